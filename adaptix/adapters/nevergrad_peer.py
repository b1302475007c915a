"""Any nevergrad optimiser by name (``nevergrad:OnePlusOne``, ``nevergrad:NGOpt``,
``nevergrad:TBPSA``, ...), one candidate per block.

The parametrization is an ``Array`` over the unit box (``common.UnitBox``)
starting at the parameters' initial values, its random state seeded with the
adapter's seed. ``budget`` is the number of blocks the optimiser plans for
(some optimisers pick their strategy from it).

State: a nevergrad optimiser has no plain state; it pickles exactly
(parametrization and random state included), so the JSON state holds it as
base64 of its pickle (``common.pack``) beside the open candidate.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ..parameters import ParameterSpace
from .base import Adapter
from .common import UnitBox, options_model, pack, require, unpack


class NevergradOptions(BaseModel):
    model_config = ConfigDict(extra="forbid")

    # not NGOpt: with numpy >= 2.4 its metamodel step fails after ~100 candidates (nevergrad 1.0.12
    # converts a 1-element array with float()); it works by name, for shorter runs
    optimizer: str = Field(default="OnePlusOne", description="a name of nevergrad.optimizers.registry")
    budget: int = Field(default=300, ge=1, description="blocks the optimiser plans for")
    sigma: float = Field(default=0.1, gt=0, le=1, description="initial mutation scale, fraction of each range")


class NevergradAdapter(Adapter):
    """A nevergrad optimiser chosen by name (options ``optimizer``, or the registered name's suffix)."""

    def __init__(self, space: ParameterSpace, options: Mapping | NevergradOptions | None = None, seed: int = 0):
        super().__init__(space)
        ng = require("nevergrad", "nevergrad")
        self.options = options_model(NevergradOptions, options)
        name = self.options.optimizer
        if name not in ng.optimizers.registry:
            close = sorted(k for k in ng.optimizers.registry if k.lower().startswith(name[:3].lower()))[:10]
            raise ValueError(f"nevergrad has no optimizer {name!r}" + (f"; similar: {', '.join(close)}" if close else ""))
        self.box = UnitBox(space)
        self.seed = seed
        param = ng.p.Array(init=np.array(self.box.initial()), lower=0.0, upper=1.0)
        param.set_mutation(sigma=self.options.sigma)
        param.random_state = np.random.RandomState(seed % 2**32)
        self._opt = ng.optimizers.registry[name](parametrization=param, budget=self.options.budget, num_workers=1)
        self._candidate = None

    @classmethod
    def named(cls, optimizer: str):
        """The factory of ``nevergrad:<optimizer>``: this adapter with that optimizer."""

        def factory(space: ParameterSpace, options: Mapping | None = None, seed: int = 0) -> NevergradAdapter:
            return cls(space, {**dict(options or {}), "optimizer": optimizer}, seed)

        factory.__qualname__ = factory.__name__ = f"NevergradAdapter[{optimizer}]"
        return factory

    def _propose(self) -> dict[str, float]:
        self._candidate = self._opt.ask()
        return self.box.from_unit(np.clip(self._candidate.value, 0.0, 1.0))

    def _observe(self, values: Mapping[str, float], cost: float) -> None:
        self._opt.tell(self._candidate, cost)
        self._candidate = None

    def _state(self) -> dict[str, Any]:
        return {"optimizer_pickle_b64": pack((self._opt, self._candidate))}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        self._opt, self._candidate = unpack(state["optimizer_pickle_b64"], "nevergrad")

    def describe(self) -> dict[str, Any]:
        return {"options": self.options.model_dump(), "library": "nevergrad"}
