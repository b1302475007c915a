"""The identification's search space: its unknown constants, named points and stages, read from stages.toml.

The stage history is data (stages.toml, beside docs/identify/), not code: a new stage is a new table
there, and this module only turns the tables into typed objects and a candidate into plant settings.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources

from adaptix.experiments.sweep import GridAxis

from ..settings import LEG_LINKS

R, P = "stride_angle", "touchdown_pressure"
#: every link of the four legs (uped.urdf), for the leg mass factor


@dataclass(frozen=True)
class Unknown:
    """One constant to identify: where it lives, its plausible physical range, and why that range."""

    name: str
    section: str  # uped.toml section, or "settings" for a plant setting
    key: str
    lower: float
    upper: float
    log: bool
    why: str

    def value(self, u: float) -> float:
        """The constant at scaled coordinate u in [0, 1]."""
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return float(math.exp(math.log(self.lower) + u * (math.log(self.upper) - math.log(self.lower))))
        return float(self.lower + u * (self.upper - self.lower))

    def coordinate(self, value: float) -> float:
        if self.log:
            return (math.log(value) - math.log(self.lower)) / (math.log(self.upper) - math.log(self.lower))
        return (value - self.lower) / (self.upper - self.lower)


@dataclass(frozen=True)
class Stage:
    """One identification set-up: its unknowns, its start, and whether Figure 3's shape is in the objective."""

    number: int
    unknowns: tuple[Unknown, ...]
    start: Mapping[tuple[str, str], float]
    figure3_axes: list[GridAxis]
    shape_terms: bool
    cliff: str = "mean"  # the cliff term over the grid's neighbour pairs: "mean" (stage 2) or "largest"
    r_offsets_deg: tuple[float, ...] = (-2.5, 0.0, 2.5)  # the reduced grids' stride angles about the paper's
    p_offsets_1e5pa: tuple[float, ...] | None = None  # and touchdown pressures (None: stages 1-3's four)
    uphill_levels: bool = True  # whether the +6 deg rows' optimum CoT is in the objective (their locations always)
    date: str = ""
    outcome: str = ""
    #: plant settings this stage fixes on top of the common ``STRUCTURE`` (a drive, a slope mode)
    structure: Mapping[str, object] = field(default_factory=dict)
    #: "reduced": the stages' own objective (:mod:`.reduced`); "score": the one objective's formula
    #: (:func:`.score.score`) on the stage's reduced grids, so that the search minimises what its finalists
    #: are judged by
    objective: str = "reduced"
    #: the shipped defaults this stage ran on (stages.toml's ``shipped_defaults``), stated in its candidates
    #: so that a later adoption does not change what its documented command measures; not in its tag
    ran_on: Mapping[str, object] = field(default_factory=dict)

    @property
    def settings(self) -> dict:
        """The fixed plant settings of every candidate of this stage."""
        return {**self.ran_on, **STRUCTURE, **self.structure}


def _load() -> dict:
    return tomllib.loads(resources.files(__package__).joinpath("stages.toml").read_text(encoding="utf-8"))


_DATA = _load()
CATALOGUE: dict[str, Unknown] = {key: Unknown(**fields) for key, fields in _DATA["unknowns"].items()}
STRUCTURE: dict[str, str] = dict(_DATA["structure"])
MINIMUM_SLACK: float = _DATA["shape"]["minimum_slack"]
CLIFF_FREE: float = _DATA["shape"]["cliff_free"]


def _point(name: str) -> dict[tuple[str, str], float]:
    """A named point of stages.toml as {(section, key): value}, its ``base`` point's values first."""
    table = dict(_DATA["points"][name])
    values = _point(table.pop("base")) if "base" in table else {}
    values.update({(section, key): float(v) for section, keys in table.items() for key, v in keys.items()})
    return values


def _axes(name: str) -> list[GridAxis]:
    table = _DATA["figure3_axes"][name]
    return [GridAxis(R, tuple(table["stride_angle_deg"]), "deg"),
            GridAxis(P, tuple(table["touchdown_pressure_1e5pa"]), "1e5 Pa")]


