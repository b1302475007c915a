"""Registers Solo-12 with adaptix (entry point ``solo`` of the ``adaptix`` group): the
``solo12`` plant and its speed benchmark (``adaptix bench solo12``).

Building the plant needs example-robot-data (solo12.urdf); without it only using
``solo12`` fails, with the one-line install hint of description.INSTALL_HINT.
"""

from adaptix.hooks import hookimpl


def solo12(settings=None):
    """Factory of the ``solo12`` plant (imports DART and reads the URDF only when used)."""
    from .plant import Solo12Plant

    return Solo12Plant(settings)


def speed_benchmark(quick: bool = False) -> int:
    """The real-time factor of a 20 s trot at the default dt (``python -m adaptix_solo.bench speed``);
    2 s with ``quick``."""
    from .bench import main

    return main(["speed", "--seconds", "2" if quick else "20"])


@hookimpl
def adaptix_plants():
    return {"solo12": solo12}


@hookimpl
def adaptix_benchmarks():
    return {"solo12": speed_benchmark}
