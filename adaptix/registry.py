"""The plugin manager and the registry of plants, gaits, metrics, adapters,
benchmarks and paper reproductions.

Order of loading (as tox does it): the built-in plugin first, then the entry
points of the plugins shipped with adaptix (``uped``, ``gaits``, ``solo``), then every
other module of the ``adaptix`` entry-point group in name order. A name that
two plugins register goes to the one loaded first, so a shipped plugin always
wins over a third party's; the other stays reachable as ``PLUGIN:NAME`` and
the clash is reported. A plugin that implements a hook with a misspelled name
is disabled with a warning (its names fail when used); ``strict`` mode turns
every problem into an error.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.metadata as md
import logging
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import lru_cache

import pluggy

from . import hooks

KINDS = ("plants", "gaits", "metrics", "adapters", "benchmarks", "reproductions")

#: Modules registered before any entry point, exactly as a third party registers.
BUILTIN_PLUGINS = ("adaptix.builtin",)

#: The distributions whose entry points are the shipped plugins: adaptix itself, whose packages
#: include every in-tree plugin (uped, gaits, solo).
SHIPPED_DISTRIBUTIONS = ("adaptix",)

#: Set (to anything but "" or "0") to make every plugin problem an error; ``adaptix --strict`` sets it.
STRICT_ENV = "ADAPTIX_STRICT_PLUGINS"

log = logging.getLogger("adaptix.plugins")


class PluginError(RuntimeError):
    """A plugin could not be used (misspelled hook, bad return value)."""


class UnknownNameError(KeyError):
    """A name that no plugin registered."""

    def __init__(self, kind: str, name: str, available: list[str], not_loaded: list[str] = ()):
        self.kind, self.name, self.available = kind, name, available
        singular = kind[:-1]
        message = f"unknown {singular} {name!r}; available: {', '.join(available) or '(none)'}"
        if not_loaded:  # the name may be one of theirs
            message += f" (plugins that failed to load: {', '.join(repr(n) for n in not_loaded)})"
        super().__init__(message)

    def __str__(self) -> str:
        return self.args[0]


@dataclass(frozen=True)
class Entry:
    """One registered factory and where it came from.

    ``distribution`` is the label "NAME VERSION" of the installed distribution
    that provided it ("adaptix (built-in)" for the built-in plugin), and
    ``distribution_name`` / ``distribution_version`` its parts (for run
    summaries); ``shipped`` is True for everything that comes with adaptix itself.
    """

    kind: str
    name: str
    factory: Callable
    plugin: str
    distribution: str
    shipped: bool = False
    distribution_name: str = ""
    distribution_version: str = ""


@dataclass
class Registry:
    entries: dict[str, dict[str, Entry]] = field(default_factory=lambda: {k: {} for k in KINDS})
    #: Messages about plugins that failed to load, clashed or were disabled; the rest loaded.
    problems: list[str] = field(default_factory=list)
    #: Disabled plugin -> why.
    disabled: dict[str, str] = field(default_factory=dict)
    #: (kind, name) a disabled plugin would have provided -> why it is unavailable.
    unavailable: dict[tuple[str, str], str] = field(default_factory=dict)
    #: Plugins whose module failed to import (what they provide is unknown).
    not_loaded: list[str] = field(default_factory=list)

    def add(self, entry: Entry) -> None:
        """Register ``entry``; on a clash the first one keeps the name (shipped
        plugins load first) and the newcomer is registered as ``PLUGIN:NAME``."""
        existing = self.entries[entry.kind].get(entry.name)
        if existing is not None:
            qualified = f"{entry.plugin}:{entry.name}"
            self.problems.append(
                f"{entry.kind[:-1]} {entry.name!r} is registered twice: by plugin {existing.plugin!r} "
                f"({existing.distribution}) and by plugin {entry.plugin!r} ({entry.distribution}); "
                f"{entry.name!r} stays {existing.plugin!r}'s"
                + (" (shipped plugins win)" if existing.shipped and not entry.shipped else " (the first loaded)")
                + f", the other is available as {qualified!r}"
            )
            entry = dataclasses.replace(entry, name=qualified)
        self.entries[entry.kind][entry.name] = entry

    def names(self, kind: str) -> list[str]:
        return sorted(self.entries[kind])

    def get(self, kind: str, name: str) -> Entry:
        """The entry of ``name``; PluginError if its plugin is disabled, UnknownNameError if nobody has it."""
        try:
            return self.entries[kind][name]
        except KeyError:
            why = self.unavailable.get((kind, name))
            if why is not None:
                raise PluginError(f"{kind[:-1]} {name!r} is unavailable: {why}") from None
            family = self._family_member(kind, name)
            if family is not None:
                return family
            raise UnknownNameError(kind, name, self.names(kind), self.not_loaded) from None

    def _family_member(self, kind: str, name: str) -> Entry | None:
        """``PREFIX:MEMBER`` through a factory registered as ``PREFIX:*`` (e.g. ``nevergrad:*``), whose
        ``named(MEMBER)`` gives the member's factory: a family too large to list (any nevergrad optimiser)."""
        prefix, sep, member = name.partition(":")
        entry = self.entries[kind].get(f"{prefix}:*") if sep and member else None
        if entry is None or not hasattr(entry.factory, "named"):
            return None
        return dataclasses.replace(entry, name=name, factory=entry.factory.named(member))

    def factory(self, kind: str, name: str) -> Callable:
        return self.get(kind, name).factory

    def all(self, kind: str | None = None) -> list[Entry]:
        kinds = KINDS if kind is None else (kind,)
        return [e for k in kinds for e in sorted(self.entries[k].values(), key=lambda e: e.name)]

    def distributions(self) -> dict[str, str]:
        """Plugin name -> the distribution label it came from, for every plugin that registered a name."""
        return {e.plugin: e.distribution for e in self.all()}

    def versions(self, used: Iterable[tuple[str, str]]) -> dict[str, str]:
        """Distribution name -> version of the distributions that provided the
        ``(kind, name)`` entries ``used`` (e.g. a run's plant, gait, metric and adapter)."""
        entries = [self.get(kind, name) for kind, name in used]
        return {e.distribution_name: e.distribution_version for e in entries if e.distribution_name}


