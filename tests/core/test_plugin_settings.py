"""A plugin factory that cannot take what the config gives it: one line naming the plugin,
its distribution, what it was given and what it accepts; exit status 2, no traceback."""

from __future__ import annotations

import pytest

from adaptix.cli import main
from adaptix.registry import build_registry
from adaptix.runs.config import ConfigError, RunConfig
from adaptix.runs.resolve import resolve

from test_registry import fake_distribution  # tests/core is on sys.path (rootdir-relative imports)

# A cost metric in the first release's style: a class without settings (``__init__(self)``).
NO_SETTINGS_METRIC = """
import numpy as np
from adaptix.hooks import hookimpl
from adaptix.metrics import CostMetric


class RmsCurrentPerSpeed(CostMetric):
    def __init__(self):
        super().__init__()

    def compute(self, record):
        return float(np.sqrt(np.mean(record.motor_current_a ** 2)) / max(record.forward_speed_m_s, 1e-9))


@hookimpl
def adaptix_metrics():
    return {"rms-current": RmsCurrentPerSpeed}
"""


@pytest.fixture
def registry(tmp_path, monkeypatch):
    fake_distribution(tmp_path, monkeypatch, "adaptix-test-settings", {"rms_metric_plugin": NO_SETTINGS_METRIC},
                      {"rms": "rms_metric_plugin"}, dist="rmsmetric")
    return build_registry(entry_point_group="adaptix-test-settings")


def test_a_metric_without_settings_builds_with_no_options(registry):
    setup = resolve(RunConfig(plant="landscape", metric="rms-current", blocks=2), registry, build_adapter=False)
    try:
        assert type(setup.metric).__name__ == "RmsCurrentPerSpeed"
    finally:
        setup.close()


def test_options_to_a_metric_without_settings_name_plugin_and_distribution(registry):
    config = RunConfig(plant="landscape", metric="rms-current", metric_options={"window": 3}, blocks=2)
    with pytest.raises(ConfigError) as exc:
        resolve(config, registry, build_adapter=False)
    assert str(exc.value) == ("metric 'rms-current' (plugin 'rms', rmsmetric 1.0) takes no settings, "
                              "but metric_options gives window")


def test_an_unknown_plant_setting_names_what_the_plant_accepts():
    config = RunConfig(plant="landscape", plant_settings={"no_such_setting": 1.0}, blocks=2)
    with pytest.raises(ConfigError) as exc:
        resolve(config)
    text = str(exc.value)
    assert "plant_settings.no_such_setting" in text
    assert "plant 'landscape' (plugin 'adaptix.builtin', adaptix " in text
    assert "it accepts: " in text and "noise_std" in text


def test_the_cli_refuses_it_in_one_line_with_exit_2(registry, monkeypatch, tmp_path, capsys):
    monkeypatch.setattr("adaptix.registry.default_registry", lambda: registry)
    monkeypatch.setattr("adaptix.runs.resolve.default_registry", lambda: registry)
    code = main(["run", "--plant", "landscape", "--blocks", "2", "--set", "metric=rms-current",
                 "--set", "metric_options.window=3", "--out", str(tmp_path / "out"), "--store",
                 str(tmp_path / "s.db")])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    assert "takes no settings, but metric_options gives window" in err

