"""``adaptix dashboard [STORE]``: watch and compare the store's runs live, in the browser."""

from __future__ import annotations

import sys
import threading
from pathlib import Path


def add_parser(sub) -> None:
    from ..dashboard import DEFAULT_HOST, DEFAULT_PORT  # imports no third-party package: the extra may be absent
    from .numbers import PORT

    p = sub.add_parser("dashboard", help="a live, read-only web page over the run store",
                       description="Serve a web page over the run store: the runs table, one run's cost and "
                       "parameters per block, a sweep's heat map, a Monte-Carlo batch's mean and band, several "
                       "runs overlaid, CSV downloads. It opens the store read-only and never blocks a writer; "
                       "runs written by other processes appear while it serves (docs/dashboard.md). "
                       "Needs the dashboard extra: pip install \"adaptix[dashboard]\".")
    p.add_argument("store", nargs="?", type=Path, default=None,
                   help="run store (SQLite; default: $ADAPTIX_STORE or adaptix-runs/adaptix.db)")
    p.add_argument("--host", default=DEFAULT_HOST,
                   help=f"address to listen on (default: {DEFAULT_HOST}, this machine only; any other address "
                   "lets others on the network read the store)")
    p.add_argument("--port", type=PORT, default=DEFAULT_PORT,
                   help=f"TCP port (default: {DEFAULT_PORT}; 0 picks a free port, printed with the URL)")
    p.set_defaults(func=main)


def main(args) -> int:
    from .common import EXIT_USAGE, fail, store_path

    try:
        from ..dashboard import DashboardError, create_app, is_loopback
        from ..dashboard.server import bind, serve, url_of
    except ImportError as exc:
        fail("dashboard", f"needs the dashboard extra ({(exc.name or 'a package').split('.')[0]} is not installed): "
             'pip install "adaptix[dashboard]"')
        return EXIT_USAGE
    path = store_path(args)
    try:
        app = create_app(path)
    except DashboardError as exc:
        fail("dashboard", exc)
        return EXIT_USAGE
    try:
        sock = bind(args.host, args.port)
    except OSError as exc:
        fail("dashboard", f"cannot listen on {args.host}:{args.port}: {exc.strerror or exc}")
        return EXIT_USAGE
    if not is_loopback(args.host):
        print(f"adaptix dashboard: warning: listening on {args.host}: anyone who reaches this address can read "
              "the store (configs, results, paths); use the default 127.0.0.1 to keep it to this machine",
              file=sys.stderr)
    print(f"adaptix dashboard: serving {path} read-only at {url_of(sock)} (Ctrl-C stops)", flush=True)
    threading.Thread(target=app.state.reader.warm, daemon=True).start()
    serve(app, sock)
    return 0

