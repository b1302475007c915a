"""Speed benchmark of the simulated UPed (issue #3, section 6).

Prints the real-time factor (simulated seconds per wall-clock second, one process,
one core) of ``UPedPlant.run_block`` at the default dt, and the ratio of its
per-step time to a bare ``world.step()`` of the same skeleton (no contact, no
piston, no controller: DART's own cost).
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def measure(dt_s: float | None = None, simulated_s: float = 20.0, seed: int = 0,
            kernel: str | None = None) -> dict[str, float]:
    """Real-time factor and step overhead ratio of the UPed trot at omega = 105 deg/s."""
    from adaptix_gaits.trot import TrotGait

    from .plant import UPedPlant
    from .settings import values_si

    settings = {"cost_noise_std": 0.0}
    if dt_s is not None:
        settings["dt_s"] = dt_s
    if kernel is not None:
        settings["kernel"] = kernel
    plant = UPedPlant(settings)
    plant.reset(seed)
    gait = TrotGait()
    values = values_si([*plant.parameters(), *gait.parameters()], stride_angle=15.0, touchdown_pressure=4.0)
    plant.run_block(gait, values, 1)  # warm-up strides happen here
    stride = gait.stride_period_s(values)
    n_strides = max(1, int(round(simulated_s / stride)))
    start = time.perf_counter()
    record = plant.run_block(gait, values, n_strides)
    wall = time.perf_counter() - start
    if not record.valid:
        raise RuntimeError(f"benchmark block invalid: {record.invalid_reason}")
    simulated = record.duration_s
    steps = simulated / plant.settings.dt_s

    # bare DART step of the same skeleton, from the state the walk ended in
    world = plant.world
    skeleton = plant.skeleton
    saved_q, saved_v = skeleton.getPositions(), skeleton.getVelocities()
    skeleton.setForces(np.zeros(skeleton.getNumDofs()))
    n_bare = 20000
    t0 = time.perf_counter()
    for _ in range(n_bare):
        world.step()
    bare = (time.perf_counter() - t0) / n_bare
    skeleton.setPositions(saved_q)
    skeleton.setVelocities(saved_v)
    per_step = wall / steps
    return {
        "dt_s": plant.settings.dt_s,
        "kernel": plant.settings.kernel,
        "simulated_s": simulated,
        "wall_s": wall,
        "real_time_factor": simulated / wall,
        "per_step_us": per_step * 1e6,
        "bare_step_us": bare * 1e6,
        "step_overhead_ratio": per_step / bare,
    }


def benchmark(quick: bool = False) -> None:
    """``adaptix bench uped``: 20 simulated seconds timed (2 with ``quick``)."""
    main(["--seconds", "2"] if quick else [])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dt", type=float, default=None, help="physics step (s); default: the plant's default")
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds to time")
    parser.add_argument("--kernel", choices=("numba", "python"), default=None,
                        help="per-step loop: compiled (default) or the reference Python loop")
    args = parser.parse_args([] if argv is None else argv)
    r = measure(args.dt, args.seconds, kernel=args.kernel)
    print(f"kernel: {r['kernel']}, dt: {r['dt_s']} s, simulated {r['simulated_s']:.1f} s in {r['wall_s']:.2f} s wall")
    print(f"per step: {r['per_step_us']:.1f} us, bare world.step(): {r['bare_step_us']:.1f} us")
    print(f"real-time factor: {r['real_time_factor']:.1f}")
    print(f"step overhead ratio: {r['step_overhead_ratio']:.2f}")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
