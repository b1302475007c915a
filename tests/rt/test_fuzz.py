"""Random input at the link's edges (issue 22, section 4): the frame decoder and the
message models on both sides, the host's command check and the loopback target.

Every malformed input must end in the documented error (a ``LinkError``: a
``MalformedMessageError`` for a bad frame, a ``LinkClosedError`` for a stream
that ends mid-frame; ``CommandRefused`` for a command outside the envelope),
never another exception; no command outside the parameter bounds reaches a
plant; and the target always ends in its safe state. Bounded in examples, and
``deadline=None`` because a loaded machine must not fail a correct decoder.
"""

from __future__ import annotations

import json
import socket
import struct
import threading

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adaptix.parameters import ParameterSpace
from adaptix.rt.hardware import CommandRefused
from adaptix.rt.link import RealTimeLink
from adaptix.rt.loopback import LoopbackServer, LoopbackSpec, gait_wire_name
from adaptix.rt.protocol import (
    MAX_FRAME_BYTES,
    BlockData,
    Configure,
    FrameChannel,
    Hello,
    LinkClosedError,
    MalformedMessageError,
    decode_body,
    encode_frame,
    frame_bytes,
    pop_raw_frame,
    pop_resynchronised_frame,
)
from adaptix_uped.hardware import UPedHardwarePlant
from rt_fakes import VALUES_SI, FakeGait, FakePlant, describe_message

