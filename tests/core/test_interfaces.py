"""What the base classes declare, so the framework never probes with getattr/hasattr."""

import json

import numpy as np

import adaptix
from adaptix import Adapter, Gait, ParameterSpace, ParameterSpec, Plant


class Counting(Adapter):
    def _propose(self):
        return self.space.initial()

    def _observe(self, values, cost):
        pass

    def _state(self):
        return {}

    def _load_state(self, state):
        pass


class Still(Gait):
    def parameters(self):
        return []

    def stride_period_s(self, values_si):
        return 1.0

    def targets(self, t_s, values_si):
        return np.zeros(4)


def test_every_interface_imports_from_adaptix():
    for name in ("Adapter", "AdapterError", "CostMetric", "Gait", "Plant", "Settings", "ParameterSpace",
                 "ParameterSpec", "BlockRecord", "MotorConstants", "PaperConditions", "SettingsChange", "hookimpl"):
        assert name in adaptix.__all__ and getattr(adaptix, name) is not None


def test_adapter_counts_the_costs_it_was_told_and_keeps_the_count_in_its_state():
    space = ParameterSpace([ParameterSpec(name="x", initial=1.0, lower=0.0, upper=2.0, step=0.1)])
    a = Counting(space)
    assert a.blocks_told == 0
    for cost in (0.3, 0.2, 0.1):
        a.ask()
        a.tell(cost)
    a.ask()  # a pending ask is not a told block
    assert a.blocks_told == 3
    b = Counting(space)
    b.load_state_dict(json.loads(json.dumps(a.state_dict())))
    assert b.blocks_told == 3 and b.state_dict() == a.state_dict()
    old = {"pending": None, "adapter": {}}  # a checkpoint written before the count was kept
    b.load_state_dict(old)
    assert b.blocks_told == 0


def test_optional_members_have_defaults_on_the_bases():
    assert Plant.default_adapted is None and Gait.default_adapted is None
    assert Still().swing_mask(0.0, {}) is None  # the plant infers swing from the targets
    from adaptix.runs.execution import Executor, InProcessExecutor, LocalPoolExecutor, executor_slots

    assert Executor.slots is None and InProcessExecutor().slots == 1 and executor_slots(InProcessExecutor()) == 1
    assert issubclass(LocalPoolExecutor, Executor)
