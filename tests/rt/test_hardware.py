"""The hardware plant over its real-time link (issue #3, section 4; issue #8, section 4).

The loopback tests run the served plant in a real separate process; the fake
plant and gait (tests/rt_fakes.py) are imported there by their import paths.
"""

from __future__ import annotations

import json
import math
import os
import re
import socket
import struct
import time
import zlib

import numpy as np
import pytest

from adaptix.metrics import ElectricalCoT
from adaptix.rt.hardware import CommandRefused, FaultLatched, LinkFault
from adaptix.rt.link import LinkError, NoHardwareError, NoHardwareLink, RealTimeLink, RobotError
from adaptix.rt.loopback import LoopbackLink, gait_wire_name, resolve_factory
from adaptix.rt.protocol import (
    BlockData,
    Configure,
    ErrorMessage,
    FrameChannel,
    Heartbeat,
    MalformedMessageError,
    Pong,
    SafeState,
    decode_body,
    encode_frame,
    frame_bytes,
)
from adaptix_uped.hardware import UPED_LOOPBACK, UPedHardwarePlant, robot_parameters
from rt_fakes import (
    MASS_KG,
    MOTOR,
    N_MOTORS,
    ROBOT_NAMES,
    VALUES_SI,
    FakeGait,
    FakePlant,
    RogueTarget,
    assert_short_message,
    describe_message,
    loopback_settings,
    values,
)

def assert_gone(pid: int) -> None:
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def served_pid(plant: UPedHardwarePlant) -> int:
    assert isinstance(plant.link, LoopbackLink) and plant.link.process is not None
    return plant.link.process.pid


# ------------------------------------------------------------------------- stub link


def test_no_hardware_link_fails_on_connect_saying_how_to_configure_one():
    with pytest.raises(NoHardwareError, match="no hardware connected") as caught:
        NoHardwareLink().connect()
    assert "link = 'tcp'" in str(caught.value) and "loopback" in str(caught.value)
    plant = UPedHardwarePlant()
    assert isinstance(plant.link, NoHardwareLink)
    with pytest.raises(NoHardwareError, match="no hardware connected"):
        plant.reset(0)
    with pytest.raises(NoHardwareError, match="no hardware connected"):
        plant.run_block(FakeGait(), VALUES_SI, 5)


def test_hardware_plant_declares_the_simulated_upeds_parameters_and_links_default_sensibly():
    from adaptix_uped.plant import UPedPlant

    with UPedPlant() as simulated:
        assert robot_parameters() == simulated.parameters()
    assert "touchdown_pressure" in ROBOT_NAMES
    with pytest.raises(ValueError, match="needs a port"):
        UPedHardwarePlant({"link": "tcp"})
    loopback = UPedHardwarePlant({"link": "loopback"})
    assert loopback.settings.loopback.plant == UPED_LOOPBACK["plant"]
    assert not loopback.faults_latch  # a simulation may walk on after a fault
    assert UPedHardwarePlant({"link": "tcp", "port": 5000}).faults_latch  # a real robot may not


# ------------------------------------------------------------------ bounds before link


class RecordingLink(RealTimeLink):
    """Records every call; answers like a healthy target with a 3-sample block,
    echoing the commanded values unless ``applied`` changes some, and
    reporting ``extras``."""

    def __init__(self, applied: dict | None = None, extras: dict | None = None, **describe):
        self.calls: list[tuple] = []
        self.applied = applied or {}
        self.extras = extras or {}
        self.describe = describe
        self.commanded: dict = {}

    def connect(self):
        self.calls.append(("connect",))
        return describe_message(sample_period_s=0.01, **self.describe)

    def close(self):
        self.calls.append(("close",))

    def heartbeat(self, timeout_s):
        self.calls.append(("heartbeat",))

    def send_command(self, gait, gait_settings, values_si):
        self.calls.append(("send_command", gait, dict(gait_settings), dict(values_si)))
        self.commanded = dict(values_si)

    def start_block(self, block_id, n_strides):
        self.calls.append(("start_block", block_id, n_strides))

    def receive_block(self, block_id, heartbeat_timeout_s, block_timeout_s):
        self.calls.append(("receive_block", block_id))
        return BlockData(
            block_id=block_id,
            time_s=[0.0, 0.01, 0.02],
            sample_period_s=[0.01, 0.01, 0.02],
            motor_current_a=[[1.0, 2.0, 1.0, 2.0], [1.5, 2.5, 1.5, 2.5], [0.5, 1.0, 0.5, 1.0]],
            joint_velocity_rad_s=[[1.0, -1.0, 1.0, -1.0], [1.0, -1.0, 1.0, -1.0], [-1.0, 1.0, -1.0, 1.0]],
            forward_speed_m_s=[0.2, 0.4, 0.5],
            applied_values_si={**self.commanded, **self.applied},
            extras=self.extras,
        )

    def command_safe_state(self, reason, timeout_s):
        self.calls.append(("safe_state", reason))
        return True

    def reset(self, seed):
        self.calls.append(("reset", seed))


