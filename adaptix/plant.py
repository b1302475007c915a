"""The Plant and Gait interfaces.

A plant is anything that can walk one block with given parameter values: a
simulation, or a real robot behind a hardware link. It takes its adaptable
parameters *by name* (SI units), never as hard-wired fields, so a new
adaptable parameter is a new entry in :meth:`Plant.parameters`, not a new
argument.
"""

from __future__ import annotations

import math
import warnings
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, model_validator

from .parameters import ParameterSpec
from .records import BlockRecord, RobotFigures


class PlantFault(RuntimeError):
    """The plant cannot go on, and the run must stop (a faulted robot, a lost link).

    Attributes:
        record: the invalid record of the block that was under way when the
            fault happened, or None when no block was (e.g. at connect time).
            The online loop records it as an invalid block before it stops, so
            a faulted block is never missing from the run's record.
    """

    def __init__(self, message: str, record: BlockRecord | None = None):
        super().__init__(message)
        self.record = record

#: settings-key suffixes of working units that are not SI, longest first: (suffix, SI suffix, SI per unit).
#: The grammar of unit suffixes is in docs/config.md ("Unit suffixes").
NON_SI_SUFFIXES: tuple[tuple[str, str, float], ...] = (
    ("_deg_s", "_rad_s", math.pi / 180.0),
    ("_deg", "_rad", math.pi / 180.0),
    ("_kn_per_m", "_n_per_m", 1e3),
)


class Settings(BaseModel):
    """Base of every plant/gait settings model: unknown keys are errors.

    Keys end in their unit (docs/config.md, "Unit suffixes"). ``to_si`` is the one place
    where settings leave their declared units; ``renamed`` lists keys that were renamed,
    still accepted (converted, with a warning) for a release.
    """

    model_config = ConfigDict(extra="forbid")

    #: old key -> (new key, value of one old unit in the new key's unit)
    renamed: ClassVar[dict[str, tuple[str, float]]] = {}

    @classmethod
    def current_keys(cls, data: Mapping[str, Any]) -> dict[str, Any]:
        """``data`` with renamed keys under their new names (values converted), warning for each."""
        out = dict(data)
        for old, (new, factor) in cls.renamed.items():
            if old not in out:
                continue
            if new in out:
                raise ValueError(f"{old!r} is the old name of {new!r}: give only {new!r}")
            value = out.pop(old)
            out[new] = value * factor if isinstance(value, (int, float)) and not isinstance(value, bool) else value
            warnings.warn(f"{cls.__name__}: setting {old!r} is now {new!r}"
                          f"{'' if factor == 1 else f' (x {factor:g})'}; the old name will be refused in the next "
                          f"release (docs/config.md, 'Unit suffixes')", FutureWarning, stacklevel=4)
        return out

    def updated(self, changes: Mapping[str, Any]) -> Settings:
        """These settings with ``changes`` applied (renamed keys accepted), validated as a whole: how
        a plant's or gait's operating conditions change between blocks."""
        data = self.model_dump()
        data.update(self.current_keys(changes))
        return self.model_validate(data)

    @model_validator(mode="before")
    @classmethod
    def _accept_renamed_keys(cls, data: Any) -> Any:
        return cls.current_keys(data) if cls.renamed and isinstance(data, Mapping) else data

    def to_si(self) -> dict[str, Any]:
        """Every setting, those in a non-SI working unit converted and renamed to their SI key
        (``slope_deg`` -> ``slope_rad``); the others as they are."""
        out: dict[str, Any] = {}
        for name, value in self:
            for suffix, si_suffix, factor in NON_SI_SUFFIXES:
                if name.endswith(suffix) and isinstance(value, (int, float)) and not isinstance(value, bool):
                    out[name[: -len(suffix)] + si_suffix] = float(value) * factor
                    break
            else:
                out[name] = value
        return out


class GaitMismatchError(ValueError):
    """A gait paired with a plant it cannot drive (legs, joints or the targets' shape)."""


@dataclass(frozen=True)
class LegLayout:
    """A plant's legs and the joints a gait commands on each, in the order of the targets.

    This is the one place a plant's leg order is declared: a gait names legs and
    joints, and :meth:`Gait.fit` adopts the plant's order. The targets a gait
    returns are leg-major: column ``k * len(joints) + j`` is joint ``j`` of leg ``k``
    (:attr:`columns`).

    Attributes:
        legs: leg names, in the plant's order (e.g. front_left, front_right, hind_left, hind_right).
        joints: the commanded joints of every leg, in order (e.g. ("hip",) or ("haa", "hfe", "kfe")).
        planar: the legs all move in one sagittal plane, so the left and right leg of a pair are
            mechanically the same leg (a gait that differs from another only by swapping left and
            right legs is that gait on such a plant).
    """

    legs: tuple[str, ...]
    joints: tuple[str, ...] = ("hip",)
    planar: bool = False

    @property
    def columns(self) -> tuple[str, ...]:
        """Target column names, ``{leg}_{joint}``, leg-major."""
        return tuple(f"{leg}_{joint}" for leg in self.legs for joint in self.joints)

    def describe(self) -> str:
        kind = "planar " if self.planar else ""
        return f"{len(self.legs)} {kind}legs ({', '.join(self.legs)}), joints per leg ({', '.join(self.joints)})"


