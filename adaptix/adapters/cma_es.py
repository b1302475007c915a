"""CMA-ES through pycma (the ``cma`` package; Hansen 2016), one candidate per block.

pycma samples a population of ``popsize`` candidates per generation; each
candidate is walked for one block, in the order pycma returned them, and the
generation is told once its last candidate has a cost. The search runs in the
unit box (``common.UnitBox``) with pycma's own bound handling, so ``sigma0`` is a
fraction of each range; proposals are projected onto the bounds as well.

Seeding: pycma draws from ``numpy.random`` unless given a sampler, so it gets
its own generator (``_Randn``, a seeded ``numpy.random.Generator``) and its
``seed`` option is left unset, so it never reseeds the global generator.

State: pycma's ``CMAEvolutionStrategy`` has no plain state; it pickles
exactly, generator included, so the JSON state holds it as base64 of its
pickle (``common.pack``) beside the generation's candidates and costs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ..parameters import ParameterSpace
from .base import Adapter
from .common import UnitBox, options_model, pack, require, unpack


class CMAOptions(BaseModel):
    model_config = ConfigDict(extra="forbid")

    sigma0: float = Field(default=0.2, gt=0, le=1, description="initial step size, fraction of each range")
    popsize: int | None = Field(default=None, ge=2, description="candidates per generation (None: pycma's 4 + 3 ln N)")


class _Randn:
    """A seeded standard-normal sampler in the call form pycma expects, ``randn(*shape)``."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


class CMAES(Adapter):
    """pycma's CMA-ES, one candidate per block."""

    def __init__(self, space: ParameterSpace, options: Mapping | CMAOptions | None = None, seed: int = 0):
        super().__init__(space)
        cma = require("cma", "cma")
        self.options = options_model(CMAOptions, options)
        self.box = UnitBox(space)
        self.seed = seed
        n = len(space)
        inopts = {"bounds": [[0.0] * n, [1.0] * n], "seed": math.nan, "verbose": -9, "randn": _Randn(seed)}
        if self.options.popsize is not None:
            inopts["popsize"] = self.options.popsize
        if n == 1:
            # pycma refuses N = 1 (it needs N >= 2); a second, dummy coordinate that no cost depends on.
            inopts["bounds"] = [[0.0, 0.0], [1.0, 1.0]]
        x0 = self.box.initial() + ([0.5] if n == 1 else [])
        self._es = cma.CMAEvolutionStrategy(x0, self.options.sigma0, inopts)
        self._candidates: list[list[float]] = []
        self._costs: list[float] = []

    def _propose(self) -> dict[str, float]:
        if not self._candidates:
            self._candidates = [[float(v) for v in c] for c in self._es.ask()]
            self._costs = []
        return self.box.from_unit(self._candidates[len(self._costs)][: len(self.space)])

    def _observe(self, values: Mapping[str, float], cost: float) -> None:
        self._costs.append(cost)
        if len(self._costs) == len(self._candidates):
            self._es.tell([np.array(c) for c in self._candidates], list(self._costs))
            self._candidates, self._costs = [], []

    def _state(self) -> dict[str, Any]:
        return {"es_pickle_b64": pack(self._es), "candidates": [list(c) for c in self._candidates],
                "costs": list(self._costs)}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        self._es = unpack(state["es_pickle_b64"], "cma")
        self._candidates = [[float(v) for v in c] for c in state["candidates"]]
        self._costs = [float(c) for c in state["costs"]]

    def describe(self) -> dict[str, Any]:
        return {"options": self.options.model_dump(), "popsize": int(self._es.popsize), "library": "cma"}
