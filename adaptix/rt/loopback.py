"""A simulation plant served as a real-time target in another process.

:class:`LoopbackLink` starts a server process (``spawn`` context, so the
simulator never shares state with the host), which builds any adaptix
:class:`~adaptix.plant.Plant` from a factory, listens on 127.0.0.1, and speaks
the target side of the ``adaptix-rt`` protocol: it runs ``plant.run_block``
for each ``start_block``, streams heartbeats while the block runs, and sends
back the record's sampled signals. The whole hardware path therefore runs end
to end without hardware, exactly as it would against a MicroLabBox.
"""

from __future__ import annotations

import importlib
import json
import math
import multiprocessing
import socket
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from adaptix.parameters import ParameterSpace
from adaptix.plant import Gait, Plant
from adaptix.records import BlockRecord, MotorConstants

from .link import TcpLink
from .protocol import (
    Ack,
    BlockData,
    Bye,
    Configure,
    Describe,
    ErrorMessage,
    FrameChannel,
    Heartbeat,
    Hello,
    LinkClosedError,
    LinkError,
    LinkTimeoutError,
    MalformedMessageError,
    MotorConstantsMessage,
    Ping,
    Pong,
    Reset,
    SafeState,
    StartBlock,
    finite_or_none,
    validation_summary,
)

Factory = Callable[..., Any]
#: ``lookup(kind, name) -> factory`` for kinds "plants" and "gaits" (``Registry.factory``).
Lookup = Callable[[str, str], Factory]


class LoopbackSpec(BaseModel):
    """What the loopback server serves.

    Attributes:
        plant: the plant factory: an import path ``"module:attr"``, a
            picklable callable ``factory(settings) -> Plant`` (a Plant class
            works), or a registry name (e.g. ``"uped"``) that the host
            resolves before starting the server (:meth:`resolved`).
        plant_settings: passed to the factory.
        gaits: wire gait name -> gait factory (import path, callable, or a
            registry name the host resolves). A wire name that is itself an
            import path ``"module:attr"`` needs no entry.
        robot: robot name for the describe message.
        describer: optional ``describer(plant) -> RobotFigures`` (import path
            or callable); unset, the plant's own
            :meth:`~adaptix.plant.Plant.robot_figures`.
        total_mass_kg, motor, n_motors, sample_period_s: override single
            figures of the describe message.
        startup_timeout_s: for building the plant and for the host to connect (s).
        event_log: a file the target appends its safety events to, one JSON
            object a line: ``{"event": "safe_state", "reason": ...}`` each
            time it enters its safe state, ``{"event": "ack", "of":
            "safe_state", "seq": ...}`` each time a safe-state
            acknowledgement has left it. The target's own account, to check
            the host's record against.
    """

    model_config = ConfigDict(extra="forbid")

    plant: str | Factory
    plant_settings: dict[str, Any] = Field(default_factory=dict)
    gaits: dict[str, str | Factory] = Field(default_factory=dict)
    robot: str = "loopback"
    describer: str | Factory | None = None
    total_mass_kg: float | None = Field(default=None, gt=0)
    motor: MotorConstantsMessage | None = None
    n_motors: int | None = Field(default=None, ge=1)
    sample_period_s: float | None = Field(default=None, gt=0)
    startup_timeout_s: float = Field(default=60.0, gt=0)
    event_log: str | None = None

    def resolved(self, lookup: Lookup | None) -> LoopbackSpec:
        """A copy whose registry names are replaced by the factories ``lookup(kind, name)``
        returns (e.g. ``Registry.factory``), so the server process needs no registry."""

        def resolve(kind: str, factory: str | Factory) -> str | Factory:
            if callable(factory) or ":" in str(factory):
                return factory
            if lookup is None:
                raise ValueError(
                    f"{kind[:-1]} {factory!r} is a registry name but no registry was given; "
                    "use an import path 'module:attr'"
                )
            return lookup(kind, str(factory))

        return self.model_copy(
            update={
                "plant": resolve("plants", self.plant),
                "gaits": {name: resolve("gaits", f) for name, f in self.gaits.items()},
            }
        )