@dataclass(frozen=True)
class ContactProgram:
    """A contact-triggered hip controller that a plant runs inside its control loop (a reactive gait).

    An open-loop gait gives joint targets as a function of time; a reactive gait gives this
    instead: per group of legs that share one phase (e.g. the fore and the hind pair of a
    bound, after Scout II: Poulakakis, Smith and Buehler, IJRR 24(4), 2005), a two-phase
    machine switched by the group's sensed contacts, which the plant evaluates at every
    controller sample:

    * **stance**, from the group's touchdown (a foot of the group in contact while its leg is
      charged for landing): the hips sweep back from where they were at ``stance_sweep_rate_rad_s``
      up to ``sweep_limit_rad``; the leg's spring is closed.
    * **flight**, from the group's lift-off (no foot of the group in contact for
      ``liftoff_debounce_s``) or from the sweep limit, whichever comes first (with
      ``liftoff_waits_for_support``, a group at its sweep limit holds it until another group stands,
      so that the sweep limit never lifts the last group standing): the leg is shortened
      and the hips swing forward at ``swing_rate_rad_s`` to ``touchdown_angle_rad`` and hold it; the
      leg is readied for landing (the plant's own lead time before the hips arrive) and the next
      touchdown starts the stance.

    Angles are the hip convention of plugins/gaits (0: foot below the hip, positive: foot backward).

    Attributes:
        groups: leg names of each group, sharing one phase (every leg of the plant in one group).
        starts_in_flight: per group, whether it starts in flight after a reset (the first group to
            lift off; the others start in stance at their current hip angle).
        touchdown_angle_rad: per group, the hip angle held in flight until touchdown (rad).
        stance_sweep_rate_rad_s: per group, the commanded hip rate through the stance (rad/s, > 0).
        sweep_limit_rad: per group, the hip angle at which the stance sweep ends if the group has not
            lifted off (rad).
        swing_rate_rad_s: per group, the commanded hip rate of the forward swing in flight (rad/s, > 0).
        liftoff_debounce_s: time out of contact that counts as a lift-off (s): a touchdown's bounce
            does not end the stance.
        liftoff_waits_for_support: a group at its sweep limit leaves the ground only while another group
            is in stance.
    """

    groups: tuple[tuple[str, ...], ...]
    starts_in_flight: tuple[bool, ...]
    touchdown_angle_rad: tuple[float, ...]
    stance_sweep_rate_rad_s: tuple[float, ...]
    sweep_limit_rad: tuple[float, ...]
    swing_rate_rad_s: tuple[float, ...]
    liftoff_debounce_s: float
    liftoff_waits_for_support: bool = False

    def group_of_leg(self, legs: tuple[str, ...]) -> tuple[int, ...]:
        """The group index of each of ``legs`` (a plant's leg order)."""
        where = {leg: g for g, group in enumerate(self.groups) for leg in group}
        missing = [leg for leg in legs if leg not in where]
        if missing:
            raise GaitMismatchError(f"the contact program's groups {self.groups} leave out the legs {missing}")
        return tuple(where[leg] for leg in legs)


