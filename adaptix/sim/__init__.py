"""The simulation helpers shared by the simulated robots (UPed, Solo-12, a third one).

* :mod:`~adaptix.sim.simulated`: ``SimulatedPlant``, the block every simulated plant walks;
* :mod:`~adaptix.sim.ground`: the paper's uneven compliant ground (Eq. 12) and its settings;
* :mod:`~adaptix.sim.contact`: the ground table lookup and the 3-D spring-damper/Coulomb contact
  law that the step kernels call;
* :mod:`~adaptix.sim.compiled`: numba's compile-or-interpret switch with its hash-keyed cache;
* :mod:`~adaptix.sim.gait_sampling`: a gait's targets and swing phases at the controller samples;
* :mod:`~adaptix.sim.dart_world`: the DART world of a one-skeleton plant;
* :mod:`~adaptix.sim.animation`: animations of a recorded block.

The old paths ``adaptix.ground``, ``adaptix.dart_world``, ``adaptix.simulated`` and
``adaptix.animation`` still import these modules for one release, through :mod:`adaptix._moved`.
"""
