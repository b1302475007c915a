"""adaptix.sim holds the simulation helpers; their old top-level paths re-export them for one release."""

import importlib

import pytest


@pytest.mark.parametrize("name", ["ground", "dart_world", "simulated", "animation"])
def test_the_old_path_re_exports_the_new_module(name):
    old, new = importlib.import_module(f"adaptix.{name}"), importlib.import_module(f"adaptix.sim.{name}")
    assert old.__all__ == new.__all__ and new.__all__
    for attribute in new.__all__:
        assert getattr(old, attribute) is getattr(new, attribute), attribute
