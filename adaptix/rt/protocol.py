"""The ``adaptix-rt`` wire protocol between the learning host and a real-time target.

The paper ran the PID and the learning loop on a dSpace MicroLabBox; adaptix
runs the learning loop on a host and talks to the real-time target (the
MicroLabBox, or a simulation serving as one) with the messages below.

Framing: every message is one frame, a 13-byte big-endian header followed by
a payload of UTF-8 JSON (an object). The header is the protocol version (1
byte), the frame number (4 bytes: 1, 2, 3, ... per sender and connection), the
payload length (4 bytes) and a CRC32 (4 bytes, ``zlib.crc32``) over the frame
number, length and payload. A frame with another version, a bad CRC or a
frame number that is not the next one (a frame lost, repeated or out of
order) is a fault: the stream cannot be trusted after it for anything but
the safe state. Only to confirm the safe state does a side read on through a
damaged stream (``FrameChannel.recv(..., resynchronise=True)``): it skips
stale and unusable frames, finds the next frame whose CRC holds even after
a corrupted length, and accepts a gap in the numbers.

Numbers are plain JSON numbers (NaN and infinity are not JSON and are
refused); arrays are lists of floats, 2-D arrays lists of rows (one row per
sample, one column per motor). All quantities are SI. Every payload carries
``"v": PROTOCOL_VERSION`` and a ``"type"``; unknown types, unknown fields,
wrong versions and inconsistent arrays are errors that name what is wrong.

The framing is written by hand (struct + zlib + json) rather than taken from
a library because it is the part a MicroLabBox-side program must reproduce
exactly, in C or Simulink: a fixed header with a CRC32 and a JSON text is the
smallest thing that is unambiguous on a byte stream, detects corruption, and
is easy to write there.
"""

from __future__ import annotations

import json
import math
import socket
import struct
import threading
import time
import zlib
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, model_validator

from adaptix.plant import PlantFault

#: Version of the framing and message set below; bump it on any incompatible change.
#: Version 2 added the frame header's number and CRC32, and ``applied_values_si``.
PROTOCOL_VERSION = 2
#: Name both sides put in their hello/describe, so a stray peer is recognised.
PROTOCOL_NAME = "adaptix-rt"
#: Largest frame accepted (bytes). A 10 s block at 0.5 ms with 4 motors is about 3 MB.
MAX_FRAME_BYTES = 64 * 1024 * 1024

#: version, frame number, payload length, CRC32 of (frame number, length, payload).
_HEADER = struct.Struct(">BIII")
#: The part of the header the CRC covers (frame number and length).
_CRC_FIELDS = struct.Struct(">II")


# --------------------------------------------------------------------------- errors


class LinkError(PlantFault):
    """The real-time link failed; the block cannot be trusted."""


class NoHardwareError(LinkError):
    """No real-time target is configured."""


class LinkTimeoutError(LinkError):
    """The target did not answer (heartbeat, acknowledgement or block) in time."""


class LinkClosedError(LinkError):
    """The connection to the target closed."""


class MalformedMessageError(LinkError):
    """A frame that is not a valid protocol message."""


class RobotError(LinkError):
    """The target answered with an ``error`` message."""


class EchoMismatchError(LinkError):
    """The robot reports having applied other values than the host commanded."""


# ------------------------------------------------------------------------- messages

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    v: Literal[2] = PROTOCOL_VERSION


