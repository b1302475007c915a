"""Built-in plugin: registered first, through the same hooks a third party uses."""

from __future__ import annotations

from .adapters.bo import BayesianOptimisation
from .adapters.cma_es import CMAES
from .adapters.esc import ExtremumSeeking
from .adapters.nevergrad_peer import NevergradAdapter
from .adapters.sgd import CyclicSGD, SignSGD
from .adapters.spsa import SPSA
from .adapters.tracking import TrackingSPSA
from .adapters.trend import TrendSPSA
from .experiments.bench import bench_ask_tell
from .hooks import hookimpl
from .landscape import LandscapePlant
from .landscape_suite import (CliffLandscapePlant, CyclingLandscapePlant, DriftingLandscapePlant, MovingLandscapePlant,
                              OutlierLandscapePlant, PlateauLandscapePlant, RuggedLandscapePlant, UnitsLandscapePlant,
                              Valley8Plant, ValleyPlant)
from .metrics import ElectricalCoT, ReportedCost


@hookimpl
def adaptix_plants():
    return {"landscape": LandscapePlant,
            # benchmark variants for adaptix compare (docs/adapters.md)
            "landscape-rugged": RuggedLandscapePlant, "landscape-moving": MovingLandscapePlant,
            "landscape-drift": DriftingLandscapePlant, "landscape-sine": CyclingLandscapePlant,
            "landscape-outliers": OutlierLandscapePlant, "landscape-units": UnitsLandscapePlant,
            "landscape-cliff": CliffLandscapePlant,
            "landscape-plateau": PlateauLandscapePlant, "valley-4": ValleyPlant, "valley-8": Valley8Plant}


@hookimpl
def adaptix_metrics():
    return {"electrical-cot": ElectricalCoT, "reported": ReportedCost}


@hookimpl
def adaptix_adapters():
    # sgd-tanh: Table 1 (tanh, d = 2); sgd-sign: the d = 1 signum variant;
    # cyclic-sgd: the same N-parameter rule with f and d from the options.
    return {"sgd-tanh": CyclicSGD, "sgd-sign": SignSGD, "cyclic-sgd": CyclicSGD,
            # beyond the paper (docs/adapters.md); the peers' libraries are imported only when built
            "tracking-spsa": TrackingSPSA, "trend-spsa": TrendSPSA, "spsa": SPSA, "esc": ExtremumSeeking, "cma": CMAES,
            "bo": BayesianOptimisation, "nevergrad:*": NevergradAdapter}


@hookimpl
def adaptix_benchmarks():
    return {"adapter": bench_ask_tell}
