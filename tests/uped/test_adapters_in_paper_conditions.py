"""examples/adapters_in_paper_conditions.py: adapters on the same seeds in one of Table 2's conditions, their
excess over the reproduction's optimum, and ``--resume`` reading the finished runs back from the store."""

import csv
import importlib.util
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "adapters_in_paper_conditions",
    Path(__file__).resolve().parents[2] / "examples" / "adapters_in_paper_conditions.py")
script = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(script)


def _table2(path: Path, optimum: float) -> Path:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["slope_deg", "omega_deg_s", "k_gnd_kn_m", "opt_cost"])
        w.writerow([0, 105, 100, optimum])
    return path


def test_two_adapters_in_one_condition_against_the_reproductions_optimum(tmp_path, capsys):
    table2 = _table2(tmp_path / "table2.csv", 0.25)
    args = ["--table2", str(table2), "--adapters", "trend-spsa,sgd-tanh", "--runs", "1", "--blocks", "6",
            "--conditions", "4", "--store", str(tmp_path / "s.db"), "--workers", "1"]
    assert script.main(args) == 0
    out = capsys.readouterr().out.splitlines()
    row = next(line for line in out if line.startswith("| slope +0 deg, omega 105 deg/s, K_gnd 100 kN/m"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1] == "0.2500"
    # from the paper's start (12 deg, 4e5 Pa) the first blocks cost well above the optimum
    excess = [float(c.split()[0]) for c in cells[2:4]]
    assert all(e > 10 for e in excess), excess
    assert cells[4] in ("yes", "no") and out[-1].endswith("in %d of 1 conditions" % (cells[4] == "yes"))
    # the same experiment again with --resume reads the stored runs: the same row
    assert script.main([*args, "--resume"]) == 0
    assert row in capsys.readouterr().out.splitlines()


def test_a_table2_without_the_condition_is_an_error(tmp_path):
    table2 = _table2(tmp_path / "table2.csv", 0.25)
    with pytest.raises(SystemExit):
        script.main(["--table2", str(table2), "--conditions", "0", "--runs", "1", "--blocks", "6",
                     "--store", str(tmp_path / "s.db"), "--workers", "1"])