class MotorConstantsMessage(BaseModel):
    """The Eq. 5 motor constants, shared by every hip/shoulder motor."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    resistance_ohm: PositiveFloat
    torque_constant_nm_per_a: PositiveFloat
    gear_ratio: PositiveFloat


# host -> target ---------------------------------------------------------------


class Hello(_Message):
    """First frame from the host.

    ``heartbeat_period_s``: the target must send a ``heartbeat`` at least this
    often while a block runs. ``host_watchdog_s``: while a block runs, the
    target must enter its safe state by itself if it hears nothing from the
    host for this long (the host sends heartbeats too).
    """

    type: Literal["hello"] = "hello"
    protocol: Literal["adaptix-rt"] = PROTOCOL_NAME
    heartbeat_period_s: PositiveFloat
    host_watchdog_s: PositiveFloat


class Configure(_Message):
    """Gait and parameter values for the next block (SI, every parameter by name)."""

    type: Literal["configure"] = "configure"
    seq: int
    gait: str = Field(min_length=1)
    gait_settings: dict[str, Any] = Field(default_factory=dict)
    values_si: dict[str, FiniteFloat]


class StartBlock(_Message):
    """Walk ``n_strides`` strides with the configured values, then send ``block_data``."""

    type: Literal["start_block"] = "start_block"
    seq: int
    block_id: int = Field(ge=0)
    n_strides: int = Field(ge=1)


class Ping(_Message):
    """Liveness check outside blocks; answered by ``pong``."""

    type: Literal["ping"] = "ping"
    seq: int


class SafeState(_Message):
    """Motors to zero current, valves vented, any running block abandoned."""

    type: Literal["safe_state"] = "safe_state"
    seq: int
    reason: str = ""


class Reset(_Message):
    """Put the robot (or simulation) in its initial state; leaves the safe state."""

    type: Literal["reset"] = "reset"
    seq: int
    seed: int


class Bye(_Message):
    """The host closes the link; the target goes to its safe state."""

    type: Literal["bye"] = "bye"


# both directions -------------------------------------------------------------


class Heartbeat(_Message):
    """Sent by both sides while a block runs; ``elapsed_s`` is time since start_block."""

    type: Literal["heartbeat"] = "heartbeat"
    block_id: int = Field(ge=0)
    elapsed_s: FiniteFloat = 0.0


# target -> host ---------------------------------------------------------------


class Describe(_Message):
    """The target's answer to ``hello``: what the host needs to cost a block.

    Attributes:
        robot: free-text robot name.
        total_mass_kg: M of Eq. 4.
        motor: R, k_t, R_G of Eq. 5.
        n_motors: columns of the current and velocity arrays.
        sample_period_s: nominal controller sample period.
        parameters: names of the adaptable robot parameters the target accepts.
    """

    type: Literal["describe"] = "describe"
    protocol: Literal["adaptix-rt"] = PROTOCOL_NAME
    robot: str = ""
    total_mass_kg: PositiveFloat
    motor: MotorConstantsMessage
    n_motors: int = Field(ge=1)
    sample_period_s: PositiveFloat
    parameters: list[str] = Field(default_factory=list)


class Ack(_Message):
    """Acknowledges the host command with the same ``seq``."""

    type: Literal["ack"] = "ack"
    seq: int


class Pong(_Message):
    type: Literal["pong"] = "pong"
    seq: int


class ErrorMessage(_Message):
    """The target refused or failed a command (``seq`` of it, if any)."""

    type: Literal["error"] = "error"
    seq: int | None = None
    message: str


class BlockData(_Message):
    """The sampled signals of one block, one row per controller sample.

    Attributes:
        block_id: the ``start_block`` this answers.
        time_s: sample times (s), non-decreasing.
        sample_period_s: Delta t(n) of Eq. 5 (s), positive.
        motor_current_a: I_i(n) (A), rows of ``n_motors`` values.
        joint_velocity_rad_s: omega_i(n) after the gearbox (rad/s), same shape.
        forward_speed_m_s: optional forward speed samples (m/s).
        forward_distance_m: optional distance travelled forward in the block (m).
        mean_forward_velocity_m_s: optional V(m) of Eq. 4 (m/s).
        stride_start_s: start time of each stride (s).
        applied_values_si: the parameter values the robot actually applied
            in this block (SI, by name); the host compares them with what it
            commanded, so a value changed on the way is never recorded as
            the commanded one.
        valid: False when the robot itself ended the block early (a fall).
        invalid_reason: why, when not valid.
        extras: further per-block figures (plain floats), named like
            parameters (letters, digits, underscores); the host records them
            as ``robot_<name>``.

    At least one of the three forward-motion fields must be present in a valid block.
    """

    type: Literal["block_data"] = "block_data"
    block_id: int = Field(ge=0)
    time_s: list[FiniteFloat]
    sample_period_s: list[PositiveFloat]
    motor_current_a: list[list[FiniteFloat]]
    joint_velocity_rad_s: list[list[FiniteFloat]]
    forward_speed_m_s: list[FiniteFloat] | None = None
    forward_distance_m: FiniteFloat | None = None
    mean_forward_velocity_m_s: FiniteFloat | None = None
    stride_start_s: list[FiniteFloat] = Field(default_factory=list)
    applied_values_si: dict[str, FiniteFloat]
    valid: bool = True
    invalid_reason: str = ""
    extras: dict[Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")], FiniteFloat] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _consistent(self) -> BlockData:
        n = len(self.time_s)
        for name in ("sample_period_s", "motor_current_a", "joint_velocity_rad_s"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} has {len(getattr(self, name))} samples but time_s has {n}")
        if self.forward_speed_m_s is not None and len(self.forward_speed_m_s) != n:
            raise ValueError(f"forward_speed_m_s has {len(self.forward_speed_m_s)} samples but time_s has {n}")
        for name in ("motor_current_a", "joint_velocity_rad_s"):
            widths = {len(row) for row in getattr(self, name)}
            if len(widths) > 1:
                raise ValueError(f"{name} rows have different lengths {sorted(widths)}")
        if n:
            width_i, width_w = len(self.motor_current_a[0]), len(self.joint_velocity_rad_s[0])
            if width_i != width_w:
                raise ValueError(
                    f"motor_current_a has {width_i} motors per sample but joint_velocity_rad_s has {width_w}"
                )
        if any(b < a for a, b in zip(self.time_s, self.time_s[1:])):
            raise ValueError("time_s decreases")
        if self.valid:
            if n == 0:
                raise ValueError("a valid block has no samples")
            if self.forward_speed_m_s is None and self.forward_distance_m is None and self.mean_forward_velocity_m_s is None:
                raise ValueError(
                    "a valid block carries no forward motion "
                    "(give forward_distance_m, forward_speed_m_s or mean_forward_velocity_m_s)"
                )
        elif not self.invalid_reason:
            raise ValueError("an invalid block must say why (invalid_reason)")
        return self

    @property
    def n_motors(self) -> int:
        return len(self.motor_current_a[0]) if self.motor_current_a else 0


HostMessage = Annotated[
    Union[Hello, Configure, StartBlock, Ping, SafeState, Reset, Bye, Heartbeat], Field(discriminator="type")
]
TargetMessage = Annotated[
    Union[Describe, Ack, Pong, ErrorMessage, BlockData, Heartbeat], Field(discriminator="type")
]
_HOST_ADAPTER: TypeAdapter = TypeAdapter(HostMessage)
_TARGET_ADAPTER: TypeAdapter = TypeAdapter(TargetMessage)


def validation_summary(error: ValidationError, limit: int = 5) -> str:
    """A one-line account of a pydantic error: ``field.path: problem; ...``."""
    parts = []
    for item in error.errors()[:limit]:
        where = ".".join(str(p) for p in item["loc"]) or "message"
        parts.append(f"{where}: {item['msg']}")
    more = len(error.errors()) - limit
    if more > 0:
        parts.append(f"... and {more} more")
    return "; ".join(parts)


# --------------------------------------------------------------------------- framing


def _refuse_constant(name: str) -> float:
    raise ValueError(f"non-finite number {name} (not JSON)")


def encode_body(message: BaseModel) -> bytes:
    """The UTF-8 JSON payload of ``message``; refuses non-finite numbers."""
    body = json.dumps(message.model_dump(mode="json"), allow_nan=False, separators=(",", ":")).encode()
    if len(body) > MAX_FRAME_BYTES:
        raise ValueError(f"message of {len(body)} bytes exceeds the {MAX_FRAME_BYTES}-byte frame limit")
    return body


def frame_crc(number: int, body: bytes) -> int:
    """CRC32 of a frame: over its frame number, its length and its payload."""
    return zlib.crc32(body, zlib.crc32(_CRC_FIELDS.pack(number, len(body))))


def frame_bytes(number: int, body: bytes, *, version: int = PROTOCOL_VERSION) -> bytes:
    """Header + ``body`` for frame ``number`` (``version`` only differs in tests of refusal)."""
    return _HEADER.pack(version, number, len(body), frame_crc(number, body)) + body


def encode_frame(message: BaseModel, number: int = 1) -> bytes:
    """The whole frame number ``number`` carrying ``message``."""
    return frame_bytes(number, encode_body(message))


@dataclass(frozen=True)
class RawFrame:
    """One frame as it travels: header fields and the undecoded payload."""

    version: int
    number: int
    crc: int
    body: bytes

    def to_bytes(self, *, length: int | None = None) -> bytes:
        """The frame as sent; ``length`` replaces the header's payload length (to corrupt it in tests)."""
        return _HEADER.pack(self.version, self.number, len(self.body) if length is None else length, self.crc) + self.body


