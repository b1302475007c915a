"""``python -m adaptix_uped.identify``: run a stage's search on the run store, or report its best."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from .report import report
from .search import identify
from .space import STAGES


def main(argv: list[str] | None = None) -> None:
    from adaptix.runs.execution import EXECUTOR_KINDS
    from adaptix.runs.store import DEFAULT_STORE_PATH, RunStore

    parser = argparse.ArgumentParser(prog="python -m adaptix_uped.identify", description="Identify the simulated UPed's unknown constants from the paper's sweep results.")
    parser.add_argument("--store", type=Path, default=DEFAULT_STORE_PATH, help="run store (SQLite file)")
    parser.add_argument("--executor", choices=EXECUTOR_KINDS, default="local")
    parser.add_argument("--workers", type=int, default=1, help="worker processes (local / local Dask)")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address")
    parser.add_argument("--generations", type=int, default=6)
    parser.add_argument("--popsize", type=int, default=6)
    parser.add_argument("--sigma", type=float, default=0.2, help="CMA step size in scaled coordinates")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--stage", type=int, choices=sorted(STAGES), default=max(STAGES),
                        help="which stage of stages.toml (its unknowns, start and objective; default the latest): "
                        + "; ".join(f"{n}: {STAGES[n].outcome}" for n in sorted(STAGES)).replace("%", "%%"))
    parser.add_argument("--duration", type=float, default=2.0, help="counted simulated seconds per grid point")
    parser.add_argument("--report", action="store_true", help="print the best candidate in the store and stop")
    parser.add_argument("--out", type=Path, default=None, help="also write the report (Markdown) and best (JSON) here")
    parser.add_argument("--candidate", type=Path, default=None, metavar="TOML",
                        help="also write the best as a candidate run config, for "
                        "`python -m adaptix_uped.identify.score` to score on the common grids")
    args = parser.parse_args(argv)
    if args.report and not Path(args.store).is_file():  # a report reads a store; it must not create one
        raise SystemExit(f"no run store at {args.store}")
    if args.report:
        best = None
        for e in RunStore(args.store).list_experiments():
            of_stage = e["kind"] == "identify" and e["config"].get("stage", 1) == args.stage
            stats = e["statistics"] if of_stage else None
            if stats and stats.get("best") and (best is None or stats["best"]["objective"] < best["objective"]):
                best = stats["best"]
        if best is None:
            raise SystemExit(f"no stage-{args.stage} identification in this store yet")
    else:
        from adaptix.experiments.runner import open_context
        from adaptix.runs.signals import exit_code_of_signal

        # the commands' own store + executor context: SIGTERM/SIGHUP end it like Ctrl-C, and a second
        # signal cannot cut the executor's shutdown short; the identification always resumes, and logs
        # one line per generation instead of a progress bar per sweep
        if args.executor == "serial" or (args.executor == "dask" and args.scheduler):
            args.workers = None  # serial runs in this process; a cluster has its own workers
        try:
            with open_context(args.store, args.executor, workers=args.workers, scheduler=args.scheduler,
                              resume=True) as ctx:
                best = identify(ctx, generations=args.generations, popsize=args.popsize, sigma=args.sigma,
                                seed=args.seed, duration_s=args.duration, stage=args.stage)
        except KeyboardInterrupt as exc:
            print(f"identification interrupted; every finished grid point is in {args.store}: run the same "
                  "command again to resume", file=sys.stderr)
            raise SystemExit(exit_code_of_signal(exc)) from None
    text = report(best)
    print(text)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "identify.md").write_text(text + "\n")
        (args.out / "identify-best.json").write_text(json.dumps(best, indent=1) + "\n")
    if args.candidate is not None:
        command = shlex.join(["python", "-m", "adaptix_uped.identify", *(sys.argv[1:] if argv is None else argv)])
        write_candidate(args.candidate, best, command=command)


def write_candidate(path: Path, best: dict, *, command: str = "python -m adaptix_uped.identify --report --candidate"
                    ) -> None:
    """The run config of ``best`` (an identification's best candidate): the trot adapting Table 2's two
    parameters on UPed with the candidate's plant settings, read back by ``load_config``. Its header names
    the candidate, its objective and ``command``, the one that wrote it (so that the file says how to remake it)."""
    import tomli_w

    header = (f"# stage {best.get('stage', 1)}'s best, {best['name']}: objective {best['objective']:.4g} on its "
              f"reduced grids\n# Written by: {command}\n")
    config = {"plant": "uped", "gait": "trot", "adapt": ["stride_angle", "touchdown_pressure"],
              "plant_settings": best["settings"]}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(header + tomli_w.dumps(config))
