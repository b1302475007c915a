"""A robot behind a real-time link: a :class:`~adaptix.plant.Plant` that walks hardware.

Robot-agnostic: a robot plugin describes its robot with a :class:`HardwareRobot`
(adaptable parameter specs, motors, expected motor constants, safety envelope,
default loopback simulation) and registers a :class:`HardwarePlant` subclass
naming it (UPed's is ``adaptix_uped.hardware.UPedHardwarePlant``).

Safety rules, enforced here before anything reaches the link:

* every commanded value must belong to a declared parameter and lie inside its
  bounds (working units), and move by no more than its rate limit since the
  last command; otherwise :class:`CommandRefused` and nothing is sent;
* a link that stops answering (no heartbeat within ``heartbeat_timeout_s``), a
  block that overruns ``block_timeout_s``, malformed or corrupted frames, an
  error reported by the target, or applied values that differ from the
  commanded ones end the block as invalid with the reason, and the robot is
  commanded to its safe state (motors to zero current, valves vented), and
  the host reads on through the damaged stream until the target acknowledges
  or ``safe_state_timeout_s`` passes: the record says "acknowledged" exactly
  when the acknowledgement arrived;
* on a real robot such a fault latches: the plant raises :class:`LinkFault`
  carrying the invalid block's record (so the loop records it and stops), and
  further blocks and resets are refused until an operator calls
  :meth:`HardwarePlant.clear_fault`. On the loopback link (a simulation)
  faults do not latch by default: the invalid record is returned and the run
  follows its invalid-block policy.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from adaptix.parameters import ParameterSpace, ParameterSpec
from adaptix.plant import Gait, Plant, PlantFault, Settings
from adaptix.records import BlockRecord, MotorConstants

from .link import NoHardwareLink, RealTimeLink, TcpLink
from .loopback import LoopbackLink, LoopbackSpec, Lookup, gait_wire_name
from .protocol import BlockData, Describe, EchoMismatchError, LinkError, MalformedMessageError

#: Prefix of the extras a robot reports, so they can never shadow a record column.
ROBOT_EXTRA_PREFIX = "robot_"


class CommandRefused(PlantFault, ValueError):
    """A command the safety envelope refuses (outside bounds, too large a change,
    undeclared or missing parameter); nothing was sent to the robot."""


class FaultLatched(PlantFault):
    """A fault is latched: the robot may not walk until an operator clears it."""


class LinkFault(PlantFault):
    """A link fault during a block on a robot whose faults latch.

    The robot was commanded to its safe state; ``record`` is the block's
    invalid record (``invalid_reason``, extras ``safe_state_sent`` and
    ``safe_state_acknowledged``), for the run to record before it stops.
    """


class SafetyEnvelope(Settings):
    """Limits the host enforces before sending a command (working units).

    Attributes:
        bounds: ``[lower, upper]`` per parameter, narrowing the declared
            bounds (a pair that widens them is refused).
        max_change_per_block: largest change of a parameter from one command
            to the next (a rate limit); the first command after the plant is
            built is limited by the bounds only.
        echo_tolerance: largest difference between the value the robot
            reports having applied and the commanded one; unset, they must
            be equal.
    """

    bounds: dict[str, tuple[float, float]] = Field(
        default_factory=dict, description="[lower, upper] per parameter (working units), narrowing the declared bounds"
    )
    max_change_per_block: dict[str, float] = Field(
        default_factory=dict,
        description="rate limit: largest change per parameter from one command to the next (working units)",
    )
    echo_tolerance: dict[str, float] = Field(
        default_factory=dict,
        description="largest applied-minus-commanded difference per parameter (working units); unset: equal",
    )

    @model_validator(mode="after")
    def _sane(self) -> SafetyEnvelope:
        for name, (lower, upper) in self.bounds.items():
            if not (math.isfinite(lower) and math.isfinite(upper) and lower < upper):
                raise ValueError(f"bounds.{name}: [{lower}, {upper}] is not a finite interval with lower < upper")
        for name, limit in self.max_change_per_block.items():
            if not (math.isfinite(limit) and limit > 0):
                raise ValueError(f"max_change_per_block.{name}: {limit} must be a finite positive number")
        for name, tolerance in self.echo_tolerance.items():
            if not (math.isfinite(tolerance) and tolerance >= 0):
                raise ValueError(f"echo_tolerance.{name}: {tolerance} must be a finite non-negative number")
        return self

    def within(self, other: SafetyEnvelope) -> SafetyEnvelope:
        """The tighter of two envelopes, parameter by parameter."""

        def tightest(a: dict, b: dict, pick) -> dict:
            return {n: pick(a[n], b[n]) if n in a and n in b else a.get(n, b.get(n)) for n in {*a, *b}}

        return SafetyEnvelope(
            bounds=tightest(self.bounds, other.bounds, lambda x, y: (max(x[0], y[0]), min(x[1], y[1]))),
            max_change_per_block=tightest(self.max_change_per_block, other.max_change_per_block, min),
            echo_tolerance=tightest(self.echo_tolerance, other.echo_tolerance, min),
        )


@dataclass(frozen=True)
class HardwareRobot:
    """What the hardware plant needs to know about one robot.

    Attributes:
        name: the robot's name, for messages.
        parameters: returns the robot's adaptable parameter specs (the
            declared safe set; gait parameters come from the gait).
        n_motors: motors the target samples; a target describing another
            number is refused at connect.
        motor: the Eq. 5 motor constants the robot is known to have; a
            target describing others is refused at connect (None: trust the
            target's).
        envelope: the robot's own safety envelope; settings can only tighten it.
        loopback: the simulation served by ``link = "loopback"`` unless the
            settings name another (a :class:`~adaptix.rt.loopback.LoopbackSpec`
            mapping), or None when the robot has none.
    """

    name: str
    parameters: Callable[[], list[ParameterSpec]]
    n_motors: int
    motor: MotorConstants | None = None
    envelope: SafetyEnvelope = dataclasses.field(default_factory=SafetyEnvelope)
    loopback: Mapping[str, Any] | None = None


class HardwareSettings(SafetyEnvelope):
    """Settings of :class:`HardwarePlant`: the link, its timeouts, and the safety envelope.

    Attributes:
        link: ``"none"`` (refuses to connect), ``"loopback"`` (a simulation
            plant served in another process) or ``"tcp"`` (a real-time target
            at ``host``:``port`` speaking the adaptix-rt protocol).
        host, port: address of the ``"tcp"`` target.
        heartbeat_timeout_s: longest silence from the target during a block,
            and from the host before the target stops by itself (s).
        block_timeout_s: longest block (s).
        command_timeout_s: longest wait for a command's acknowledgement (s).
        safe_state_timeout_s: longest wait for the safe state's
            acknowledgement after a fault (s); longer than a command's, since
            the stream the fault damaged may still deliver frames held up
            before it.
        connect_timeout_s: for connecting and the handshake (s).
        loopback: what the loopback server serves; unset, the robot's own
            simulation (:attr:`HardwareRobot.loopback`).
        latch_faults: after a fault, refuse blocks and resets until
            ``clear_fault()``; unset, faults latch on every link but loopback.

    ``bounds``, ``max_change_per_block`` and ``echo_tolerance`` are those of
    :class:`SafetyEnvelope`, tightening the robot's.
    """

    link: Literal["none", "loopback", "tcp"] = Field(
        default="none", description="none (refuses to connect), loopback (a simulation in another process) or tcp"
    )
    host: str = Field(default="127.0.0.1", description="address of the tcp target")
    port: int | None = Field(default=None, ge=1, le=65535, description="port of the tcp target")
    heartbeat_timeout_s: float = Field(
        default=0.5, gt=0, description="longest silence of either side during a block (s)"
    )
    block_timeout_s: float = Field(default=120.0, gt=0, description="longest block (s)")
    command_timeout_s: float = Field(default=2.0, gt=0, description="longest wait for a command's acknowledgement (s)")
    safe_state_timeout_s: float = Field(
        default=5.0, gt=0, description="longest wait for the safe state's acknowledgement after a fault (s)"
    )
    connect_timeout_s: float = Field(default=10.0, gt=0, description="for connecting and the handshake (s)")
    loopback: LoopbackSpec | None = Field(
        default=None, description="what the loopback link serves; unset: the robot's own simulation"
    )
    latch_faults: bool | None = Field(
        default=None, description="a fault blocks the robot until clear_fault(); unset: on every link but loopback"
    )

    @model_validator(mode="after")
    def _link_complete(self) -> HardwareSettings:
        if self.link == "tcp" and self.port is None:
            raise ValueError("link 'tcp' needs a port")
        return self


#: Settings that do not touch the link: changing them keeps the connection.
_ENVELOPE_FIELDS = frozenset(SafetyEnvelope.model_fields) | {"latch_faults", "safe_state_timeout_s"}


@dataclass(frozen=True)
class SafeStateEvent:
    """One safe-state command: why, whether it reached the link, whether the target acknowledged."""

    block_id: int
    reason: str
    sent: bool
    acknowledged: bool
    send_error: str = ""


class HardwarePlant(Plant):
    """A robot (``robot``, set by each robot's subclass) behind a :class:`RealTimeLink`.

    Args:
        settings: :class:`HardwareSettings` or a mapping of them.
        link: a link to use instead of the one ``settings.link`` names (tests,
            custom targets).
        lookup: resolves registry names of a loopback spec
            (``Registry.factory``); unset, the process's registry.
    """

    Settings = HardwareSettings
    robot: ClassVar[HardwareRobot]
    default_metric = "electrical-cot"
    requires_gait = True
    #: A robot does not walk the same numbers twice: a resumed run is not replayed on it.
    replayable = False

    def __init__(
        self,
        settings: HardwareSettings | Mapping | None = None,
        *,
        link: RealTimeLink | None = None,
        lookup: Lookup | None = None,
    ):
        super().__init__(settings)
        self._lookup = lookup
        self._apply_settings()
        self._link_injected = link is not None
        self.link: RealTimeLink = link if link is not None else self._make_link()
        self.description: Describe | None = None
        self.safe_state_events: list[SafeStateEvent] = []
        self._fault: str = ""
        self._block_id = 0
        self._seed = 0
        #: The values (working units) of the last command the robot acknowledged, for the rate limit.
        self._last_command: dict[str, float] = {}

    # -- Plant interface ----------------------------------------------------------

    def parameters(self) -> list[ParameterSpec]:
        return list(self._robot_specs)

    def safe_bounds(self) -> dict[str, tuple[float, float]]:
        """The safety envelope's bounds, working units: the robot's parameters as
        narrowed by it, and the bounds it sets for gait parameters. A run
        config whose ranges leave them is refused before block 1."""
        return {**self.envelope.bounds, **{s.name: (s.lower, s.upper) for s in self._robot_specs}}

    def reset(self, seed: int) -> None:
        """Connect if needed and reset the target (the seed reaches a simulated target).

        Refused while a fault is latched; an unlatched fault is cleared.
        """
        self._refuse_if_latched()
        self._seed = int(seed)
        self._fault = ""
        self._connect()
        try:
            self.link.reset(self._seed)
        except LinkError:
            self._disconnect()
            raise

    def run_block(self, gait: Gait | None, values_si: Mapping[str, float], n_strides: int = 5) -> BlockRecord:
        """Walk one block on the robot; see the module docstring for the safety rules.

        Raises :class:`CommandRefused` (nothing sent) for values the envelope
        refuses, :class:`FaultLatched` while a fault is latched,
        :class:`LinkFault` (with the invalid record) for a fault that latches,
        and ``LinkError`` when the link cannot be opened. Other link faults
        give an invalid record.
        """
        if gait is None:
            raise CommandRefused(f"the {self.robot.name} hardware plant needs a gait")
        if int(n_strides) < 1:
            raise CommandRefused(f"n_strides must be at least 1, got {n_strides}")
        command, working = self._checked_command(gait, values_si)
        self._refuse_if_latched()
        resuming = bool(self._fault)
        self._connect()
        if resuming:  # an unlatched fault: re-arm the target left in its safe state
            self.link.reset(self._seed)
            self._fault = ""
        self._block_id += 1
        block_id = self._block_id
        try:
            self.link.heartbeat(self.settings.heartbeat_timeout_s)
            self.link.send_command(gait_wire_name(gait), gait.settings.model_dump(mode="json"), command)
            self._last_command = working
            self.link.start_block(block_id, int(n_strides))
            data = self.link.receive_block(block_id, self.settings.heartbeat_timeout_s, self.settings.block_timeout_s)
            return self._record(data, command, gait)
        except LinkError as exc:
            return self._fault_record(block_id, str(exc))

    def update_settings(self, **changes: object) -> None:
        """Change settings between blocks; a changed link or timeout takes a new connection."""
        before = self.settings
        super().update_settings(**changes)
        try:
            self._apply_settings()
        except ValueError:
            self.settings = before  # a refused envelope leaves the plant as it was
            self._apply_settings()
            raise
        link_fields = set(HardwareSettings.model_fields) - _ENVELOPE_FIELDS
        if not self._link_injected and any(getattr(before, f) != getattr(self.settings, f) for f in link_fields):
            self._disconnect()
            self.link = self._make_link()

    def close(self) -> None:
        self._disconnect()

    # -- faults -------------------------------------------------------------------

    @property
    def faults_latch(self) -> bool:
        """Whether a fault blocks the plant until :meth:`clear_fault`."""
        if self.settings.latch_faults is not None:
            return self.settings.latch_faults
        return not isinstance(self.link, LoopbackLink)

    @property
    def fault(self) -> str:
        """The reason of the last fault, "" when there is none."""
        return self._fault

    def clear_fault(self) -> None:
        """The operator's acknowledgement that the robot is safe to walk again."""
        self._fault = ""

    def _refuse_if_latched(self) -> None:
        if self._fault and self.faults_latch:
            raise FaultLatched(
                f"a link fault is latched ({self._fault}); the robot was commanded to its safe state. "
                "Check the robot, then call clear_fault() and reset(seed) to continue."
            )

    # -- commands and safety ------------------------------------------------------

    def _apply_settings(self) -> None:
        """The envelope in force (the robot's, tightened by the settings) and the bounded robot specs."""
        if self.settings.link == "loopback" and self.settings.loopback is None:
            if self.robot.loopback is None:
                raise ValueError(f"the {self.robot.name} robot has no loopback simulation: give loopback settings")
            self.settings = self.settings.model_copy(update={"loopback": LoopbackSpec.model_validate(self.robot.loopback)})
        own = SafetyEnvelope.model_validate(self.settings.model_dump(include=set(SafetyEnvelope.model_fields)))
        self.envelope = self.robot.envelope.within(own)
        self._robot_specs = self._with_bounds(self.robot.parameters())

    def _with_bounds(self, specs: list[ParameterSpec]) -> list[ParameterSpec]:
        """``specs`` narrowed to the envelope's bounds; bounds that widen a declared spec are refused."""
        out = []
        for spec in specs:
            if spec.name in self.envelope.bounds:
                lower, upper = self.envelope.bounds[spec.name]
                if lower < spec.lower or upper > spec.upper:
                    raise ValueError(
                        f"bounds.{spec.name}: [{lower:g}, {upper:g}] {spec.unit} widens the declared safe set "
                        f"[{spec.lower:g}, {spec.upper:g}] {spec.unit}; bounds may only narrow it"
                    )
                spec = spec.with_overrides(lower=lower, upper=upper, initial=spec.clip(spec.initial))
            out.append(spec)
        return out

    def _space(self, gait: Gait) -> ParameterSpace:
        return ParameterSpace(self._robot_specs + self._with_bounds(list(gait.parameters())))

    def _checked_command(self, gait: Gait, values_si: Mapping[str, float]) -> tuple[dict[str, float], dict[str, float]]:
        """Every declared parameter's SI value and working value, after checking them against the envelope."""
        try:
            space = self._space(gait)
        except ValueError as exc:
            raise CommandRefused(f"{exc}; nothing was sent to the robot") from None
        for field in ("bounds", "max_change_per_block", "echo_tolerance"):
            stray = sorted(set(getattr(self.envelope, field)) - set(space.names))
            if stray:
                raise CommandRefused(
                    f"{field} given for parameters neither the robot nor the gait has: {', '.join(stray)}"
                )
        undeclared = sorted(set(values_si) - set(space.names))
        if undeclared:
            raise CommandRefused(
                f"refusing to send undeclared parameters {', '.join(undeclared)}: no bounds are known for them; "
                "nothing was sent to the robot"
            )
        missing = [name for name in space.names if name not in values_si]
        if missing:
            raise CommandRefused(f"missing parameter values: {', '.join(missing)}; nothing was sent to the robot")
        command = {name: float(values_si[name]) for name in space.names}
        working = space.from_si(command)
        for spec in space:
            value = working[spec.name]
            if not (math.isfinite(value) and spec.lower <= value <= spec.upper):
                raise CommandRefused(
                    f"refusing to command {spec.name} = {value:g} {spec.unit} ({command[spec.name]:g} SI): outside "
                    f"its bounds [{spec.lower:g}, {spec.upper:g}] {spec.unit}; nothing was sent to the robot"
                )
            limit = self.envelope.max_change_per_block.get(spec.name)
            previous = self._last_command.get(spec.name)
            if limit is not None and previous is not None and abs(value - previous) > limit:
                raise CommandRefused(
                    f"refusing to command {spec.name} = {value:g} {spec.unit}: a change of {value - previous:+g} "
                    f"{spec.unit} from the last command ({previous:g}) exceeds max_change_per_block = {limit:g} "
                    f"{spec.unit}; nothing was sent to the robot"
                )
        return command, working

    def _fault_record(self, block_id: int, reason: str) -> BlockRecord:
        """Command the safe state and describe the block as invalid; raise
        :class:`LinkFault` with that record when the fault latches."""
        sent, acknowledged, send_error = False, False, ""
        try:
            acknowledged = self.link.command_safe_state(reason, self.settings.safe_state_timeout_s)
            sent = True
        except LinkError as exc:
            send_error = str(exc)
        self.safe_state_events.append(SafeStateEvent(block_id, reason, sent, acknowledged, send_error))
        self._fault = reason
        description = self.description
        # The stream may still carry frames of the abandoned block: start afresh next time.
        self._disconnect()
        if acknowledged:
            outcome = "safe state commanded and acknowledged"
        elif sent:
            outcome = "safe state commanded, not acknowledged"
        else:
            outcome = f"safe state could not be sent ({send_error})"
        record = BlockRecord(
            valid=False,
            invalid_reason=f"{reason}; {outcome}",
            total_mass_kg=description.total_mass_kg if description else float("nan"),
            motor=_motor(description) if description else None,
            extras={"safe_state_sent": float(sent), "safe_state_acknowledged": float(acknowledged)},
        )
        if self.faults_latch:
            raise LinkFault(
                f"link fault in block {block_id} on the {self.robot.name} robot: {record.invalid_reason}. "
                "The fault is latched: check the robot before walking it again",
                record,
            )
        return record

    def _checked_echo(self, data: BlockData, command: Mapping[str, float], gait: Gait) -> dict[str, float]:
        """Compare the values the robot applied with the commanded ones; the applied
        working values of parameters with a declared tolerance, as extras."""
        unknown = sorted(set(data.applied_values_si) - set(command))
        if unknown:
            raise EchoMismatchError(f"the robot reports having applied undeclared parameters {', '.join(unknown)}")
        missing = [name for name in command if name not in data.applied_values_si]
        if missing:
            raise EchoMismatchError(
                f"the robot does not say which value it applied for {', '.join(missing)}: the block cannot be recorded"
            )
        space = self._space(gait)
        applied, commanded = space.from_si(data.applied_values_si), space.from_si(command)
        extras = {}
        for spec in space:
            tolerance = self.envelope.echo_tolerance.get(spec.name, 0.0)
            if abs(applied[spec.name] - commanded[spec.name]) > tolerance:
                raise EchoMismatchError(
                    f"the robot applied {spec.name} = {applied[spec.name]:g} {spec.unit}, not the commanded "
                    f"{commanded[spec.name]:g} {spec.unit} (echo_tolerance {tolerance:g} {spec.unit})"
                )
            if tolerance > 0:
                extras[f"applied_{spec.name}"] = applied[spec.name]
        return extras

    def _robot_extras(self, data: BlockData, gait: Gait) -> dict[str, float]:
        """The robot's extras under :data:`ROBOT_EXTRA_PREFIX`; a name that would
        still shadow a record column or a parameter is refused."""
        from adaptix.runs.loop import BlockRow  # late: the loop imports the config, which builds plants

        reserved = {f.name for f in dataclasses.fields(BlockRow)} | set(self._space(gait).names)
        extras = {}
        for name, value in data.extras.items():
            column = ROBOT_EXTRA_PREFIX + name
            if column in reserved:
                raise MalformedMessageError(f"the robot's extra {name!r} would shadow the record's column {column!r}")
            extras[column] = float(value)
        return extras

    def _record(self, data: BlockData, command: Mapping[str, float], gait: Gait) -> BlockRecord:
        """A block record from the target's signals; V and distance from whichever the target gave."""
        extras = {**self._checked_echo(data, command, gait), **self._robot_extras(data, gait)}
        n_motors = self.description.n_motors
        dt = np.asarray(data.sample_period_s, dtype=float)
        duration = float(dt.sum()) if dt.size else float("nan")
        if data.forward_distance_m is not None:
            distance = data.forward_distance_m
        elif data.mean_forward_velocity_m_s is not None:
            distance = data.mean_forward_velocity_m_s * duration
        elif data.forward_speed_m_s is not None:
            distance = float(np.dot(np.asarray(data.forward_speed_m_s, dtype=float), dt))
        else:
            distance = float("nan")
        velocity = data.mean_forward_velocity_m_s if data.mean_forward_velocity_m_s is not None else distance / duration
        return BlockRecord(
            time_s=np.asarray(data.time_s, dtype=float),
            sample_period_s=dt,
            motor_current_a=np.asarray(data.motor_current_a, dtype=float).reshape(-1, n_motors),
            joint_velocity_rad_s=np.asarray(data.joint_velocity_rad_s, dtype=float).reshape(-1, n_motors),
            forward_distance_m=float(distance),
            mean_forward_velocity_m_s=float(velocity),
            stride_start_s=np.asarray(data.stride_start_s, dtype=float),
            total_mass_kg=self.description.total_mass_kg,
            motor=_motor(self.description),
            valid=data.valid,
            invalid_reason=data.invalid_reason,
            cost_noise=0.0,  # a real robot's measurement noise is in its signals already
            extras=extras,
        )

    # -- link ---------------------------------------------------------------------

    def _make_link(self) -> RealTimeLink:
        s = self.settings
        options = dict(
            connect_timeout_s=s.connect_timeout_s,
            command_timeout_s=s.command_timeout_s,
            heartbeat_period_s=s.heartbeat_timeout_s / 4,  # four chances before the timeout
            host_watchdog_s=s.heartbeat_timeout_s,
        )
        if s.link == "loopback":
            lookup = self._lookup
            if lookup is None:
                from adaptix.registry import default_registry  # late: building the registry imports robot plugins

                lookup = default_registry().factory
            return LoopbackLink(s.loopback, lookup=lookup, **options)
        if s.link == "tcp":
            return TcpLink(s.host, s.port, **options)
        return NoHardwareLink()

    def _connect(self) -> None:
        description = self.link.connect()
        if description is self.description:
            return
        problem = self._refusal(description)
        if problem:
            self.link.close()
            raise LinkError(f"the robot at the other end ({description.robot or 'unnamed'}) {problem}")
        self.description = description

    def _refusal(self, description: Describe) -> str:
        """Why ``description`` is not the robot this plant drives, or ""."""
        refused = [s.name for s in self._robot_specs if s.name not in description.parameters]
        if refused:
            return (
                f"does not accept the parameters {', '.join(refused)}; "
                f"it accepts {', '.join(description.parameters) or 'none'}"
            )
        if description.n_motors != self.robot.n_motors:
            return f"has {description.n_motors} motors, but the {self.robot.name} has {self.robot.n_motors}"
        if self.robot.motor is not None and _motor(description) != self.robot.motor:
            return f"describes motor constants {_motor(description)}, but the {self.robot.name} has {self.robot.motor}"
        return ""

    def _disconnect(self) -> None:
        try:
            self.link.close()
        finally:
            self.description = None


def _motor(description: Describe) -> MotorConstants:
    return MotorConstants.of(description.motor)
