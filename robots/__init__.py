"""Robot descriptions (URDF plus a TOML of what URDF cannot hold).

Shipped as data: ``importlib.resources.files("adaptix_robots") / "uped"``.
"""
from importlib.resources import files
from pathlib import Path


def robot_dir(name: str) -> Path:
    """Directory holding the description files of robot ``name``."""
    path = Path(str(files(__name__) / name))
    if not path.is_dir():
        raise FileNotFoundError(f"no robot description named {name!r} in {Path(str(files(__name__)))}")
    return path
