"""What the run store refuses, and why."""

from __future__ import annotations

class StoreError(RuntimeError):
    """The store cannot do what was asked; the message says why."""


class StoreDamagedError(StoreError):
    """The store file is damaged (or is no run store): what SQLite or a stored JSON text raised
    while it was opened or read, in one message."""


class ConfigMismatchError(StoreError):
    """A resume whose config differs from the stored experiment's.

    ``differences`` lists one line per differing setting (dotted path,
    stored value, given value).
    """

    def __init__(self, kind: str, name: str, exp_id: int, differences: list[str]):
        self.differences = differences
        shown = differences[:20]
        more = f"\n  ... and {len(differences) - len(shown)} more" if len(differences) > len(shown) else ""
        super().__init__(
            f"cannot resume {kind} {name!r} (experiment {exp_id}): the config differs from the stored one:\n  "
            + "\n  ".join(shown) + more
            + "\nrun without --resume to start a new experiment, or use the stored config"
        )


class VersionMismatchError(StoreError):
    """A resume of an experiment whose units were computed by other package versions."""

    def __init__(self, kind: str, name: str, exp_id: int, differences: list[str]):
        self.differences = differences
        super().__init__(
            f"cannot resume {kind} {name!r} (experiment {exp_id}): its units were computed by other versions:\n  "
            + "\n  ".join(differences)
            + "\nmixing them could mix numbers of two codes; pass --allow-version-change to resume anyway, "
            "or run without --resume to start a new experiment"
        )