def resolve_factory(factory: str | Factory) -> Factory:
    """A callable, or an import path ``"module:attr"`` (attr may be dotted) -> the callable."""
    if callable(factory):
        return factory
    module_name, sep, attr = str(factory).partition(":")
    if not sep or not module_name or not attr:
        raise ValueError(f"factory {factory!r} is not an import path of the form 'module:attr'")
    target: Any = importlib.import_module(module_name)
    for part in attr.split("."):
        target = getattr(target, part)
    if not callable(target):
        raise TypeError(f"factory {factory!r} is not callable")
    return target


def gait_wire_name(gait: Gait) -> str:
    """The name a gait is sent under: its class's import path."""
    cls = type(gait)
    return f"{cls.__module__}:{cls.__qualname__}"


def _describe(plant: Plant, spec: LoopbackSpec) -> Describe:
    figures = resolve_factory(spec.describer)(plant) if spec.describer is not None else plant.robot_figures()

    def figure(name: str):
        value = getattr(spec, name)
        if value is None and figures is not None:
            value = getattr(figures, name)
        if value is None:
            raise ValueError(
                f"the served plant {type(plant).__name__} declares no robot_figures(); "
                f"give a describer or {name} in the loopback spec"
            )
        return value

    motor = figure("motor")
    if isinstance(motor, MotorConstants):
        motor = MotorConstantsMessage.model_validate(motor, from_attributes=True)
    return Describe(
        robot=spec.robot,
        total_mass_kg=float(figure("total_mass_kg")),
        motor=motor,
        n_motors=int(figure("n_motors")),
        sample_period_s=float(figure("sample_period_s")),
        parameters=[p.name for p in plant.parameters()],
    )


def record_to_block_data(
    record: BlockRecord, block_id: int, description: Describe, applied_values_si: Mapping[str, float]
) -> BlockData:
    """The protocol form of a plant's record of a block walked with
    ``applied_values_si``; ``ValueError`` naming what does not fit."""
    if record.motor is not None and record.motor != MotorConstants.of(description.motor):
        raise ValueError(f"the plant's record has motor constants {record.motor}, not the described {description.motor}")
    if math.isfinite(record.total_mass_kg) and not math.isclose(record.total_mass_kg, description.total_mass_kg):
        raise ValueError(
            f"the plant's record has total_mass_kg {record.total_mass_kg}, not the described {description.total_mass_kg}"
        )

    def rows(array: np.ndarray) -> list:
        return np.asarray(array, dtype=float).tolist()

    try:
        return BlockData(
            block_id=block_id,
            time_s=rows(record.time_s),
            sample_period_s=rows(record.sample_period_s),
            motor_current_a=rows(record.motor_current_a),
            joint_velocity_rad_s=rows(record.joint_velocity_rad_s),
            forward_distance_m=finite_or_none(record.forward_distance_m),
            mean_forward_velocity_m_s=finite_or_none(record.mean_forward_velocity_m_s),
            stride_start_s=rows(record.stride_start_s),
            applied_values_si=dict(applied_values_si),
            valid=record.valid,
            invalid_reason=record.invalid_reason or ("" if record.valid else "the served plant marked the block invalid"),
            # JSON carries no NaN: a non-finite extra is a figure the plant could not measure.
            extras={k: float(v) for k, v in record.extras.items() if math.isfinite(v)},
        )
    except ValidationError as exc:
        raise ValueError(f"the served plant produced malformed block data: {validation_summary(exc)}") from None


