"""Bayesian optimisation through optuna's ask/tell interface, one trial per block.

``sampler = "tpe"`` (the default) is optuna's TPESampler; ``"gp"`` is its
GPSampler, which needs PyTorch (not part of ``adaptix[peers]``: install
``torch`` as well). Each parameter is a ``FloatDistribution`` over the unit
box (``common.UnitBox``), so the sampler sees the same problem whatever the working
units. The first trial is the parameters' initial values (``enqueue_trial``),
so every adapter starts where the robot starts.

State: an optuna ``Study`` (in-memory storage, sampler and its generator)
has no plain state; it pickles exactly, so the JSON state holds it as base64
of its pickle (``common.pack``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from ..parameters import ParameterSpace
from .base import Adapter
from .common import MissingLibraryError, UnitBox, options_model, pack, require, unpack


class BOOptions(BaseModel):
    model_config = ConfigDict(extra="forbid")

    sampler: Literal["tpe", "gp"] = "tpe"
    n_startup_trials: int = Field(default=10, ge=1, description="random trials before the model is used")


class BayesianOptimisation(Adapter):
    """optuna ask/tell with a TPE or GP sampler."""

    def __init__(self, space: ParameterSpace, options: Mapping | BOOptions | None = None, seed: int = 0):
        super().__init__(space)
        optuna = require("optuna", "bo")
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self.options = options_model(BOOptions, options)
        self.box = UnitBox(space)
        self.seed = seed
        if self.options.sampler == "gp":
            try:
                import torch  # noqa: F401  (GPSampler imports it lazily, too late for a clear message)
            except ImportError:
                raise MissingLibraryError("the 'bo' adapter's sampler 'gp' needs PyTorch: pip install torch") from None
            sampler = optuna.samplers.GPSampler(seed=seed, n_startup_trials=self.options.n_startup_trials)
        else:
            sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=self.options.n_startup_trials)
        self._study = optuna.create_study(direction="minimize", sampler=sampler)
        self._distributions = {name: optuna.distributions.FloatDistribution(0.0, 1.0) for name in space.names}
        self._study.enqueue_trial(dict(zip(space.names, self.box.initial())))
        self._trial = None

    def _propose(self) -> dict[str, float]:
        self._trial = self._study.ask(self._distributions)
        return self.box.from_unit([self._trial.params[n] for n in self.space.names])

    def _observe(self, values: Mapping[str, float], cost: float) -> None:
        self._study.tell(self._trial, cost)
        self._trial = None

    def _state(self) -> dict[str, Any]:
        # between ask and tell the open trial is part of the study and pickles with it
        return {"study_pickle_b64": pack((self._study, self._trial))}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        self._study, self._trial = unpack(state["study_pickle_b64"], "optuna")

    def describe(self) -> dict[str, Any]:
        return {"options": self.options.model_dump(), "library": "optuna"}
