"""Moved to :mod:`adaptix.sim.simulated` (SimulatedPlant, a simulated robot's block; issue 18): this old path re-exports it for one release."""

from adaptix.sim.simulated import *  # noqa: F401,F403
from adaptix.sim.simulated import __all__  # noqa: F401
