"""Every link fault is a recorded invalid block (issue #8, sections 4-5), and the
safe state is confirmed through the damaged stream (issue #22, section 1).

A :class:`~adaptix.rt.faults.FaultProxy` on 127.0.0.1 sits between the host
(a ``uped-hardware`` plant with ``link = "tcp"``) and a loopback target
serving the fake plant in its own process, and breaks one frame per test (or
two: the fault, then the safe-state exchange itself). The target writes its
own log of safety events; the host's record must say "acknowledged" exactly
when that log shows a safe-state acknowledgement leaving the target. Every
case is bounded in time by the link's timeouts and the proxy's lifetime.
"""

from __future__ import annotations

import csv
import json
import math
import multiprocessing
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from adaptix.cli import main as cli_main
from adaptix.cli.common import EXIT_FAILED
from adaptix.rt.faults import FaultProxy, FrameFault
from adaptix.rt.hardware import LinkFault
from adaptix.rt.loopback import LoopbackSpec, start_loopback_server, stop_process
from adaptix_uped.hardware import UPedHardwarePlant
from rt_fakes import VALUES_SI, FakeGait, FakePlant, assert_short_message

#: The served block sleeps this long, so that heartbeats flow while it runs (s).
BLOCK_S = 0.5
HEARTBEAT_TIMEOUT_S = 0.5
#: Long enough for the frames a delay fault holds up (3 heartbeat timeouts) to arrive after it.
SAFE_STATE_TIMEOUT_S = 2.5


@dataclass(frozen=True)
class ServedTarget:
    """A loopback target in its own process, writing its safety events to ``event_log``."""

    address: tuple[str, int]
    process: multiprocessing.process.BaseProcess
    event_log: Path

    def events(self) -> list[dict]:
        """The target's own account, once it has served its one host and exited."""
        self.process.join(5.0)
        assert not self.process.is_alive(), "the target did not end its session"
        if not self.event_log.exists():
            return []
        return [json.loads(line) for line in self.event_log.read_text().splitlines()]


@pytest.fixture
def target(tmp_path):
    """A loopback target serving the fake plant."""
    log = tmp_path / "target-events.jsonl"
    spec = LoopbackSpec(plant="rt_fakes:FakePlant", plant_settings={"misbehave": "sleep", "sleep_s": BLOCK_S},
                        event_log=str(log))
    process, port = start_loopback_server(spec)
    yield ServedTarget(("127.0.0.1", port), process, log)
    stop_process(process, 2.0)


def walk(port: int, blocks: int = 1):
    """Reset and walk ``blocks`` blocks on the target at 127.0.0.1:``port``; the records."""
    settings = {"link": "tcp", "port": port, "heartbeat_timeout_s": HEARTBEAT_TIMEOUT_S, "command_timeout_s": 0.5,
                "connect_timeout_s": 2.0, "block_timeout_s": 5.0, "safe_state_timeout_s": SAFE_STATE_TIMEOUT_S}
    with UPedHardwarePlant(settings) as plant:
        plant.reset(5)
        return [plant.run_block(FakeGait(), VALUES_SI, 2) for _ in range(blocks)]


def faulted(target: ServedTarget, faults: list[FrameFault], problem: str, *, acknowledged: bool,
            sent: bool | None = True):
    """Walk through ``faults``; check the block ends in a latched LinkFault that names ``problem``,
    that the record's acknowledgement is ``acknowledged``, and that the target's own log agrees."""
    with FaultProxy(target.address, faults, lifetime_s=20.0) as proxy:
        with pytest.raises(LinkFault, match="The fault is latched") as caught:
            walk(proxy.port)
    assert proxy.injected == faults
    record = caught.value.record
    assert not record.valid
    assert problem in record.invalid_reason, record.invalid_reason
    assert problem in str(caught.value) and "\n" not in str(caught.value)
    outcome = "safe state commanded and acknowledged" if acknowledged else "safe state commanded, not acknowledged"
    if sent:
        assert record.invalid_reason.endswith(outcome), record.invalid_reason
    if sent is not None:
        assert record.extras["safe_state_sent"] == float(sent)
    assert record.extras["safe_state_acknowledged"] == float(acknowledged)
    events = target.events()
    # The record says "acknowledged" exactly when the target says a safe-state acknowledgement left it.
    target_acknowledged = any(e["event"] == "ack" and e["of"] == "safe_state" for e in events)
    assert target_acknowledged == acknowledged, events
    if acknowledged:  # the safe state the target entered is the one commanded for this fault
        assert any(e["event"] == "safe_state" and problem in e["reason"] for e in events), events
    assert events[-1]["event"] == "safe_state", events  # the target always ends in its safe state
    return record, events


