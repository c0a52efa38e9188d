"""The Face view's render queue (``FaceImages``) on its own, with renders replaced by a stand-in
and the render thread held busy by a gate, so that the order of requests and renders is the
test's, not the machine's."""

import threading
from typing import Any, cast

import numpy as np
import pytest

from faceinspect.engine.run import Engine
from faceinspect.render import faces
from faceinspect.render.faces import FaceImages, FaceMode, FacePicture, face_key

MODE = FaceMode()
ENGINE = cast(Engine, object())  # a key holds only the engine's identity


@pytest.fixture
def rendered(monkeypatch) -> list[int]:
    """The frames rendered, in order (each a blank picture)."""
    frames: list[int] = []

    def render(engine: Any, variant: Any, frame: int, mode: FaceMode) -> FacePicture:
        frames.append(frame)
        return FacePicture(np.zeros((2, 2, 3), np.uint8), None, 0.0)

    monkeypatch.setattr(faces, "render_face", render)
    return frames


@pytest.fixture
def images():
    images = FaceImages()
    yield images
    images.close()


def drained(images: FaceImages) -> None:
    """Every render queued so far has run and told its callers (callbacks run on the render thread)."""
    images.submit(lambda: None).result(timeout=30)


def test_a_frame_queued_ahead_reaches_whoever_asks_for_it_before_it_renders(images, rendered):
    gate = threading.Event()
    images.submit(gate.wait, 30)  # the render thread is busy: what follows waits in its queue
    try:
        key = face_key(ENGINE, None, 5, MODE)
        images.want([key])
        assert images.request(ENGINE, None, 5, MODE) is None  # rendered ahead during playback: no callback
        delivered: list[tuple] = []
        # playback paused on that frame: the view asks for it, with a callback this time
        assert images.request(ENGINE, None, 5, MODE, lambda k, p: delivered.append((k, p))) is None
    finally:
        gate.set()
    drained(images)
    assert rendered == [5]  # rendered once
    assert [k for k, _ in delivered] == [key] and isinstance(delivered[0][1], FacePicture)
    assert images.cached(key) is delivered[0][1]


def test_every_caller_of_one_queued_frame_is_told_and_a_frame_not_wanted_is_skipped(images, rendered):
    gate = threading.Event()
    images.submit(gate.wait, 30)
    try:
        told: list[str] = []
        images.request(ENGINE, None, 1, MODE, lambda k, p: told.append("first"))
        images.request(ENGINE, None, 1, MODE, lambda k, p: told.append("second"))
        images.request(ENGINE, None, 2, MODE, lambda k, p: told.append("moved on"))
        images.want([face_key(ENGINE, None, 1, MODE)])  # the user left frame 2 before its turn
    finally:
        gate.set()
    drained(images)
    assert rendered == [1] and sorted(told) == ["first", "second"]
    again: list[str] = []
    images.request(ENGINE, None, 2, MODE, lambda k, p: again.append("back"))  # skipped, so asked anew
    drained(images)
    assert rendered == [1, 2] and again == ["back"]


def test_a_failed_render_is_reported_and_tried_again_when_asked_again(images, monkeypatch):
    attempts: list[int] = []

    def render(engine: Any, variant: Any, frame: int, mode: FaceMode) -> FacePicture:
        attempts.append(frame)
        if len(attempts) == 1:
            raise RuntimeError("no context")
        return FacePicture(np.zeros((2, 2, 3), np.uint8), None, 0.0)

    monkeypatch.setattr(faces, "render_face", render)
    outcomes: list[object] = []
    images.request(ENGINE, None, 3, MODE, lambda k, p: outcomes.append(p))
    drained(images)
    assert isinstance(outcomes[0], RuntimeError)
    images.request(ENGINE, None, 3, MODE, lambda k, p: outcomes.append(p))
    drained(images)
    assert attempts == [3, 3] and isinstance(outcomes[1], FacePicture)