def pop_raw_frame(buffer: bytearray) -> RawFrame | None:
    """Take one whole frame off the front of ``buffer``; None while incomplete.

    Raises ``MalformedMessageError`` for another protocol version or a length
    over the limit: after either the stream cannot be resynchronised.
    """
    if len(buffer) < _HEADER.size:
        return None
    version, number, length, crc = _HEADER.unpack_from(buffer)
    if version != PROTOCOL_VERSION:
        raise MalformedMessageError(f"frame header has protocol version {version}, expected {PROTOCOL_VERSION}")
    if length > MAX_FRAME_BYTES:
        raise MalformedMessageError(f"frame length {length} bytes exceeds the {MAX_FRAME_BYTES}-byte limit")
    if len(buffer) < _HEADER.size + length:
        return None
    body = bytes(buffer[_HEADER.size : _HEADER.size + length])
    del buffer[: _HEADER.size + length]
    return RawFrame(version, number, crc, body)


def pop_resynchronised_frame(buffer: bytearray) -> RawFrame | None:
    """Take the first whole frame whose CRC holds off ``buffer``, discarding the bytes before it; None while there is none.

    For reading on through a damaged stream: a frame with a corrupted byte,
    version or length, and any bytes that cannot start a frame, are skipped.
    A frame can only start at a version byte, and that byte never occurs in a
    payload (JSON escapes control characters), so a candidate is only ever a
    header; one whose CRC holds is a frame (a false match has chance 2**-32).
    A candidate whose claimed length runs past the buffer may be a frame
    still arriving or a corrupted length: a later candidate that is a whole
    frame decides it.
    """
    marker = bytes([PROTOCOL_VERSION])
    first_candidate = start = buffer.find(marker)
    while 0 <= start and len(buffer) - start >= _HEADER.size:
        _, number, length, crc = _HEADER.unpack_from(buffer, start)
        end = start + _HEADER.size + length
        if length <= MAX_FRAME_BYTES and end <= len(buffer):
            body = bytes(buffer[start + _HEADER.size : end])
            if crc == frame_crc(number, body):
                del buffer[:end]
                return RawFrame(PROTOCOL_VERSION, number, crc, body)
        start = buffer.find(marker, start + 1)
    # Nothing before the first version byte can start a frame.
    del buffer[: len(buffer) if first_candidate < 0 else first_candidate]
    return None


