"""Registers the UPed plants with adaptix: the DART simulation and the robot behind its
real-time link, the simulation's speed benchmark, and how the paper's conditions map onto it."""

from adaptix.hooks import PaperConditions, SettingsChange, hookimpl

from . import bench
from .hardware import UPedHardwarePlant
from .plant import UPedPlant


class UPedPaperConditions(PaperConditions):
    """Table 2's conditions as UPed plant settings and trot gait settings (Sec. 4.1)."""

    description = "adaptix's UPed simulation (DART)"
    model_notes = "docs/uped.md"

    def condition(self, slope_deg: float, omega_deg_s: float, k_gnd_kn_m: float) -> SettingsChange:
        return SettingsChange(plant_settings={"slope_deg": slope_deg, "ground_stiffness_n_per_m": k_gnd_kn_m * 1e3},
                              gait_settings={"hip_angular_velocity_deg_s": omega_deg_s})

    def speed(self, omega_deg_s: float) -> SettingsChange:
        return SettingsChange(gait_settings={"hip_angular_velocity_deg_s": omega_deg_s})


@hookimpl
def adaptix_plants():
    return {"uped": UPedPlant, "uped-hardware": UPedHardwarePlant}


@hookimpl
def adaptix_benchmarks():
    # the real-time factor of the simulation on one core, at the default dt
    return {"uped": bench.benchmark}


@hookimpl
def adaptix_reproductions():
    return {"uped": UPedPaperConditions()}