def _distribution_label(dist: md.Distribution | None) -> str:
    if dist is None:
        return "adaptix (built-in)"
    return f"{dist.metadata['Name']} {dist.version}"


def _name_and_version(dist: md.Distribution | None) -> tuple[str, str]:
    """(name, version) of a plugin's distribution; the built-in plugin's is adaptix's own."""
    if dist is None:
        try:  # read from the metadata, as adaptix.__version__ is (the package imports this module)
            return SHIPPED_DISTRIBUTIONS[0], md.version(SHIPPED_DISTRIBUTIONS[0])
        except md.PackageNotFoundError:  # a source tree without install
            return SHIPPED_DISTRIBUTIONS[0], "0.0.0"
    return str(dist.metadata["Name"]), str(dist.version)


def _distribution_name(dist: md.Distribution | None) -> str:
    return "" if dist is None else str(dist.metadata["Name"])


def _is_shipped(ep: md.EntryPoint) -> bool:
    # names compare as PEP 503 normalises them (a_b == a-b)
    return _distribution_name(ep.dist).lower().replace("_", "-").replace(".", "-") in SHIPPED_DISTRIBUTIONS


def _unknown_hooks(pm: pluggy.PluginManager) -> dict[str, list[str]]:
    """Plugin name -> the hooks it implements that no spec declares (pluggy's
    ``check_pending`` stops at the first; we need them all, per plugin)."""
    found: dict[str, list[str]] = {}
    for name in list(vars(pm.hook)):
        if name.startswith("_"):
            continue
        caller = getattr(pm.hook, name)
        if caller.has_spec():
            continue
        for impl in caller.get_hookimpls():
            if not impl.optionalhook:
                found.setdefault(impl.plugin_name, []).append(name)
    return found


def strict_from_env() -> bool:
    return os.environ.get(STRICT_ENV, "") not in ("", "0")


def build_registry(entry_point_group: str = hooks.PROJECT, builtins=BUILTIN_PLUGINS, *,
                   strict: bool = False) -> Registry:
    """Load built-ins and entry-point plugins and collect what they register.

    Problems (a plugin that fails to import, two distributions using one
    entry-point name, a misspelled hook, two plugins registering one name)
    are collected in ``Registry.problems`` and everything else loads; with
    ``strict`` they raise PluginError instead.
    """
    pm = pluggy.PluginManager(hooks.PROJECT)
    pm.add_hookspecs(hooks)
    registry = Registry()
    # plugin name -> (distribution label, shipped, distribution name, version)
    origin: dict[str, tuple[str, bool, str, str]] = {}

    def register(plugin, name: str, label: str, shipped: bool, dist: md.Distribution | None) -> None:
        try:
            pm.register(plugin, name=name)
        except pluggy.PluginValidationError as exc:  # a known hook with the wrong arguments
            pm.unregister(name=name)
            registry.disabled[name] = f"plugin {name!r} ({label}) is disabled: {exc}"
            registry.problems.append(registry.disabled[name])
            return
        except ValueError as exc:  # the same module under a second entry-point name
            registry.problems.append(f"plugin {name!r} ({label}) not loaded: {exc.args[0].splitlines()[0]}")
            return
        origin[name] = (label, shipped, *_name_and_version(dist))

    for module_name in builtins:
        register(importlib.import_module(module_name), module_name, _distribution_label(None), True, None)

    # Shipped entry points first, so their names win; then the others by name.
    # pluggy's load_setuptools_entrypoints() stops at the first plugin that
    # fails to import and drops a second distribution's plugin of the same
    # name silently; we load entry points one by one to report both.
    eps = sorted(md.entry_points(group=entry_point_group),
                 key=lambda e: (not _is_shipped(e), e.name, _distribution_name(e.dist)))
    loaded: dict[str, md.EntryPoint] = {}
    for ep in eps:
        label, shipped = _distribution_label(ep.dist), _is_shipped(ep)
        plugin_name = ep.name
        first = loaded.get(ep.name)
        if first is not None:
            if _distribution_name(first.dist) == _distribution_name(ep.dist) and first.value == ep.value:
                continue  # the same distribution seen twice on sys.path
            plugin_name = f"{_distribution_name(ep.dist) or '?'}:{ep.name}"
            registry.problems.append(
                f"entry point {ep.name!r} is declared by two distributions: {_distribution_label(first.dist)} "
                f"and {label}; the second is loaded as plugin {plugin_name!r}"
            )
        if pm.is_blocked(plugin_name) or pm.get_plugin(plugin_name) is not None:
            continue
        try:
            plugin = ep.load()
        except Exception as exc:  # any import error of third-party code
            registry.problems.append(
                f"plugin {plugin_name!r} ({label}) failed to load from {ep.value!r}: {type(exc).__name__}: {exc}"
            )
            registry.not_loaded.append(plugin_name)
            continue
        loaded.setdefault(ep.name, ep)
        register(plugin, plugin_name, label, shipped, ep.dist)

    _disable_misspelled(pm, registry, origin)
    _collect(pm, registry, origin)
    if strict and registry.problems:
        raise PluginError("plugin problems (strict mode):\n" + "\n".join(f"  {p}" for p in registry.problems))
    return registry


