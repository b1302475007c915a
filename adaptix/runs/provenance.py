"""What a run records about the software that made it: the versions of the tracked packages and of
the plugin distributions that took part (a resume or a stored unit made by other versions is refused)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from importlib.metadata import PackageNotFoundError, packages_distributions, version

#: The packages every run records the version of (plugin distributions are added per run).
TRACKED_PACKAGES = ("adaptix", "numpy", "pydantic", "pluggy", "dartpy", "pin")


def package_versions(names: Iterable[str] = TRACKED_PACKAGES) -> dict[str, str]:
    """``{package: version}`` of those of ``names`` that are installed."""
    out = {}
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            continue
    return out


def distributions_of(objects: Iterable[object]) -> dict[str, str]:
    """``{distribution: version}`` of the installed distributions that provide
    ``objects`` (factories of the plant, gait, adapter, metric that take part)."""
    by_module = packages_distributions()
    out = {}
    for obj in objects:
        module = getattr(obj, "__module__", None) or type(obj).__module__
        for dist in by_module.get(module.split(".")[0], []):
            try:
                out[dist] = version(dist)
            except PackageNotFoundError:
                continue
    return dict(sorted(out.items()))


def run_versions(distributions: Mapping[str, str] = ()) -> dict[str, str]:
    """What a run records as its versions: the tracked packages and every
    plugin distribution that took part."""
    return {**package_versions(), **dict(distributions)}


def version_differences(stored: Mapping[str, str], current: Mapping[str, str]) -> list[str]:
    """Lines ``package: stored X, installed Y`` for every package whose version differs."""
    out = []
    for name in sorted(set(stored) | set(current)):
        a, b = stored.get(name), current.get(name)
        if a != b:
            out.append(f"{name}: stored {a or 'absent'}, installed {b or 'absent'}")
    return out
