"""Micro-benchmarks of the framework itself (speed is measured here, never asserted in tests)."""

from __future__ import annotations

import time

from ..adapters.sgd import CyclicSGD
from ..landscape import LandscapePlant
from ..parameters import ParameterSpace

#: Adapters timed after sgd-tanh: ours at full length, the peers over one 300-block run
#: (their libraries' ask/tell costs grow with the history, and run in milliseconds).
OWN_ADAPTERS = ("tracking-spsa", "trend-spsa")
PEER_ADAPTERS = ("spsa", "esc", "cma", "bo", "nevergrad:OnePlusOne")


def _time_pairs(make, costs, pairs: int, repeats: int, clock=time.perf_counter) -> float:
    """Best of ``repeats``: microseconds of ``clock`` (wall by default) per ask/tell pair."""
    best = float("inf")
    for _ in range(repeats):
        adapter = make()
        start = clock()
        for k in range(pairs):
            adapter.ask()
            adapter.tell(costs[k % len(costs)])
        best = min(best, (clock() - start) / pairs * 1e6)
    return best


def bench_ask_tell(pairs: int = 200_000, repeats: int = 5, peers: bool = True, quick: bool = False) -> float:
    """Print the best-of-``repeats`` cost of one ask/tell pair (us) of ``sgd-tanh``
    and ``tracking-spsa`` over the paper's two parameters, then of every peer whose
    library is installed (one run of ``pairs / 100`` pairs each, at most 300: a
    300-block run by default); return sgd-tanh's figure."""
    from ..adapters.common import MissingLibraryError
    from ..adapters.make import make_adapter

    if quick:  # adaptix bench --quick: a look, not a figure for the record
        pairs, repeats = 2_000, 1
    space = ParameterSpace(LandscapePlant().parameters())
    # Precomputed costs so the figure is the adapter's alone.
    costs = [0.3 + 0.001 * ((k * 7919) % 97) for k in range(1000)]
    best = _time_pairs(lambda: CyclicSGD(space), costs, pairs, repeats)
    print(f"sgd-tanh ask/tell pair: {best:.2f} us (best of {repeats} x {pairs} pairs, N = 2)")
    for name in OWN_ADAPTERS:
        figure = _time_pairs(lambda: make_adapter(name, space), costs, pairs, repeats)
        print(f"{name} ask/tell pair: {figure:.2f} us (best of {repeats} x {pairs} pairs, N = 2)")
    for name in PEER_ADAPTERS if peers else ():
        try:
            make_adapter(name, space)
        except MissingLibraryError as exc:
            print(f"{name}: not installed ({exc})")
            continue
        figure = _time_pairs(lambda: make_adapter(name, space), costs, max(10, min(300, pairs // 100)), 1)
        print(f"{name} ask/tell pair: {figure:.1f} us (mean over one 300-block run, N = 2)")
    return best
