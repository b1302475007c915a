"""Experiments of the paper's Section 4.1 as library calls: grid sweeps,
Monte-Carlo online runs, speed-change schedules and the reproduction report."""
