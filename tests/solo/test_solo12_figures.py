"""examples/solo12_figures.py: docs/solo12.md's trot tables from the CSVs of docs/solo12/, and those CSVs
from a run store. A small made-up store whose numbers are known, and the committed CSVs against the doc."""

import importlib.util
import math
from pathlib import Path

from adaptix.runs.loop import BlockRow
from adaptix.runs.store import RunStore

from doc_tables import markdown_tables

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("solo12_figures", ROOT / "examples" / "solo12_figures.py")
solo12_figures = importlib.util.module_from_spec(spec)
spec.loader.exec_module(solo12_figures)

VALUES = {"stride_angle": 10.04, "knee_stiffness": 9.96, "knee_rest_angle": 40.4, "step_height": 5.126}
EXTRAS = {"swing_contact_share": 0.25, "eq5_joule_w": 20.0, "eq5_positive_mechanical_w": 4.0,
          "eq5_negative_mechanical_w": 2.5}


def block(n: int, cost: float, valid: bool = True, attempt: int = 0) -> BlockRow:
    return BlockRow(block=n, attempt=attempt, values=VALUES, cost=cost if valid else math.nan, valid=valid,
                    invalid_reason="" if valid else "fell", told_cost=cost if valid else math.nan,
                    noiseless_cost=cost, mean_velocity_m_s=0.4, extras=EXTRAS)


def test_a_stored_monte_carlo_and_sweep_give_their_tables(tmp_path):
    with RunStore(tmp_path / "s.db") as store:
        mc = store.create_experiment("montecarlo", "mc", {"runs": 2}, 1)
        # run 0: 4.0 to block 200, then 2.0 / 2.2 in turn; its first block walked on the second attempt
        run0 = [block(1, 4.0, valid=False), block(1, 4.0, attempt=1)] + [
            block(b, 4.0 if b <= 200 else 2.0 + 0.2 * (b % 2)) for b in range(2, 301)]
        store.save_result(mc, "run=0000", {"aborted": None}, run0)
        store.save_result(mc, "run=0001", {"aborted": None}, [block(b, 3.0) for b in range(1, 301)])
        sweep = store.create_experiment("sweep", "sweep", {}, 1)
        for rest, cost, invalid in ((60.0, 2.0, 1), (80.0, 3.0, 0)):  # the lower point fell once
            store.save_result(sweep, f"knee_rest_angle={rest},step_height=5.0",
                              {"point": {"knee_rest_angle": rest, "step_height": 5.0}, "mean_cost": cost,
                               "cost_std": 0.1, "blocks": 4, "invalid_blocks": invalid, "mean_velocity_m_s": 0.4})
    solo12_figures.export({"montecarlo-datasheet": (str(tmp_path / "s.db"), mc),
                           "sweep-datasheet": (str(tmp_path / "s.db"), sweep)}, tmp_path)
    text = solo12_figures.tables(tmp_path)
    assert "| 0 | 4.00 | 2.10 | 0.40 -> 0.40 | 0.25 -> 0.25 | 1 | 10.0 deg, 10.0 N m/rad, 40 deg, 5.1 cm |" in text
    assert "| 1 | 3.00 | 3.00 |" in text
    # blocks 201-300: the mean over both runs 2.55; the std the root of the mean per-run variance,
    # sqrt((0.01 x 100/99 + 0) / 2) = 0.071
    assert "blocks 201-300): CoT 2.55 +- 0.07, stride angle 10.0 +- 0.0 deg" in text
    assert "| 60 deg | 2.00 (0.40; 1 invalid block) |" in text and "| 80 deg | **3.00** (0.40) |" in text


def test_an_online_run_that_aborts_and_one_that_does_not(tmp_path):
    header = "block,attempt,valid,invalid_reason,cost,mean_velocity_m_s,knee_rest_angle\n"
    # 30 blocks at CoT 3 then 2 (one retried), then block 31 fails four times in a row: the abort
    (tmp_path / "online-a.csv").write_text(header + "".join(
        f"{b},0,1,,{3.0 if b <= 20 else 2.0},0.3,50\n" if b != 5 else "5,0,0,trunk tilted beyond 40.0 deg,nan,nan,50\n"
        "5,1,1,,3.0,0.3,50\n" for b in range(1, 31)) + "".join(
        f"31,{a},0,\"did not walk: 0.01 m/s, below min_forward_velocity_m_s = 0.05 m/s\",nan,nan,61.6\n"
        for a in range(4)))
    (tmp_path / "online-b.csv").write_text(header + "".join(f"{b},0,1,,{4.0 if b <= 100 else 3.0},0.4,50\n"
                                                           for b in range(1, 201)))
    text = solo12_figures.online_table(sorted(tmp_path.glob("online-*.csv")))
    # first 20: 3.0; the last 100 are all 30 blocks: (20 x 3 + 10 x 2) / 30 = 2.67
    assert ("| online-a | 31 | 5 of 35 (trunk tilted 1, did not walk 4; the abort at a knee rest angle of 62 deg) "
            "| 3.00 -> 2.67 over its 30 blocks | 0.30 |") in text
    assert "| online-b | - (200 blocks) | 0 of 200 | 4.00 -> 3.00 (-25%) | 0.40 |" in text


def test_the_docs_tables_are_what_the_committed_csvs_print():
    doc = markdown_tables((ROOT / "docs" / "solo12.md").read_text())
    *printed, online = markdown_tables(solo12_figures.tables(solo12_figures.SOLO12_DIR))
    assert len(printed) == 4  # the single runs, two Monte Carlos, the sweeps
    missing = [table for table in printed if table not in doc]
    assert not missing, "docs/solo12.md no longer shows these tables as examples/solo12_figures.py prints them"
    # the online runs' table: the doc's rows name the run by its command, the script by its CSV
    def figures(table: str) -> set[str]:
        return {line.split(" | ", 1)[1] for line in table.splitlines()[2:]}
    assert any(figures(online) <= figures(table) for table in doc if table.startswith(online.splitlines()[0]))
