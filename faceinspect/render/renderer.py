"""Offscreen renderers per thread: one with 4x multisampling (snapshots), one without (the
inspector's pictures).

An EGL (or OSMesa) context belongs to the thread that made it current, so a renderer must be
created and used in one thread. Creating one costs far more than a small render, so each
thread keeps its own and resizes them; :class:`RenderThread` is a long-lived thread that owns
one, for callers (the inspector) whose own threads come and go."""

from __future__ import annotations

import atexit
import contextlib
import os
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from faceinspect.render.backend import RenderUnavailable, require_platform

_local = threading.local()
_adapting = threading.Lock()
_adapted = False


MULTISAMPLES = 4  # pyrender's own choice, kept for snapshots


def render_offscreen(scene, width: int, height: int, antialias: bool = True):
    """``(color, depth)`` of a pyrender scene, by this thread's renderer with (or without)
    4x multisampling: one of each is created on first use and resized to ``width`` x ``height``."""
    renderers = _local.__dict__.setdefault("renderers", {})
    renderer = renderers.get(antialias)
    if renderer is None:
        require_platform()
        import pyrender

        _adapt_pyrender()
        try:
            renderer = pyrender.OffscreenRenderer(width, height)
        except Exception as exc:  # the platform's libraries are missing or broken
            raise RenderUnavailable(f"cannot create an offscreen renderer ({type(exc).__name__}: {exc}); "
                                    "run 'faceinspect doctor'") from None
        if not renderers and threading.current_thread() is threading.main_thread():
            atexit.register(release_thread_renderer)  # free the contexts before the interpreter tears down
        renderers[antialias] = renderer
    renderer.viewport_width, renderer.viewport_height = width, height
    # the sample count of any framebuffer this render (re)creates: on first use, after a resize
    _local.samples = MULTISAMPLES if antialias else 0
    try:
        return renderer.render(scene)
    finally:
        _local.samples = None


def _adapt_pyrender() -> None:
    """Two changes to pyrender 0.1.45 (unmaintained), made once per process:

    - its framebuffer is allocated with a hard-coded 4 samples: that call goes through the
      sample count :func:`render_offscreen` set for this thread;
    - deleting an EGL renderer terminates the EGL display, which every renderer of the
      process shares (``EGL_DEFAULT_DISPLAY``), so closing one render thread broke the
      renderers of the others (``EGL_BAD_CONTEXT``): deleting now destroys only that
      renderer's own context."""
    global _adapted
    with _adapting:
        if _adapted:
            return
        import pyrender.renderer as module

        allocate = module.glRenderbufferStorageMultisample

        def allocate_with_samples(target, samples, internal_format, width, height):
            chosen = getattr(_local, "samples", None)
            return allocate(target, samples if chosen is None else chosen, internal_format, width, height)

        module.glRenderbufferStorageMultisample = allocate_with_samples
        if os.environ.get("PYOPENGL_PLATFORM") == "egl":
            from pyrender.platforms.egl import EGLPlatform

            def delete_own_context(platform) -> None:
                from OpenGL.EGL import eglDestroyContext

                if platform._egl_display is not None and platform._egl_context is not None:
                    eglDestroyContext(platform._egl_display, platform._egl_context)
                platform._egl_context = platform._egl_display = None

            EGLPlatform.delete_context = delete_own_context
        _adapted = True


def release_thread_renderer() -> None:
    """Free this thread's renderers (in this thread, where their contexts are current)."""
    renderers = _local.__dict__.get("renderers", {})
    for renderer in list(renderers.values()):
        with contextlib.suppress(Exception):
            renderer.delete()
    renderers.clear()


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
