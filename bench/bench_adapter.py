"""Cost of one ask/tell pair in microseconds (target: under 20 us) of sgd-tanh,
tracking-spsa and trend-spsa, then of each installed peer over one 300-block run
(``adaptix bench adapter``, wall-clock time); then the same three adapters' CPU time
per pair over the paper's two parameters and the eight of the suite's ``valley-8``
(N = 8: their loops are per parameter). On a shared host the wall-clock figure is the
scheduler's as much as the adapter's; the CPU time (``time.process_time``) is the
process's own.

Run: python bench/bench_adapter.py [--pairs 200000] [--repeats 5] [--no-peers]
"""
import argparse
import time

from adaptix.adapters.make import make_adapter
from adaptix.experiments.bench import _time_pairs, bench_ask_tell
from adaptix.landscape import LandscapePlant
from adaptix.landscape_suite import Valley8Plant
from adaptix.parameters import ParameterSpace

OWN_ADAPTERS = ("sgd-tanh", "tracking-spsa", "trend-spsa")
COSTS = [0.3 + 0.001 * ((k * 7919) % 97) for k in range(1000)]  # as bench_ask_tell's: the adapter's time alone


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=200_000, help="ask/tell pairs per repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats (the best is reported)")
    parser.add_argument("--no-peers", action="store_true", help="skip adaptix bench adapter's peers")
    args = parser.parse_args()
    bench_ask_tell(args.pairs, args.repeats, peers=not args.no_peers)
    for plant in (LandscapePlant(), Valley8Plant()):
        space = ParameterSpace(plant.parameters())
        for name in OWN_ADAPTERS:
            figure = _time_pairs(lambda: make_adapter(name, space), COSTS, args.pairs, args.repeats,
                                 clock=time.process_time)
            print(f"{name} ask/tell pair: {figure:.2f} us CPU (best of {args.repeats} x {args.pairs} pairs, "
                  f"N = {len(space)})")
