"""The adaptix command line: ``adaptix run | plugins | bench | ...``.

Each sub-command lives in its own module with ``add_parser(subparsers)``
registering itself and a ``main(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: Sub-command modules, in the order ``--help`` lists them.
COMMANDS = ("run", "sweep", "montecarlo", "reproduce", "runs", "plugins", "bench",
            "compare",  # several adapters side by side (docs/adapters.md)
            "animate",  # a recorded block as a GIF/MP4 (docs/gaits.md)
            "dashboard")  # the store's runs live in the browser (docs/dashboard.md)


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="adaptix",
        description="Adapt a legged robot's parameters while it walks to minimise its cost of transport "
        "(block-wise stochastic gradient of Aboufazeli et al., 2023).",
    )
    parser.add_argument("--version", action="version", version=f"adaptix {__version__}")
    parser.add_argument("--strict", action="store_true",
                        help="fail on any plugin problem (a misspelled hook, a name clash, a plugin that does not "
                        "import) instead of disabling that plugin with a warning")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f".{name}", __name__).add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from ..plant import PlantFault
    from ..registry import PluginError
    from .common import EXIT_FAILED

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        _report_plugin_problems(strict=args.strict)
        return int(args.func(args) or 0)
    except PluginError as exc:
        print(f"adaptix: plugin error: {exc}", file=sys.stderr)
        return 2
    except PlantFault as exc:  # a faulted robot or link: what was recorded is on disk, the reason fits one line
        print(f"adaptix: plant fault: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("adaptix: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `adaptix runs export 3 | head`: the reader left, not an error
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    finally:
        if args.strict:  # main() may be called again in this process (the tests do)
            _leave_strict()


def _report_plugin_problems(strict: bool) -> None:
    """Plugin problems go to stderr as ``adaptix: warning: ...`` (once per process);
    ``--strict`` makes them errors, here and in worker processes (through the environment)."""
    import logging
    import os

    from ..registry import STRICT_ENV, default_registry

    class StderrHandler(logging.StreamHandler):
        # the stderr of the moment, not the one at the first command (main() may be called repeatedly)
        stream = property(lambda self: sys.stderr, lambda self, value: None)

    log = logging.getLogger("adaptix.plugins")
    if not log.handlers:
        handler = StderrHandler()
        handler.setFormatter(logging.Formatter("adaptix: warning: %(message)s"))
        log.addHandler(handler)
        log.propagate = False
    if strict:
        os.environ[STRICT_ENV] = "1"
        default_registry.cache_clear()
    # built before every command, so that a broken plugin is named on every command (and, with
    # --strict, raises PluginError on the first one, whatever it is)
    default_registry()


def _leave_strict() -> None:
    import os

    from ..registry import STRICT_ENV, default_registry

    os.environ.pop(STRICT_ENV, None)
    default_registry.cache_clear()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