@pytest.mark.parametrize(
    "values_si, expected",
    [
        (values(touchdown_pressure=10.5e5), r"touchdown_pressure = 10.5 1e5 Pa .*\[2, 10\] 1e5 Pa"),
        (values(touchdown_pressure=1.5e5), r"touchdown_pressure = 1.5 1e5 Pa .*\[2, 10\]"),
        (values(stride_angle=math.radians(30)), r"stride_angle = 30 deg .*\[10, 25\] deg"),
        (values(touchdown_pressure=float("nan")), r"touchdown_pressure = nan"),
        (values(knee_gain=1.0), r"undeclared .*knee_gain"),
        (values(stride_angle=None), r"missing parameter values: stride_angle"),
    ],
)
def test_commands_outside_bounds_never_reach_the_link(values_si, expected):
    link = RecordingLink()
    plant = UPedHardwarePlant(link=link)
    with pytest.raises(ValueError, match=expected) as caught:
        plant.run_block(FakeGait(), values_si, 5)
    assert "nothing was sent" in str(caught.value)
    assert link.calls == []


def test_settings_bounds_narrow_the_envelope_and_unknown_bounds_are_refused():
    link = RecordingLink()
    plant = UPedHardwarePlant({"bounds": {"touchdown_pressure": (3.0, 6.0)}}, link=link)
    assert plant.parameters()[0].upper == 6.0
    with pytest.raises(ValueError, match=r"touchdown_pressure = 7 1e5 Pa .*\[3, 6\]"):
        plant.run_block(FakeGait(), values(touchdown_pressure=7e5))
    with pytest.raises(ValueError, match="neither the robot nor the gait has: stride_angel"):
        UPedHardwarePlant({"bounds": {"stride_angel": (10.0, 20.0)}}, link=link).run_block(FakeGait(), VALUES_SI)
    plant.update_settings(bounds={"stride_angle": (10.0, 12.0)})
    with pytest.raises(ValueError, match=r"stride_angle = 14 deg .*\[10, 12\] deg"):
        plant.run_block(FakeGait(), VALUES_SI)
    assert plant.link is link
    assert link.calls == []


def test_changed_link_settings_take_a_new_link():
    plant = UPedHardwarePlant({"link": "tcp", "port": 5000})
    plant.update_settings(port=5001, heartbeat_timeout_s=0.2)
    assert (plant.link.port, plant.link.heartbeat_period_s, plant.link.host_watchdog_s) == (5001, 0.05, 0.2)


def test_values_inside_bounds_are_sent_in_si_and_the_record_built_from_speed_samples():
    link = RecordingLink()
    gait = FakeGait({"hip_velocity_deg_s": 70.0})
    record = UPedHardwarePlant(link=link).run_block(gait, VALUES_SI, 3)
    names = [c[0] for c in link.calls]
    assert names == ["connect", "heartbeat", "send_command", "start_block", "receive_block"]
    assert link.calls[2] == ("send_command", gait_wire_name(gait), {"hip_velocity_deg_s": 70.0}, VALUES_SI)
    assert link.calls[3] == ("start_block", 1, 3)
    assert record.valid and record.cost_noise == 0.0
    assert record.motor == MOTOR and record.total_mass_kg == MASS_KG
    # distance = sum v dt = 0.2*0.01 + 0.4*0.01 + 0.5*0.02; duration 0.04 s
    assert record.forward_distance_m == pytest.approx(0.016)
    assert record.mean_forward_velocity_m_s == pytest.approx(0.4)
    assert record.motor_current_a.shape == (3, 4)
    assert ElectricalCoT().evaluate(record) > 0


# ------------------------------------------------------------------ protocol framing


