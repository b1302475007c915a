"""The fidelity command (python -m adaptix_uped.fidelity) that measures docs/uped.md's figures."""

import re
import pytest

from adaptix_uped import fidelity


def test_set_parses_plant_settings():
    assert fidelity._plant_settings(["dt_s=0.0005", "swing_valve=vent", "uneven=false", "description_path=a/b.toml"]) == {
        "dt_s": 0.0005, "swing_valve": "vent", "uneven": False, "description_path": "a/b.toml"}
    with pytest.raises(SystemExit, match="expected KEY=VALUE"):  # adaptix run --set's grammar and words
        fidelity._plant_settings(["dt_s"])


def test_grid_prints_cot_and_swing_contact_tables(capsys):
    fidelity.main(["grid", "--r", "15", "--p", "3", "--seeds", "0", "--blocks", "1", "--set", "cost_noise_std=0.0"])
    out = capsys.readouterr().out
    assert "| r \\ P_td | 3e5 |" in out and "swing-contact share" in out
    cot = float(out.split("minimum ")[1].split()[0])
    assert cot == pytest.approx(fidelity.evaluate(15, 3.0, 105.0, 1, (0,))["cot"], abs=5e-4)  # printed to 3 places


def test_a_variant_description_changes_the_numbers(tmp_path):
    from adaptix_robots import robot_dir

    variant = tmp_path / "variant.toml"
    text = (robot_dir("uped") / "uped.toml").read_text()
    stiffer, count = re.subn(r"^kp_a_per_rad = .*$", "kp_a_per_rad = 90.0", text, flags=re.M)
    assert count == 1
    variant.write_text(stiffer)
    base = fidelity.evaluate(15, 3.0, 105.0, 1, (0,))
    stiff = fidelity.evaluate(15, 3.0, 105.0, 1, (0,), description_path=str(variant))
    assert stiff["cot"] != base["cot"]
