"""``adaptix plugins``: what is registered, and from which distribution."""

from __future__ import annotations

import sys

from rich.console import Console
from rich.table import Table


def add_parser(sub) -> None:
    p = sub.add_parser("plugins", help="list registered plants, gaits, metrics and adapters",
                       description="List every registered plant, gait, cost metric and adapter with the "
                       "plugin and distribution it came from, and any plugin that failed to load.")
    p.set_defaults(func=main)


def main(args) -> int:
    from ..registry import default_registry

    registry = default_registry()
    table = Table(title="adaptix plugins")
    for col in ("kind", "name", "plugin", "distribution"):
        table.add_column(col)
    for e in registry.all():
        table.add_row(e.kind[:-1], e.name, e.plugin, e.distribution)
    Console(file=sys.stdout, width=120).print(table)
    for problem in registry.problems:
        Console(stderr=True).print(f"[yellow]warning:[/] {problem}", highlight=False)
    return 0
