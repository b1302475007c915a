"""Moved to :mod:`adaptix.sim.dart_world` (the DART world of a one-skeleton plant; issue 18): this old path re-exports it for one release."""

from adaptix.sim.dart_world import *  # noqa: F401,F403
from adaptix.sim.dart_world import __all__  # noqa: F401
