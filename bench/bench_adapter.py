"""Cost of one ask/tell pair in microseconds (target: under 20 us) of sgd-tanh and
tracking-spsa, then of each installed peer over one 300-block run.

Run: python bench/bench_adapter.py   (same figures as `adaptix bench adapter`)
"""
from adaptix.experiments.bench import bench_ask_tell

if __name__ == "__main__":
    bench_ask_tell()