def test_an_untouched_or_slightly_delayed_link_gives_the_served_plants_record(target):
    direct = FakePlant({"misbehave": "sleep", "sleep_s": BLOCK_S})
    direct.reset(5)
    want = direct.run_block(FakeGait(), VALUES_SI, 2)
    delay = FrameFault("delay", "to_host", "block_data", delay_s=0.05)  # well inside every timeout
    with FaultProxy(target.address, [delay], lifetime_s=20.0) as proxy:
        (got,) = walk(proxy.port)
    assert proxy.injected == [delay]
    assert got.valid, got.invalid_reason
    np.testing.assert_array_equal(got.motor_current_a, want.motor_current_a)
    assert got.forward_distance_m == want.forward_distance_m
    assert [e["event"] for e in target.events()] == ["safe_state"]  # only at the host's bye

#: Acknowledgements the host receives before a block's own frames: reset, configure, start_block;
#: the fourth is the safe state's.
SAFE_STATE_ACK = 4
LOST_HEARTBEAT = "1 frame(s) lost"
SILENT = f"no heartbeat from the robot within heartbeat_timeout_s = {HEARTBEAT_TIMEOUT_S} s"


@pytest.mark.parametrize(
    "faults, problem, acknowledged",
    [
        pytest.param([FrameFault("drop", "to_host", "heartbeat", occurrence=2)], LOST_HEARTBEAT, True, id="drop"),
        pytest.param([FrameFault("delay", "to_host", "heartbeat", delay_s=3 * HEARTBEAT_TIMEOUT_S)], SILENT, True,
                     id="delay-past-the-heartbeat-timeout"),
        # the second ack is the configure's: the host sees it twice
        pytest.param([FrameFault("duplicate", "to_host", "ack", occurrence=2)], "the previous frame repeated", True,
                     id="duplicate"),
        pytest.param([FrameFault("reorder", "to_host", "heartbeat")], "arrived when frame", True, id="reorder"),
        pytest.param([FrameFault("corrupt", "to_host", "block_data")], "fails its CRC32 check", True, id="corrupt"),
        # half the block data is read as the payload; the host finds the next frame behind the other half
        pytest.param([FrameFault("corrupt_length", "to_host", "block_data")], "fails its CRC32 check", True,
                     id="corrupt-length"),
        # the target refuses the damaged command, enters its safe state and still answers the host's
        pytest.param([FrameFault("corrupt", "to_target", "configure")], "fails its CRC32 check", True,
                     id="corrupt-to-target"),
        pytest.param([FrameFault("corrupt_length", "to_target", "start_block")], "fails its CRC32 check", True,
                     id="corrupt-length-to-target"),
        # the target sees a gap in the host's frame numbers, enters its safe state and says why
        pytest.param([FrameFault("drop", "to_target", "heartbeat")], "robot reported an error in block 1", True,
                     id="drop-to-target"),
        # a second fault hits the safe-state exchange itself: the command is sent again until acknowledged
        pytest.param([FrameFault("drop", "to_host", "heartbeat", occurrence=2),
                      FrameFault("drop", "to_host", "ack", occurrence=SAFE_STATE_ACK)], LOST_HEARTBEAT, True,
                     id="drop-then-the-acknowledgement-lost"),
        pytest.param([FrameFault("reorder", "to_host", "heartbeat"),
                      FrameFault("corrupt", "to_host", "ack", occurrence=SAFE_STATE_ACK)], "arrived when frame", True,
                     id="reorder-then-the-acknowledgement-corrupted"),
        pytest.param([FrameFault("drop", "to_host", "heartbeat", occurrence=2),
                      FrameFault("drop", "to_target", "safe_state")], LOST_HEARTBEAT, True,
                     id="drop-then-the-command-lost"),
    ],
)
def test_after_a_link_fault_the_safe_state_is_confirmed_exactly_when_the_target_acknowledged(
    target, faults, problem, acknowledged
):
    faulted(target, faults, problem, acknowledged=acknowledged)


