"""numba's ``njit`` for a robot's step kernel, and the same functions run by the interpreter.

numba (a well-kept JIT compiler for numerical Python, LLVM-based) compiles the per-step
physics of the simulated robots: the core's ground lookup and contact law
(:mod:`adaptix.sim.contact`) and each plant's kernel, which calls them. ``interpreted``
gives the *same* function run by the Python interpreter, with every compiled function it
calls interpreted as well: the reference a compiled kernel is tested against, bit for bit,
and one to step through in a debugger. numba's own ``py_func`` is not enough for that: it
would still call the compiled callees.

A plant makes its own decorator with :func:`kernel_compiler`, naming the files whose
compiled functions call each other; without numba the decorator returns the function
itself, so a kernel still runs (interpreted, slowly) and :data:`NUMBA_MISSING` says why.
"""

from __future__ import annotations

import hashlib
import os
import types
from collections.abc import Callable
from pathlib import Path

try:
    from numba import njit as _numba_njit
    from numba.core import config as _numba_config
except ImportError as exc:  # a project dependency; without it the kernels run interpreted
    NUMBA_MISSING = f"the compiled step kernels need numba ({exc}); pip install numba"
    _numba_njit = None
else:
    NUMBA_MISSING = ""

#: the core's compiled modules, which every kernel may call
CORE_SOURCES = tuple(Path(__file__).with_name(name) for name in ("compiled.py", "contact.py", "drive_torque.py"))


def cache_dir(sources: tuple[Path, ...]) -> str:
    """numba's on-disk cache for functions compiled from ``sources``: one folder per version of them.

    numba keys a cached function on its own file only: a change to a force law in another
    file would leave a kernel's cached machine code calling the old law. A folder named after
    a hash of all the sources involved (the core's included) cannot go stale. It lies in
    numba's ``NUMBA_CACHE_DIR`` when set, else in the first source's ``__pycache__``.
    """
    files = tuple(sources) + tuple(f for f in CORE_SOURCES if f not in sources)
    digest = hashlib.sha256(b"".join(Path(f).read_bytes() for f in files)).hexdigest()[:16]
    root = (_numba_config.CACHE_DIR if _numba_njit is not None else "") or str(Path(files[0]).parent / "__pycache__")
    return os.path.join(root, f"numba-{digest}")


def kernel_compiler(*sources: str | Path) -> Callable:
    """An ``njit`` decorator for functions of ``sources`` (paths of the files whose compiled functions
    call each other; the core's are added): compiled with numba, cached on disk in :func:`cache_dir`
    (so spawned workers load the machine code instead of compiling again); without numba, the
    function itself, with ``py_func`` as numba's dispatchers have it."""
    folder = cache_dir(tuple(Path(s) for s in sources)) if _numba_njit is not None else ""

    def njit(function):
        if _numba_njit is None:
            function.py_func = function
            return function
        saved = _numba_config.CACHE_DIR
        _numba_config.CACHE_DIR = folder  # read when the dispatcher sets up its cache, i.e. now
        try:
            return _numba_njit(cache=True)(function)
        finally:
            _numba_config.CACHE_DIR = saved

    return njit


def interpreted(function, _done: dict | None = None):
    """``function`` (a compiled one or its ``py_func``) run by the interpreter, every compiled
    global it calls replaced by its interpreted twin, recursively."""
    done = {} if _done is None else _done
    source = getattr(function, "py_func", function)
    if id(source) in done:
        return done[id(source)]
    names = dict(source.__globals__)
    twin = types.FunctionType(source.__code__, names, source.__name__, source.__defaults__, source.__closure__)
    done[id(source)] = twin
    for name in source.__code__.co_names:
        value = names.get(name)
        if hasattr(value, "py_func"):
            names[name] = interpreted(value, done)
    return twin


#: the core's own decorator (adaptix.sim.contact)
njit = kernel_compiler(*CORE_SOURCES)

__all__ = ["CORE_SOURCES", "NUMBA_MISSING", "cache_dir", "interpreted", "kernel_compiler", "njit"]