def _stage(table: Mapping) -> Stage:
    p_offsets = table.get("p_offsets_1e5pa")
    return Stage(number=table["number"], unknowns=tuple(CATALOGUE[k] for k in table["unknowns"]),
                 start=_point(table["start"]), figure3_axes=_axes(table["figure3"]), shape_terms=table["shape_terms"],
                 cliff=table.get("cliff", "mean"), r_offsets_deg=tuple(table.get("r_offsets_deg", (-2.5, 0.0, 2.5))),
                 p_offsets_1e5pa=None if p_offsets is None else tuple(p_offsets),
                 uphill_levels=table.get("uphill_levels", True), date=str(table.get("date", "")),
                 outcome=table.get("outcome", ""), structure=dict(table.get("structure", {})),
                 objective=table.get("objective", "reduced"),
                 ran_on=dict(_DATA["shipped_defaults"][table["ran_on"]]) if "ran_on" in table else {})


#: the keys a stage's ``base`` does not pass on: what makes each stage its own
OWN_KEYS = ("number", "date", "outcome", "start")


def _stage_tables(tables: Sequence[Mapping]) -> dict[int, dict]:
    """stages.toml's stage tables by number, each ``base = N`` resolved: stage N's table (itself resolved) with this
    one's keys on top, but for ``OWN_KEYS`` (a restart of a search restates only its number, date, start and
    outcome)."""
    resolved: dict[int, dict] = {}
    for table in tables:
        table = dict(table)
        if "base" in table:
            base = resolved[table.pop("base")]  # an earlier stage: the file is in the order the stages ran
            table = {**{k: v for k, v in base.items() if k not in OWN_KEYS}, **table}
        resolved[table["number"]] = table
    return resolved


STAGES: dict[int, Stage] = {n: _stage(t) for n, t in _stage_tables(_DATA["stages"]).items()}
#: stage 1's eight constants (what uped.toml's identified values are)
UNKNOWNS = STAGES[1].unknowns
PRIOR = _point("prior")
STAGE1_BEST = _point("stage1_best")
FIGURE3_AXES = _axes("points")
FIGURE3_SHAPE_AXES = _axes("shape")


def candidate_settings(theta: Sequence[float], unknowns: Sequence[Unknown] = UNKNOWNS,
                       structure: Mapping[str, object] | None = None) -> dict:
    """The plant settings of candidate ``theta`` (scaled coordinates) on ``structure`` (default: the common
    ``STRUCTURE``; a stage's ``Stage.settings``)."""
    overrides: dict[str, dict[str, float]] = {}
    settings: dict = {}
    rod_area_m2 = None
    for unknown, u in zip(unknowns, theta, strict=True):
        value = unknown.value(u)
        if unknown.section == "settings":
            settings[unknown.key] = value
        elif unknown.section == "mass_scale":
            settings.setdefault("mass_scale", {})[unknown.key] = value
        elif unknown.section == "mass_scale_legs":  # one factor for every link of the four legs
            settings.setdefault("mass_scale", {}).update({link: value for link in LEG_LINKS})
        elif unknown.section == "derived":
            rod_area_m2 = value  # the annulus follows the bore: set below, once the bore is known
        else:
            overrides.setdefault(unknown.section, {})[unknown.key] = value
    if rod_area_m2 is not None:
        overrides.setdefault("retraction", {})["rod_side_area_m2"] = overrides["piston"]["area_m2"] - rod_area_m2
    settings["description_overrides"] = overrides
    return {**(STRUCTURE if structure is None else structure), **settings}


def theta_of(values: Mapping[tuple[str, str], float], unknowns: Sequence[Unknown]) -> list[float]:
    """The scaled coordinates of ``values`` ({(section, key): value}), clipped to [0, 1]."""
    return [min(max(u.coordinate(values[(u.section, u.key)]), 0.0), 1.0) for u in unknowns]


def prior_theta(unknowns: Sequence[Unknown] = UNKNOWNS) -> list[float]:
    """The scaled coordinates of ``PRIOR``: stage 1's start."""
    return theta_of(PRIOR, unknowns)


def current_theta(unknowns: Sequence[Unknown] = UNKNOWNS) -> list[float]:
    """The scaled coordinates of the shipped uped.toml and settings (the identified values, once adopted)."""
    from ..description import load_description
    from ..settings import UPedSettings

    description = load_description().model_dump()
    settings = UPedSettings().model_dump()

    def shipped(u: Unknown) -> float:
        if u.section == "settings":
            return settings[u.key]
        if u.section == "mass_scale":
            return settings["mass_scale"].get(u.key, 1.0)
        if u.section == "mass_scale_legs":  # one factor for every leg link
            return settings["mass_scale"].get(LEG_LINKS[0], 1.0)
        return description[u.section][u.key]

    return theta_of({(u.section, u.key): shipped(u) for u in unknowns}, unknowns)
