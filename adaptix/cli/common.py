"""Options and plumbing shared by the experiment commands."""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

# the grammar of --set and the signal's exit code belong to the run machinery; imported here for one release
from ..runs.config import parse_set
from ..runs.signals import exit_code_of_signal  # noqa: F401
from .numbers import SEED, WORKERS

err = Console(stderr=True, highlight=False, soft_wrap=True)  # messages keep their lines: paths are not cut

#: Exit codes of every command (docs/reliability.md).
EXIT_OK = 0
EXIT_FAILED = 1  # the run or some work units failed (the robot kept falling, a unit raised)
EXIT_USAGE = 2  # a config, flag, output folder or store refused before any work
EXIT_OUTPUT = 74  # output could not be written during the run (full disk, unwritable file): sysexits EX_IOERR

#: The run store every command uses unless --store says otherwise; ADAPTIX_STORE overrides it.
DEFAULT_STORE = Path("adaptix-runs") / "adaptix.db"


def add_store_options(g, default: Path = DEFAULT_STORE) -> None:
    g.add_argument("--store", type=Path, default=None,
                   help=f"run store (SQLite; default: $ADAPTIX_STORE or {default})")
    g.add_argument("--allow-version-change", action="store_true",
                   help="let --resume continue work recorded by other adaptix or plugin versions")


def store_path(args) -> Path:
    from ..runs.store import default_store_path

    return args.store if args.store is not None else default_store_path()


def fail(command: str, message: object) -> None:
    """Print ``adaptix COMMAND: message`` in red on stderr; the message is escaped so
    rich does not take "[lower, upper]" in it for markup, and not wrapped (soft_wrap), so each of
    its lines stays one line for grep and logs."""
    err.print(f"[red]adaptix {command}:[/] {escape(str(message))}", soft_wrap=True)


def config_default(name: str) -> str:
    """A run-config field's default, for --help (flags left out keep the config file's value)."""
    from ..runs.config import RunConfig

    return str(RunConfig.model_fields[name].default)


def add_run_options(p: argparse.ArgumentParser, *, adapter: bool = True) -> None:
    """The config file, what walks and adapts, --set and --adapt. ``adapter=False``
    for commands that adapt nothing (a sweep holds the parameters fixed)."""
    p.add_argument("config", nargs="?", type=Path, help="TOML run config (docs/config.md); flags override it")
    p.add_argument("--plant", help=f"plant name (default: {config_default('plant')}; adaptix plugins lists them)")
    p.add_argument("--gait", help=f"gait name (default: {config_default('gait')})")
    if adapter:
        p.add_argument("--adapter", help=f"adapter name (default: {config_default('adapter')})")
    p.add_argument("--seed", type=SEED, help=f"random seed of the experiment (default: {config_default('seed')})")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="set_values",
                   help="set any run-config key, dotted for tables, VALUE as in TOML (repeatable), e.g. "
                   "--set plant_settings.slope_deg=6 --set parameters.stride_angle.initial=14")
    p.add_argument("--adapt", metavar="NAME,NAME", help="the adapted parameters in update order, e.g. "
                   "stride_angle,touchdown_pressure (default: the gait's then the plant's defaults; "
                   "adaptix plugins NAME lists a plant's or gait's parameters)")


def add_execution_options(p: argparse.ArgumentParser) -> None:
    from ..runs.execution import EXECUTOR_KINDS

    g = p.add_argument_group("execution and storage")
    g.add_argument("--executor", choices=EXECUTOR_KINDS, default="local",
                   help="local (the default): a process pool over all cores; dask: a Dask cluster; "
                   "serial: this process")
    g.add_argument("--workers", type=WORKERS, help="local pool size (default: all cores)")
    g.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 "
                   "(default with --executor dask: a local cluster)")
    add_store_options(g)
    g.add_argument("--resume", action="store_true",
                   help="continue the interrupted experiment with the same config: finished units are kept")
    g.add_argument("--out", type=Path, help="output folder (default: a new folder under ./adaptix-runs/); "
                   "refused when it already holds results, unless --resume or --overwrite")
    g.add_argument("--overwrite", action="store_true", help="replace the results --out holds")
    g.add_argument("-q", "--quiet", action="store_true", help="no progress bars")


def run_overrides(args, **extra) -> dict:
    """Config overrides from the run options (for ``config.load_config``): --set first, then
    the named flags, so ``--plant`` wins over ``--set plant=...``. Raises ValueError."""
    overrides: dict[str, object] = dict(parse_set(text) for text in getattr(args, "set_values", None) or [])
    adapt = getattr(args, "adapt", None)
    if adapt is not None:
        overrides["adapt"] = [name.strip() for name in adapt.split(",") if name.strip()]
    keys = ("plant", "gait", "adapter", "seed")
    named = {**{k: getattr(args, k, None) for k in keys}, **extra}
    return {**overrides, **{k: v for k, v in named.items() if v is not None}}


#: The result files of each experiment command: a folder holding any of them holds results.
RESULT_FILES = {
    "montecarlo": ("per_block.csv", "statistics.json", "cost.png"),
    "sweep": ("grid.csv", "minima.json", "heatmap.png"),
    "reproduce": ("report.md", "table2.csv", "table3.csv"),
}


def out_dir(args, kind: str) -> Path:
    """The command's output folder, checked before any work (see
    :func:`adaptix.runs.run.check_out_dir`); the default is a new folder, created
    here (:func:`adaptix.runs.run.new_out_dir`), so two commands started in the same second get two."""
    from ..runs.run import check_out_dir, new_out_dir

    if args.out is not None:
        check_out_dir(args.out, overwrite=getattr(args, "overwrite", False) or getattr(args, "resume", False),
                      run_files=RESULT_FILES.get(kind, ()), what=f"{kind} result")
        return args.out
    return new_out_dir(kind + "-{stamp}")


@contextlib.contextmanager
def progress_bars(quiet: bool):
    """Yields ``update(label, done, total)`` driving one bar per label, with ETA."""
    progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                        TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(), console=err,
                        disable=quiet)
    tasks: dict[str, int] = {}

    def update(label: str, done: int, total: int) -> None:
        if label not in tasks:
            tasks[label] = progress.add_task(label, total=total)
        progress.update(tasks[label], completed=done, total=total)

    with progress:
        yield update


@contextlib.contextmanager
def experiment_context(args):
    """:func:`adaptix.experiments.runner.open_context` from a command's execution and storage
    options, with progress bars unless --quiet."""
    from ..experiments.runner import open_context

    args.store = store_path(args)
    with progress_bars(args.quiet) as update:
        with open_context(args.store, args.executor, workers=args.workers, scheduler=args.scheduler,
                          resume=args.resume, progress=update,
                          allow_version_change=getattr(args, "allow_version_change", False)) as ctx:
            yield ctx
