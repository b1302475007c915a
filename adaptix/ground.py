"""Moved to :mod:`adaptix.sim.ground` (the Eq. 12 ground; issue 18): this old path re-exports it for one release."""

from adaptix.sim.ground import *  # noqa: F401,F403
from adaptix.sim.ground import __all__  # noqa: F401
