"""adaptix.sim holds the simulation helpers; their old top-level paths still import them for one release
(adaptix/_moved.py, with no module file left at the top level)."""

import importlib
import warnings

import pytest


@pytest.mark.parametrize("name", ["ground", "dart_world", "simulated", "animation"])
def test_the_old_path_re_exports_the_new_module(name):
    with warnings.catch_warnings():  # the old path warns once per process (tests/core/test_moved.py)
        warnings.simplefilter("ignore", DeprecationWarning)
        old = importlib.import_module(f"adaptix.{name}")
    new = importlib.import_module(f"adaptix.sim.{name}")
    assert old.__all__ == new.__all__ and new.__all__
    for attribute in new.__all__:
        assert getattr(old, attribute) is getattr(new, attribute), attribute
