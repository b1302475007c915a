"""The old import paths of the modules that moved into subpackages (docs/architecture.md), kept for one
release: ``import adaptix.config`` still works, with a DeprecationWarning naming the new home.

One meta-path finder serves every old name, so the old paths cost no module file at adaptix's top level.
An old module that became one new module is that module (``adaptix.store is adaptix.runs.store``); one
that was split reads each name from the new modules in turn.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import types
import warnings

#: Old dotted name -> the new modules that hold its names, the first being its main heir.
MOVED: dict[str, tuple[str, ...]] = {
    "adaptix.config": ("adaptix.runs.config", "adaptix.runs.setup", "adaptix.runs.resolve"),
    "adaptix.execution": ("adaptix.runs.execution",),
    "adaptix.loop": ("adaptix.runs.loop",),
    "adaptix.run": ("adaptix.runs.run", "adaptix.runs.signals"),
    "adaptix.runio": ("adaptix.runs.runio", "adaptix.runs.provenance"),
    "adaptix.runplots": ("adaptix.runs.runplots",),
    "adaptix.store": ("adaptix.runs.store",),
    "adaptix.bench": ("adaptix.experiments.bench",),
    "adaptix.animation": ("adaptix.sim.animation",),
    "adaptix.dart_world": ("adaptix.sim.dart_world",),
    "adaptix.ground": ("adaptix.sim.ground",),
    "adaptix.simulated": ("adaptix.sim.simulated",),
}


def _caller_stacklevel() -> int:
    """The warning's stack level of the first frame outside the import machinery and this module."""
    frame, level = sys._getframe(1), 1
    while frame is not None and (frame.f_code.co_filename.startswith("<frozen importlib")
                                 or frame.f_code.co_filename == __file__):
        frame, level = frame.f_back, level + 1
    return level


class _Merged(types.ModuleType):
    """An old module split in several: each attribute is read from the first new module that has it."""

    def __init__(self, name: str, parts: list[types.ModuleType]):
        super().__init__(name, f"Moved: {', '.join(p.__name__ for p in parts)} (the old name {name} goes in the "
                         "next release).")
        self._parts = parts

    def __getattr__(self, attribute: str):
        if attribute.startswith("__"):  # a module's own dunders (__file__, __path__) are not the new modules'
            raise AttributeError(attribute)
        for part in object.__getattribute__(self, "_parts"):
            if hasattr(part, attribute):
                return getattr(part, attribute)
        raise AttributeError(f"module {self.__name__!r} has no attribute {attribute!r}")

    def __dir__(self):
        return sorted({name for part in self._parts for name in dir(part)})


class MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds each old name of :data:`MOVED` and loads it as its new module(s), warning once per import."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec):
        return None  # a plain module, replaced in exec_module by the new one

    def exec_module(self, module):
        name = module.__name__
        heirs = MOVED[name]
        warnings.warn(f"{name} moved to {' and '.join(heirs)}; import it from there (the old name goes in the "
                      "next release)", DeprecationWarning, stacklevel=_caller_stacklevel())
        parts = [importlib.import_module(heir) for heir in heirs]
        # the import statement returns what sys.modules holds once this returns: the new module itself,
        # whose own __spec__ and __name__ stay untouched
        if len(parts) == 1:
            sys.modules[name] = parts[0]
        else:
            merged = _Merged(name, parts)
            merged.__spec__, merged.__loader__ = module.__spec__, self
            sys.modules[name] = merged


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once): an old name is its new module even where a
    file of that name is left behind. Any other name costs one dict lookup."""
    if not any(isinstance(finder, MovedModuleFinder) for finder in sys.meta_path):
        sys.meta_path.insert(0, MovedModuleFinder())
