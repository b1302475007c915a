"""Moved to :mod:`adaptix.sim.animation` (the animations of a recorded block; issue 18): this old path re-exports it for one release."""

from adaptix.sim.animation import *  # noqa: F401,F403
from adaptix.sim.animation import __all__  # noqa: F401
