"""``adaptix plugins``: what is registered, from which distribution, and each
plant's and gait's adaptable parameters and settings.

``adaptix plugins --markdown --shipped`` writes docs/parameters.md, so that page
is generated from the code; a test checks the committed page is current.
"""

from __future__ import annotations

import sys
import types
import typing
from dataclasses import dataclass, field

from rich.console import Console
from rich.markup import escape
from rich.table import Table

#: The kinds whose entries are built with default settings to show their parameters and settings.
DESCRIBED = ("plants", "gaits", "metrics")

PAGE_COMMAND = "adaptix plugins --markdown --shipped > docs/parameters.md"


def add_parser(sub) -> None:
    p = sub.add_parser("plugins", help="list registered plants, gaits, metrics, adapters and benchmarks",
                       description="List every registered plant, gait, cost metric, adapter, benchmark and paper "
                       "reproduction with the plugin and distribution it came from, then each plant's and gait's "
                       "adaptable parameters (working units) and settings with their defaults. Plugin problems "
                       "are warned about on stderr.")
    p.add_argument("name", nargs="?", help="show only the entries of this name (e.g. uped, trot)")
    p.add_argument("--markdown", action="store_true", help="print the parameters and settings as a Markdown page")
    p.add_argument("--shipped", action="store_true", help="only what ships with adaptix (the docs page)")
    p.set_defaults(func=main)


@dataclass
class Described:
    """One plant's, gait's or metric's adaptable parameters and settings (or options)."""

    kind: str
    name: str
    plugin: str
    distribution: str
    shipped: bool = False
    summary: str = ""
    parameters: list = field(default_factory=list)  # ParameterSpec
    default_adapted: tuple[str, ...] | None = None
    settings: list[tuple[str, str, str, str]] = field(default_factory=list)  # name, type, default, description
    error: str = ""


def _type_name(annotation) -> str:
    if annotation is type(None):
        return "None"
    if isinstance(annotation, type) and not typing.get_args(annotation):
        return annotation.__name__
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return " | ".join(_type_name(a) for a in typing.get_args(annotation))
    if typing.get_origin(annotation) is typing.Literal:
        return " | ".join(repr(a) for a in typing.get_args(annotation))
    return str(annotation).replace("typing.", "")


def _default_text(info) -> str:
    value = info.get_default(call_default_factory=True)
    return repr(value) if isinstance(value, str) else str(value)


def describe(entry) -> Described:
    """Build ``entry`` with default settings and read its parameters and settings model."""
    from ..metrics import CostMetric
    from ..plant import Plant

    out = Described(entry.kind, entry.name, entry.plugin, entry.distribution, entry.shipped)
    try:
        obj = entry.factory(None)
    except Exception as exc:  # noqa: BLE001 - a plugin's factory; the listing goes on
        out.error = f"cannot be built with default settings: {type(exc).__name__}: {exc}"
        return out
    try:
        doc = (type(obj).__doc__ or "").strip()
        out.summary = doc.split("\n\n")[0].replace("\n", " ") if doc else ""
        model = obj.Options if isinstance(obj, CostMetric) else obj.Settings
        if not isinstance(obj, CostMetric):
            out.parameters = list(obj.parameters())
            out.default_adapted = obj.default_adapted
        out.settings = [(name, _type_name(info.annotation), _default_text(info), info.description or "")
                        for name, info in model.model_fields.items()]
    finally:
        if isinstance(obj, Plant):
            obj.close()
    return out


def _entries(registry, name: str | None, shipped: bool):
    return [e for e in registry.all() if (name is None or e.name == name) and (e.shipped or not shipped)]


def _adapted_mark(d: Described, parameter: str) -> str:
    return "*" if d.default_adapted is None or parameter in d.default_adapted else ""