#: No example database: the tests write nothing into the work tree; a failure prints its example.
FUZZ = settings(max_examples=100, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
#: The target examples each serve a session in a thread: fewer of them.
FUZZ_TARGET = settings(FUZZ, max_examples=40)

FakeSpace = ParameterSpace([*FakePlant().parameters(), *FakeGait().parameters()])
NAMES = FakeSpace.names

json_scalars = st.none() | st.booleans() | st.integers(-(2**70), 2**70) | st.floats(allow_nan=False) | st.text(max_size=8)
json_values = st.recursive(json_scalars, lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=12)
HOST_TYPES = ["hello", "configure", "start_block", "ping", "safe_state", "reset", "bye", "heartbeat"]
TARGET_TYPES = ["describe", "ack", "pong", "error", "block_data", "heartbeat"]
WIRE_GAIT = gait_wire_name(FakeGait())


@st.composite
def near_bounds_si(draw) -> dict[str, float]:
    """Every parameter, drawn in working units from its range widened by a tenth on each side, in SI."""
    working = {}
    for spec in FakeSpace:
        margin = 0.1 * (spec.upper - spec.lower)
        working[spec.name] = draw(st.floats(spec.lower - margin, spec.upper + margin))
    return FakeSpace.to_si(working)


def _block_data(n: int, n_motors: int, block_id: int) -> dict:
    return BlockData(block_id=block_id, time_s=[0.002 * i for i in range(n)], sample_period_s=[0.002] * n,
                     motor_current_a=[[1.0] * n_motors] * n, joint_velocity_rad_s=[[0.5] * n_motors] * n,
                     forward_distance_m=0.01, applied_values_si=VALUES_SI).model_dump(mode="json")


seqs = st.integers(0, 9)
VALID_MESSAGES = {
    "target": st.one_of(
        st.builds(lambda q: {"v": 2, "type": "ack", "seq": q}, seqs),
        st.builds(lambda q: {"v": 2, "type": "pong", "seq": q}, seqs),
        st.builds(lambda b, e: {"v": 2, "type": "heartbeat", "block_id": b, "elapsed_s": e}, st.integers(0, 3),
                  st.floats(0, 10)),
        st.builds(lambda q, m: {"v": 2, "type": "error", "seq": q, "message": m}, st.none() | seqs, st.text(max_size=10)),
        st.just(describe_message().model_dump(mode="json")),
        st.builds(_block_data, st.integers(1, 4), st.integers(1, 4), st.integers(0, 2)),
    ),
    "host": st.one_of(
        st.just(Hello(heartbeat_period_s=0.05, host_watchdog_s=0.5).model_dump(mode="json")),
        configures := st.builds(lambda q, v: {"v": 2, "type": "configure", "seq": q, "gait": WIRE_GAIT,
                                              "values_si": v}, seqs, near_bounds_si()),
        starts := st.builds(lambda q, b, n: {"v": 2, "type": "start_block", "seq": q, "block_id": b,
                                             "n_strides": n}, seqs, st.integers(0, 3), st.integers(1, 2)),
        st.builds(lambda q: {"v": 2, "type": "ping", "seq": q}, seqs),
        st.builds(lambda q, r: {"v": 2, "type": "safe_state", "seq": q, "reason": r}, seqs, st.text(max_size=8)),
        st.builds(lambda q, seed: {"v": 2, "type": "reset", "seq": q, "seed": seed}, seqs, st.integers(0, 9)),
        st.builds(lambda b: {"v": 2, "type": "heartbeat", "block_id": b}, st.integers(0, 3)),
    ),
}


@st.composite
def wrong_messages(draw, side):
    """A valid-looking message of ``side``: one field's value replaced by any JSON value, one field dropped,
    or an unknown one added (its version and type may be among those changed)."""
    message = dict(draw(VALID_MESSAGES[side]))
    key = draw(st.sampled_from(sorted(message)))
    change = draw(st.sampled_from(["replace", "drop", "add"]))
    if change == "replace":
        message[key] = draw(json_values)
    elif change == "drop":
        del message[key]
    else:
        message[draw(st.text(max_size=6))] = draw(json_values)
    return message


def bodies(side):
    """Payloads of frames from ``side`` ("host" or "target"): valid messages, wrong ones, other JSON, bytes."""
    as_json = lambda m: json.dumps(m).encode()  # noqa: E731
    return st.one_of(VALID_MESSAGES[side].map(as_json), wrong_messages(side).map(as_json),
                     json_values.map(as_json), st.binary(max_size=40))


def read_stream(data: bytes, *, resynchronise: bool, from_target: bool = True) -> list:
    """Every message a channel reads from ``data`` followed by the end of the stream."""
    host, peer = socket.socketpair()
    channel = FrameChannel(host, peer_is_target=from_target)
    got = []
    try:
        peer.sendall(data)
        peer.shutdown(socket.SHUT_WR)
        while True:
            try:
                message = channel.recv(1.0, resynchronise=resynchronise)
            except LinkClosedError:
                return got
            assert message is not None, "a stream that has ended must not look like a silent one"
            got.append(message)
    finally:
        channel.close()
        peer.close()


# ------------------------------------------------------------------------------- decoder


@FUZZ
@given(side=st.sampled_from(["host", "target"]), data=st.data())
def test_any_body_decodes_to_a_message_of_its_side_or_is_malformed(side, data):
    body = data.draw(bodies(side))
    from_target = data.draw(st.booleans())  # also a body read by the wrong side
    try:
        message = decode_body(body, from_target=from_target)
    except MalformedMessageError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    assert message.type in (TARGET_TYPES if from_target else HOST_TYPES)


def test_json_nested_past_the_parsers_recursion_is_malformed_not_a_recursion_error():
    deep = b'{"v":2,"type":"ack","seq":' + b"[" * 100_000 + b"]" * 100_000 + b"}"
    for from_target in (True, False):
        with pytest.raises(MalformedMessageError, match="nests its JSON too deeply"):
            decode_body(deep, from_target=from_target)


@FUZZ
@given(stream=st.binary(max_size=400), resynchronise=st.booleans())
def test_random_bytes_are_malformed_or_a_closed_stream_never_another_error(stream, resynchronise):
    try:
        read_stream(stream, resynchronise=resynchronise)
    except MalformedMessageError:
        assert not resynchronise, "reading on must skip what it cannot use, not raise"


@st.composite
def damaged_streams(draw):
    """Frames of random bodies, numbered mostly in order, then truncated, bit-flipped, given oversized
    lengths or interleaved with noise."""
    frames = []
    number = 0
    for body in draw(st.lists(bodies("target"), min_size=1, max_size=5)):
        number += draw(st.sampled_from([1, 1, 1, 0, 2, -1]))
        frame = bytearray(frame_bytes(max(number, 0), body))
        damage = draw(st.sampled_from(["none", "none", "flip", "cut", "length", "oversize", "noise"]))
        if damage == "flip":
            i = draw(st.integers(0, len(frame) - 1))
            frame[i] ^= 1 << draw(st.integers(0, 7))
        elif damage == "cut":
            frame = frame[: draw(st.integers(0, len(frame) - 1))]
        elif damage == "length":
            struct.pack_into(">I", frame, 5, draw(st.integers(0, 2 * len(frame))))
        elif damage == "oversize":
            struct.pack_into(">I", frame, 5, draw(st.integers(MAX_FRAME_BYTES + 1, 2**32 - 1)))
        elif damage == "noise":
            frame = draw(st.binary(max_size=20)) + frame
        frames.append(bytes(frame))
    return b"".join(frames)


@FUZZ
@given(stream=damaged_streams())
def test_damaged_frame_streams_are_malformed_or_closed_and_reading_on_never_raises(stream):
    try:
        read_stream(stream, resynchronise=False)
    except MalformedMessageError:
        pass
    read_stream(stream, resynchronise=True)  # only LinkClosedError at the end, handled inside


@FUZZ
@given(buffer=st.binary(max_size=300))
def test_the_frame_splitters_consume_only_what_they_return(buffer):
    strict = bytearray(buffer)
    try:
        frame = pop_raw_frame(strict)
    except MalformedMessageError:
        assert strict == buffer  # a refused header is left for the caller to give up on
    else:
        assert frame is None and strict == buffer or frame is not None and strict == buffer[13 + len(frame.body):]
    tolerant = bytearray(buffer)
    frame = pop_resynchronised_frame(tolerant)
    if frame is not None:  # what comes back is a whole frame with a CRC that holds
        assert buffer.endswith(frame.to_bytes() + bytes(tolerant))


@FUZZ
@given(numbers=st.lists(st.integers(1, 6), min_size=1, max_size=6))
def test_frames_of_valid_messages_in_any_order_decode_or_are_refused_by_number(numbers):
    pong = b'{"v":2,"type":"pong","seq":1}'
    stream = b"".join(frame_bytes(n, pong) for n in numbers)
    in_order = all(n == i + 1 for i, n in enumerate(numbers))
    try:
        got = read_stream(stream, resynchronise=False)
    except MalformedMessageError as exc:
        assert not in_order and "was due" in str(exc)
    else:
        assert in_order and len(got) == len(numbers)
    # Reading on keeps exactly the frames whose number rises past every one before.
    rising = [n for i, n in enumerate(numbers) if all(n > m for m in numbers[:i])]
    assert len(read_stream(stream, resynchronise=True)) == len(rising)


# ---------------------------------------------------------------------- host's commands


class _CommandRecorder(RealTimeLink):
    """Takes commands and ends each block at start_block, as a link that failed there would."""

    def __init__(self):
        self.commanded: list[dict] = []

    def connect(self):
        return describe_message()

    def close(self):
        pass

    def heartbeat(self, timeout_s):
        pass

    def send_command(self, gait, gait_settings, values_si):
        self.commanded.append(dict(values_si))

    def start_block(self, block_id, n_strides):
        raise LinkClosedError("the recorder walks no block")

    def receive_block(self, block_id, heartbeat_timeout_s, block_timeout_s) -> BlockData:
        raise AssertionError("unreachable")

    def command_safe_state(self, reason, timeout_s):
        return True

    def reset(self, seed):
        pass


any_float = st.floats(allow_nan=True, allow_infinity=True) | st.floats(-1e7, 1e7)


@FUZZ
@given(near=near_bounds_si(), values=st.just({}) | st.dictionaries(st.sampled_from([*NAMES, "knee_gain"]), any_float, max_size=1))
def test_the_host_sends_no_command_outside_the_bounds_whatever_it_is_asked(near, values):
    link = _CommandRecorder()
    plant = UPedHardwarePlant({"latch_faults": False}, link=link)
    request = {**near, **values}
    try:
        record = plant.run_block(FakeGait(), request, 2)
    except CommandRefused:
        assert link.commanded == []
        return
    assert not record.valid  # the recorder ends every block
    (sent,) = link.commanded
    space = plant._space(FakeGait())
    space.check(space.from_si(sent))


# --------------------------------------------------------------------------- the target


def host_frames():
    """What a broken or hostile host might send after its hello: up to two well-formed configure and
    start_block pairs (values in and out of bounds), then its messages, wrong ones and raw bytes,
    mostly numbered in order, sometimes with a gap."""
    as_json = lambda m: json.dumps(m).encode()  # noqa: E731
    walk = st.tuples(configures.map(as_json), starts.map(as_json)).map(lambda pair: [(b, "in order") for b in pair])
    walks = st.lists(walk, max_size=2).map(lambda pairs: [step for pair in pairs for step in pair])
    steps = st.lists(st.tuples(bodies("host"), st.sampled_from(["in order"] * 8 + ["gap", "raw"])), max_size=6)
    return st.builds(lambda first, then: first + then, walks, steps)


class RecordingFakePlant(FakePlant):
    """The fake plant, keeping every value set it was asked to walk."""

    walked: list[dict]

    def run_block(self, gait, values_si, n_strides=5):
        self.walked.append(dict(values_si))
        return super().run_block(gait, values_si, n_strides)


@FUZZ_TARGET
@given(frames=host_frames())
def test_the_target_walks_only_values_inside_the_bounds_and_always_ends_in_its_safe_state(frames):
    plant = RecordingFakePlant()
    plant.walked = []
    spec = LoopbackSpec(plant="rt_fakes:FakePlant")
    target_sock, host = socket.socketpair()
    server = LoopbackServer(FrameChannel(target_sock, peer_is_target=False), plant, spec, describe_message())
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        host.sendall(encode_frame(Hello(heartbeat_period_s=0.05, host_watchdog_s=0.5), number=1))
        number = 1
        for body, how in frames:
            if how == "raw":
                host.sendall(body)
                continue
            number += 2 if how == "gap" else 1
            host.sendall(frame_bytes(number, body))
        host.shutdown(socket.SHUT_WR)  # the host vanishes
        thread.join(10.0)
        assert not thread.is_alive(), "the target did not end its session"
    finally:
        host.close()
        target_sock.close()
    assert server.in_safe_state and server.block is None
    for walked in plant.walked:
        FakeSpace.check(FakeSpace.from_si(walked))


CALLED: list = []


def _not_a_gait(settings):
    """A callable a host could name as a gait: the target must not call it."""
    CALLED.append(settings)
    return FakeGait(settings)


def test_the_target_builds_only_gait_classes_from_a_hosts_import_path():
    target_sock, host = socket.socketpair()
    server = LoopbackServer(FrameChannel(target_sock, peer_is_target=False), FakePlant(),
                            LoopbackSpec(plant="rt_fakes:FakePlant"), describe_message())
    replies = FrameChannel(host, peer_is_target=True)
    try:
        server._handle(Hello(heartbeat_period_s=0.05, host_watchdog_s=0.5))
        for gait in (f"{__name__}:_not_a_gait", "rt_fakes:FakePlant"):
            server._handle(Configure(seq=1, gait=gait, values_si=VALUES_SI))
        server._handle(Configure(seq=2, gait=WIRE_GAIT, values_si=VALUES_SI))
        got = [replies.recv(1.0) for _ in range(4)]
    finally:
        replies.close()
        target_sock.close()
    assert CALLED == []
    assert [type(m).__name__ for m in got] == ["Describe", "ErrorMessage", "ErrorMessage", "Ack"]
    assert "names no Gait class" in got[1].message and "names no Gait class" in got[2].message