class Gait(ABC):
    """Joint targets as a function of time and gait parameters.

    Subclasses set ``Settings`` to their pydantic settings model; operating
    conditions (e.g. hip angular velocity) are settings and may be changed
    between blocks with :meth:`update_settings`.
    """

    Settings: type[Settings] = Settings
    #: The legs the gait drives, by name (any order; None: it declares none and fits any plant
    #: that declares no legs either, unchecked).
    required_legs: tuple[str, ...] | None = None
    #: The joints it commands on every leg, in the order of its targets (None: undeclared).
    required_joints: tuple[str, ...] | None = None
    #: The gait this one becomes on a planar plant (:attr:`LegLayout.planar`), where a left and
    #: a right leg are the same leg: the pace is the trot there. Such a gait refuses a planar plant.
    planar_equivalent: str | None = None
    #: The parameters adapted when a run config gives no ``adapt`` list (None: all of them).
    default_adapted: tuple[str, ...] | None = None
    #: Per plant (its registered name), overrides of its parameter specs (working units; the fields of
    #: adaptix.runs.config's ParameterOverride) that keep this gait in the region it walks in, e.g.
    #: ``{"solo12": {"knee_rest_angle": {"lower": 55.0}}}``; a run config's own ``parameters`` overrides
    #: apply on top, and a name the plant does not declare is ignored.
    plant_parameter_overrides: Mapping[str, Mapping[str, Mapping[str, float]]] = {}
    #: The registered gait this one is on a plant that senses its feet's contacts
    #: (:attr:`Plant.senses_contact`): the bound is the reactive bound there (None: itself everywhere).
    contact_variant: str | None = None

    def __init__(self, settings: Settings | Mapping | None = None):
        self.settings = self.Settings.model_validate(settings or {})
        self._layout: LegLayout | None = None

    @property
    def layout(self) -> LegLayout:
        """The leg layout of the plant this gait was fitted to (:meth:`fit`)."""
        if self._layout is None:
            raise GaitMismatchError(
                f"gait {type(self).__name__} is not fitted to a plant's legs: call gait.fit(plant.legs) first"
            )
        return self._layout

    def fit(self, layout: LegLayout | None) -> None:
        """Check that this gait can drive a plant with ``layout`` and adopt its leg order.

        Raises :class:`GaitMismatchError` saying what does not fit. A plant calls it
        before walking; :func:`adaptix.runs.resolve.resolve` calls it before the first block.
        """
        if layout is self._layout and layout is not None:
            return
        name = type(self).__name__
        if self.required_legs is None and self.required_joints is None:
            self._layout = layout
            return
        if layout is None:
            raise GaitMismatchError(
                f"gait {name} drives {len(self.required_legs or ())} legs ({', '.join(self.required_legs or ())}) "
                f"but the plant declares no legs (Plant.legs)"
            )
        if self.required_legs is not None and sorted(self.required_legs) != sorted(layout.legs):
            missing = [leg for leg in self.required_legs if leg not in layout.legs]
            extra = [leg for leg in layout.legs if leg not in self.required_legs]
            detail = "; ".join(part for part in (
                f"the plant lacks {', '.join(missing)}" if missing else "",
                f"the gait does not drive {', '.join(extra)}" if extra else "") if part)
            raise GaitMismatchError(
                f"gait {name} drives {len(self.required_legs)} legs ({', '.join(self.required_legs)}); "
                f"the plant has {layout.describe()}: {detail}"
            )
        if self.required_joints is not None and tuple(self.required_joints) != tuple(layout.joints):
            raise GaitMismatchError(
                f"gait {name} commands the joints ({', '.join(self.required_joints)}) on every leg; "
                f"the plant has {layout.describe()}"
            )
        if self.planar_equivalent and layout.planar:
            raise GaitMismatchError(
                f"the plant's legs are planar ({layout.describe()}): a left and a right leg are the same leg "
                f"there, so gait {name} would be the {self.planar_equivalent} with the legs relabelled; use the "
                f"{self.planar_equivalent}, or a 3D plant"
            )
        self._layout = layout

    @abstractmethod
    def parameters(self) -> list[ParameterSpec]:
        """The gait's adaptable parameters, with their default specs."""

    @abstractmethod
    def stride_period_s(self, values_si: Mapping[str, float]) -> float:
        """Duration of one stride for the given parameter values (SI)."""

    @abstractmethod
    def targets(self, t_s: float, values_si: Mapping[str, float]) -> np.ndarray:
        """Joint position targets (rad) at time ``t_s`` within the gait cycle."""

    def target_velocities(self, t_s: float, values_si: Mapping[str, float]) -> np.ndarray:
        """Joint velocity targets (rad/s); central difference unless overridden."""
        h = 1e-5
        return (self.targets(t_s + h, values_si) - self.targets(t_s - h, values_si)) / (2 * h)

    def swing_mask(self, t_s: float | np.ndarray, values_si: Mapping[str, float]) -> np.ndarray | None:
        """Which legs swing at ``t_s`` (bool per joint target; with a column of
        times, one row per time), or None when the gait does not say and the
        plant infers it from the targets."""
        return None

    def contact_program(self, values_si: Mapping[str, float]) -> ContactProgram | None:
        """The contact-triggered controller the plant runs instead of this gait's timed targets
        (a reactive gait; :class:`ContactProgram`), or None for an open-loop gait (the default)."""
        return None

    def update_settings(self, **changes: object) -> None:
        """Change operating conditions between blocks (validated; renamed keys accepted)."""
        self.settings = self.settings.updated(changes)