def test_frames_round_trip_and_malformed_bodies_are_named():
    message = Configure(seq=3, gait="trot", gait_settings={"hip_velocity_deg_s": 105}, values_si={"a": 0.1 + 0.2})
    frame = encode_frame(message, number=7)
    version, number, length, crc = struct.unpack(">BIII", frame[:13])
    body = frame[13:]
    assert (version, number, length) == (2, 7, len(body))
    assert crc == zlib.crc32(body, zlib.crc32(struct.pack(">II", 7, len(body))))
    assert decode_body(body, from_target=False) == message
    with pytest.raises(MalformedMessageError, match="non-finite number NaN"):
        decode_body(b'{"v":2,"type":"pong","seq":NaN}', from_target=True)
    with pytest.raises(MalformedMessageError, match="protocol version 3"):
        decode_body(b'{"v":3,"type":"pong","seq":1}', from_target=True)
    with pytest.raises(MalformedMessageError, match="seq"):
        decode_body(b'{"v":2,"type":"pong"}', from_target=True)
    with pytest.raises(MalformedMessageError, match="joint_velocity_rad_s has 1 samples but time_s has 2"):
        decode_body(
            json.dumps(
                {"v": 2, "type": "block_data", "block_id": 1, "time_s": [0, 1], "sample_period_s": [1, 1],
                 "motor_current_a": [[1], [1]], "joint_velocity_rad_s": [[1]], "forward_distance_m": 1,
                 "applied_values_si": {}}
            ).encode(),
            from_target=True,
        )
    with pytest.raises(MalformedMessageError, match="applied_values_si"):
        decode_body(_block_body(applied_values_si=None), from_target=True)
    with pytest.raises(MalformedMessageError, match="extras"):
        decode_body(_block_body(extras={"cost, valid": 1.0}), from_target=True)
    # A target must not send host commands, nor the host target answers.
    with pytest.raises(MalformedMessageError, match="configure"):
        decode_body(body, from_target=True)


PONG = b'{"v":2,"type":"pong","seq":1}'


@pytest.mark.parametrize(
    "numbers, tamper, problem",
    [
        ([1, 2], None, None),
        ([1, 3], None, "frame 3 arrived when frame 2 was due: 1 frame(s) lost"),
        ([1, 1], None, "frame 1 arrived when frame 2 was due: the previous frame repeated"),
        ([2, 1], None, "frame 2 arrived when frame 1 was due: 1 frame(s) lost"),
        ([1, 2, 3, 2], None, "frame 2 arrived when frame 4 was due: frames out of order"),
        ([1], lambda f: f[:20] + bytes([f[20] ^ 0x01]) + f[21:], "frame 1 fails its CRC32 check"),
        ([1], lambda f: bytes([1]) + f[1:], "frame header has protocol version 1, expected 2"),
    ],
)
def test_every_frame_is_checked_for_its_crc_version_and_number(numbers, tamper, problem):
    host, target = socket.socketpair()
    channel = FrameChannel(host, peer_is_target=True)
    try:
        frames = [frame_bytes(n, PONG) for n in numbers]
        if tamper:
            frames[-1] = tamper(frames[-1])
        target.sendall(b"".join(frames))
        if problem is None:
            assert [channel.recv(1.0) for _ in numbers] == [Pong(seq=1)] * len(numbers)
            return
        with pytest.raises(MalformedMessageError, match=re.escape(problem)):
            for _ in numbers:
                assert channel.recv(1.0) is not None
    finally:
        channel.close()
        target.close()


def test_factories_resolve_from_import_paths_and_registry_names():
    from adaptix_gaits.trot import TrotGait

    from adaptix.registry import default_registry
    from adaptix.rt.loopback import LoopbackSpec

    assert resolve_factory("rt_fakes:FakePlant") is FakePlant
    assert resolve_factory("adaptix_gaits.trot:TrotGait") is TrotGait
    assert resolve_factory(FakePlant) is FakePlant
    with pytest.raises(ValueError, match="not an import path"):
        resolve_factory("FakePlant")
    # Registry names are resolved by the host, with the registry it is given.
    spec = LoopbackSpec(plant="uped", gaits={"walk": "trot"}).resolved(default_registry().factory)
    assert spec.gaits["walk"] is TrotGait and spec.plant.__name__ == "UPedPlant"
    with pytest.raises(ValueError, match="registry name but no registry"):
        LoopbackSpec(plant="uped").resolved(None)


# ------------------------------------------------------------------- loopback process


