"""Where worker processes come from: the one place that decides the start method, starts the
pools and makes every process it starts die with its parent.

- A single-threaded program (the CLI's ``study``, ``sweep``, ``bench``) forks: cheapest, and safe
  because no other thread can hold a lock at the moment of the fork.
- A threaded program (the inspector runs the study from a worker thread) must not fork
  itself. It uses a *fork server*: a clean process started early, which forks the workers.
- Starting the fork server (and multiprocessing's resource tracker, which every non-fork start
  method needs) hands the child the descriptor of ``sys.stderr``. A terminal UI replaces
  ``sys.stderr`` with an object whose ``fileno()`` is invalid, and the start then fails with
  "bad value(s) in fds_to_keep". So :func:`prepare_processes` must run *before* the UI takes
  over the terminal; afterwards the server and tracker are already running and nothing needs
  a stderr descriptor again.
- A process that has imported bpy (Blender's peers, a .blend or .fbx head) counts as threaded:
  Blender runs its own task threads, which Python's thread count does not see.
- Elsewhere (Windows) spawn is the only method.

Nothing outlives its parent, even one that is SIGKILLed (:func:`end_with_parent`): a pool's
workers (:func:`worker_pool`), the fork server (it imports :mod:`faceinspect.engine.fork_server`
first) and a process started with :data:`PARENT_PID_VARIABLE` naming its parent (``faceinspect
serve``'s tabs, ``python -m faceinspect``). A worker of the fork server follows the fork server,
which follows its owner.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Callable, Generator, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing.context import BaseContext
from pathlib import Path
from typing import TypeVar

# imported once in the fork server: first what makes it die with its owner, then numpy, scipy
# and the engine (the study's imports), which its workers then start with
PRELOAD = ["faceinspect.engine.fork_server", "faceinspect.engine.study"]
PARENT_PID_VARIABLE = "FACEINSPECT_END_WITH_PARENT"  # the pid a process started with it dies with
PR_SET_PDEATHSIG = 1  # linux/prctl.h
_prepared = False
_fork_server_pid: int | None = None  # in the fork server and the workers it forks: the fork server
RETRIES = 2  # new pools a task gets after its worker died while running it
Task = TypeVar("Task")
Outcome = TypeVar("Outcome")


def interactive_threads() -> int:
    """Threads one run may use when someone waits for it alone (the inspector's variant switch,
    ``faceinspect run``): the machine's cores, up to four. A study or sweep worker uses one, as
    its pool already has a process per core."""
    return max(1, min(4, os.cpu_count() or 1))


def capped_workers(requested: int | None, tasks: int) -> tuple[int, str | None]:
    """Worker processes for ``tasks`` tasks: ``requested`` (default: all), at most one per core
    and per task, as more only compete for the same cores and memory; with a note when the
    request was cut."""
    cap = max(1, min(tasks, os.cpu_count() or 1))
    if requested is None or requested <= cap:
        return (cap if requested is None else requested), None
    return cap, (f"--workers {requested}: using {cap} (at most one per core, {os.cpu_count() or 1}, "
                 f"and per task, {tasks})")


def has_fork_server() -> bool:
    return os.name == "posix" and "forkserver" in multiprocessing.get_all_start_methods()


def prepare_processes() -> None:
    """Start the fork server and the resource tracker now, while ``sys.stderr`` is still the
    process' own. Call once before a UI replaces stderr or starts threads; idempotent."""
    global _prepared
    if _prepared or not has_fork_server():
        return
    from multiprocessing import forkserver, resource_tracker

    try:
        sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        return  # no usable stderr even now: leave the decision to process_context
    forkserver.set_forkserver_preload(PRELOAD)
    resource_tracker.ensure_running()  # before the variable is set: the tracker ends by itself (below)
    _start_fork_server()
    _prepared = True


def _start_fork_server() -> None:
    """The fork server, started if it is not running (first, or again after it died), told
    whose death to follow: it learns it from the environment it starts with (its command line
    is multiprocessing's), and nothing started later is told, as this process is not its parent."""
    from multiprocessing import forkserver

    children_end_with_this_process()
    try:
        forkserver.ensure_running()
    finally:
        del os.environ[PARENT_PID_VARIABLE]


def process_context(threaded: bool | None = None) -> BaseContext:
    """The multiprocessing context for a pool started now. ``threaded`` defaults to whether
    this process runs more than one thread at this moment."""
    if os.name != "posix":
        return multiprocessing.get_context("spawn")
    threaded = threading.active_count() > 1 if threaded is None else threaded
    # Blender's task threads are not Python's: a process that has loaded bpy is threaded too
    threaded = threaded or "bpy" in sys.modules
    if not threaded:
        return multiprocessing.get_context("fork")
    if not has_fork_server():
        return multiprocessing.get_context("spawn")
    prepare_processes()  # a no-op when done already; the fork server must start with PRELOAD
    if not _prepared:
        # forkserver and spawn would both fail on the missing descriptor, and forking a
        # threaded program can deadlock the child: a bug of the caller, said plainly
        raise RuntimeError("worker processes were not prepared before stderr was replaced "
                           "(call faceinspect.engine.processes.prepare_processes() first)")
    _start_fork_server()  # else multiprocessing would start one again itself, not told its owner
    return multiprocessing.get_context("forkserver")