class _RunningBlock:
    """One ``plant.run_block`` call in a worker thread, so heartbeats keep flowing."""

    def __init__(self, plant: Plant, gait: Gait | None, values_si: dict[str, float], block_id: int, n_strides: int):
        self.block_id = block_id
        self.values_si = values_si
        self.started = time.monotonic()
        self.last_heartbeat = self.started
        self.record: BlockRecord | None = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(
            target=self._run, args=(plant, gait, values_si, n_strides), daemon=True, name=f"block-{block_id}"
        )
        self._thread.start()

    def _run(self, plant, gait, values_si, n_strides) -> None:
        try:
            self.record = plant.run_block(gait, values_si, n_strides)
        except BaseException as exc:  # reported to the host as an error frame
            self.error = exc

    @property
    def done(self) -> bool:
        return not self._thread.is_alive()


class LoopbackServer:
    """Target side of the protocol around one plant, on one connection."""

    def __init__(self, channel: FrameChannel, plant: Plant, spec: LoopbackSpec, description: Describe):
        self.channel = channel
        self.plant = plant
        self.spec = spec
        self.description = description
        self.heartbeat_period_s = 0.1
        self.host_watchdog_s = 1.0
        self.greeted = False
        self.configured: tuple[Gait | None, dict[str, float]] | None = None
        self.block: _RunningBlock | None = None
        # A block abandoned by a safe-state command may still be inside run_block.
        self.abandoned: _RunningBlock | None = None
        self.in_safe_state = False
        self.safe_state_reason = ""
        # After a damaged host frame the stream is trusted for the safe-state exchange only.
        self.stream_damaged = False

    def run(self) -> None:
        """Serve until ``bye`` or a closed connection; always ends in the safe state."""
        try:
            self._serve()
        except LinkClosedError:  # the host went away while we were sending
            self.enter_safe_state("host connection closed")

    def log(self, event: str, **fields: Any) -> None:
        """Append one safety event to the spec's ``event_log`` (if any)."""
        if self.spec.event_log is None:
            return
        with open(self.spec.event_log, "a", encoding="utf-8") as fh:
            fh.write(json.dumps({"event": event, **fields}) + "\n")

    def _serve(self) -> None:
        last_host = time.monotonic()
        while True:
            tick = self.heartbeat_period_s / 2 if self.block else 0.25
            try:
                message = self.channel.recv(tick, resynchronise=self.stream_damaged)
            except LinkClosedError:
                self.enter_safe_state("host connection closed")
                return
            except MalformedMessageError as exc:
                # After a bad frame the stream cannot be trusted: stop safely, say why, and from
                # now on answer only the host's safe-state command (read on through the damage).
                self.enter_safe_state(str(exc))
                self.stream_damaged = True
                self._send_quietly(ErrorMessage(message=f"{exc}; target entered its safe state"))
                continue
            now = time.monotonic()
            if message is not None:
                last_host = now
                if isinstance(message, Bye):
                    self.enter_safe_state("host said bye")
                    return
                self._handle(message)
            if self.block is not None:
                if self.block.done:
                    self._finish_block()
                elif now - last_host > self.host_watchdog_s:
                    self.enter_safe_state("host watchdog")
                    self._send_quietly(
                        ErrorMessage(message=f"host silent for {now - last_host:.3f} s during a block: entered safe state")
                    )
                elif now - self.block.last_heartbeat >= self.heartbeat_period_s:
                    self.channel.send(Heartbeat(block_id=self.block.block_id, elapsed_s=now - self.block.started))
                    self.block.last_heartbeat = now

    def enter_safe_state(self, reason: str) -> None:
        """Abandon any running block. A simulation has no motors to stop; a real
        target sets motor currents to zero and vents the valves here."""
        self.in_safe_state = True
        self.safe_state_reason = reason
        self.log("safe_state", reason=reason)
        if self.block is not None:
            self.abandoned, self.block = self.block, None

    def _send_quietly(self, message) -> None:
        try:
            self.channel.send(message)
        except LinkError:
            pass

    def _handle(self, message) -> None:
        seq = getattr(message, "seq", None)
        try:
            if isinstance(message, Hello):
                self.heartbeat_period_s, self.host_watchdog_s = message.heartbeat_period_s, message.host_watchdog_s
                self.greeted = True
                self.channel.send(self.description)
                return
            if isinstance(message, Heartbeat):
                return
            if not self.greeted:
                raise RuntimeError("hello expected first")
            if isinstance(message, SafeState):
                self.enter_safe_state(message.reason)
                self.channel.send(Ack(seq=seq))
                self.log("ack", of="safe_state", seq=seq)
            elif self.stream_damaged:
                raise RuntimeError(f"the host's stream was damaged ({self.safe_state_reason}): only safe_state "
                                   "is answered on this connection; reconnect")
            elif isinstance(message, Ping):
                self.channel.send(Pong(seq=seq))
            elif isinstance(message, Configure):
                self.configured = self._configure(message)
                self.channel.send(Ack(seq=seq))
            elif isinstance(message, StartBlock):
                start = self._accept_start(message)
                # Acknowledge before walking, so the ack never waits on the plant.
                self.channel.send(Ack(seq=seq))
                start()
            elif isinstance(message, Reset):
                self._require_idle("reset")
                self.plant.reset(message.seed)
                self.in_safe_state = False
                self.channel.send(Ack(seq=seq))
            else:
                raise RuntimeError(f"unexpected {message.type} frame")
        except LinkError:
            raise
        except Exception as exc:
            self.channel.send(ErrorMessage(seq=seq, message=f"{type(exc).__name__}: {exc}"))

    def _configure(self, message: Configure) -> tuple[Gait | None, dict[str, float]]:
        gait = None
        specs = list(self.plant.parameters())
        if self.plant.requires_gait:
            factory = resolve_factory(self.spec.gaits.get(message.gait, message.gait))
            # A wire name the spec does not map is an import path from the host: only a Gait class is
            # built from it, never just any callable it names.
            if message.gait not in self.spec.gaits and not (isinstance(factory, type) and issubclass(factory, Gait)):
                raise ValueError(f"gait {message.gait!r} names no Gait class")
            gait = factory(message.gait_settings)
            specs += list(gait.parameters())
        space = ParameterSpace(specs)
        unknown = sorted(set(message.values_si) - set(space.names))
        if unknown:
            raise ValueError(f"unknown parameters: {', '.join(unknown)}")
        # The target checks bounds as well as the host: a second, independent guard.
        space.check(space.from_si({n: message.values_si[n] for n in space.names if n in message.values_si}))
        return gait, dict(message.values_si)

    def _require_idle(self, what: str) -> None:
        if self.block is not None:
            raise RuntimeError(f"cannot {what} while block {self.block.block_id} runs")
        if self.abandoned is not None and not self.abandoned.done:
            raise RuntimeError(f"cannot {what}: the abandoned block {self.abandoned.block_id} is still stopping")

    def _accept_start(self, message: StartBlock) -> Callable[[], None]:
        """Check a start_block; return what starts the block."""
        if self.in_safe_state:
            raise RuntimeError(f"the robot is in its safe state ({self.safe_state_reason}); send reset first")
        self._require_idle("start a block")
        if self.configured is None:
            raise RuntimeError("no configure before start_block")
        gait, values_si = self.configured

        def start() -> None:
            self.block = _RunningBlock(self.plant, gait, values_si, message.block_id, message.n_strides)

        return start

    def _finish_block(self) -> None:
        block, self.block = self.block, None
        if block.error is not None:
            self.channel.send(ErrorMessage(message=f"plant failed: {type(block.error).__name__}: {block.error}"))
            return
        try:
            data = record_to_block_data(block.record, block.block_id, self.description, block.values_si)
        except ValueError as exc:
            self.channel.send(ErrorMessage(message=str(exc)))
            return
        self.channel.send(data)