def decode_body(body: bytes, *, from_target: bool) -> BaseModel:
    """Parse and validate one frame body; ``MalformedMessageError`` names the problem."""
    try:
        data = json.loads(body.decode("utf-8"), parse_constant=_refuse_constant)
    except UnicodeDecodeError as exc:
        raise MalformedMessageError(f"frame is not UTF-8: {exc}") from None
    except ValueError as exc:  # json.JSONDecodeError is a ValueError, so is a refused NaN
        raise MalformedMessageError(f"frame is not valid JSON: {exc}") from None
    except RecursionError:  # json recurses once per nesting level: "[[[[..." exhausts the stack
        raise MalformedMessageError("frame nests its JSON too deeply") from None
    if not isinstance(data, dict):
        raise MalformedMessageError(f"frame is a JSON {type(data).__name__}, not an object")
    kind = data.get("type")
    if data.get("v") != PROTOCOL_VERSION:
        raise MalformedMessageError(
            f"{kind or 'untyped'} frame has protocol version {data.get('v')!r}, expected {PROTOCOL_VERSION}"
        )
    adapter = _TARGET_ADAPTER if from_target else _HOST_ADAPTER
    try:
        return adapter.validate_python(data)
    except ValidationError as exc:
        raise MalformedMessageError(f"malformed {kind or 'untyped'} frame: {validation_summary(exc)}") from None


