"""What the adapters beyond the paper share: the unit box, optional libraries,
and packing a library's state into the JSON state.

Every peer and ``tracking-spsa`` search the *unit box*: each parameter mapped
affinely from ``[lower, upper]`` (working unit) onto ``[0, 1]``. A step of 0.05
is then 5 % of that parameter's range whatever its working unit, so the
working unit a user picks (deg or rad, Pa or 1e5 Pa) changes no proposal.
"""

from __future__ import annotations

import base64
import importlib
import io
import pickle
from collections.abc import Mapping, Sequence
from types import ModuleType
from typing import Any

from ..parameters import ParameterSpace
from .state_pickles import ALLOWED, ATTRIBUTES

PEERS_EXTRA = "pip install 'adaptix[peers]'"


class MissingLibraryError(ValueError):
    """A peer adapter whose library is not installed (raised when it is built, not when adaptix loads)."""


def require(module: str, adapter: str, distribution: str | None = None) -> ModuleType:
    """Import ``module`` for adapter ``adapter`` or say how to install it."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingLibraryError(
            f"the {adapter!r} adapter needs the {distribution or module!r} package ({exc}); "
            f"install the peers with: {PEERS_EXTRA}"
        ) from None


class UnitBox:
    """Affine map between a parameter space (working units) and ``[0, 1]^N``."""

    def __init__(self, space: ParameterSpace):
        self.space = space
        self.lower = [s.lower for s in space]
        self.span = [s.upper - s.lower for s in space]
        self._rows = tuple((s.name, s.lower, s.upper - s.lower, s.upper) for s in space)

    def to_unit(self, values: Mapping[str, float]) -> list[float]:
        return [(float(values[s.name]) - lo) / w for s, lo, w in zip(self.space, self.lower, self.span)]

    def from_unit(self, x: Sequence[float]) -> dict[str, float]:
        """Working values of a unit-box point, projected onto the bounds (also
        undoing a rounding of ``lower + x * span`` past ``upper``)."""
        out = {}
        for (name, lo, w, hi), xi in zip(self._rows, x):  # ParameterSpec.clip, inlined: the hot path of ask()
            v = lo + float(xi) * w
            out[name] = hi if v > hi else (lo if v < lo else v)
        return out

    def initial(self) -> list[float]:
        return self.to_unit(self.space.initial())


class StateRefusedError(ValueError):
    """A peer adapter's state that cannot be loaded: it names a global its
    library's allow-list does not admit (nothing in it ran), or it is no pickle."""


def pack(obj: Any) -> str:
    """A library object that has no plain state, as base64 of its pickle.

    Used for pycma's CMAEvolutionStrategy, optuna's Study and nevergrad's
    optimisers: they pickle exactly (random generator included), and a
    pickle is the only complete state they offer. :func:`unpack` reads it
    back through an allow-list.
    """
    return base64.b64encode(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)).decode("ascii")


class _AllowListUnpickler(pickle.Unpickler):
    """The standard restricted unpickler: ``find_class`` admits only the allow-list's
    ``module:name`` globals, checked before anything is imported."""

    def __init__(self, file, library: str, allowed: frozenset[str]):
        super().__init__(file)
        self.library = library
        self.allowed = allowed

    def find_class(self, module: str, name: str) -> Any:
        if f"{module}:{name}" not in self.allowed:
            raise StateRefusedError(
                f"refusing the {self.library} state: it names {module}:{name}, which a {self.library} state "
                "never needs (adaptix.adapters.state_pickles lists what it may name); nothing in it was run"
            )
        if (module, name) == ("builtins", "getattr"):
            return self._getattr
        return super().find_class(module, name)

    def _getattr(self, obj: Any, name: str) -> Any:
        """``getattr`` for the pairs of ``state_pickles.ATTRIBUTES`` only (how a bound method is rebuilt)."""
        cls = type(obj)
        where = f"{cls.__module__}:{cls.__qualname__}"
        if (where, name) not in ATTRIBUTES:
            raise StateRefusedError(
                f"refusing the {self.library} state: it looks up {name!r} on a {where}, which a "
                f"{self.library} state never needs; nothing in it was run"
            )
        return getattr(obj, name)


def unpack(text: str, library: str) -> Any:
    """The object :func:`pack` wrote, for ``library`` (``"cma"``, ``"optuna"``, ``"nevergrad"``).

    The pickle may name only the classes and functions the library's states
    need (``adaptix.adapters.state_pickles``); a state naming anything else
    (a function that runs commands or writes files, say) raises
    :class:`StateRefusedError` before that name is even imported.
    """
    allowed = ALLOWED[library]
    try:
        data = base64.b64decode(text.encode("ascii"), validate=True)
        return _AllowListUnpickler(io.BytesIO(data), library, allowed).load()
    except StateRefusedError:
        raise
    except Exception as exc:  # not base64, a cut or corrupted pickle, a library refusing its own state
        raise StateRefusedError(f"the {library} state cannot be read: {type(exc).__name__}: {exc}") from None


def options_model(model, options) -> Any:
    """Validate ``options`` (a mapping, a model instance or None) with pydantic ``model``."""
    if isinstance(options, model):
        return options
    return model.model_validate(dict(options or {}))