def serve_loopback(spec: LoopbackSpec, started) -> None:
    """Server process entry point: build the plant, report the port on ``started``, serve one host."""
    try:
        plant = resolve_factory(spec.plant)(dict(spec.plant_settings))
        description = _describe(plant, spec)
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.bind(("127.0.0.1", 0))  # loopback only: never reachable from the network
        listener.listen(1)
    except Exception as exc:
        started.send(("error", f"{type(exc).__name__}: {exc}"))
        started.close()
        return
    started.send(("port", listener.getsockname()[1]))
    started.close()
    listener.settimeout(spec.startup_timeout_s)
    try:
        sock, _ = listener.accept()
    except socket.timeout:
        return
    finally:
        listener.close()
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    channel = FrameChannel(sock, peer_is_target=False)
    try:
        LoopbackServer(channel, plant, spec, description).run()
    finally:
        channel.close()
        plant.close()


def start_loopback_server(
    spec: LoopbackSpec, *, stop_grace_s: float = 1.0
) -> tuple[multiprocessing.process.BaseProcess, int]:
    """Start a :func:`serve_loopback` process (``spawn``: it shares no state with
    the host); returns it and the 127.0.0.1 port it listens on for one host.

    ``spec`` must hold no registry names (see :meth:`LoopbackSpec.resolved`).
    """
    context = multiprocessing.get_context("spawn")
    receiver, sender = context.Pipe(duplex=False)
    process = context.Process(target=serve_loopback, args=(spec, sender), daemon=True, name="adaptix-loopback-target")
    process.start()
    sender.close()  # so that a dead child shows as EOF on the receiver
    try:
        if not receiver.poll(spec.startup_timeout_s):
            raise LinkTimeoutError(f"loopback server did not start within {spec.startup_timeout_s} s")
        try:
            kind, value = receiver.recv()
        except EOFError:
            process.join(stop_grace_s)
            raise LinkError(f"loopback server exited during start-up (exit code {process.exitcode})") from None
        if kind == "error":
            raise LinkError(f"loopback server failed to start: {value}")
        return process, int(value)
    except BaseException:
        stop_process(process, stop_grace_s)
        raise
    finally:
        receiver.close()


