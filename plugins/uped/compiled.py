"""numba's ``njit`` for UPed's physics and step kernel (the core's switch, adaptix.sim.compiled).

physics.py's scalar force laws, valves.py's states and kernel.py's step call each other
compiled, so they share one cache folder, named after a hash of these files and the core's
(adaptix.sim.compiled.cache_dir). ``interpreted`` runs the same functions in the interpreter:
``kernel = "python"``, the reference the compiled kernel is tested against bit for bit
(tests/uped/test_plant.py).
"""

from __future__ import annotations

from pathlib import Path

from adaptix.sim.compiled import NUMBA_MISSING, interpreted, kernel_compiler

#: the files whose compiled functions call each other
_SOURCES = ("compiled.py", "physics.py", "valves.py", "kernel.py")

njit = kernel_compiler(*(Path(__file__).with_name(name) for name in _SOURCES))

__all__ = ["NUMBA_MISSING", "interpreted", "njit"]
