"""Cost of one sgd-tanh ask/tell pair in microseconds (target: under 20 us).

Run: python bench/bench_adapter.py   (same figure as `adaptix bench adapter`)
"""
from adaptix.bench import bench_ask_tell

if __name__ == "__main__":
    bench_ask_tell()