class Plant(ABC):
    """Runs blocks of strides and reports what was measured.

    Subclasses set ``Settings`` to their pydantic settings model and
    ``default_metric`` to the name of the cost metric that suits them.
    ``requires_gait`` is False for plants that need no gait (the landscape).
    ``legs`` declares the legs and commanded joints in the order the plant
    reads a gait's targets (the one declaration of that order).
    ``replayable`` is True for a plant that walks the same numbers again
    after ``reset(seed)`` with the same inputs (a simulation): ``adaptix run
    --resume`` then replays the recorded blocks to continue bit for bit. A
    robot sets it False.
    """

    Settings: type[Settings] = Settings
    default_metric: str = "electrical-cot"
    requires_gait: bool = True
    legs: LegLayout | None = None
    #: The plant's parameters adapted when a run config gives no ``adapt`` list (None: all of them).
    default_adapted: tuple[str, ...] | None = None
    replayable: bool = True
    #: The plant reads its feet's contacts in its control loop and runs a reactive gait's
    #: :class:`ContactProgram` there.
    senses_contact: bool = False

    def __init__(self, settings: Settings | Mapping | None = None):
        self.settings = self.Settings.model_validate(settings or {})

    @abstractmethod
    def parameters(self) -> list[ParameterSpec]:
        """The plant's own adaptable parameters, with their default specs."""

    @abstractmethod
    def reset(self, seed: int) -> None:
        """Put the plant in its initial state; every random thing derives from ``seed``."""

    @abstractmethod
    def run_block(self, gait: Gait | None, values_si: Mapping[str, float], n_strides: int = 5) -> BlockRecord:
        """Walk ``n_strides`` strides with ``values_si`` (every plant and gait
        parameter, by name, SI units) and return the block record."""

    update_settings = Gait.update_settings  # the same rule for plants and gaits: Settings.updated

    def safe_bounds(self) -> Mapping[str, tuple[float, float]]:
        """Hard limits ``{name: (lower, upper)}`` in working units that no adapted
        range may exceed: a robot's safety envelope. Checked when a config is
        resolved (:func:`adaptix.runs.resolve.resolve`); empty for a simulation."""
        return {}

    def robot_figures(self) -> RobotFigures | None:
        """Mass, motor constants, motor count and sample period of the robot
        this plant walks, for serving it as a real-time target
        (:mod:`adaptix.rt.loopback`); None (the default) when the plant is no
        robot (the benchmark landscape)."""
        return None

    def start_recording(self, fps: float = 30.0) -> None:
        """Record what the robot does from now on (for :mod:`adaptix.sim.animation`), ``fps`` frames
        per simulated second, until :meth:`stop_recording`. Plants that can draw themselves
        override both; the default says the plant cannot."""
        raise NotImplementedError(f"plant {type(self).__name__} cannot record")

    def stop_recording(self) -> dict[str, np.ndarray]:
        """Stop recording and return the frames: ``t_s`` (n,), ``segments`` (n, k, 2, 3) world
        coordinates (m) of k line segments per frame, ``segment_kinds`` (k,) strings (trunk,
        thigh, shank, foot, piston, ...), optionally ``ground_x``, ``ground_z`` (m,) the ground
        profile (m) and ``contacts`` (n, legs) bool (:func:`adaptix.sim.animation.check_trajectory`)."""
        raise NotImplementedError(f"plant {type(self).__name__} cannot record")

    def close(self) -> None:
        """Release resources (simulators, hardware links)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def fit_gait(plant: Plant, gait: Gait, values_si: Mapping[str, float]) -> None:
    """Check, before the first block, that ``gait`` can drive ``plant``.

    Fits the gait to the plant's legs and joints (:meth:`Gait.fit`) and, when the plant
    declares its legs, asks for the targets at t = 0 with ``values_si`` (every parameter,
    SI) to check that there is one per column the plant reads. Raises
    :class:`GaitMismatchError` saying what does not fit.
    """
    gait.fit(plant.legs)
    name = type(gait).__name__
    program = gait.contact_program(values_si)
    if program is not None:
        if not plant.senses_contact:
            raise GaitMismatchError(f"gait {name} is reactive (switched by its feet's contacts); plant "
                                    f"{type(plant).__name__} does not run a contact program (Plant.senses_contact)")
        if plant.legs is not None:
            program.group_of_leg(plant.legs.legs)
    if plant.legs is None:
        return
    try:
        targets = np.asarray(gait.targets(0.0, values_si), dtype=float)
    except GaitMismatchError:
        raise
    except Exception as exc:  # a gait that cannot compute its targets for this plant: say so, not a traceback
        raise GaitMismatchError(
            f"gait {name} could not compute its targets for this plant: {type(exc).__name__}: {exc}"
        ) from exc
    columns = plant.legs.columns
    if targets.shape != (len(columns),):
        raise GaitMismatchError(
            f"gait {name} gives targets of shape {targets.shape}; the plant reads {len(columns)} "
            f"({', '.join(columns)})"
        )
