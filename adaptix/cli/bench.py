"""``adaptix bench``: the speed benchmarks plugins register (adapter ask/tell, a plant's real-time factor)."""

from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser("bench", help="print speed benchmarks",
                       description="Print speed figures from the benchmarks plugins register (adaptix plugins "
                       "lists them): the cost of one adapter ask/tell pair and, with the UPed plugin, the "
                       "simulation's real-time factor on one core.")
    # no argparse `choices` here: they come from the registry, built only when the command runs
    p.add_argument("which", nargs="*", metavar="NAME", help="benchmarks to run (default: all)")
    p.add_argument("--quick", action="store_true",
                   help="a look in seconds: each benchmark that has a quick mode times less (figures not for the record)")
    p.set_defaults(func=main)


def main(args) -> int:
    from ..registry import default_registry

    registry = default_registry()
    available = registry.names("benchmarks")
    which = args.which or available
    unknown = [w for w in which if w not in available]
    if unknown:
        print(f"adaptix bench: unknown benchmark(s) {unknown}; choose from {', '.join(available)}")
        return 2
    for name in which:
        benchmark = registry.factory("benchmarks", name)
        if args.quick and _takes_quick(benchmark):
            benchmark(quick=True)
        else:
            benchmark()
    return 0


def _takes_quick(benchmark) -> bool:
    import inspect

    try:
        return "quick" in inspect.signature(benchmark).parameters
    except (TypeError, ValueError):
        return False
