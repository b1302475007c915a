"""Random input to the run store's opener (issue 22, section 4): random bytes, a real store
truncated or with bytes overwritten anywhere. Opening and reading must either work or end in
a ``StoreError`` with a message, never another exception, and ``adaptix runs`` on such a file
is a one-line message with exit status 2. Bounded in examples; ``deadline=None`` so that a
loaded machine cannot fail it.
"""

from __future__ import annotations

import shutil

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adaptix.cli import main
from adaptix.runs.store import RunStore, StoreError

FUZZ = settings(max_examples=60, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def real_store(tmp_path_factory):
    """A small store with two experiments and their blocks, checkpointed into one file."""
    folder = tmp_path_factory.mktemp("real")
    path = folder / "store.db"
    for seed in (1, 2):
        assert main(["run", "--plant", "landscape", "--blocks", "6", "--seed", str(seed), "-q", "--no-plots",
                     "--out", str(folder / f"run{seed}"), "--store", str(path)]) == 0
    with RunStore(path) as store:
        store._conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")  # every page in the main file
    return path


def _open_and_read(path) -> None:
    """What every command does with a store: open it, list it, read an experiment's blocks."""
    try:
        with RunStore(path) as store:
            for experiment in store.list_experiments():
                store.blocks(experiment["id"])
                store.units(experiment["id"])
    except StoreError as exc:
        assert str(exc)


@FUZZ
@given(st.binary(max_size=8192))
def test_random_bytes_are_no_store(tmp_path, data):
    path = tmp_path / "random.db"
    path.write_bytes(data)
    _open_and_read(path)


@FUZZ
@given(st.data())
def test_a_truncated_store(tmp_path, real_store, data):
    size = real_store.stat().st_size
    cut = data.draw(st.integers(0, size - 1))
    path = tmp_path / "cut.db"
    path.write_bytes(real_store.read_bytes()[:cut])
    _open_and_read(path)


@FUZZ
@given(st.data())
def test_a_store_with_damaged_bytes(tmp_path, real_store, data):
    blob = bytearray(real_store.read_bytes())
    for _ in range(data.draw(st.integers(1, 8))):
        at = data.draw(st.integers(0, len(blob) - 1))
        blob[at] = data.draw(st.integers(0, 255))
    path = tmp_path / "damaged.db"
    path.write_bytes(bytes(blob))
    _open_and_read(path)


def test_adaptix_runs_on_a_damaged_store_is_one_line_and_exit_2(tmp_path, real_store, capsys):
    path = tmp_path / "damaged.db"
    shutil.copy(real_store, path)
    with open(path, "r+b") as f:
        f.write(b"not an sqlite header at all")
    assert main(["runs", "--store", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