def test_loopback_end_to_end_gives_the_served_plants_record_and_cost():
    gait = FakeGait({"hip_velocity_deg_s": 105.0})
    direct = FakePlant()
    direct.reset(7)
    expected = [direct.run_block(gait, VALUES_SI, 3), direct.run_block(gait, VALUES_SI, 2)]

    with UPedHardwarePlant(loopback_settings()) as plant:
        plant.reset(7)
        pid = served_pid(plant)
        assert pid != os.getpid()
        got = [plant.run_block(gait, VALUES_SI, 3), plant.run_block(gait, VALUES_SI, 2)]
        assert served_pid(plant) == pid  # one server process serves the whole run
    assert_gone(pid)

    metric = ElectricalCoT()
    for want, record in zip(expected, got):
        assert record.valid, record.invalid_reason
        np.testing.assert_array_equal(record.motor_current_a, want.motor_current_a)
        np.testing.assert_array_equal(record.joint_velocity_rad_s, want.joint_velocity_rad_s)
        np.testing.assert_array_equal(record.sample_period_s, want.sample_period_s)
        np.testing.assert_array_equal(record.stride_start_s, want.stride_start_s)
        assert record.total_mass_kg == MASS_KG and record.motor == MOTOR and record.cost_noise == 0.0
        # Robot-reported extras are prefixed so they cannot shadow a column; the non-finite one is not sent.
        assert record.extras == {"robot_pitch_range_rad": 0.05}
        assert metric.evaluate(record) == pytest.approx(metric.evaluate(want), rel=1e-12)
    assert metric.evaluate(got[0]) != metric.evaluate(got[1])  # the noise differs: blocks are really walked


def test_loopback_serves_the_simulated_uped_by_default():
    from adaptix_gaits.trot import TrotGait
    from adaptix_uped.plant import UPedPlant

    gait = TrotGait()
    walk = values(stride_angle=math.radians(13.5), touchdown_pressure=4e5)
    with UPedPlant() as simulated:
        simulated.reset(3)
        want = simulated.run_block(gait, walk, 1)
    with UPedHardwarePlant({"link": "loopback"}) as plant:
        plant.reset(3)
        got = plant.run_block(gait, walk, 1)
    assert got.valid == want.valid and got.invalid_reason == want.invalid_reason
    np.testing.assert_array_equal(got.motor_current_a, want.motor_current_a)
    np.testing.assert_array_equal(got.joint_velocity_rad_s, want.joint_velocity_rad_s)
    assert got.motor_current_a.shape[1] == 4
    assert got.motor == want.motor and got.total_mass_kg == want.total_mass_kg
    np.testing.assert_equal(got.mean_forward_velocity_m_s, want.mean_forward_velocity_m_s)
    assert got.cost_noise == 0.0


def test_a_frozen_target_ends_the_block_on_heartbeat_and_latches_the_fault():
    plant = UPedHardwarePlant({**loopback_settings(misbehave="freeze"), "latch_faults": True})
    try:
        plant.reset(0)
        pid = served_pid(plant)
        with pytest.raises(LinkFault, match="The fault is latched") as caught:
            plant.run_block(FakeGait(), VALUES_SI, 2)
        record = caught.value.record  # the faulted block, for the run to record before it stops
        assert not record.valid
        assert "no heartbeat from the robot within heartbeat_timeout_s = 0.3 s" in record.invalid_reason
        event = plant.safe_state_events[-1]
        assert event.sent and not event.acknowledged  # a frozen target cannot answer
        assert record.extras["safe_state_sent"] == 1.0
        assert record.motor == MOTOR  # the record still says which robot it was
        assert_gone(pid)
        with pytest.raises(FaultLatched, match="fault is latched"):
            plant.run_block(FakeGait(), VALUES_SI, 2)
        with pytest.raises(FaultLatched, match="fault is latched"):
            plant.reset(1)  # an online loop's retry cannot re-arm a latched robot
        plant.clear_fault()
        plant.reset(1)
        assert served_pid(plant) != pid
    finally:
        plant.close()


def test_a_crashed_target_gives_an_invalid_block_and_a_safe_state_attempt():
    with UPedHardwarePlant(loopback_settings(misbehave="crash")) as plant:
        plant.reset(0)
        record = plant.run_block(FakeGait(), VALUES_SI, 2)
        # Unlatched (loopback): the next block starts a fresh target, which crashes again.
        again = plant.run_block(FakeGait(), VALUES_SI, 2)
    assert not record.valid
    assert "lost the robot's heartbeat in block 1: connection closed" in record.invalid_reason
    assert "lost the robot's heartbeat in block 2" in again.invalid_reason
    assert len(plant.safe_state_events) == 2 and not plant.safe_state_events[0].acknowledged


