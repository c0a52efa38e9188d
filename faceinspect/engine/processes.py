"""Where worker processes come from: the one place that decides the start method.

- A single-threaded program (the CLI's ``study``, ``bench``) forks: cheapest, and safe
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
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from multiprocessing.context import BaseContext

PRELOAD = ["faceinspect.engine.study"]  # numpy, scipy, trimesh and the engine, imported once in the server
_prepared = False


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
    resource_tracker.ensure_running()
    forkserver.ensure_running()
    _prepared = True


def stderr_is_real() -> bool:
    try:
        return sys.stderr.fileno() >= 0
    except (AttributeError, OSError, ValueError):
        return False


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
    if not (_prepared or stderr_is_real()):
        # forkserver and spawn would both fail on the missing descriptor, and forking a
        # threaded program can deadlock the child: a bug of the caller, said plainly
        raise RuntimeError("worker processes were not prepared before stderr was replaced "
                           "(call faceinspect.engine.processes.prepare_processes() first)")
    return multiprocessing.get_context("forkserver")


def end_process(process: subprocess.Popen, timeout: float) -> None:
    """Ask ``process`` to end (SIGTERM), wait up to ``timeout`` seconds, then kill it."""
    if process.poll() is None:
        process.terminate()
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


PARENT_PID_VARIABLE = "FACEINSPECT_END_WITH_PARENT"  # set by 'faceinspect serve' for each tab's inspector
PR_SET_PDEATHSIG = 1  # linux/prctl.h


def end_with_parent(parent: int) -> bool:
    """Have the kernel kill this process the moment ``parent`` ends, however it ends (also by
    SIGKILL, when it can run no clean-up of its own): Linux' parent-death signal,
    ``prctl(PR_SET_PDEATHSIG, SIGKILL)``. A watchdog thread on the parent's pid or on stdin
    would poll, and would then have to bring down a process that may be busy or stuck; the
    kernel's signal needs nothing from this process. The fork server
    and its workers follow by themselves: they end when the pipes from this process close.
    False where there is no such call (not Linux)."""
    import ctypes
    import ctypes.util
    import signal

    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
        return False
    if os.getppid() != parent:  # it ended before the call: the signal will never come
        os._exit(1)
    return True


def end_with_server() -> None:
    """:func:`end_with_parent` of the server named in the environment, if any (see ``serve``).
    The variable is removed: it names this process' parent, not that of its own children."""
    value = os.environ.pop(PARENT_PID_VARIABLE, None)
    if value and value.isdigit():
        end_with_parent(int(value))


def start_pool_worker(parent: int | None = None) -> None:
    """What every pool worker does first: leave Ctrl+C to its parent (which stops the pool
    cleanly), and die with it, also when it is SIGKILLed (:func:`end_with_parent`): an orphaned
    worker would go on computing cells nobody collects. ``parent``: the pool's owner, for a
    forked pool; None for a fork server's worker, whose parent (the fork server) ends itself
    when its owner's pipes close."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl+C held back since the fork is dropped
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # as it was held back (ctrl_c_held)
    end_with_parent(os.getppid() if parent is None else parent)


@contextlib.contextmanager
def ctrl_c_held() -> Iterator[None]:
    """Ctrl+C (SIGINT) blocked, not lost, while pool workers are started: a worker inherits the
    block, so one that has not yet run :func:`start_pool_worker` (which ignores it) cannot die
    of a KeyboardInterrupt, a traceback each, from a Ctrl+C to the whole process group; this
    process gets its Ctrl+C as the block ends. Nothing is held where there is no signal mask."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)