@pytest.mark.parametrize(
    "fault, problem, sent",
    [
        # Whether the safe-state frame still reaches the local socket buffer is up to the OS; no ack can come.
        pytest.param(FrameFault("cut", "to_host", "heartbeat"), "connection closed", None, id="cut"),
        # The command is sent (again and again) into a link that forwards nothing.
        pytest.param(FrameFault("freeze", "to_host", "heartbeat"), SILENT, True, id="freeze"),
    ],
)
def test_a_link_that_delivers_nothing_more_leaves_the_safe_state_unacknowledged(target, fault, problem, sent):
    _, events = faulted(target, [fault], problem, acknowledged=False, sent=sent)
    # The block ends before the target's host watchdog; it stops when the connection ends.
    assert events == [{"event": "safe_state", "reason": "host connection closed"}]


def _other_pressure(message: dict) -> dict:
    values_si = dict(message["values_si"], touchdown_pressure=message["values_si"]["touchdown_pressure"] + 0.5e5)
    return {**message, "values_si": values_si}


def test_a_command_rewritten_in_flight_is_caught_by_the_robots_echo(target):
    # The CRC is recomputed: only the echo of the applied values can tell.
    faulted(
        target,
        [FrameFault("rewrite", "to_target", "configure", rewrite=_other_pressure)],
        "the robot applied touchdown_pressure = 5 1e5 Pa, not the commanded 4.5 1e5 Pa",
        acknowledged=True,
    )


def test_adaptix_run_records_the_faulted_block_then_stops_with_one_line(target, tmp_path, capsys):
    """Through the whole online loop: block 2's command is rewritten in flight."""
    rewrite = FrameFault("rewrite", "to_target", "configure", occurrence=2, rewrite=_other_pressure)
    with FaultProxy(target.address, [rewrite], lifetime_s=30.0) as proxy:
        config = tmp_path / "run.toml"
        config.write_text(
            'plant = "uped-hardware"\ngait = "trot"\nblocks = 4\nstrides_per_block = 1\n'
            "[plant_settings]\n"
            f'link = "tcp"\nport = {proxy.port}\nheartbeat_timeout_s = {HEARTBEAT_TIMEOUT_S}\n'
            "command_timeout_s = 0.5\nconnect_timeout_s = 2.0\n"
        )
        out = tmp_path / "out"
        code = cli_main(["run", str(config), "--out", str(out), "-q"])
    assert proxy.injected == [rewrite]
    assert code == EXIT_FAILED
    assert_short_message(capsys.readouterr().err, "link fault in block 2 on the UPed robot: the robot applied")
    with open(out / "blocks.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["block"], r["valid"]) for r in rows] == [("1", "1"), ("2", "0")]
    faulted_row = rows[1]
    assert "the robot applied touchdown_pressure" in faulted_row["invalid_reason"]
    assert (faulted_row["safe_state_sent"], faulted_row["safe_state_acknowledged"]) == ("1.0", "1.0")
    assert faulted_row["cost"] == "" and math.isfinite(float(rows[0]["cost"]))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] != "complete" and "link fault in block 2" in json.dumps(summary)


def test_on_the_loopback_link_a_fault_follows_the_runs_invalid_block_policy(tmp_path):
    """A simulation's faults do not latch: each is a recorded invalid block, retried as the policy says."""
    from adaptix.runs.config import RunConfig
    from adaptix.runs.loop import RunAborted
    from adaptix.runs.run import run_to_dir

    config = RunConfig(
        plant="uped-hardware", gait="trot", blocks=3, strides_per_block=1,
        invalid_blocks={"policy": "retry", "max_retries": 1},
        plant_settings={"link": "loopback", "heartbeat_timeout_s": HEARTBEAT_TIMEOUT_S,
                        "loopback": {"plant": "rt_fakes:FakePlant", "plant_settings": {"misbehave": "crash"}}},
    )
    with pytest.raises(RunAborted, match="block 1 was invalid 2 times"):
        run_to_dir(config, tmp_path / "run")
    with open(tmp_path / "run" / "blocks.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["block"], r["attempt"], r["valid"]) for r in rows] == [("1", "0", "0"), ("1", "1", "0")]
    assert all("lost the robot's heartbeat in block" in r["invalid_reason"] for r in rows)
    assert all(r["safe_state_acknowledged"] == "0.0" for r in rows)