def test_an_overrunning_block_times_out_and_the_target_acknowledges_the_safe_state():
    settings = loopback_settings(misbehave="sleep", sleep_s=5.0)
    settings["block_timeout_s"] = 0.8  # heartbeats keep coming: only the block timeout can end it
    with UPedHardwarePlant(settings) as plant:
        plant.reset(0)
        record = plant.run_block(FakeGait(), VALUES_SI, 2)
    assert not record.valid
    assert "did not finish within block_timeout_s = 0.8 s" in record.invalid_reason
    assert "safe state commanded and acknowledged" in record.invalid_reason
    assert plant.safe_state_events[-1].acknowledged


@pytest.mark.parametrize("misbehave, problem", [("three_motors", "motor_current_a has 3 motors"), ("nan", "motor_current_a.5.1")])
def test_malformed_signals_from_the_served_plant_give_an_invalid_block(misbehave, problem):
    with UPedHardwarePlant(loopback_settings(misbehave=misbehave)) as plant:
        plant.reset(0)
        record = plant.run_block(FakeGait(), VALUES_SI, 2)
    assert not record.valid
    assert "malformed block data" in record.invalid_reason and problem in record.invalid_reason
    assert plant.safe_state_events[-1].acknowledged


def test_the_target_checks_bounds_itself_and_stops_when_the_host_falls_silent():
    spec = {"plant": "rt_fakes:FakePlant", "plant_settings": {"misbehave": "sleep", "sleep_s": 5.0}}
    link = LoopbackLink(spec, heartbeat_period_s=0.05, host_watchdog_s=0.3)
    try:
        described = link.connect()
        assert described.n_motors == N_MOTORS and described.parameters == ROBOT_NAMES
        gait = gait_wire_name(FakeGait())
        # A host that skipped its own check still cannot command out-of-bounds values.
        with pytest.raises(RobotError, match="touchdown_pressure.*outside"):
            link.send_command(gait, {}, values(touchdown_pressure=12e5))
        link.send_command(gait, {}, VALUES_SI)
        link.start_block(1, 2)
        channel = link._require()  # now stay silent: no host heartbeats
        deadline = time.monotonic() + 5.0
        message = None
        while time.monotonic() < deadline and not isinstance(message, ErrorMessage):
            message = channel.recv(0.5)
            assert message is None or isinstance(message, (Heartbeat, ErrorMessage))
        assert isinstance(message, ErrorMessage) and "host silent" in message.message
        with pytest.raises(RobotError, match="safe state"):
            link.start_block(2, 2)
    finally:
        link.close()


# ------------------------------------------------------- malformed frames from a target


def _frame(body: bytes):
    """The bad frame, numbered as the target's next frame."""
    return lambda number: frame_bytes(number, body)


def _block_body(**changes) -> bytes:
    data = {
        "v": 2, "type": "block_data", "block_id": 1, "time_s": [0.0, 0.002], "sample_period_s": [0.002, 0.002],
        "motor_current_a": [[1, 1, 1, 1], [1, 1, 1, 1]], "joint_velocity_rad_s": [[1, 1, 1, 1], [1, 1, 1, 1]],
        "forward_distance_m": 0.001, "applied_values_si": VALUES_SI,
    }
    data.update(changes)
    return json.dumps({k: v for k, v in data.items() if v is not None}).encode()


def _block_json(**changes):
    return _frame(_block_body(**changes))


