"""For ``faceinspect bench``: how fast the inspector answers a keystroke whose answer is cached: a frame step in the
Frames view and in the Face view (images already rendered), measured headless through
Textual's pilot from the key press until the app is idle again (its screen refreshed)."""

from __future__ import annotations

import asyncio
import statistics
import time

TARGET_MS = 100.0


async def _measure(steps: int) -> dict:
    from faceinspect.engine.session import Session
    from faceinspect.tui.app import FaceInspectApp
    from faceinspect.tui.widgets.face import FaceView

    session = Session()
    session.load()
    app = FaceInspectApp(session=session)
    out: dict = {"steps": steps, "target_ms": TARGET_MS}
    async with app.run_test(size=(100, 32)) as pilot:
        while app.result is None:
            await pilot.pause(0.05)
        app.query_one("#lips").focus()
        for view, key in (("frames", "1"), ("face", "4")):
            await pilot.press(key)
            if view == "face":  # render the frames once, then come back to frame 0
                face = app.query_one(FaceView)
                for _ in range(steps):
                    await pilot.press("right")
                    while any(k is None or k[2] != app.frame for k in face.showing()):
                        await pilot.pause(0.02)
                await pilot.press("home")
            await pilot.pause(0.3)
            seconds = []
            for _ in range(steps):
                start = time.perf_counter()
                await pilot.press("right")  # returns when the app has handled the key and is idle
                seconds.append(time.perf_counter() - start)
            out[f"{view}_step_ms"] = statistics.median(seconds) * 1000
            out[f"{view}_step_max_ms"] = max(seconds) * 1000
    return out


def keystroke_ms(steps: int = 20) -> dict:
    """Median and worst milliseconds per cached frame step, Frames and Face views."""
    return asyncio.run(_measure(steps))
