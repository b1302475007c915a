"""Solo-12 is a package of the root ``adaptix`` distribution, registered through the
``adaptix`` entry-point group as a third party's plugin; the installed metadata names no
folder of this machine; without example-robot-data (the ``solo`` extra) only ``solo12``
fails, in one line naming the extra."""

import importlib.metadata as md
from pathlib import Path

import pytest

from adaptix.cli import main
from adaptix.registry import build_registry
from adaptix_solo import description

ROOT = Path(__file__).resolve().parents[2]


def test_solo_registers_through_the_entry_point_group_of_the_adaptix_distribution():
    (entry_point,) = md.distribution("adaptix").entry_points.select(group="adaptix", name="solo")
    assert entry_point.value == "adaptix_solo.plugin"
    with pytest.raises(md.PackageNotFoundError):  # no separate distribution (a second "solo" entry point)
        md.distribution("adaptix-solo")
    registry = build_registry()
    assert not registry.problems
    for kind in ("plants", "benchmarks"):
        entry = registry.get(kind, "solo12")
        assert (entry.plugin, entry.distribution_name, entry.shipped) == ("solo", "adaptix", True)


def test_the_installed_metadata_names_no_folder_of_this_machine():
    dist = md.distribution("adaptix")
    requirements = dist.requires or []
    assert not [r for r in requirements if "@" in r]  # no direct reference (file://...) among the dependencies
    assert 'example-robot-data>=6.0; extra == "solo"' in requirements  # the big wheel only with [solo] (and [test])
    # direct_url.json records where pip installed from, by design (PEP 610); nothing else may
    metadata_files = [f for f in dist.files if f.parent.name.endswith(".dist-info") and f.name != "direct_url.json"]
    assert {f.name for f in metadata_files} >= {"METADATA", "entry_points.txt"}
    for f in metadata_files:
        text = f.read_text()
        assert str(ROOT) not in text and "file:" not in text, f


def test_without_robot_data_only_solo12_fails_in_one_line_naming_the_extra(monkeypatch, tmp_path, capsys):
    # as if example-robot-data were not installed: its distribution is not found
    monkeypatch.setattr(description, "ROBOT_DATA_DISTRIBUTION", "example-robot-data-not-installed")
    assert not build_registry().problems  # the plugin itself loads
    code = main(["run", "--plant", "solo12", "--blocks", "1", "--no-plots", "--out", str(tmp_path / "solo"),
                 "--store", str(tmp_path / "s.db")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.count("\n") == 0 and "the 'solo' extra of adaptix" in err, err
    assert main(["run", "--plant", "landscape", "--blocks", "1", "--no-plots", "-q", "--out", str(tmp_path / "land"),
                 "--store", str(tmp_path / "s.db")]) == 0