def _disable_misspelled(pm: pluggy.PluginManager, registry: Registry, origin: dict) -> None:
    """Unregister every plugin implementing a hook no spec declares, remembering
    what it would have provided so that using one of those names says why."""
    known = ", ".join(f"adaptix_{k}" for k in KINDS)
    for name, unknown in _unknown_hooks(pm).items():
        label = origin.get(name, ("unknown distribution",))[0]
        plugin = pm.get_plugin(name)
        provides = []
        for kind in KINDS:
            for impl in getattr(pm.hook, f"adaptix_{kind}").get_hookimpls():
                if impl.plugin is plugin:
                    try:
                        provides += [(kind, n) for n in dict(impl.function())]
                    except Exception:  # noqa: BLE001 - a broken plugin's hook; it is disabled anyway
                        pass
        pm.unregister(name=name)
        why = (f"plugin {name!r} ({label}) is disabled: it implements unknown hook(s) {', '.join(unknown)} "
               f"(known hooks: {known}); fix the name or uninstall {label.split(' ')[0]}")
        registry.disabled[name] = why
        registry.problems.append(
            why + ("; unavailable: " + ", ".join(f"{k[:-1]} {n!r}" for k, n in provides) if provides else ""))
        for key in provides:
            registry.unavailable[key] = why


def _collect(pm: pluggy.PluginManager, registry: Registry, origin: dict) -> None:
    """Call every plugin's hooks and add what they return to ``registry``."""
    for kind in KINDS:
        caller = getattr(pm.hook, f"adaptix_{kind}")
        # Call each implementation on its own so every name keeps its plugin.
        for impl in caller.get_hookimpls():  # in registration order: built-ins first
            label, shipped, dist_name, dist_version = origin.get(impl.plugin_name, ("?", False, "", ""))
            try:
                provided = impl.function()
            except Exception as exc:
                registry.problems.append(
                    f"plugin {impl.plugin_name!r} ({label}) failed in adaptix_{kind}(): {type(exc).__name__}: {exc}"
                )
                continue
            if not isinstance(provided, dict):
                registry.problems.append(
                    f"plugin {impl.plugin_name!r} returned {type(provided).__name__} from adaptix_{kind}(); "
                    f"expected a dict of name -> factory"
                )
                continue
            for name, factory in provided.items():
                wrong = _wrong_type(kind, factory)
                if wrong:
                    registry.problems.append(f"plugin {impl.plugin_name!r} ({label}) registered {kind[:-1]} "
                                             f"{name!r} as {type(factory).__name__}: {wrong}; skipped")
                    continue
                registry.add(Entry(kind, name, factory, impl.plugin_name, label, shipped, dist_name, dist_version))


def _wrong_type(kind: str, factory: object) -> str:
    """Why ``factory`` cannot be a ``kind`` entry ("" when it can): the hook specs' types, checked."""
    if kind == "reproductions":
        return "" if isinstance(factory, hooks.PaperConditions) else "expected a PaperConditions instance"
    return "" if callable(factory) else "expected a callable factory"


@lru_cache(maxsize=1)
def default_registry() -> Registry:
    """The process-wide registry (built once); each problem is logged as a
    warning on the ``adaptix.plugins`` logger. Strict when ``ADAPTIX_STRICT_PLUGINS`` is set."""
    registry = build_registry(strict=strict_from_env())
    for problem in registry.problems:
        log.warning("%s", problem)
    return registry
