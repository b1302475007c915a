"""The online loop: ask, walk one block, cost it, tell, record."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass, field, fields

import numpy as np

from ..metrics import CostMetric
from ..plant import Gait, Plant, PlantFault
from ..records import BlockRecord
from .setup import Setup


@dataclass
class BlockRow:
    """One row of ``blocks.csv`` and of the store's block table: one attempt at one block.

    This dataclass is the one list of a row's fields: the CSV columns
    (:mod:`adaptix.runs.runio`), the store's columns and dict form
    (:mod:`adaptix.runs.store`) are all derived from it with
    :func:`dataclasses.fields`, so a new field is added here only.
    """

    block: int
    attempt: int
    values: dict[str, float]  # adapted parameters, working units
    cost: float  # what the metric measured (noise included); NaN when invalid
    valid: bool
    invalid_reason: str = ""
    told_cost: float = math.nan  # what the adapter was told (penalty policy may differ)
    noiseless_cost: float = math.nan  # metric.compute(record): the cost without the plant's measurement noise
    duration_s: float = math.nan
    distance_m: float = math.nan
    mean_velocity_m_s: float = math.nan
    extras: dict[str, float] = field(default_factory=dict)


#: BlockRow's scalar float fields that may be NaN (absent), in column order.
BLOCK_ROW_FLOATS = tuple(f.name for f in fields(BlockRow) if f.type == "float")


@dataclass
class WalkedBlock:
    """One block walked and costed: the plant's record and what the metric made of it."""

    record: BlockRecord
    valid: bool
    invalid_reason: str
    cost: float  # NaN when invalid
    noiseless_cost: float  # NaN when invalid
    #: The plant cannot go on (a faulted robot): the block is invalid, and the
    #: caller records it and then raises this.
    fault: PlantFault | None = None


def walk_block(plant: Plant, gait: Gait | None, metric: CostMetric, values_si: Mapping[str, float],
               strides: int) -> WalkedBlock:
    """Walk one block and cost it: THE rule for what counts as an invalid block.

    A block is invalid when the plant says so (a fall, a link fault), or when
    the metric cannot give it a finite, non-negative cost (e.g. no forward
    progress); its costs are then NaN. A :class:`adaptix.plant.PlantFault`
    that carries the faulted block's record comes back as an invalid block
    with ``fault`` set (the caller records the block, then raises it); one
    without a record propagates. Every block-walking loop that judges blocks (the online loop, a sweep
    point, UPed's fidelity checks) uses this function, so they agree on which
    blocks count; the speed benchmarks time ``plant.run_block`` alone.
    """
    try:
        record = plant.run_block(gait, values_si, strides)
    except PlantFault as exc:
        if exc.record is None:
            raise
        return WalkedBlock(exc.record, False, exc.record.invalid_reason or str(exc), math.nan, math.nan, exc)
    if not record.valid:
        return WalkedBlock(record, False, record.invalid_reason, math.nan, math.nan)
    try:
        noiseless = float(metric.compute(record))
        cost = metric.evaluate(record)
        if cost < 0:
            raise ValueError(f"negative cost {cost}")
    except ValueError as exc:
        return WalkedBlock(record, False, f"cost: {exc}", math.nan, math.nan)
    return WalkedBlock(record, True, "", cost, noiseless)


class RunAborted(RuntimeError):
    """The invalid-block policy gave up (e.g. the robot kept falling)."""


def derived_seed(seed: int, *keys: int) -> int:
    """A reproducible seed for a sub-stream (restart after a fall, a run of a batch)."""
    return int(np.random.SeedSequence([seed, *keys]).generate_state(1)[0])


class ReplayMismatch(RuntimeError):
    """A resumed run's replay did not give the recorded numbers (another plant,
    adapter or version computed them): resuming would not continue that run."""


def _same_row(a: BlockRow, b: BlockRow) -> bool:
    """Field by field, NaN equal to NaN; an extra that is NaN counts as absent (blocks.csv leaves it empty),
    and so do Eq. 5's parts (``eq5_*``, recorded since issue 17) when one row lacks them: a run recorded
    before them replays to the same numbers."""
    def same(x, y):
        return x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))

    parts_in_both = "eq5_joule_w" in a.extras and "eq5_joule_w" in b.extras

    def present(extras):
        return {k: v for k, v in extras.items() if not math.isnan(v) and (parts_in_both or not k.startswith("eq5_"))}

    return all(present(a.extras) == present(b.extras) if f.name == "extras" else
               same(getattr(a, f.name), getattr(b, f.name)) for f in fields(BlockRow))