def markdown(described: list[Described]) -> str:
    """The parameters-and-settings page (docs/parameters.md)."""
    def cell(text: object) -> str:
        return str(text).replace("|", "\\|").replace("\n", " ")

    lines = ["# Plants' and gaits' parameters and settings", "",
             f"Generated from the code by `{PAGE_COMMAND}`; tests/core/test_parameters_page.py fails when it "
             "is not current. Parameters are in their working units (the adapter's; SI = value x SI per "
             "unit); c is the step scale c_i and S the saturation scale S_i of the paper's update "
             "(Sec. 4.1.3, Eqs. 10-11); * marks the parameters adapted when a config gives no `adapt` list. "
             "Override a parameter in `[parameters.NAME]` and a setting in `[plant_settings]`, "
             "`[gait_settings]` or `[metric_options]` (docs/config.md), or with `--set` on the command line.", ""]
    for d in described:
        # no version for shipped entries: the page changes with the code, not with each release
        origin = f"Plugin `{d.plugin}`" + ("" if d.shipped else f" ({d.distribution})")
        lines += [f"## {d.kind[:-1]} `{d.name}`", "", f"{origin}. {cell(d.summary)}".rstrip(), ""]
        if d.error:
            lines += [f"*{cell(d.error)}*", ""]
            continue
        if d.kind != "metrics":
            if d.parameters:
                lines += ["| parameter | unit | initial | lower | upper | c | S | SI per unit | description |",
                          "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
                lines += [f"| `{p.name}`{_adapted_mark(d, p.name)} | {cell(p.unit)} | {p.initial:g} | {p.lower:g} "
                          f"| {p.upper:g} | {p.step:g} | {p.saturation:g} | {p.si_per_unit:.6g} | {cell(p.description)} |"
                          for p in d.parameters]
            else:
                lines.append("No adaptable parameters.")
            lines.append("")
        label = "option" if d.kind == "metrics" else "setting"
        if d.settings:
            lines += [f"| {label} | type | default | description |", "| --- | --- | --- | --- |"]
            lines += [f"| `{n}` | {cell(t)} | `{cell(v)}` | {cell(desc)} |" for n, t, v, desc in d.settings]
        else:
            lines.append(f"No {label}s.")
        lines.append("")
    return "\n".join(lines)


def page_text(registry=None) -> str:
    """docs/parameters.md: every shipped plant's and gait's parameters and settings."""
    from ..registry import default_registry

    registry = registry or default_registry()
    return markdown([describe(e) for e in _entries(registry, None, shipped=True) if e.kind in ("plants", "gaits")])


def print_described(console: Console, d: Described) -> None:
    console.print(f"\n[bold]{d.kind[:-1]} {escape(d.name)}[/] ({escape(d.plugin)}, {escape(d.distribution)})"
                  + (f": {escape(d.summary)}" if d.summary else ""))
    if d.error:
        console.print(f"  [yellow]{escape(d.error)}[/]")
        return
    if d.kind != "metrics":
        params = Table(title=None, box=None, pad_edge=False)
        for col in ("parameter", "unit", "initial", "lower", "upper", "c", "S"):
            params.add_column(col)
        for p in d.parameters:
            params.add_row(escape(p.name + _adapted_mark(d, p.name)), escape(p.unit), f"{p.initial:g}",
                           f"{p.lower:g}", f"{p.upper:g}", f"{p.step:g}", f"{p.saturation:g}")
        console.print(params if d.parameters else "  no adaptable parameters")
    settings = Table(title=None, box=None, pad_edge=False)
    for col in ("option" if d.kind == "metrics" else "setting", "type", "default"):
        settings.add_column(col)
    for n, t, v, _ in d.settings:
        settings.add_row(escape(n), escape(t), escape(v))
    if d.settings:
        console.print(settings)


def main(args) -> int:
    from ..registry import default_registry

    registry = default_registry()
    entries = _entries(registry, args.name, args.shipped)
    if args.name is not None and not entries:
        print(f"adaptix plugins: nothing is registered as {args.name!r}; adaptix plugins lists every name",
              file=sys.stderr)
        return 2
    described = [describe(e) for e in entries if e.kind in DESCRIBED and (e.kind != "metrics" or args.name)]
    if args.markdown:
        sys.stdout.write(markdown(described))
        return _problems_status(registry)
    console = Console(file=sys.stdout, width=120, highlight=False)
    table = Table(title="adaptix plugins")
    for col in ("kind", "name", "plugin", "distribution"):
        table.add_column(col)
    for e in entries:
        table.add_row(e.kind[:-1], escape(e.name), escape(e.plugin), escape(e.distribution))
    console.print(table)
    console.print("Parameters in working units; c: step scale, S: saturation scale (Sec. 4.1.3); "
                  "*: adapted by default.")
    for d in described:
        print_described(console, d)
    return _problems_status(registry)


def _problems_status(registry) -> int:
    """Exit status 1 while any plugin has a problem: the warnings went to stderr, and a CI script
    that checks its plugins with ``adaptix plugins`` must not pass over a misspelled hook."""
    if not registry.problems:
        return 0
    print(f"adaptix plugins: {len(registry.problems)} plugin problem(s), named in the warnings above",
          file=sys.stderr)
    return 1
