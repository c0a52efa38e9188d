"""Messages posted from worker threads back to the app."""

from __future__ import annotations

from pathlib import Path

from textual.message import Message

from faceinspect.engine.run import RunResult
from faceinspect.engine.scene import Scene
from faceinspect.engine.study import StudyRow
from faceinspect.engine.variant import Variant


class SceneLoaded(Message):
    """``variant``: the one the worker runs next on it; ``request``: the run request it answers."""

    def __init__(self, scene: Scene, variant: Variant, request: int) -> None:
        self.scene, self.variant, self.request = scene, variant, request
        super().__init__()


class RunProgress(Message):
    def __init__(self, fraction: float, text: str) -> None:
        self.fraction, self.text = fraction, text
        super().__init__()


class RunFinished(Message):
    """``request``: the run request it answers (a newer one makes it stale)."""

    def __init__(self, result: RunResult, cached: bool, request: int) -> None:
        self.result, self.cached, self.request = result, cached, request
        super().__init__()


class WorkFailed(Message):
    def __init__(self, what: str, error: str) -> None:
        self.what, self.error = what, error
        super().__init__()


# What a study ran on: the profile and the landmarks file its mask was generated on (None: the
# profile's own), so that rows of the same profile on a mask since replaced (m) are not taken.
SceneKey = tuple[str, Path | None]


class StudyProgress(Message):
    """``row``: the variant that has just finished; ``scene``: what the study ran on."""

    def __init__(self, done: int, total: int, letter: str, row: StudyRow | None, scene: SceneKey) -> None:
        self.done, self.total, self.letter, self.row, self.scene = done, total, letter, row, scene
        super().__init__()


class StudyFinished(Message):
    def __init__(self, rows: list, seconds: float, scene: SceneKey) -> None:
        self.rows, self.seconds, self.scene = rows, seconds, scene
        super().__init__()


class FileWritten(Message):
    """Files written for the user; ``download_prefix`` starts the names a browser saves them
    under when their own names do not say which variant they are (``dataMetrics.txt``)."""

    def __init__(self, what: str, paths: list, download_prefix: str | None = None) -> None:
        self.what, self.paths, self.download_prefix = what, paths, download_prefix
        super().__init__()

    def download_name(self, path) -> str:
        return path.name if self.download_prefix is None else f"{self.download_prefix}-{path.name}"
