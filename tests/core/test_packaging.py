"""pyproject.toml lists its packages by hand (the in-tree plugins live outside adaptix/, mapped by
``package-dir``), so a new subpackage must be added there: an editable install finds it anyway,
but ``pip install .`` and the wheel of ``python -m build`` would leave it out."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def python_packages_on_disk(name: str, folder: Path) -> set[str]:
    """Dotted names of ``folder`` and of every folder below it that holds a .py file."""
    found = {name}
    for path in folder.rglob("*.py"):
        parts = path.parent.relative_to(folder).parts
        if "__pycache__" not in parts:
            found.add(".".join((name, *parts)))
    return found


def test_every_folder_of_python_code_is_a_listed_package():
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(setuptools["packages"])
    top_level = {name: ROOT / folder for name, folder in setuptools["package-dir"].items() if "." not in name}
    assert set(top_level) == {name for name in listed if "." not in name}
    assert {"adaptix", "adaptix_uped", "adaptix_gaits", "adaptix_solo", "adaptix_robots"} <= set(top_level)
    on_disk = set().union(*(python_packages_on_disk(name, folder) for name, folder in top_level.items()))
    assert not on_disk - listed, f"add to [tool.setuptools] packages: {sorted(on_disk - listed)}"
    assert not listed - on_disk, f"listed but absent: {sorted(listed - on_disk)}"
