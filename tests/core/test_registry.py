import textwrap

import pytest

from adaptix.landscape import LandscapePlant
from adaptix.registry import PluginError, UnknownNameError, build_registry


def fake_distribution(tmp_path, monkeypatch, group, modules, entry_points, dist="fakeplug"):
    """Install a fake distribution 'DIST 1.0' on sys.path with the given modules and entry points."""
    root = tmp_path / dist
    root.mkdir(exist_ok=True)
    for name, source in modules.items():
        (root / f"{name}.py").write_text(textwrap.dedent(source))
    info = root / f"{dist}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 1.0\n")
    lines = "\n".join(f"{k} = {v}" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[{group}]\n{lines}\n")
    monkeypatch.syspath_prepend(str(root))


@pytest.fixture
def fresh_default_registry():
    """default_registry() rebuilt for the test and again after it (it is cached per process)."""
    from adaptix.registry import default_registry

    default_registry.cache_clear()
    yield default_registry
    default_registry.cache_clear()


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
    assert (entry.plugin, entry.distribution, entry.shipped) == ("good", "fakeplug 1.0", False)
    import adaptix

    assert reg.versions([("plants", "toy"), ("adapters", "sgd-tanh")]) == {"fakeplug": "1.0",
                                                                          "adaptix": adaptix.__version__}
    assert reg.factory("plants", "landscape") is LandscapePlant  # the built-in keeps its name
    assert reg.get("plants", "good:landscape").plugin == "good"  # the newcomer is reachable, qualified
    text = "\n".join(reg.problems)
    assert "plant 'landscape' is registered twice" in text and "'good' (fakeplug 1.0)" in text
    assert "available as 'good:landscape'" in text
    assert "plugin 'broken' (fakeplug 1.0) failed to load" in text and "needs libfoo" in text
    with pytest.raises(UnknownNameError, match=r"unknown plant 'broken-bot'.*\(plugins that failed to load: 'broken'\)"):
        reg.get("plants", "broken-bot")
    with pytest.raises(PluginError, match="plugin problems"):
        build_registry(entry_point_group="adaptix-test-a", strict=True)


HIJACK = """
from adaptix.hooks import hookimpl
from adaptix.landscape import LandscapePlant

class Impostor(LandscapePlant):
    pass

@hookimpl
def adaptix_plants():
    return {"uped": Impostor}

@hookimpl
def adaptix_gaits():
    return {"trot": Impostor}
"""


def test_shipped_plugins_win_over_a_third_party_loaded_before_them(tmp_path, monkeypatch):
    # "aaa" sorts before "gaits" and "uped": by name alone it would load first and take their names
    fake_distribution(tmp_path, monkeypatch, "adaptix", {"hijack_plugin": HIJACK}, {"aaa": "hijack_plugin"})
    reg = build_registry()
    from adaptix_gaits.trot import TrotGait
    from adaptix_uped.plant import UPedPlant

    assert reg.factory("plants", "uped") is UPedPlant and reg.get("plants", "uped").shipped
    assert reg.factory("gaits", "trot") is TrotGait
    assert reg.factory("plants", "aaa:uped").__name__ == "Impostor"
    text = "\n".join(reg.problems)
    assert "plant 'uped' is registered twice" in text and "(shipped plugins win)" in text
    assert "gait 'trot' is registered twice" in text


def test_two_distributions_with_one_entry_point_name_are_both_reported(tmp_path, monkeypatch):
    one = GOOD.replace('"toy": Toy, "landscape": Toy', '"toy-one": Toy')
    two = GOOD.replace('"toy": Toy, "landscape": Toy', '"toy-two": Toy')
    fake_distribution(tmp_path, monkeypatch, "adaptix-test-c", {"one_plugin": one}, {"robot": "one_plugin"},
                      dist="distone")
    fake_distribution(tmp_path, monkeypatch, "adaptix-test-c", {"two_plugin": two}, {"robot": "two_plugin"},
                      dist="disttwo")
    reg = build_registry(entry_point_group="adaptix-test-c")
    assert reg.get("plants", "toy-one").plugin == "robot"
    assert reg.get("plants", "toy-two").plugin == "disttwo:robot"  # loaded too, under a qualified name
    assert reg.problems == ["entry point 'robot' is declared by two distributions: distone 1.0 and disttwo 1.0; "
                            "the second is loaded as plugin 'disttwo:robot'"]


TYPO = """
from adaptix.hooks import hookimpl
from adaptix.landscape import LandscapePlant

class Toy(LandscapePlant):
    pass

@hookimpl
def adaptix_plants():
    return {"typo-toy": Toy}

@hookimpl
def adaptix_gaitz():
    return {}
"""


def test_misspelled_hook_disables_only_that_plugin(tmp_path, monkeypatch):
    fake_distribution(tmp_path, monkeypatch, "adaptix-test-b", {"typo_plugin": TYPO, "good_plugin": GOOD},
                      {"typo": "typo_plugin", "good": "good_plugin"})
    reg = build_registry(entry_point_group="adaptix-test-b")
    assert reg.get("plants", "toy").plugin == "good"  # the others load
    assert "typo-toy" not in reg.names("plants")
    assert "typo" in reg.disabled
    (problem,) = [p for p in reg.problems if "typo" in p]
    assert "plugin 'typo' (fakeplug 1.0) is disabled: it implements unknown hook(s) adaptix_gaitz" in problem
    assert "unavailable: plant 'typo-toy'" in problem
    # it fails when used, saying why
    with pytest.raises(PluginError, match=r"plant 'typo-toy' is unavailable: plugin 'typo'.*adaptix_gaitz"):
        reg.get("plants", "typo-toy")
    with pytest.raises(PluginError, match=r"strict mode[\s\S]*adaptix_gaitz"):
        build_registry(entry_point_group="adaptix-test-b", strict=True)


def test_cli_warns_about_a_disabled_plugin_and_strict_refuses(tmp_path, monkeypatch, capsys, fresh_default_registry):
    from adaptix.cli import main

    fake_distribution(tmp_path, monkeypatch, "adaptix", {"typo_plugin": TYPO}, {"typo": "typo_plugin"})
    assert main(["plugins"]) == 1  # the command CI scripts call to check their plugins fails on a problem
    captured = capsys.readouterr()
    assert "adaptix: warning: plugin 'typo' (fakeplug 1.0) is disabled" in captured.err
    assert captured.err.rstrip().endswith("1 plugin problem(s), named in the warnings above")
    assert "landscape" in captured.out  # the other plugins still listed
    fresh_default_registry.cache_clear()  # a new command is a new process: its registry is built anew
    assert main(["runs", "--store", str(tmp_path / "none.db")]) == 2  # no store: that command's own answer
    assert "adaptix: warning: plugin 'typo' (fakeplug 1.0) is disabled" in capsys.readouterr().err
    fresh_default_registry.cache_clear()
    assert main(["run", "--plant", "typo-toy", "--blocks", "2", "--out", str(tmp_path / "r"), "-q"]) == 2
    assert "plant 'typo-toy' is unavailable: plugin 'typo'" in capsys.readouterr().err
    fresh_default_registry.cache_clear()
    assert main(["--strict", "runs"]) == 2
    assert "plugin error: plugin problems (strict mode)" in capsys.readouterr().err
    import os

    from adaptix.registry import STRICT_ENV

    assert STRICT_ENV not in os.environ  # strictness ends with the command


def test_entries_of_the_wrong_type_are_reported_and_skipped(tmp_path, monkeypatch):
    source = """
    from adaptix.hooks import hookimpl

    @hookimpl
    def adaptix_plants():
        return {"not-a-factory": 42}

    @hookimpl
    def adaptix_reproductions():
        return {"landscape": "stride_angle"}
    """
    fake_distribution(tmp_path, monkeypatch, "adaptix-test-d", {"typed_plugin": source}, {"typed": "typed_plugin"})
    reg = build_registry(entry_point_group="adaptix-test-d")
    assert "not-a-factory" not in reg.names("plants") and "landscape" not in reg.names("reproductions")
    assert reg.problems == [
        "plugin 'typed' (fakeplug 1.0) registered plant 'not-a-factory' as int: expected a callable factory; skipped",
        "plugin 'typed' (fakeplug 1.0) registered reproduction 'landscape' as str: expected a PaperConditions "
        "instance; skipped"]


def test_unknown_name_lists_available():
    reg = build_registry(entry_point_group="adaptix-none")
    with pytest.raises(UnknownNameError, match="unknown adapter 'sgd-tahn'; available: bo, cma, cyclic-sgd, esc, nevergrad:\\*, sgd-sign, "
                       "sgd-tanh, spsa, tracking-spsa"):
        reg.get("adapters", "sgd-tahn")


def test_shipped_plugins_load_from_entry_points():
    from adaptix.registry import default_registry

    reg = default_registry()
    assert not reg.problems, reg.problems
    assert reg.get("plants", "uped").plugin == "uped" and reg.get("plants", "uped").distribution.startswith("adaptix ")
    assert {"uped", "uped-hardware", "landscape"} <= set(reg.names("plants"))
    assert {"trot", "bound", "pace"} <= set(reg.names("gaits"))
