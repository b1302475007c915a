"""``adaptix dashboard``: a live, read-only web page over the run store (docs/dashboard.md).

Needs the ``dashboard`` extra (``pip install "adaptix[dashboard]"``): Starlette
and uvicorn serve it, plotly's JavaScript (shipped inside the ``plotly``
package) draws it. Importing this package imports none of them (the command
line lists ``adaptix dashboard`` without the extra); its names load on use.
"""

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080  # optuna-dashboard's; --port 0 picks a free one

_NAMES = {"DashboardError": "reader", "StoreReader": "reader", "check_store": "reader",
          "create_app": "server", "is_loopback": "server", "serving": "server"}

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", *_NAMES]


def __getattr__(name: str):
    if name in _NAMES:
        import importlib

        return getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
