"""Pool workers as the kernel treats them: one SIGKILLed mid-sweep costs only its own cells,
and every worker (of a sweep or a study) dies with its parent when the parent is SIGKILLed."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from terminal import alive, children, descendants

REPO = Path(__file__).resolve().parent.parent
# 2 algorithms x 3 radii x 2 exponents: 12 distinct cells, a few seconds each
GRID = ["--algorithms", "barycentrics2,surfaceoriented", "--weights", "distance", "--radii", "10,20,30",
        "--param", "local=1,2"]

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc and the parent-death signal are Linux'")


def env() -> dict:
    return {**os.environ, "PYTHONPATH": str(REPO)}


def wait_for(condition, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        assert time.monotonic() < deadline, f"timed out: {what}"
        time.sleep(0.02)


def pool_workers(pid: int, count: int) -> list[int] | None:
    """The ``count`` forked workers of ``pid`` (children running its own command), once started."""
    try:
        own = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return None
    found = []
    for child in children(pid):
        try:
            if Path(f"/proc/{child}/cmdline").read_bytes() == own:
                found.append(child)
        except OSError:
            continue
    return found if len(found) >= count else None


def test_a_killed_worker_costs_only_its_own_cells_which_are_run_again(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "faceinspect", "sweep", *GRID, "--workers", "2", "--out", str(out)],
                            env=env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        workers = wait_for(lambda: pool_workers(proc.pid, 2), 120, "the pool's workers did not start")
        # mid-sweep: the first cells written, the others still running
        wait_for(lambda: list((out / "parts").glob("cells-*.parquet")) or proc.poll() is not None, 300,
                 "no cell finished")
        assert proc.poll() is None, "the sweep ended before a worker could be killed"
        os.kill(workers[0], signal.SIGKILL)
        printed, _ = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, printed
    assert "failed" not in printed and "Traceback" not in printed
    rows = pq.read_table(out / "sweep.parquet").to_pylist()
    assert len(rows) == 12 and all(r["mean_roughness"] is not None for r in rows)


@pytest.mark.parametrize("command", [
    ["sweep", *GRID, "--workers", "2", "--out", "{tmp}/out"],
    ["study", "--workers", "2"],
], ids=["sweep", "study"])
def test_workers_die_with_their_killed_parent(tmp_path, command):
    args = [a.replace("{tmp}", str(tmp_path)) for a in command]
    proc = subprocess.Popen([sys.executable, "-m", "faceinspect", *args], env=env(), cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    family: list[int] = []
    try:
        wait_for(lambda: pool_workers(proc.pid, 2), 120, "the pool's workers did not start")
        time.sleep(0.5)  # the workers at work (past their start, loading or running)
        family = descendants(proc.pid)
        proc.kill()
        proc.wait()
        killed_at = time.monotonic()
        wait_for(lambda: not [p for p in family if alive(p)], 2.0, "workers outlived their SIGKILLed parent by 2 s")
        assert time.monotonic() - killed_at < 2.0
    finally:
        for pid in family:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)


def _started_worker() -> None:
    from faceinspect.engine.processes import start_pool_worker

    start_pool_worker(os.getppid())


def test_a_ctrl_c_while_the_workers_start_is_held_until_they_ignore_it():
    # was: a Ctrl+C to the process group in the moment a sweep's pool started its workers killed
    # each one that had not yet ignored it, with a KeyboardInterrupt traceback apiece
    import multiprocessing

    from faceinspect.engine.processes import ctrl_c_held

    # a terminal's Ctrl+C meets Python's handler; CI may start us with SIGINT ignored, which the worker would inherit
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with ctrl_c_held():
            worker = multiprocessing.get_context("fork").Process(target=_started_worker)
            worker.start()
            assert worker.pid is not None
            os.kill(worker.pid, signal.SIGINT)  # before it can have run a line of its own
    finally:
        signal.signal(signal.SIGINT, inherited)
    worker.join(60)
    assert worker.exitcode == 0
