import textwrap

import pytest

from adaptix.landscape import LandscapePlant
from adaptix.registry import PluginError, UnknownNameError, build_registry


def fake_distribution(tmp_path, monkeypatch, group, modules, entry_points):
    """Install a fake distribution 'fakeplug 1.0' on sys.path with the given modules and entry points."""
    for name, source in modules.items():
        (tmp_path / f"{name}.py").write_text(textwrap.dedent(source))
    info = tmp_path / "fakeplug-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fakeplug\nVersion: 1.0\n")
    lines = "\n".join(f"{k} = {v}" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[{group}]\n{lines}\n")
    monkeypatch.syspath_prepend(str(tmp_path))


GOOD = """
from adaptix.hooks import hookimpl
from adaptix.landscape import LandscapePlant

class Toy(LandscapePlant):
    pass

@hookimpl
def adaptix_plants():
    return {"toy": Toy, "landscape": Toy}
"""


def test_builtins_register_through_hooks():
    reg = build_registry(entry_point_group="adaptix-none")
    assert reg.factory("plants", "landscape") is LandscapePlant
    assert {"sgd-tanh", "sgd-sign", "cyclic-sgd"} <= set(reg.names("adapters"))
    assert {"electrical-cot", "reported"} <= set(reg.names("metrics"))
    assert reg.get("plants", "landscape").distribution == "adaptix (built-in)"
    assert not reg.problems


def test_third_party_plugin_duplicates_and_broken_imports(tmp_path, monkeypatch):
    fake_distribution(
        tmp_path, monkeypatch, "adaptix-test-a",
        {"good_plugin": GOOD, "broken_plugin": "raise ImportError('needs libfoo')\n"},
        {"good": "good_plugin", "broken": "broken_plugin"},
    )
    reg = build_registry(entry_point_group="adaptix-test-a")
    entry = reg.get("plants", "toy")
    assert (entry.plugin, entry.distribution) == ("good", "fakeplug 1.0")
    assert reg.factory("plants", "landscape") is LandscapePlant  # first registration wins
    text = "\n".join(reg.problems)
    assert "plant 'landscape' is registered twice" in text and "'good' (fakeplug 1.0)" in text
    assert "plugin 'broken' (fakeplug 1.0) failed to load" in text and "needs libfoo" in text


def test_misspelled_hook_fails_loudly(tmp_path, monkeypatch):
    source = """
    from adaptix.hooks import hookimpl

    @hookimpl
    def adaptix_plantz():
        return {}
    """
    fake_distribution(tmp_path, monkeypatch, "adaptix-test-b", {"typo_plugin": source}, {"typo": "typo_plugin"})
    with pytest.raises(PluginError, match=r"plugin 'typo' \(fakeplug 1.0\) implements an unknown hook.*adaptix_plantz"):
        build_registry(entry_point_group="adaptix-test-b")


def test_unknown_name_lists_available():
    reg = build_registry(entry_point_group="adaptix-none")
    with pytest.raises(UnknownNameError, match="unknown adapter 'sgd-tahn'; available: cyclic-sgd, sgd-sign, sgd-tanh"):
        reg.get("adapters", "sgd-tahn")


def test_shipped_plugins_load_from_entry_points():
    from adaptix.registry import default_registry

    reg = default_registry()
    assert not reg.problems, reg.problems
    assert reg.get("plants", "uped").plugin == "uped" and reg.get("plants", "uped").distribution.startswith("adaptix ")
    assert {"uped", "uped-hardware", "landscape"} <= set(reg.names("plants"))
    assert {"trot", "bound", "pace"} <= set(reg.names("gaits"))
