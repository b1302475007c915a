"""``adaptix runs``: list, show and export what the run store holds."""

from __future__ import annotations

import json
import sys
from pathlib import Path


def add_parser(sub) -> None:
    from .numbers import STORE_ID

    p = sub.add_parser("runs", help="list and export experiments in the run store",
                       description="List the experiments of the run store, show one, or export its work "
                       "units or per-block records as CSV.")
    p.add_argument("--store", type=Path, default=None,
                   help="run store (SQLite; default: $ADAPTIX_STORE or adaptix-runs/adaptix.db)")
    rs = p.add_subparsers(dest="runs_command", metavar="ACTION")
    rs.add_parser("list", help="one line per experiment (the default)")
    show = rs.add_parser("show", help="config, status and statistics of one experiment")
    show.add_argument("id", type=STORE_ID)
    export = rs.add_parser("export", help="an experiment's units or blocks as CSV")
    export.add_argument("id", type=STORE_ID)
    export.add_argument("--what", choices=["units", "blocks"], default="units")
    export.add_argument("-o", "--output", type=Path, help="CSV file (default: standard output)")
    p.set_defaults(func=main)


def main(args) -> int:
    import sqlite3

    from ..runs.store import RunStore, StoreError
    from .common import EXIT_USAGE, store_path

    path = store_path(args)
    if not path.exists():
        print(f"adaptix runs: no run store at {path}", file=sys.stderr)
        return EXIT_USAGE
    try:
        with RunStore(path) as store:
            return _act(args, store, path)
    except (StoreError, KeyError) as exc:
        print(f"adaptix runs: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except sqlite3.DatabaseError as exc:
        print(f"adaptix runs: run store {path} is damaged ({exc})", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        print(f"adaptix runs: {exc}", file=sys.stderr)
        return 74


def _act(args, store, path: Path) -> int:
    if args.runs_command in (None, "list"):
        rows = store.list_experiments()
        print(f"{'id':>4}  {'kind':<11} {'status':<11} {'units done':>10}  {'created':<20} name")
        for e in rows:
            units = str(e["units_complete"]) + (f" ({e['units_failed']} failed)" if e["units_failed"] else "")
            print(f"{e['id']:>4}  {e['kind']:<11} {e['status']:<11} {units:>10}  {e['created_at'][:19]:<20} "
                  f"{e['name']}")
        return 0
    if args.runs_command == "show":
        print(json.dumps(store.experiment(args.id), indent=2, default=str))
        return 0
    store.experiment(args.id)  # a missing experiment is an error, before any output
    if args.output:
        store.export_csv(args.id, args.output, what=args.what)
        print(f"wrote {args.output}", file=sys.stderr)
    else:
        store.export_csv(args.id, sys.stdout, what=args.what)
    return 0
