"""UPed's real-time factor with and without the hip drive of issue 17 (docs/uped.md, "Hip drive: where
the energy goes"; docs/benchmarks.md).

The walk of ``adaptix bench uped`` (trot at 105 deg/s, 15 deg, 4e5 Pa, one block to walk in), 10
simulated seconds timed around ``run_block``, with the default (ideal) drive or, with ``--datasheet``,
HIP_DRIVE_DATASHEET. The code before the drive runs the same script from an exported tree::

    git archive aab2c66 adaptix plugins | tar -x -C /tmp/before
    mkdir /tmp/before/pkgs && cd /tmp/before/pkgs && ln -s ../adaptix adaptix && \\
        ln -s ../plugins/uped adaptix_uped && ln -s ../plugins/gaits adaptix_gaits
    cd /tmp && PYTHONPATH=/tmp/before/pkgs python /work/main/bench/hip_drive_rtf.py

(PYTHONPATH comes before the editable install's finder on sys.path). Interleave the three a few times
in one sitting: the host is shared, the scatter is about 10%.
"""

from __future__ import annotations

import argparse
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--datasheet", action="store_true", help="the hip drive at its datasheet values")
    parser.add_argument("--simulated-s", type=float, default=10.0)
    args = parser.parse_args()

    import adaptix_uped
    from adaptix_gaits.trot import TrotGait
    from adaptix_uped.plant import UPedPlant
    from adaptix_uped.settings import values_si

    settings = {"cost_noise_std": 0.0}
    if args.datasheet:
        from adaptix.sim.drive import HIP_DRIVE_DATASHEET

        settings.update(HIP_DRIVE_DATASHEET)
    plant = UPedPlant(settings)
    plant.reset(0)
    gait = TrotGait()
    values = values_si([*plant.parameters(), *gait.parameters()], stride_angle=15.0, touchdown_pressure=4.0)
    plant.run_block(gait, values, 1)
    strides = max(1, int(round(args.simulated_s / gait.stride_period_s(values))))
    start = time.perf_counter()
    record = plant.run_block(gait, values, strides)
    wall = time.perf_counter() - start
    drive = "datasheet" if args.datasheet else "default"
    print(f"{adaptix_uped.__file__}: {drive} drive, real-time factor {record.duration_s / wall:.2f}")


if __name__ == "__main__":
    main()
