"""The dashboard's web server: a Starlette app with a read-only JSON API and the page.

Routes (every one a GET; there is no route that writes):

- ``/``: the page; ``/static/...``: its script and style sheet, and plotly.js
  from the installed ``plotly`` package (no CDN, no font service);
- ``/api/version``: a token that changes whenever a writer commits to the store;
- ``/api/experiments?version=V``: the runs table (``{"unchanged": true}`` when
  the store has not changed since version ``V``, so polling is cheap);
- ``/api/experiments/{id}``: one experiment's config, provenance, units and,
  for a sweep, its grid and minima;
- ``/api/experiments/{id}/blocks?unit=KEY&after=N``: one unit's block attempts
  after block ``N``, the ones the page does not have yet;
- ``/api/experiments/{id}/band``: a batch's mean and band per block;
- ``/api/experiments/{id}/recordings/{block}``: a run's recorded block (from its folder),
  played back in 3-D by the page;
- ``/api/experiments/{id}/export.csv?what=blocks|units``: the store's export.

An experiment that cannot be read (deleted, damaged while served) answers with
``{"error": ...}`` and a 404 or 500; the page shows it in that panel only.
"""

from __future__ import annotations

import functools
import ipaddress
import json
import socket
import sqlite3
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from ..runs.store import StoreDamagedError, StoreError
from . import DEFAULT_HOST, DEFAULT_PORT
from .reader import StoreReader, check_store, json_safe

STATIC = resources.files(__package__) / "static"


class _JSON(JSONResponse):
    def render(self, content) -> bytes:
        # NaN -> null: JSON has no NaN, and the browser's JSON.parse refuses one
        return json.dumps(json_safe(content), separators=(",", ":"), allow_nan=False).encode()


def _error(status: int, message: str) -> _JSON:
    return _JSON({"error": message}, status_code=status)


def _guarded(handler):
    """One experiment's failure is that request's error, never the server's."""
    @functools.wraps(handler)
    async def wrapped(request: Request):
        try:
            return await handler(request)
        except (sqlite3.DatabaseError, json.JSONDecodeError, StoreDamagedError) as exc:  # damaged while served
            return _error(500, f"the store could not be read ({exc})")
        except (KeyError, StoreError) as exc:
            return _error(404, str(exc.args[0] if isinstance(exc, KeyError) and exc.args else exc))
        except ValueError as exc:
            return _error(400, str(exc))
    return wrapped


@functools.cache
def _plotly_js() -> bytes:
    from plotly.offline import get_plotlyjs

    return get_plotlyjs().encode()


def create_app(store_path: str | Path) -> Starlette:
    """The dashboard over the store at ``store_path`` (checked first: see :func:`check_store`)."""
    from starlette.concurrency import run_in_threadpool

    reader = StoreReader(check_store(store_path))

    def exp_id(request: Request) -> int:
        return int(request.path_params["exp_id"])

    async def page(request: Request) -> Response:
        return Response((STATIC / "index.html").read_bytes(), media_type="text/html; charset=utf-8")

    async def plotly_js(request: Request) -> Response:
        return Response(_plotly_js(), media_type="text/javascript",
                        headers={"Cache-Control": "max-age=86400"})

    @_guarded
    async def experiments(request: Request) -> Response:
        version = reader.version()
        if request.query_params.get("version") == version:
            return _JSON({"unchanged": True, "version": version})
        rows = await run_in_threadpool(reader.experiments)
        return _JSON({"store": str(reader.path.resolve()), "version": version, "experiments": rows})

    async def version(request: Request) -> Response:
        return _JSON({"version": reader.version()})

    @_guarded
    async def experiment(request: Request) -> Response:
        return _JSON(await run_in_threadpool(reader.experiment, exp_id(request)))

    @_guarded
    async def blocks(request: Request) -> Response:
        unit = request.query_params.get("unit")
        if not unit:
            raise ValueError("give the unit: ?unit=KEY")
        try:
            after = int(request.query_params.get("after", "0"))
        except ValueError:
            raise ValueError(f"after must be a block number, not {request.query_params['after']!r}") from None
        return _JSON(await run_in_threadpool(reader.blocks, exp_id(request), unit, after))

    @_guarded
    async def band(request: Request) -> Response:
        return _JSON(await run_in_threadpool(reader.band, exp_id(request)))

    @_guarded
    async def recording(request: Request) -> Response:
        return _JSON(await run_in_threadpool(reader.recording, exp_id(request), int(request.path_params["block"])))

    @_guarded
    async def export(request: Request) -> Response:
        what = request.query_params.get("what", "blocks")
        if what not in ("blocks", "units"):
            raise ValueError(f"what must be blocks or units, not {what!r}")
        text = await run_in_threadpool(reader.export_csv, exp_id(request), what)
        name = f"experiment-{exp_id(request)}-{what}.csv"
        return Response(text, media_type="text/csv; charset=utf-8",
                        headers={"Content-Disposition": f'attachment; filename="{name}"'})

    routes = [
        Route("/", page),
        Route("/static/plotly.min.js", plotly_js),
        Mount("/static", StaticFiles(directory=str(STATIC)), name="static"),
        Route("/api/version", version),
        Route("/api/experiments", experiments),
        Route("/api/experiments/{exp_id:int}", experiment),
        Route("/api/experiments/{exp_id:int}/blocks", blocks),
        Route("/api/experiments/{exp_id:int}/band", band),
        Route("/api/experiments/{exp_id:int}/recordings/{block:int}", recording),
        Route("/api/experiments/{exp_id:int}/export.csv", export),
    ]
    app = Starlette(routes=routes)
    app.state.reader = reader
    return app


def is_loopback(host: str) -> bool:
    """True for an address only this machine reaches (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def bind(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT) -> socket.socket:
    """A listening socket on ``host:port`` (``port`` 0: a free port the system picks)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError:
        sock.close()
        raise
    sock.listen(128)
    return sock


def url_of(sock: socket.socket) -> str:
    host, port = sock.getsockname()[:2]
    return f"http://[{host}]:{port}/" if ":" in host else f"http://{host}:{port}/"


def _server(app: Starlette):
    import uvicorn

    return uvicorn.Server(uvicorn.Config(app, log_level="warning", access_log=False, lifespan="off"))


def serve(app: Starlette, sock: socket.socket) -> None:
    """Serve ``app`` on the bound ``sock`` until Ctrl-C or SIGTERM."""
    _server(app).run(sockets=[sock])


@contextmanager
def serving(store_path: str | Path, host: str = DEFAULT_HOST, port: int = 0) -> Iterator[str]:
    """The dashboard served from a thread of this process for the ``with`` block;
    yields its URL (for tests, benchmarks and notebooks)."""
    app = create_app(store_path)
    sock = bind(host, port)
    server = _server(app)  # in a thread, uvicorn leaves the signals to the main thread
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    try:
        while not server.started and thread.is_alive():
            threading.Event().wait(0.01)
        yield url_of(sock)
    finally:
        server.should_exit = True
        thread.join(timeout=10)
        sock.close()
