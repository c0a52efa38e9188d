"""Face images for an interactive viewer: rendered on one long-lived render thread (one
renderer, renders never overlap), cached per (variant, frame, mode), requested ahead during
playback, and skipped when nobody wants them any more by the time their turn comes."""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Iterable
from concurrent.futures import Future
from dataclasses import dataclass

import numpy as np

from faceinspect.engine.run import Engine
from faceinspect.engine.variant import Variant
from faceinspect.render.renderer import RenderThread
from faceinspect.render.snapshot import heat_range_of, render_panel

FACE_SIZE = (320, 320)  # pixels of a Face view image (the terminal scales it to its cells)


@dataclass(frozen=True)
class FaceMode:
    view: str = "front"
    heatmap: bool = False
    overlay: bool = False
    size: tuple[int, int] = FACE_SIZE


@dataclass(frozen=True)
class FacePicture:
    image: np.ndarray  # (h, w, 3) uint8
    heat_range: tuple[float, float] | None
    seconds: float  # render time


FaceKey = tuple  # (engine id, variant key or "truth", frame, mode)


def face_key(engine: Engine, variant: Variant | None, frame: int, mode: FaceMode) -> FaceKey:
    return (id(engine), "truth" if variant is None else variant.key, frame, mode)


def render_face(engine: Engine, variant: Variant | None, frame: int, mode: FaceMode) -> FacePicture:
    """One face image, in the calling thread (with that thread's renderer)."""
    start = time.perf_counter()
    heat = heat_range_of(engine, [variant], frame) if mode.heatmap else None
    # no multisampling: the terminal scales the picture to its cells, where it would not show
    image = render_panel(engine, variant, frame, mode.size, mode.view, heat, mode.overlay, antialias=False)
    return FacePicture(image, heat, time.perf_counter() - start)


class FaceImages:
    """Cache and render queue of face images. ``request`` answers from the cache at once or
    queues a render whose result reaches ``done(key, picture_or_error)`` on the render thread;
    a key is rendered once however often it is asked for, and every caller's ``done`` hears of it."""

    def __init__(self, capacity: int = 600) -> None:
        self.capacity = capacity
        self.thread = RenderThread()
        self._cache: OrderedDict[FaceKey, FacePicture] = OrderedDict()
        # renders queued or under way: a later request of the same key (the frame playback
        # rendered ahead, then paused on) waits on the same render rather than on none
        self._pending: dict[FaceKey, Future] = {}
        self._wanted: set[FaceKey] = set()
        self._lock = threading.Lock()

    def cached(self, key: FaceKey) -> FacePicture | None:
        with self._lock:
            picture = self._cache.get(key)
            if picture is not None:
                self._cache.move_to_end(key)
            return picture

    def want(self, keys: Iterable[FaceKey]) -> None:
        """Only these keys are still worth rendering; queued renders of others are skipped."""
        with self._lock:
            self._wanted = set(keys)

    def request(self, engine: Engine, variant: Variant | None, frame: int, mode: FaceMode,
                done: Callable[[FaceKey, FacePicture | BaseException], None] | None = None) -> FacePicture | None:
        key = face_key(engine, variant, frame, mode)
        with self._lock:
            picture = self._cache.get(key)
            if picture is not None:
                self._cache.move_to_end(key)
                return picture
            self._wanted.add(key)
            future = self._pending.get(key)
            if future is None:  # submitted under the lock: a request sees a render or a picture
                future = self._pending[key] = self.thread.submit(self._render, key, engine, variant, frame, mode)
        if done is not None:
            future.add_done_callback(lambda f: self._deliver(f, key, done))
        return None

    def _deliver(self, future: Future, key: FaceKey, done) -> None:
        if future.cancelled():
            return
        error = future.exception()
        picture = future.result() if error is None else None
        if error is not None:
            done(key, error)
        elif picture is not None:
            done(key, picture)

    def _render(self, key, engine, variant, frame, mode) -> FacePicture | None:
        with self._lock:
            if key not in self._wanted:
                del self._pending[key]
                return None  # the user has moved on
        picture = None
        try:
            picture = render_face(engine, variant, frame, mode)
        finally:  # a failed render is tried again when asked again
            with self._lock:
                del self._pending[key]
                if picture is not None:
                    self._cache[key] = picture
                    while len(self._cache) > self.capacity:
                        self._cache.popitem(last=False)
        return picture

    def submit(self, job: Callable, *args, **kwargs) -> Future:
        """Run any other render job (a snapshot) on the same thread, after the queued ones."""
        return self.thread.submit(job, *args, **kwargs)

    def clear(self) -> None:
        with self._lock:
            self._cache.clear()
            self._wanted.clear()

    def close(self) -> None:
        self.thread.close()