def stop_process(process: multiprocessing.process.BaseProcess, grace_s: float) -> None:
    """Wait ``grace_s`` (s) for ``process`` to exit, then kill it (SIGKILL also ends a stopped one)."""
    process.join(grace_s)
    if process.is_alive():
        process.kill()
        process.join()


class LoopbackLink(TcpLink):
    """A :class:`TcpLink` to a :func:`serve_loopback` process it starts on connect and stops on close.

    Args:
        spec: what to serve.
        lookup: resolves registry names in ``spec`` (e.g. ``Registry.factory``).
        stop_grace_s: how long ``close`` waits for the server to exit after
            ``bye`` before killing it (s).
        **link_options: timeouts and heartbeat period of :class:`TcpLink`.
    """

    def __init__(
        self,
        spec: LoopbackSpec | Mapping,
        *,
        lookup: Lookup | None = None,
        stop_grace_s: float = 1.0,
        **link_options: float,
    ):
        super().__init__("127.0.0.1", 0, **link_options)
        self.spec = LoopbackSpec.model_validate(spec).resolved(lookup)
        self.stop_grace_s = stop_grace_s
        self.process: multiprocessing.process.BaseProcess | None = None

    def connect(self) -> Describe:
        if self.connected:
            return self.description
        self.process, self.port = start_loopback_server(self.spec, stop_grace_s=self.stop_grace_s)
        try:
            return super().connect()
        except BaseException:
            self._stop_process()
            raise

    def close(self) -> None:
        super().close()
        self._stop_process()

    def _stop_process(self) -> None:
        process, self.process = self.process, None
        if process is not None:
            stop_process(process, self.stop_grace_s)