class FrameChannel:
    """Frames over a connected stream socket.

    ``recv`` keeps partial frames across timeouts, so a timeout never desynchronises
    the stream, and checks every frame's CRC and number. ``send`` is
    thread-safe (the loopback server sends heartbeats and block data from
    different places) and numbers the frames 1, 2, 3, ...

    ``skipped`` lists what ``recv(..., resynchronise=True)`` read past, one
    reason per frame or run of bytes.
    """

    def __init__(self, sock: socket.socket, *, peer_is_target: bool):
        self.sock = sock
        self._from_target = peer_is_target
        self._buffer = bytearray()
        self._send_lock = threading.Lock()
        self._sent = 0
        self._received = 0
        self.skipped: list[str] = []

    def send(self, message: BaseModel) -> None:
        body = encode_body(message)
        with self._send_lock:
            self._sent += 1
            frame = frame_bytes(self._sent, body)
            try:
                self.sock.sendall(frame)
            except OSError as exc:
                raise LinkClosedError(f"cannot send {type(message).__name__}: {exc}") from None

    def recv(self, timeout_s: float, *, resynchronise: bool = False) -> BaseModel | None:
        """The next message, or None if none completed within ``timeout_s`` (s).

        Normally a frame that fails its CRC, version or number check raises
        ``MalformedMessageError``. With ``resynchronise``, for the safe-state
        exchange after a fault, such frames are skipped instead (noted in
        :attr:`skipped`): the next message is the next frame whose CRC holds,
        whose number is past the last one read (a gap is accepted, a repeated
        or overtaken frame skipped) and whose payload is a valid message.
        """
        deadline = time.monotonic() + max(timeout_s, 0.0)
        pop = self._pop_resynchronised if resynchronise else self._pop_frame
        while True:
            message = pop()
            if message is not None:
                return message
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            self.sock.settimeout(remaining)
            try:
                chunk = self.sock.recv(1 << 16)
            except (socket.timeout, BlockingIOError):
                return None
            except OSError as exc:
                raise LinkClosedError(f"connection failed: {exc}") from None
            if not chunk:
                raise LinkClosedError("connection closed by the peer")
            self._buffer.extend(chunk)

    def _pop_frame(self) -> BaseModel | None:
        frame = pop_raw_frame(self._buffer)
        if frame is None:
            return None
        if frame.crc != frame_crc(frame.number, frame.body):
            raise MalformedMessageError(
                f"frame {frame.number} fails its CRC32 check (sent {frame.crc:#010x}, "
                f"received data gives {frame_crc(frame.number, frame.body):#010x}): corrupted in transit"
            )
        expected = self._received + 1
        if frame.number != expected:
            if frame.number > expected:
                problem = f"{frame.number - expected} frame(s) lost"
            elif frame.number == self._received:
                problem = "the previous frame repeated"
            else:
                problem = "frames out of order"
            # The CRC held, so frame boundaries are intact: count on from this frame, so that
            # a safe-state acknowledgement behind it can still be read.
            self._received = frame.number
            raise MalformedMessageError(f"frame {frame.number} arrived when frame {expected} was due: {problem}")
        self._received = frame.number
        return decode_body(frame.body, from_target=self._from_target)

    def _pop_resynchronised(self) -> BaseModel | None:
        while True:
            size = len(self._buffer)
            frame = pop_resynchronised_frame(self._buffer)
            discarded = size - len(self._buffer) - (_HEADER.size + len(frame.body) if frame else 0)
            if discarded:
                self.skipped.append(f"{discarded} bytes that start no frame whose CRC holds")
            if frame is None:
                return None
            if frame.number <= self._received:
                self.skipped.append(f"frame {frame.number}: already past frame {self._received}")
                continue
            self._received = frame.number
            try:
                return decode_body(frame.body, from_target=self._from_target)
            except MalformedMessageError as exc:
                self.skipped.append(f"frame {frame.number}: {exc}")

    def close(self) -> None:
        try:
            self.sock.close()
        except OSError:
            pass


def finite_or_none(value: float | None) -> float | None:
    """``value`` if it is a finite number, else None (optional protocol scalars)."""
    return float(value) if value is not None and math.isfinite(value) else None