@pytest.mark.parametrize(
    "bad_frame, problem",
    [
        (_frame(b"{not json"), "frame is not valid JSON"),
        (_frame(b'{"v":2,"type":"pong","seq":NaN}'), "non-finite number NaN"),
        (_frame(b'{"v":7,"type":"heartbeat","block_id":1}'), "protocol version 7, expected 2"),
        (_frame(b'{"v":2,"type":"telemetry"}'), "'telemetry'"),
        (lambda n: struct.pack(">BIII", 2, n, 2**31, 0) + b"{}", "frame length 2147483648 bytes exceeds"),
        (lambda n: frame_bytes(n, PONG)[:-2] + b"9}", "fails its CRC32 check"),
        (lambda n: frame_bytes(n + 1, PONG), "1 frame(s) lost"),
        (_block_json(motor_current_a=[[1, 1, 1, "x"], [1, 1, 1, 1]]), "motor_current_a.0.3"),
        (_block_json(sample_period_s=[0.002, -0.002]), "sample_period_s.1"),
        (_block_json(time_s=[0.002, 0.0]), "time_s decreases"),
        (_block_json(forward_distance_m=None), "no forward motion"),
        (_block_json(motor_current_a=[[1, 1], [1, 1]], joint_velocity_rad_s=[[1, 1], [1, 1]]), "2 motors per sample but the robot described 4"),
        (_block_json(block_id=9), "block_data for block 9 while waiting for block 1"),
        (_block_json(applied_values_si={**VALUES_SI, "touchdown_pressure": 5e5}),
         "the robot applied touchdown_pressure = 5 1e5 Pa, not the commanded 4.5 1e5 Pa (echo_tolerance 0 1e5 Pa)"),
        (_block_json(applied_values_si={}), "does not say which value it applied for touchdown_pressure"),
        (_block_json(applied_values_si={**VALUES_SI, "knee_gain": 1.0}), "applied undeclared parameters knee_gain"),
        (_frame(describe_message().model_dump_json().encode()), "unexpected describe frame"),
    ],
)
def test_malformed_frames_from_the_target_end_the_block_naming_the_problem(bad_frame, problem):
    target = RogueTarget(bad_frame)
    settings = {"link": "tcp", "port": target.port, "heartbeat_timeout_s": 1.0, "command_timeout_s": 0.5}
    with UPedHardwarePlant(settings) as plant:
        with pytest.raises(LinkFault, match="latched") as caught:  # a real robot's fault latches
            plant.run_block(FakeGait(), VALUES_SI, 2)
    record = caught.value.record
    target.thread.join(10)
    assert not target.thread.is_alive()
    assert not record.valid
    assert problem in record.invalid_reason and problem in str(caught.value)
    assert any(isinstance(m, SafeState) for m in target.received), "no safe-state command reached the target"
    assert plant.safe_state_events[-1].sent
    # The host reads on past the bad frame to the rogue target's acknowledgement.
    assert plant.safe_state_events[-1].acknowledged, record.invalid_reason
    assert record.extras["safe_state_sent"] == 1.0 and record.extras["safe_state_acknowledged"] == 1.0


def test_resynchronising_reads_on_past_every_kind_of_damage_to_the_next_usable_frame():
    """The safe-state exchange's reading (issue #22): after a fault, the next frame whose CRC holds,
    whose number is past the last one read and whose payload is a message."""
    host, target = socket.socketpair()
    channel = FrameChannel(host, peer_is_target=True)
    pong = lambda seq: json.dumps({"v": 2, "type": "pong", "seq": seq}).encode()  # noqa: E731
    good = frame_bytes(2, pong(2))
    damaged = [
        good[:13] + bytes([good[13] ^ 0x20]) + good[14:],  # a payload byte flipped
        struct.pack(">BIII", 2, 3, 5, zlib.crc32(b"")) + pong(3),  # a length cut short
        b"noise between frames",
        struct.pack(">BIII", 2, 4, 2**31, 0),  # a length past the limit
        frame_bytes(6, pong(6)),  # a gap: 3 to 5 never arrive intact
        frame_bytes(5, pong(5)),  # overtaken: already past it
        frame_bytes(6, pong(6)),  # repeated
        frame_bytes(7, b'{"v":2,"type":"telemetry"}'),  # a CRC that holds over a payload that is no message
        frame_bytes(8, pong(8)),
    ]
    try:
        target.sendall(frame_bytes(1, pong(1)) + b"".join(damaged))
        assert channel.recv(1.0) == Pong(seq=1)
        assert channel.recv(1.0, resynchronise=True) == Pong(seq=6)
        assert channel.recv(1.0, resynchronise=True) == Pong(seq=8)
        assert channel.recv(0.05, resynchronise=True) is None
        skipped = " | ".join(channel.skipped)
        discarded = sum(len(part) for part in damaged[:4])  # everything before frame 6
        for note in (f"{discarded} bytes that start no frame whose CRC holds", "frame 5: already past frame 6",
                     "frame 6: already past frame 6", "frame 7: malformed telemetry frame"):
            assert note in skipped, skipped
        # The strict reading goes on from there: frame 9 is due.
        target.sendall(frame_bytes(10, pong(10)))
        with pytest.raises(MalformedMessageError, match="frame 10 arrived when frame 9 was due"):
            channel.recv(1.0)
    finally:
        channel.close()
        target.close()


