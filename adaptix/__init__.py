"""adaptix: online, model-free adaptation of legged-robot parameters to minimise
the cost of transport (Aboufazeli et al., 2023, Front. Robot. AI 10:1127898)."""

from importlib.metadata import PackageNotFoundError, version

from . import _moved

# The interfaces a plugin implements, importable from one place.
from .adapters.base import Adapter, AdapterError
from .adapters.make import make_adapter
from .hooks import PaperConditions, SettingsChange, hookimpl
from .metrics import CostMetric, ElectricalCoT
from .parameters import ParameterSpace, ParameterSpec
from .plant import Gait, Plant, Settings
from .records import BlockRecord, MotorConstants

_moved.install()  # adaptix.config, adaptix.store, ...: the old paths, for one release

try:
    __version__ = version("adaptix")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0"

__all__ = [
    "Adapter",
    "AdapterError",
    "PaperConditions",
    "SettingsChange",
    "hookimpl",
    "make_adapter",
    "BlockRecord",
    "CostMetric",
    "ElectricalCoT",
    "Gait",
    "MotorConstants",
    "ParameterSpace",
    "ParameterSpec",
    "Plant",
    "Settings",
    "__version__",
]
