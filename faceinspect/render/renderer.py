"""One offscreen renderer per thread.

An EGL (or OSMesa) context belongs to the thread that made it current, so a renderer must be
created and used in one thread. Creating one costs far more than a small render, so each
thread keeps its own and resizes it; :class:`RenderThread` is a long-lived thread that owns
one, for callers (the inspector) whose own threads come and go."""

from __future__ import annotations

import atexit
import contextlib
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from faceinspect.render.backend import RenderUnavailable, require_platform

_local = threading.local()


def thread_renderer(width: int, height: int):
    """This thread's ``pyrender.OffscreenRenderer``, created on first use, resized to
    ``width`` x ``height``."""
    renderer = getattr(_local, "renderer", None)
    if renderer is None:
        require_platform()
        import pyrender

        try:
            renderer = pyrender.OffscreenRenderer(width, height)
        except Exception as exc:  # the platform's libraries are missing or broken
            raise RenderUnavailable(f"cannot create an offscreen renderer ({type(exc).__name__}: {exc}); "
                                    "run 'faceinspect doctor'") from None
        _local.renderer = renderer
        if threading.current_thread() is threading.main_thread():
            atexit.register(release_thread_renderer)  # free the context before the interpreter tears down
    renderer.viewport_width, renderer.viewport_height = width, height
    return renderer


def release_thread_renderer() -> None:
    """Free this thread's renderer (in this thread, where its context is current)."""
    renderer = getattr(_local, "renderer", None)
    if renderer is not None:
        _local.renderer = None
        with contextlib.suppress(Exception):
            renderer.delete()


class RenderThread:
    """A single long-lived thread that renders jobs one at a time with its own renderer:
    renders never overlap (one context, one job) and the renderer is made once."""

    def __init__(self) -> None:
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="faceinspect-render")

    def submit(self, job: Callable[..., Any], *args: Any, **kwargs: Any) -> Future:
        return self._pool.submit(job, *args, **kwargs)

    def close(self) -> None:
        """Free the renderer in its own thread, then stop the thread."""
        with contextlib.suppress(Exception):
            self._pool.submit(release_thread_renderer).result(timeout=10)
        self._pool.shutdown(wait=False, cancel_futures=True)