# ------------------------------------------------------------------ safety envelope


def test_the_rate_limit_refuses_too_large_a_change_before_sending():
    link = RecordingLink()
    plant = UPedHardwarePlant({"max_change_per_block": {"touchdown_pressure": 0.5}}, link=link)
    plant.run_block(FakeGait(), values(touchdown_pressure=4.5e5))  # the first command: bounds only
    plant.run_block(FakeGait(), values(touchdown_pressure=5.0e5))  # +0.5: at the limit
    sent = len(link.calls)
    with pytest.raises(CommandRefused, match=r"change of \+0.6 1e5 Pa from the last command \(5\) exceeds "
                                             r"max_change_per_block = 0.5 1e5 Pa; nothing was sent"):
        plant.run_block(FakeGait(), values(touchdown_pressure=5.6e5))
    assert len(link.calls) == sent
    plant.run_block(FakeGait(), values(touchdown_pressure=4.6e5))  # -0.4 from the last command sent
    with pytest.raises(CommandRefused, match="max_change_per_block given for parameters neither"):
        UPedHardwarePlant({"max_change_per_block": {"stride_angel": 1.0}}, link=link).run_block(FakeGait(), VALUES_SI)
    with pytest.raises(ValueError, match="max_change_per_block.touchdown_pressure: -1.0 must be a finite positive"):
        UPedHardwarePlant({"max_change_per_block": {"touchdown_pressure": -1.0}})


def test_bounds_may_only_narrow_the_declared_safe_set():
    with pytest.raises(ValueError, match=r"bounds.touchdown_pressure: \[1, 12\] 1e5 Pa widens the declared "
                                         r"safe set \[2, 10\] 1e5 Pa"):
        UPedHardwarePlant({"bounds": {"touchdown_pressure": (1.0, 12.0)}})
    # ... which a run config meets when it is resolved, before block 1, with the field's path.
    from adaptix.runs.config import ConfigError, RunConfig
    from adaptix.runs.resolve import resolve

    wide = RunConfig(plant="uped-hardware", plant_settings={"bounds": {"knee_stiffness": [0.0, 1e9]}})
    with pytest.raises(ConfigError, match=r"plant_settings: bounds.knee_stiffness: \[0, 1e\+09\] .* widens"):
        resolve(wide)
    plant = UPedHardwarePlant({"bounds": {"touchdown_pressure": (3.0, 6.0), "stride_angle": (10.0, 20.0)}})
    assert plant.safe_bounds() == {"touchdown_pressure": (3.0, 6.0), "stride_angle": (10.0, 20.0),
                                   "knee_stiffness": (plant.parameters()[1].lower, plant.parameters()[1].upper),
                                   "knee_rest_angle": (plant.parameters()[2].lower, plant.parameters()[2].upper)}
    plant = UPedHardwarePlant(link=RecordingLink())
    with pytest.raises(ValueError, match="widens"):
        plant.update_settings(bounds={"touchdown_pressure": (1.0, 12.0)})
    assert plant.settings.bounds == {} and plant.parameters()[0].lower == 2.0
    with pytest.raises(CommandRefused, match=r"bounds.stride_angle: \[5, 20\] deg widens"):
        UPedHardwarePlant({"bounds": {"stride_angle": (5.0, 20.0)}}, link=RecordingLink()).run_block(FakeGait(), VALUES_SI)


def test_applied_values_within_a_declared_tolerance_are_recorded_as_applied():
    applied = {"touchdown_pressure": 4.52e5}
    record = UPedHardwarePlant(
        {"echo_tolerance": {"touchdown_pressure": 0.05}}, link=RecordingLink(applied=applied)
    ).run_block(FakeGait(), VALUES_SI)
    assert record.valid and record.extras["applied_touchdown_pressure"] == pytest.approx(4.52)
    with pytest.raises(LinkFault, match=r"applied touchdown_pressure = 4.52 1e5 Pa, not the commanded 4.5 1e5 Pa"):
        UPedHardwarePlant(link=RecordingLink(applied=applied)).run_block(FakeGait(), VALUES_SI)


