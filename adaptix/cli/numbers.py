"""Numeric command-line values, checked where argparse reads them.

A count of 0, a negative worker count, a NaN duration or a block count of 1e300 is refused
while the command line is parsed: a one-line ``adaptix CMD: error: argument --FLAG: ...``,
exit status 2, before a store, an output folder or a worker exists. Every numeric flag of
every command takes one of these types (tests/core/test_cli_numbers.py checks that from the
parsers, and probes each with 0, -1, nan, inf and an absurdly large value).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

from ..runs.config import MAX_BLOCKS, MAX_RUNS, MAX_SWEEP_DURATION_S, MAX_SWEEP_REPEATS

#: The largest integer SQLite stores (run store ids, seeds).
INT64_MAX = 2**63 - 1


@dataclass(frozen=True)
class Number:
    """An argparse ``type`` for an int or a float within ``[minimum, maximum]`` (``minimum``
    itself excluded when ``exclusive_minimum``), always finite."""

    kind: type  # int or float
    minimum: float
    maximum: float
    exclusive_minimum: bool = False

    @property
    def __name__(self) -> str:  # argparse names the type in some messages
        return "integer" if self.kind is int else "number"

    def domain(self) -> str:
        low = f"above {self.minimum:g}" if self.exclusive_minimum else f"at least {self.minimum:g}"
        return f"{'an integer' if self.kind is int else 'a number'} {low} and at most {self.maximum:g}"

    def accepts(self, value: float) -> bool:
        above = value > self.minimum if self.exclusive_minimum else value >= self.minimum
        return math.isfinite(value) and above and value <= self.maximum

    def __call__(self, text: str) -> int | float:
        try:
            value = int(text) if self.kind is int else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {self.domain()}") from None
        if not self.accepts(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not {self.domain()}")
        return value


#: Blocks of a run (the run config's own limit, stated once in adaptix.runs.config).
BLOCKS = Number(int, 1, MAX_BLOCKS)
#: Runs of a Monte Carlo batch or of each adapter in a comparison.
RUNS = Number(int, 1, MAX_RUNS)
#: Repeats of each sweep point.
REPEATS = Number(int, 1, MAX_SWEEP_REPEATS)
#: Blocks walked before counting: none is fine.
WARMUP_BLOCKS = Number(int, 0, MAX_BLOCKS)
#: A 1-based block number.
BLOCK_NUMBER = Number(int, 1, MAX_BLOCKS)
#: Worker processes of a local pool.
WORKERS = Number(int, 1, 1024)
#: A random seed (stored in the run store's 64-bit integer columns).
SEED = Number(int, 0, INT64_MAX)
#: A run store row id.
STORE_ID = Number(int, 1, INT64_MAX)
#: Simulated seconds per sweep point: more than nothing, at most a day.
DURATION_S = Number(float, 0.0, MAX_SWEEP_DURATION_S, exclusive_minimum=True)
#: A cost of transport (or any cost an optimum is given in): positive and finite.
COST = Number(float, 0.0, 1e9, exclusive_minimum=True)
#: A positive rate or scale (playback speed, frames per second, a step size).
POSITIVE = Number(float, 0.0, 1e6, exclusive_minimum=True)
#: A TCP port; 0 asks the system for a free one.
PORT = Number(int, 0, 65535)