def worker_pool(workers: int, context: BaseContext | None = None,
                initializer: Callable[..., object] | None = None, initargs: tuple = ()) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes (the start method of ``context``, by default
    :func:`process_context`'s) each of which first runs :func:`start_pool_worker`, so that it
    dies with its parent, then ``initializer(*initargs)``."""
    context = process_context() if context is None else context
    # a fork server's worker is the fork server's child, not ours: it learns the fork server's pid from it
    parent = None if context.get_start_method() == "forkserver" else os.getpid()
    return ProcessPoolExecutor(workers, mp_context=context, initializer=_start_worker,
                               initargs=(parent, initializer, initargs))


def _start_worker(parent: int | None, initializer: Callable[..., object] | None, initargs: tuple) -> None:
    start_pool_worker(parent)
    if initializer is not None:
        initializer(*initargs)


class WorkerDied(Exception):
    """The process running a task ended without an answer (killed, out of memory, crashed)."""


def run_on_workers(
    function: Callable[[Task], Outcome], tasks: Sequence[Task], workers: int, context: BaseContext | None = None,
    initializer: Callable[..., object] | None = None, initargs: tuple = (), retries: int = RETRIES,
) -> Generator[tuple[int, Outcome | Exception], None, None]:
    """``(index, function(tasks[index]))`` as tasks finish, in any order, from a :func:`worker_pool`;
    ``(index, the exception)`` for one that raised. Closing the generator stops the pool (the
    tasks not started never are).

    A worker that dies (SIGKILL, the out-of-memory killer, a crash in native code) breaks a
    ``ProcessPoolExecutor`` and fails every task not yet finished. Those tasks are run again on
    a new pool; only the tasks the dead worker was running count a death (each worker marks the
    task it runs, :class:`RunningMarks`), and one whose worker died ``retries + 1`` times comes
    back as :class:`WorkerDied`, so a task that crashes its worker cannot stop the others."""
    context = process_context() if context is None else context  # once: every new pool starts the same way
    deaths: dict[int, int] = {}
    todo = list(range(len(tasks)))
    with RunningMarks() as marks:
        while todo:
            pool = worker_pool(workers, context, initializer, initargs)
            broken: list[int] = []
            pending: dict = {}
            try:
                try:
                    with ctrl_c_held():  # the submissions start the workers
                        for index in todo:
                            pending[pool.submit(_run_marked, function, index, tasks[index], marks.folder)] = index
                except BrokenProcessPool:  # a worker died before every task was handed over
                    submitted = set(pending.values())
                    broken.extend(index for index in todo if index not in submitted)  # never started: no death
                while pending:
                    done, _ = wait(pending, return_when=FIRST_COMPLETED)
                    for future in done:
                        index = pending.pop(future)
                        error = future.exception()
                        if isinstance(error, BrokenProcessPool):
                            broken.append(index)
                        else:
                            yield index, (error if isinstance(error, Exception) else future.result())
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
            killed = marks.take_dead()
            todo = []
            for index in broken:
                deaths[index] = deaths.get(index, 0) + (index in killed)
                if deaths[index] > retries:
                    yield index, WorkerDied(f"its worker process died {deaths[index]} times")
                else:
                    todo.append(index)


class RunningMarks:
    """A private folder where each pool worker marks the task it is running: ``<pid>`` holds
    the task's index while it runs. After a pool breaks, the marks of processes that died
    mid-task name the tasks that cost a worker; a worker the broken pool stopped itself
    (SIGTERM) removes its mark on the way out."""

    def __init__(self) -> None:
        import tempfile

        self.folder = tempfile.mkdtemp(prefix="faceinspect-running-")

    def __enter__(self) -> RunningMarks:
        return self

    def __exit__(self, *exc: object) -> None:
        import shutil

        shutil.rmtree(self.folder, ignore_errors=True)

    def take_dead(self) -> set[int]:
        """The indices of tasks whose worker died while running them; their marks are removed."""
        indices = set()
        for mark in Path(self.folder).iterdir():
            try:
                indices.add(int(mark.read_text(encoding="utf-8")))
                mark.unlink()
            except (OSError, ValueError):
                continue
        return indices


def _run_marked(function: Callable[[Task], Outcome], index: int, task: Task, marks: str) -> Outcome:
    """``function(task)`` with this process' mark set in ``marks`` while it runs."""
    mark = Path(marks) / str(os.getpid())
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
        signal.signal(signal.SIGTERM, _unmark_and_exit(mark))
    mark.write_text(str(index), encoding="utf-8")
    try:
        return function(task)
    finally:
        mark.unlink(missing_ok=True)


def _unmark_and_exit(mark: Path) -> Callable[[int, object], None]:
    def handler(signum: int, frame: object) -> None:
        mark.unlink(missing_ok=True)
        os._exit(128 + signum)

    return handler


def end_process(process: subprocess.Popen, timeout: float) -> None:
    """Ask ``process`` to end (SIGTERM), wait up to ``timeout`` seconds, then kill it."""
    if process.poll() is None:
        process.terminate()
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def end_with_parent(parent: int) -> bool:
    """Have the kernel kill this process the moment ``parent`` ends, however it ends (also by
    SIGKILL, when it can run no clean-up of its own): Linux' parent-death signal,
    ``prctl(PR_SET_PDEATHSIG, SIGKILL)``. A watchdog thread on the parent's pid or on stdin
    would poll, and would then have to bring down a process that may be busy or stuck; the
    kernel's signal needs nothing from this process. If ``parent`` has ended already, this
    process exits at once. False where there is no such call (not Linux)."""
    import ctypes

    if not sys.platform.startswith("linux"):
        return False
    # the process' own symbols, libc's among them: ctypes.util.find_library would run ldconfig
    # in a subprocess, forked from a worker that may hold hundreds of MB, at every pool start
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
        return False
    if os.getppid() != parent:  # it ended before the call: the signal will never come
        os._exit(1)
    return True


def end_with_starter() -> bool:
    """:func:`end_with_parent` of the process named in :data:`PARENT_PID_VARIABLE`, if this
    process was started with it (``faceinspect serve`` names itself for each tab's inspector,
    :func:`prepare_processes` for the fork server). The variable is removed: it names this
    process' parent, not that of the processes it starts."""
    value = os.environ.pop(PARENT_PID_VARIABLE, None)
    if not (value and value.isdigit()):
        return False
    return end_with_parent(int(value))


def children_end_with_this_process() -> None:
    """Every process this one starts from now on is told this process' pid (in
    :data:`PARENT_PID_VARIABLE`), and one that calls :func:`end_with_starter` first, as
    ``python -m faceinspect`` does, dies with it (``faceinspect serve``: each tab's inspector,
    started by textual-serve)."""
    os.environ[PARENT_PID_VARIABLE] = str(os.getpid())


def arm_fork_server() -> None:
    """In the fork server, at its start: die with its owner, and let the workers it forks
    know whose death to follow (theirs is the fork server's; the owner's pipes close only
    once every worker has gone too, so the fork server alone would wait for them)."""
    global _fork_server_pid
    _fork_server_pid = os.getpid()
    end_with_starter()


def start_pool_worker(parent: int | None = None) -> None:
    """What every pool worker does first: leave Ctrl+C to its parent (which stops the pool
    cleanly), and die with it, also when it is SIGKILLed (:func:`end_with_parent`): an orphaned
    worker would go on computing cells nobody collects; and keep its linear algebra to one
    thread (:func:`one_blas_thread`). ``parent``: the pool's owner, for a forked or spawned pool;
    None for a fork server's worker, whose parent is the fork server."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl+C held back since the fork is dropped
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # as it was held back (ctrl_c_held)
    if parent is None:
        parent = _fork_server_pid or os.getppid()
    end_with_parent(parent)
    one_blas_thread()


# what the OpenBLAS builds numpy and scipy ship call their thread count setter
BLAS_THREAD_SETTERS = ("openblas_set_num_threads64_", "openblas_set_num_threads", "scipy_openblas_set_num_threads",
                       "scipy_openblas_set_num_threads64_")


def one_blas_thread() -> int:
    """Limit every OpenBLAS this process has loaded to one thread; returns how many it limited.
    A pool has one worker per core already, and an engine that measures a run on several
    threads has a thread per core: BLAS threads on top would only take those cores, and
    OpenBLAS's idle threads spin while they wait (a cold study of 20 variants on two workers
    spent about 1 s more processor time with them). The libraries read
    ``OPENBLAS_NUM_THREADS`` only when they load, which in a forked worker was long before; so
    their own setter is called, found by name in the loaded libraries (Linux' map of them)."""
    import ctypes

    try:
        with open("/proc/self/maps", encoding="utf-8") as maps:
            libraries = {line.split()[-1] for line in maps if "openblas" in line.lower() and line.rstrip().endswith(".so")}
    except OSError:
        return 0  # not Linux: the libraries keep their own thread counts
    limited = 0
    for path in sorted(libraries):
        try:
            library = ctypes.CDLL(path)
        except OSError:
            continue
        for name in BLAS_THREAD_SETTERS:
            setter = getattr(library, name, None)
            if setter is not None:
                setter(1)
                limited += 1
                break
    return limited


@contextlib.contextmanager
def ctrl_c_held() -> Iterator[None]:
    """Ctrl+C (SIGINT) blocked, not lost, while pool workers are started: a forked worker
    inherits the block, so one that has not yet run :func:`start_pool_worker` (which ignores
    it) cannot die of a KeyboardInterrupt, a traceback each, from a Ctrl+C to the whole process
    group; this process gets its Ctrl+C as the block ends. Nothing is held where there is no
    signal mask."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)