def run_online(
    setup: Setup,
    blocks: int | None = None,
    *,
    on_row: Callable[[BlockRow], None] | None = None,
    reset: bool = True,
    replay: Sequence[BlockRow] = (),
    keep_rows: bool = True,
    record_blocks: Collection[int] = (),
    on_recording: Callable[[int, dict], None] | None = None,
    record_fps: float = 20.0,
) -> list[BlockRow]:
    """Run ``blocks`` blocks (default: the config's) and return every attempt.

    The plant is reset with the run seed once at the start; the walk goes on
    across blocks. Schedule steps are applied at the start of their block.
    Invalid blocks follow :class:`adaptix.runs.config.InvalidBlockPolicy`.

    ``replay``: the recorded attempts of an interrupted run (``--resume``),
    in order. They are played again first: the adapter is asked and told
    exactly as before (it is a pure function of its seed and the costs it is
    told), and a plant whose ``replayable`` is True walks each recorded block
    again, so the run continues bit for bit as if it had never stopped. Every
    replayed number must equal the recorded one, else :class:`ReplayMismatch`.
    A plant that cannot replay (a robot) is not walked for the recorded
    blocks; it is reset with a seed derived from the run seed and the first
    new block instead. Replayed rows are returned but not passed to ``on_row``
    (they are already on disk). ``keep_rows=False`` returns nothing, so a long
    run holds no rows in memory.
    Blocks in ``record_blocks`` (every attempt at them) are recorded
    (:meth:`Plant.start_recording`) and handed to ``on_recording(block, trajectory)``.
    """
    cfg = setup.config
    n_blocks = cfg.blocks if blocks is None else blocks
    policy = cfg.invalid_blocks
    adapter = setup.adapter
    pending = deque(replay)
    walk_recorded = setup.plant.replayable
    if reset:
        setup.plant.reset(cfg.seed if walk_recorded or not pending else
                          derived_seed(cfg.seed, _RESUME_KEY, pending[-1].block))
    schedule = {step.block: step for step in cfg.schedule}
    rows: list[BlockRow] = []
    worst_valid = -math.inf
    first_block = adapter.blocks_told + 1

    def restart(block: int, attempt: int, recorded: BlockRow | None) -> None:
        # After a fall: the robot restarts from its initial state with a fresh, derived seed
        # (not while replaying a record without walking: the robot did not walk it again).
        if recorded is None or walk_recorded:
            setup.plant.reset(derived_seed(cfg.seed, block, attempt))

    def emit(row: BlockRow, replayed: bool) -> None:
        if keep_rows:
            rows.append(row)
        if on_row and not replayed:
            on_row(row)

    for block in range(first_block, first_block + n_blocks):
        step = schedule.get(block)
        if step is not None:
            if step.plant_settings:
                setup.plant.update_settings(**step.plant_settings)
            if step.gait_settings and setup.gait is not None:
                setup.gait.update_settings(**step.gait_settings)
        values = adapter.ask()
        attempt = 0
        if block in record_blocks:
            setup.plant.start_recording(record_fps)
        while True:
            recorded = pending.popleft() if pending else None
            if recorded is not None and not walk_recorded:
                row = BlockRow(**{f.name: getattr(recorded, f.name) for f in fields(BlockRow)})
                row.told_cost = math.nan
            else:
                walked = walk_block(setup.plant, setup.gait, setup.metric, setup.values_si(values),
                                    cfg.strides_per_block)
                record = walked.record
                row = BlockRow(block, attempt, dict(values), walked.cost, walked.valid, walked.invalid_reason,
                               noiseless_cost=walked.noiseless_cost, duration_s=record.duration_s,
                               distance_m=record.forward_distance_m,
                               mean_velocity_m_s=record.mean_forward_velocity_m_s,
                               extras={**record.extras, **record.eq5_extras()})
                if walked.fault is not None:  # the run must stop; the faulted block is recorded first
                    emit(row, False)
                    raise walked.fault
            done = row.valid
            if row.valid:
                row.told_cost = row.cost
                worst_valid = max(worst_valid, row.cost)
            elif policy.policy == "penalty" and math.isfinite(worst_valid):
                row.told_cost = policy.penalty_factor * worst_valid
                done = True
            if recorded is not None and not (recorded.block == block and recorded.attempt == attempt
                                             and _same_row(row, recorded)):
                raise ReplayMismatch(
                    f"replaying block {recorded.block} attempt {recorded.attempt} gave {row} instead of the "
                    f"recorded {recorded}: this run's plant, adapter or version does not reproduce the record"
                )
            if done:
                break
            # An invalid block is recorded before anything else happens (a restart may fail on a robot).
            emit(row, recorded is not None)
            attempt += 1
            if attempt > policy.max_retries:
                raise RunAborted(
                    f"block {block} was invalid {attempt} times in a row ({row.invalid_reason}) "
                    f"with {values}; giving up"
                )
            restart(block, attempt, recorded)
        if block in record_blocks:
            trajectory = setup.plant.stop_recording()
            if on_recording:
                on_recording(block, trajectory)
        adapter.tell(row.told_cost)
        emit(row, recorded is not None)
        if not row.valid:  # a penalised fall: the robot restarts for the next block
            restart(block, attempt + 1, recorded)
    if pending:
        raise ReplayMismatch(f"the record holds {len(pending)} attempt(s) past the run's {n_blocks} blocks")
    return rows


#: Key of the seed a non-replayable plant is reset with when a run resumes.
_RESUME_KEY = 0x5E5


def steady_state_window(n_blocks: int) -> int:
    """Blocks averaged for the steady state: the last 100 (Sec. 4.1.3), or
    the last third of a run shorter than 300 blocks."""
    return 100 if n_blocks >= 300 else max(1, n_blocks // 3)


def told_rows(rows: list[BlockRow]) -> list[BlockRow]:
    """The rows whose cost reached the adapter, one per block."""
    return [r for r in rows if math.isfinite(r.told_cost)]
