"""What the TUI tests share: waiting on the app, the notifications it showed (through its public
``notify``, not Textual's private list), and sessions over one loaded default scene (the
``default_app`` fixtures in conftest.py)."""

from __future__ import annotations

from collections.abc import Callable

from faceinspect import paths
from faceinspect.engine.session import Session
from faceinspect.io.setup import read_setup
from faceinspect.tui.app import FaceInspectApp


async def until(pilot, condition: Callable[[], object], timeout: float = 60.0) -> None:
    for _ in range(int(timeout / 0.05)):
        if condition():
            return
        await pilot.pause(0.05)
    workers = [f"{w.name}: {w.state.name}{f' ({w.error!r})' if w.error else ''}" for w in pilot.app.workers]
    raise AssertionError(f"timed out waiting for the app; its workers: {workers or 'none'}")


async def run_algorithm(pilot, algorithm: str):
    """Pick ``algorithm`` in the pickers and wait for its result (the one shown before it ran
    is returned first)."""
    app = pilot.app
    await until(pilot, lambda: app.result is not None)
    first = app.result
    app.query_one("#algorithm").value = algorithm
    await until(pilot, lambda: app.result is not first and app.result is not None)
    return first, app.result


def recorded(app: FaceInspectApp) -> list[str]:
    """The messages of every notification ``app`` shows from now on (widgets notify through it)."""
    messages: list[str] = []
    notify = app.notify

    def recording(message: str, *args, **kwargs) -> None:
        messages.append(str(message))
        notify(message, *args, **kwargs)

    app.notify = recording  # type: ignore[method-assign]
    return messages


def shared_session(scene, engine) -> Session:
    """A fresh session (no results, nothing pinned) over the default scene loaded once per test run."""
    return Session(paths.DEFAULT_SETUP, setup=read_setup(paths.DEFAULT_SETUP, lenient=True), scene=scene, engine=engine)