def test_robot_extras_cannot_shadow_the_records_columns(tmp_path):
    from adaptix.runs.config import RunConfig
    from adaptix.runs.resolve import resolve
    from adaptix.runs.run import run_to_dir

    shadowing = {"cost": 0.0, "told_cost": 0.0, "valid": 0.0, "touchdown_pressure": 9.0, "pitch_range_rad": 0.1}
    record = UPedHardwarePlant(link=RecordingLink(extras=shadowing)).run_block(FakeGait(), VALUES_SI)
    assert record.extras == {f"robot_{k}": v for k, v in shadowing.items()}
    # Through the loop to blocks.csv: the record's own columns keep their meaning.
    setup = resolve(RunConfig(plant="uped-hardware", gait="trot", blocks=2, strides_per_block=1))
    setup.plant = UPedHardwarePlant(link=RecordingLink(extras=shadowing))
    result = run_to_dir(setup.config, tmp_path / "run", setup=setup)
    header = (tmp_path / "run" / "blocks.csv").read_text().splitlines()[0].split(",")
    assert len(header) == len(set(header))
    assert {"robot_cost", "robot_valid", "robot_touchdown_pressure"} <= set(header)
    assert all(row.valid and row.cost > 0 for row in result.rows)


# ------------------------------------------------------------- a second robot, and connect time


def test_a_second_robot_reuses_the_hardware_plant_with_its_own_specs_motors_and_envelope():
    from adaptix.parameters import ParameterSpec
    from adaptix.records import MotorConstants
    from adaptix.rt.hardware import HardwarePlant, HardwareRobot, SafetyEnvelope

    specs = [ParameterSpec(name="hip_stiffness", initial=5, lower=1, upper=9, unit="Nm/rad", step=0.5)]

    class BiPlant(HardwarePlant):
        robot = HardwareRobot(name="Bi", parameters=lambda: specs, n_motors=2,
                              motor=MotorConstants(1.0, 0.02, 30.0),
                              envelope=SafetyEnvelope(bounds={"hip_stiffness": (2.0, 8.0)}))

    plant = BiPlant({"bounds": {"hip_stiffness": (3.0, 9.0)}}, link=RecordingLink())
    assert [(s.name, s.lower, s.upper) for s in plant.parameters()] == [("hip_stiffness", 3.0, 8.0)]
    with pytest.raises(NoHardwareError):
        BiPlant().reset(0)
    with pytest.raises(ValueError, match="the Bi robot has no loopback simulation"):
        BiPlant({"link": "loopback"})
    # A target that is another robot is refused at connect, before any command.
    link = RecordingLink(parameters=["hip_stiffness"])
    with pytest.raises(LinkError, match="has 4 motors, but the Bi has 2"):
        BiPlant(link=link).run_block(FakeGait(), {"hip_stiffness": 5.0, "stride_angle": 0.25})
    assert [c[0] for c in link.calls] == ["connect", "close"]
    link = RecordingLink(parameters=["hip_stiffness"], n_motors=2)
    with pytest.raises(LinkError, match="describes motor constants"):
        BiPlant(link=link).run_block(FakeGait(), {"hip_stiffness": 5.0, "stride_angle": 0.25})


def test_connect_time_link_errors_are_one_line_messages(tmp_path, capsys):
    import socket as socket_module

    from adaptix.cli import main as cli_main
    from adaptix.cli.common import EXIT_FAILED

    silent = socket_module.create_server(("127.0.0.1", 0))  # accepts, never answers
    closed = socket_module.create_server(("127.0.0.1", 0))
    closed_port = closed.getsockname()[1]
    closed.close()  # nothing listens there any more: connection refused
    cases = {
        "none": ('link = "none"', "no hardware connected: the hardware plant has link = 'none'"),
        "refused": (f'link = "tcp"\nport = {closed_port}', f"cannot connect to the real-time target at 127.0.0.1:{closed_port}"),
        "silent": (f'link = "tcp"\nport = {silent.getsockname()[1]}\nconnect_timeout_s = 0.3',
                   "accepted the connection but sent no describe within connect_timeout_s = 0.3 s"),
    }
    try:
        for name, (settings, message) in cases.items():
            config = tmp_path / f"{name}.toml"
            config.write_text(f'plant = "uped-hardware"\ngait = "trot"\nblocks = 2\n[plant_settings]\n{settings}\n')
            code = cli_main(["run", str(config), "--out", str(tmp_path / name), "-q"])
            assert code == EXIT_FAILED, name
            assert_short_message(capsys.readouterr().err, message)
    finally:
        silent.close()
