"""The old import paths of the moved modules (adaptix/_moved.py): they still import, warn, and give the new
modules' objects."""

from __future__ import annotations

import importlib
import sys

import pytest

from adaptix._moved import MOVED


def _import_fresh(name: str, monkeypatch):
    monkeypatch.delitem(sys.modules, name, raising=False)
    with pytest.warns(DeprecationWarning, match=rf"{name} moved to {MOVED[name][0]}"):
        return importlib.import_module(name)


@pytest.mark.parametrize("old", sorted(MOVED))
def test_every_old_name_imports_with_a_warning(old, monkeypatch):
    module = _import_fresh(old, monkeypatch)
    heirs = [importlib.import_module(h) for h in MOVED[old]]
    for heir in heirs:  # every public name of every heir is there under the old name
        for name in (n for n in vars(heir) if not n.startswith("_")):
            assert getattr(module, name) is getattr(heir, name), f"{old}.{name}"


def test_a_module_moved_whole_is_the_new_module(monkeypatch):
    import adaptix.runs.store

    store = _import_fresh("adaptix.store", monkeypatch)
    assert store is adaptix.runs.store
    assert store.__name__ == "adaptix.runs.store"  # the new module's own identity is untouched


def test_a_split_module_reads_each_name_from_its_new_home(monkeypatch):
    from adaptix.runs import config, resolve, setup

    old = _import_fresh("adaptix.config", monkeypatch)
    assert (old.RunConfig, old.Setup, old.resolve) == (config.RunConfig, setup.Setup, resolve.resolve)
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        old.not_a_name
    assert old.__spec__.name == "adaptix.config" and not hasattr(old, "__file__")


def test_from_import_of_an_old_path(monkeypatch):
    from adaptix.runs.signals import signals_deferred

    monkeypatch.delitem(sys.modules, "adaptix.run", raising=False)
    with pytest.warns(DeprecationWarning, match="adaptix.run moved to adaptix.runs.run and adaptix.runs.signals"):
        from adaptix.run import signals_deferred as old
    assert old is signals_deferred


def test_names_that_did_not_move_are_not_found():
    from adaptix._moved import MovedModuleFinder

    assert MovedModuleFinder().find_spec("adaptix.runs.config") is None
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("adaptix.no_such_module")
