"""``adaptix bench``: speed figures (adapter ask/tell, UPed real-time factor)."""

from __future__ import annotations

import importlib


def add_parser(sub) -> None:
    p = sub.add_parser("bench", help="print speed benchmarks",
                       description="Print speed figures: the cost of one adapter ask/tell pair and, when the "
                       "UPed plugin is installed, the simulation's real-time factor on one core.")
    # no argparse `choices` here: with nargs="*" Python 3.11 checks the empty default against them
    p.add_argument("which", nargs="*", metavar="{adapter,uped}", help="benchmarks to run (default: all)")
    p.set_defaults(func=main)


def main(args) -> int:
    which = args.which or ["adapter", "uped"]
    unknown = sorted(set(which) - {"adapter", "uped"})
    if unknown:
        print(f"adaptix bench: unknown benchmark(s) {unknown}; choose from adapter, uped")
        return 2
    if "adapter" in which:
        from ..bench import bench_ask_tell

        bench_ask_tell()
    if "uped" in which:
        try:
            module = importlib.import_module("adaptix_uped.bench")
        except ImportError as exc:
            print(f"uped benchmark unavailable: {exc}")
            return 1
        module.main()
    return 0
