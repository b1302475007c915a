"""Micro-benchmarks of the framework itself (speed is measured here, never asserted in tests)."""

from __future__ import annotations

import time

from .adapters.sgd import CyclicSGD
from .landscape import LandscapePlant
from .parameters import ParameterSpace


def bench_ask_tell(pairs: int = 200_000, repeats: int = 5) -> float:
    """Print and return the best-of-``repeats`` cost of one ask/tell pair (us)
    of ``sgd-tanh`` over the paper's two parameters."""
    space = ParameterSpace(LandscapePlant().parameters())
    # Precomputed costs so the figure is the adapter's alone.
    costs = [0.3 + 0.001 * ((k * 7919) % 97) for k in range(1000)]
    best = float("inf")
    for _ in range(repeats):
        adapter = CyclicSGD(space)
        start = time.perf_counter()
        for k in range(pairs):
            adapter.ask()
            adapter.tell(costs[k % 1000])
        best = min(best, (time.perf_counter() - start) / pairs * 1e6)
    print(f"sgd-tanh ask/tell pair: {best:.2f} us (best of {repeats} x {pairs} pairs, N = 2)")
    return best
