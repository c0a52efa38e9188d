"""A sweep's final tables are one set: SIGKILL at random moments while they are written over
and over never leaves a reader a partial or mixed set."""

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from faceinspect.reports.sweep_store import TABLE_FILES

REPO = Path(__file__).resolve().parent.parent
# A child that rewrites the tables of a folder of 40 finished cells, a different number of
# them each time, until it is killed; "ready" once the first set is written.
WRITER = """
import sys
from types import SimpleNamespace
from faceinspect.reports.sweep_store import SweepStore
from faceinspect.reports.sweep_tables import SWEEP_SCHEMA

store = SweepStore(sys.argv[1])
cells = []
for i in range(40):
    key = f"cell-{i}"
    row = {name: 0.5 + i for name in SWEEP_SCHEMA.names}
    row.update(cell=key, profile="p", algorithm=f"a{i % 3}", weights="none", radius="", params="{}",
               discontinuity="none", worker="w", over_smoothed=False)
    labels = [{"cell": key, "label_index": j, "label": f"l{j}", "n_frames": 3, "mean_roughness": 0.1 * j} for j in range(5)]
    store.add({"cell": key, "row": row, "labels": labels, "frames": {}})
    cells.append(SimpleNamespace(key=key))
store.flush()
n = 0
while True:
    store.write_tables(cells[:2 + n % 38])
    if n == 0:
        print("ready", flush=True)
    n += 1
"""


def consistent_set(folder: Path) -> int | None:
    """The number of cells of the folder's table set, read by its own paths; None if there is
    none. Fails on a partial set or on files of different sets."""
    present = [name for name in TABLE_FILES if (folder / name).exists()]
    if not present:
        return None
    assert present == list(TABLE_FILES), f"a partial set: only {present}"
    return cells_of({name: (folder / name).read_bytes() for name in TABLE_FILES})


def set_in_flight(folder: Path) -> int | None:
    """The same, read while the set is being rewritten: the current ``tables`` folder is opened
    once, and its files are read from it (one at a time by name, they may come from two sets)."""
    try:
        fd = os.open(folder / "tables", os.O_RDONLY | os.O_DIRECTORY)
    except FileNotFoundError:
        return None
    try:
        present = set(os.listdir(fd))
        files = {}
        for name in TABLE_FILES:
            with open(os.open(name, os.O_RDONLY, dir_fd=fd), "rb") as handle:
                files[name] = handle.read()
    except FileNotFoundError:
        if replaced(fd, folder / "tables"):
            return None  # the set opened was replaced meanwhile, and is being removed
        raise AssertionError(f"a partial set: only {sorted(present)}") from None
    finally:
        os.close(fd)
    return cells_of(files)


def replaced(fd: int, tables: Path) -> bool:
    """Whether the folder open as ``fd`` is no longer the one at ``tables``."""
    try:
        return os.stat(tables).st_ino != os.fstat(fd).st_ino
    except FileNotFoundError:
        return True


def cells_of(files: dict[str, bytes]) -> int:
    cells = pq.read_table(pa.BufferReader(files["sweep.parquet"])).column("cell").to_pylist()
    labels = set(pq.read_table(pa.BufferReader(files["labels.parquet"])).column("cell").to_pylist())
    csv_rows = files["sweep.csv"].decode().splitlines()[1:]
    report = json.loads(files["validity.json"])
    assert labels == set(cells), "labels.parquet is of another set than sweep.parquet"
    assert len(csv_rows) == len(cells), "sweep.csv is of another set than sweep.parquet"
    assert report["variants"] == len(cells), "validity.json is of another set than sweep.parquet"
    return len(cells)


def test_a_kill_during_the_final_writes_leaves_one_whole_set(tmp_path):
    chance = random.Random(1)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    seen = []
    for attempt in range(10):
        folder = tmp_path / f"try-{attempt}"
        child = subprocess.Popen([sys.executable, "-c", WRITER, str(folder)], stdout=subprocess.PIPE, env=env)
        try:
            assert child.stdout is not None
            assert child.stdout.readline().strip() == b"ready"
            deadline = time.monotonic() + chance.uniform(0.05, 1.5)
            while time.monotonic() < deadline:  # a reader at work meanwhile: whole sets only
                set_in_flight(folder)
        finally:
            child.send_signal(signal.SIGKILL)
            child.wait()
        seen.append(consistent_set(folder))
    assert all(n is not None for n in seen)


def test_the_set_is_read_through_the_sweeps_own_paths(tmp_path):
    subprocess.run([sys.executable, "-c", WRITER.replace("while True:", "for _ in range(2):"), str(tmp_path)],
                   check=True, env={**os.environ, "PYTHONPATH": str(REPO)}, capture_output=True)
    assert consistent_set(tmp_path) == 3
    for name in TABLE_FILES:
        assert (tmp_path / name).resolve().parent == (tmp_path / "tables").resolve()
