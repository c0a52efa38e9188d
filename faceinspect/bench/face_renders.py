"""For ``faceinspect bench``: per-frame render time of the Face view's images (320x320): plain, heat map and control-mesh
overlay, each on the render thread the inspector uses (one renderer, created once and
excluded from the timing, as the inspector pays it once per session)."""

from __future__ import annotations

import statistics

from faceinspect.engine.run import Engine
from faceinspect.engine.variant import Variant
from faceinspect.render.faces import FACE_SIZE, FaceMode, render_face
from faceinspect.render.renderer import RenderThread

TARGET_MS = 50.0


def face_render_ms(engine: Engine, variant: Variant, frames: list[int]) -> dict:
    """Median milliseconds per frame of each Face view mode at :data:`FACE_SIZE`."""
    thread = RenderThread()
    modes = {"plain": FaceMode(), "heatmap": FaceMode(heatmap=True), "overlay": FaceMode(overlay=True)}
    try:
        thread.submit(render_face, engine, variant, frames[0], modes["plain"]).result()  # make the renderer
        out: dict = {"size": f"{FACE_SIZE[0]}x{FACE_SIZE[1]}", "frames": len(frames), "target_ms": TARGET_MS}
        for name, mode in modes.items():
            seconds = [thread.submit(render_face, engine, variant, f, mode).result().seconds for f in frames]
            out[f"{name}_ms"] = statistics.median(seconds) * 1000
        return out
    finally:
        thread.close()
