"""Pool workers as the kernel treats them: one SIGKILLed mid-sweep costs only its own cells,
and every worker (of a sweep or a study) dies with its parent when the parent is SIGKILLed."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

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


def run_killing_a_worker(args: list[str], cwd: Path, at_work=lambda: True) -> tuple[int, str]:
    """``faceinspect ARGS`` with 2 workers, one of them SIGKILLed once ``at_work()`` says so:
    its exit status and what it printed."""
    proc = subprocess.Popen([sys.executable, "-m", "faceinspect", *args, "--workers", "2"], env=env(), cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        workers = wait_for(lambda: pool_workers(proc.pid, 2), 120, "the pool's workers did not start")
        wait_for(lambda: at_work() or proc.poll() is not None, 300, "the workers did not get to work")
        assert proc.poll() is None, "the run ended before a worker could be killed"
        os.kill(workers[0], signal.SIGKILL)
        printed, _ = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    return proc.returncode, printed


def test_a_killed_worker_costs_only_its_own_cells_which_are_run_again(tmp_path):
    out = tmp_path / "out"
    # mid-sweep: the first cells written, the others still running
    code, printed = run_killing_a_worker(["sweep", *GRID, "--out", str(out)], tmp_path,
                                         lambda: list((out / "parts").glob("cells-*.parquet")))
    assert code == 0, printed
    assert "failed" not in printed and "Traceback" not in printed
    rows = pq.read_table(out / "sweep.parquet").to_pylist()
    assert len(rows) == 12 and all(r["mean_roughness"] is not None for r in rows)


def test_a_killed_study_worker_costs_only_its_variant_which_runs_again(tmp_path):
    """As a sweep's: the study's pool comes from the same place (engine/processes.py). The pool
    is handed every variant at once, so a worker is at work from its start."""
    from faceinspect.engine.study import read_study

    code, printed = run_killing_a_worker(["study"], tmp_path)
    assert code == 0, printed
    assert "Traceback" not in printed and "BrokenProcessPool" not in printed
    assert f"thesis study: {len(read_study())} variants" in printed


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


def test_a_fork_server_started_again_is_told_whose_death_to_follow():
    """multiprocessing starts a dead fork server again by itself, with the environment of the
    moment: the new one must be told its owner too, or it and its workers outlive a SIGKILL."""
    from faceinspect.engine.processes import PARENT_PID_VARIABLE, process_context, worker_pool

    def fork_servers() -> list[int]:
        return [pid for pid in children(os.getpid()) if b"forkserver" in Path(f"/proc/{pid}/cmdline").read_bytes()]

    process_context(threaded=True)  # the session's fork server (conftest prepared it)
    (first,) = fork_servers()
    os.kill(first, signal.SIGKILL)
    deadline = time.monotonic() + 30
    while alive(first):
        assert time.monotonic() < deadline
        time.sleep(0.02)
    with worker_pool(1, process_context(threaded=True)) as pool:  # a pool, and a fork server again
        assert pool.submit(os.getpid).result(timeout=60) != os.getpid()
    (second,) = [pid for pid in fork_servers() if pid != first and alive(pid)]
    told = Path(f"/proc/{second}/environ").read_bytes().split(b"\0")
    assert f"{PARENT_PID_VARIABLE}={os.getpid()}".encode() in told
    assert PARENT_PID_VARIABLE not in os.environ  # nothing started later is told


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


def test_a_pool_that_breaks_while_its_tasks_are_handed_over_runs_them_all_on_the_next(monkeypatch):
    # was: a worker killed before the last submission made pool.submit raise BrokenProcessPool
    # out of the study (exit 70, seen once in CI once the variants got faster)
    from concurrent.futures.process import BrokenProcessPool

    from faceinspect.engine import processes

    real_pool = processes.worker_pool
    pools: list[Any] = []

    class BreaksOnSecondSubmit:
        def __init__(self, pool):
            self.pool, self.submitted = pool, 0

        def submit(self, *args):
            self.submitted += 1
            if len(pools) == 1 and self.submitted == 2:
                raise BrokenProcessPool("a child process terminated abruptly")
            return self.pool.submit(*args)

        def shutdown(self, **kwargs):
            self.pool.shutdown(**kwargs)

    def pool(*args, **kwargs):
        pools.append(BreaksOnSecondSubmit(real_pool(*args, **kwargs)))
        return pools[-1]

    monkeypatch.setattr(processes, "worker_pool", pool)
    results = dict(processes.run_on_workers(abs, [-1, -2, -3, -4], 2))
    assert results == {0: 1, 1: 2, 2: 3, 3: 4} and len(pools) == 2
