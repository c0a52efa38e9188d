"""The faceinspect app: pick a variant, run it in a worker, browse frames, syllables and the
comparison of everything run in the session; export and snapshot (docs/inspector.md)."""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator
from itertools import takewhile
from pathlib import Path
from typing import ClassVar

from textual import on, work
from textual.app import App, ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical
from textual.driver import Driver
from textual.drivers.web_driver import WebDriver
from textual.notifications import SeverityLevel
from textual.timer import Timer
from textual.widget import Widget
from textual.widgets import Footer, Header, ProgressBar, TabbedContent, TabPane
from textual.worker import Worker, WorkerState, get_current_worker

from faceinspect import paths
from faceinspect.engine.run import Cancelled, Engine, RunResult
from faceinspect.engine.scene import Scene
from faceinspect.engine.session import Session
from faceinspect.engine.variant import Variant
from faceinspect.errors import FaceinspectError
from faceinspect.tui.messages import (
    FileWritten,
    RunFinished,
    RunProgress,
    SceneKey,
    SceneLoaded,
    StudyFinished,
    StudyProgress,
    WorkFailed,
)
from faceinspect.tui.views import COMPARE, FACE, FRAMES, LANDMARKS, SYLLABLES, VIEWS
from faceinspect.tui.web_driver import SerialWebDriver
from faceinspect.tui.widgets.compare import CompareView
from faceinspect.tui.widgets.dialogs import ExportScreen, GotoScreen, HelpScreen
from faceinspect.tui.widgets.face import FacePanel, FaceView
from faceinspect.tui.widgets.frames import FramesView
from faceinspect.tui.widgets.landmarks import LandmarksView
from faceinspect.tui.widgets.pairdiff import PIN_NAMES, PairDiff
from faceinspect.tui.widgets.pickers import Pickers
from faceinspect.tui.widgets.status import StatusLine
from faceinspect.tui.widgets.syllables import SyllablesView

PLAY_INTERVAL = 0.08  # seconds between playback updates
FREEZE_EVERY = 1.0  # seconds between freezes of the heap's survivors (freeze_survivors)

# keys that share a line of the help
STEP = Binding.Group("previous / next frame")
ENDS = Binding.Group("first / last frame")
VIEW_KEYS = Binding.Group(" / ".join(view.title.lower() for view in VIEWS) + " view")
FACE_MODES = Binding.Group("face view: heat map / control mesh overlay / front, lips, three-quarter")


def settle_heap() -> None:
    """Collect all garbage, then exempt every surviving object from later collections.

    The inspector's heap holds a few hundred thousand long-lived objects (modules, the scene's
    tables, the widgets). While frames are stepped Python starts a full collection every second
    or two, and scanning them all took 110-230 ms: the slowest keystrokes. Frozen (``gc.freeze``),
    they are skipped. Done after a new result is on screen, when the user has just waited for a
    run; unfreezing first lets this collection reclaim whatever was frozen and has since become
    garbage (only reference cycles wait for it: everything else is freed when its last
    reference goes, frozen or not)."""
    gc.unfreeze()
    gc.collect()
    gc.freeze()


def freeze_survivors() -> None:
    """Every second: freeze what was made since, so that Python's own full collections only
    ever scan the objects of the last second (a few milliseconds) instead of the heap. It
    collects nothing itself: a collection every second, even while idle, once made an event of
    the app's go missing in the test suite, and what dies frozen waits for ``settle_heap``."""
    gc.freeze()


def message_of(exc: BaseException) -> str:
    return str(exc) if isinstance(exc, (FaceinspectError, ValueError, KeyError)) else f"{type(exc).__name__}: {exc}"


class ProfileLoadFailed(Exception):
    """Raised by the loading worker: the one worker-error handler then empties the views."""

    def __init__(self, profile: str | None, error: str) -> None:
        super().__init__(error)
        self.profile, self.error = profile, error


class FaceInspectApp(App[None]):
    TITLE = "faceinspect"
    CSS_PATH = "app.tcss"
    # The help screen is generated from these: the description is the footer's word; the help's line
    # is the group's description, else the tooltip.
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("ctrl+q", "quit", "quit", priority=True, tooltip="quit"),
        Binding("question_mark,f1", "help", "help", tooltip="this help"),
        Binding("space", "play", "play/pause", tooltip="play / pause"),
        Binding("left", "step(-1)", "prev", show=False, key_display="←", group=STEP),
        Binding("right", "step(1)", "next", show=False, key_display="→", group=STEP),
        Binding("home", "first", "first", show=False, key_display="Home", group=ENDS),
        Binding("end", "last", "last", show=False, key_display="End", group=ENDS),
        Binding("g", "goto", "go to frame", show=False, tooltip="go to a frame (in any view)"),
        Binding("escape", "focus_view", "back to the view", show=False,
                tooltip="leave a field, its applied value back (Enter or Tab applies it), for the view's keys"),
        Binding("e", "export", "export",
                tooltip="export the current variant (dataMetrics.txt, resultados.txt, syllables.csv, segments.csv)"),
        Binding("n", "snapshot", "snapshot", tooltip="snapshot of the current frame (PNG)"),
        Binding("p", "pin", "pin", tooltip="pin / unpin the variant for comparison"),
        Binding("S", "study", "study", tooltip="run the study (setups/study.txt) in the background"),
        *[Binding(view.key, f"tab('{view.id}')", view.id, show=False, tooltip=view.help, group=VIEW_KEYS) for view in VIEWS],
        Binding("h", "face('heatmap')", "heat map", show=False, group=FACE_MODES),
        Binding("c", "face('overlay')", "control mesh", show=False, group=FACE_MODES),
        Binding("v", "face('view')", "face view", show=False, group=FACE_MODES),
    ]

    def get_driver_class(self) -> type[Driver]:
        driver = super().get_driver_class()
        # served by textual-serve: the stock web driver can interleave a download with the screen
        return SerialWebDriver if driver is WebDriver else driver

    def __init__(self, setup: Path | None = None, profile: str | None = None, control: Path | None = None,
                 session: Session | None = None, sweep: Path | None = None):
        """``session``: one already loaded (its scene is used as is; tests share one); ``sweep``:
        a sweep's folder, whose cells Compare shows."""
        super().__init__()
        self.sweep = sweep
        self.session = session or Session(Path(setup) if setup else paths.DEFAULT_SETUP)
        self._preloaded = session is not None and session.scene is not None
        self.start_profile = profile
        self.control = control
        self.result: RunResult | None = None
        # The scene the app was told of (SceneLoaded): the one its views and keys act on. A
        # worker sets the session's scene before that message arrives, mid-load.
        self.shown_scene: Scene | None = None
        self._request = 0  # the latest run request: a scene or result of an older one is stale
        # The variant whose run becomes the current result, while no result is current (a new
        # profile or mask: the previous numbers describe another head or mask and are not exported).
        self._awaited: Variant | None = None
        self._queued_export: tuple[int, str] | None = None  # (request, folder): exported when that run finishes
        self.frame = 0
        self.playing: Timer | None = None
        self.play_step = 1
        self._filled_view: str | None = None  # a view given its frame just before it was shown
        self.profiles: list[str] = []
        self.setup_error: str | None = None
        self._snapshot_paths: set[Path] = set()  # queued snapshots are not on disk yet
        # the status bar's widgets, held: a worker's message may still arrive while the app closes
        self.status = StatusLine("starting…", id="status")
        self.progress = ProgressBar(total=1.0, show_eta=False, show_percentage=False, id="progress")
        # the scene the Compare view's study rows are of: its profile and the landmarks file
        # its mask was generated on (after m, the same profile's numbers on another mask)
        self._study_scene: SceneKey | None = None
        try:
            setup_file = self.session.read()
            self.profiles = setup_file.names() + list(setup_file.broken)  # a broken one shows its error when picked
        except FaceinspectError as exc:
            self.setup_error = str(exc)

    @property
    def scene(self) -> Scene:
        """The loaded scene (only asked for while there is a result)."""
        scene = self.session.scene
        assert scene is not None
        return scene

    @property
    def engine(self) -> Engine:
        engine = self.session.engine
        assert engine is not None
        return engine

    # -- layout ---------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        yield Header(show_clock=False)
        with Horizontal(id="main"):
            yield Pickers(self.profiles, id="pickers")
            with Vertical(id="views"):
                with Horizontal(id="status-bar"):
                    yield self.status
                    yield self.progress
                with TabbedContent(id="tabs", initial=VIEWS[0].id):
                    for view in VIEWS:
                        with TabPane(view.title, id=view.id):
                            yield from self.view_widgets(view.id)
        yield Footer()

    def view_widgets(self, view: str) -> Iterator[Widget]:
        if view == FRAMES.id:
            yield FramesView(id="frames-view")
        elif view == SYLLABLES.id:
            yield SyllablesView(id="syllables-view")
        elif view == COMPARE.id:
            if self.sweep is not None:
                from faceinspect.tui.widgets.sweep_compare import SweepCompareView

                yield SweepCompareView(self.sweep, id="sweep-view")
            yield CompareView(id="compare-view")
            yield PairDiff(id="pair-diff")
        elif view == FACE.id:
            yield FaceView(id="face-view")
        elif view == LANDMARKS.id:
            yield LandmarksView(id="landmarks-view")

    def help_rows(self) -> list[tuple[str, str]]:
        """The help screen's lines, from the bindings: the keys of a group share a line; quit and
        help come last."""
        rows: dict[str, list[str]] = {}
        bindings = [b for b in self.BINDINGS if isinstance(b, Binding)]
        for binding in sorted(bindings, key=lambda b: b.action in ("quit", "help")):
            text = binding.group.description if binding.group else binding.tooltip or binding.description
            for key in binding.key.split(","):
                display = binding.key_display or self.get_key_display(Binding(key.strip(), binding.action))
                rows.setdefault(text, []).append(display)
        return [("/".join(keys), text) for text, keys in rows.items()]

    def on_mount(self) -> None:
        import asyncio
        import signal

        # SIGTERM (kill, systemd, textual-serve closing a session) quits cleanly, like ctrl+q;
        # not possible off the main thread or off POSIX.
        with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
            asyncio.get_running_loop().add_signal_handler(signal.SIGTERM, self.exit)
        self.set_interval(FREEZE_EVERY, freeze_survivors)
        for error in self.session.setup.broken.values() if self.session.setup else ():
            self.notify(f"{error} (the other profiles are usable)", title="setup", severity="error", timeout=15)
        if self.sweep is not None:
            self.query_one(CompareView).display = False  # the sweep's cells take the view
            self.action_tab("compare")
        if self.setup_error:
            self.notify(self.setup_error, title="setup", severity="error", timeout=15)
            self.status.say("no setup loaded")
            return
        if self.start_profile and self.start_profile in self.profiles:
            self.query_one(Pickers).show_profile(self.start_profile)
        self.load_profile(self.start_profile, self.next_request())

    def notify(self, message: str, *, title: str = "", severity: SeverityLevel = "information",
               timeout: float | None = None, markup: bool = False) -> None:
        """Textual's notify, with the message as plain text by default: the app's messages carry
        paths, file contents and install lines such as ``pip install 'faceinspect[blender]'``,
        whose brackets Rich would take for markup and drop."""
        super().notify(message, title=title, severity=severity, timeout=timeout, markup=markup)

    def on_unmount(self) -> None:
        gc.unfreeze()  # the process goes on without the inspector (tests, a caller of run_tui)

    def scene_key(self) -> SceneKey | None:
        """What a study's rows must have been run on to be the loaded scene's numbers."""
        scene = self.session.scene
        return None if scene is None else (scene.name, self.session.landmarks)

    # -- workers (their errors all go to on_worker_state_changed) --------------------------------
    def next_request(self) -> int:
        """A new run request (on the UI thread): the scenes and results of older ones are stale."""
        self._request += 1
        return self._request

    @work(thread=True, exclusive=True, group="run", exit_on_error=False)
    def load_profile(self, profile: str | None, request: int) -> None:
        self.post_message(RunProgress(0.0, f"loading profile {profile or '(default)'}…"))
        try:
            if self._preloaded:
                self._preloaded, scene = False, self.session.scene
            else:
                scene = self.session.load(profile, self.control)
            variant = self.session.profile_variant()
        except Exception as exc:  # shown by on_worker_state_changed; the app stays usable
            raise ProfileLoadFailed(profile, message_of(exc)) from exc
        assert scene is not None
        _ = scene.mouth_slit  # for the Landmarks view's checks, off the UI thread
        self.post_message(SceneLoaded(scene, variant, request))
        self._run(variant, request)

    @work(thread=True, exclusive=True, group="run", exit_on_error=False)
    def regenerate_mask(self, profile: str, landmarks: Path, variant: Variant, request: int) -> None:
        """The mask generated on the corrected landmarks, then ``variant`` run on it."""
        self.post_message(RunProgress(0.0, f"generating the mask on {landmarks.name}…"))
        try:
            scene = self.session.load(profile, self.control, landmarks=landmarks)
        except Exception as exc:
            raise ProfileLoadFailed(profile, message_of(exc)) from exc
        _ = scene.mouth_slit  # for the Landmarks view's checks, off the UI thread
        self.post_message(SceneLoaded(scene, variant, request))
        self._run(variant, request)

    @work(thread=True, exclusive=True, group="run", exit_on_error=False)
    def run_variant(self, values: dict, request: int) -> None:
        self._run(self.session.profile_variant(**values), request)

    def _run(self, variant: Variant, request: int) -> None:
        worker = get_current_worker()
        cached = self.session.cached(variant) is not None
        try:
            result = self.session.run(variant, progress=lambda f, m: self.report_progress(f, m),
                                      cancelled=lambda: worker.is_cancelled)
        except Cancelled:
            return
        if not worker.is_cancelled:
            self.post_message(RunFinished(result, cached, request))

    def report_progress(self, fraction: float, text: str) -> None:  # on a worker thread
        self.post_message(RunProgress(fraction, text))

    @work(thread=True, exclusive=True, group="study", exit_on_error=False)
    def run_study(self, on: SceneKey) -> None:
        """The study on the scene on show (``on``: its profile and, after m, its corrected landmarks)."""
        from faceinspect.engine.study import run_study, study_plan

        worker = get_current_worker()
        try:
            variants, left_out = study_plan()
            if left_out:
                self.call_from_thread(self.notify, "\n".join(left_out), severity="warning", timeout=10)
            rows, seconds = run_study(self.session.setup_path, on[0], self.control, variants,
                                      progress=lambda i, n, row: self.post_message(StudyProgress(i, n, row.letter, row, on)),
                                      cancelled=lambda: worker.is_cancelled,  # quitting ends the pool
                                      keep_results=True,  # a study row is a run: pinned and drawn as it is
                                      landmarks=on[1])
        except Cancelled:
            return
        self.post_message(StudyFinished(rows, seconds, on))

    @work(thread=True, group="export", exit_on_error=False)
    def export(self, result: RunResult, folder: str) -> None:
        from faceinspect.reports.exports import EXPORT_FILES, export_run

        written = export_run(result, Path(folder).expanduser(), self.scene.perceptual, self.session.agreement(result))
        # a browser saves every download in one folder: each file's name says which run it is
        self.post_message(FileWritten("export", [written / name for name in EXPORT_FILES],
                                      download_prefix=result.variant.file_name(result.scene_name)))

    def on_worker_state_changed(self, event: Worker.StateChanged) -> None:
        """The one place a failed worker is reported: the app stays usable."""
        if event.state != WorkerState.ERROR or event.worker.error is None:
            return
        error = event.worker.error
        if event.worker.group == "run":
            self.drop_awaited_run("its run failed")
        if isinstance(error, ProfileLoadFailed):
            self.profile_failed(error.profile, error.error)
        else:
            self.post_message(WorkFailed(event.worker.group, message_of(error)))

    def on_work_failed(self, message: WorkFailed) -> None:
        """Failures of workers and of the render thread's jobs (snapshots, face images)."""
        self.status.say(f"{message.what} failed")
        self.notify(message.error, title=message.what, severity="error", timeout=10)

    def snapshot(self, result: RunResult, frame: int) -> None:
        """Render the current frame to a PNG on the render thread (after any queued face image,
        never two at once), in the Face view's modes; in a browser the PNG is also downloaded."""
        try:
            from faceinspect.render.snapshot import render_frame, snapshot_path
        except ImportError:
            self.notify("snapshots need the render package (faceinspect[render]); "
                        "see 'faceinspect doctor'", title="snapshot", severity="warning")
            return
        engine, mode = self.engine, self.query_one(FaceView).mode
        path = snapshot_path(result, frame, reserved=self._snapshot_paths)
        self._snapshot_paths.add(path)

        def job() -> None:
            try:
                render_frame(engine, result.variant, frame, path, view=mode.view, heatmap=mode.heatmap,
                             overlay=mode.overlay)
            except Exception as exc:
                self.post_message(WorkFailed("snapshot", message_of(exc)))
                return
            self.post_message(FileWritten("snapshot", [path]))

        self.query_one(FaceView).images.submit(job)

    def on_file_written(self, message: FileWritten) -> None:
        """Tell the user; in a browser also hand the files over as downloads (they stay on
        the server too)."""
        self.notify(f"wrote {', '.join(str(p) for p in message.paths)}", title=message.what)
        if self.is_web:
            for path in message.paths:
                name = message.download_name(path)
                if path.suffix == ".png":
                    self.deliver_binary(path, save_filename=name, mime_type="image/png")
                else:
                    self.deliver_text(path, save_filename=name, mime_type="text/plain")

    # -- messages from workers ------------------------------------------------------------------
    def on_run_progress(self, message: RunProgress) -> None:
        self.status.say(message.text)
        self.progress.display = True
        self.progress.update(progress=message.fraction)

    def profile_failed(self, profile: str | None, error: str) -> None:
        """The previous profile's numbers must not stay on screen (nor be exported under the
        new profile's name): the session forgets its scene and the views are emptied."""
        self.session.forget_scene()
        self.result = self.shown_scene = None
        self.drop_awaited_run("the profile failed to load")
        if self.playing is not None:
            self.playing.stop()
            self.playing = None
        self.query_one(FramesView).clear()
        self.query_one(SyllablesView).clear()
        self.query_one(FaceView).clear()
        self.query_one(CompareView).forget_study()
        self.refresh_compare()
        self.sub_title = f"{profile or 'default profile'}: not loaded"
        self.progress.display = False
        self.status.say(f"profile {profile or '(default)'} failed: pick another")
        self.notify(error, title="profile", severity="error", timeout=15)

    def drop_awaited_run(self, why: str) -> None:
        """No run is awaited any more; an export that waited for it is dropped, and said so."""
        self._awaited = None
        if self._queued_export is not None:
            self._queued_export = None
            self.notify(f"the export waiting for the run was dropped: {why}; press e again", title="export",
                        severity="warning", timeout=10)

    async def on_scene_loaded(self, message: SceneLoaded) -> None:
        if message.request != self._request:
            return  # a newer request superseded the worker that loaded it
        scene = self.shown_scene = message.scene
        # the numbers on show describe the previous head or mask: until this scene's run
        # finishes nothing is current (an export waits for that run, rather than taking them)
        self.result, self._awaited = None, message.variant
        self.sub_title = (
            f"{scene.name}: {scene.head.n_vertices} head vertices, {len(scene.control.vertices)} control, {scene.n_frames} frames"
        )
        if self.scene_key() != self._study_scene:  # the study's rows are another profile's or mask's numbers
            self.query_one(CompareView).forget_study()
            self._study_scene = None
        pickers = self.query_one(Pickers)
        if scene.name in self.profiles:
            pickers.show_profile(scene.name)
        await pickers.show_variant(message.variant)  # the variant being run (after m, the one picked)
        for warning in scene.warnings:
            self.notify(warning, title="input", severity="warning", timeout=10)
        self.refresh_landmarks()  # correctable now, before the run finishes

    def on_syllables_view_tier_picked(self, message: SyllablesView.TierPicked) -> None:
        """Another TextGrid tier: the label tables of every cached run are recomputed, no re-run."""
        if self.session.scene is None or message.tier == self.session.scene.label_tier:
            return
        try:
            self.session.relabel(message.tier)
        except Exception as exc:
            self.notify(message_of(exc), title="labels", severity="error", timeout=10)
            return
        if self.result is not None:
            self.result = self.session.cached(self.result.variant) or self.result
        self.refresh_views()

    def on_run_finished(self, message: RunFinished) -> None:
        if message.request != self._request:
            return  # superseded: its worker was cancelled after it had posted this
        result = message.result
        self.result, self._awaited = result, None
        queued, self._queued_export = self._queued_export, None
        if queued is not None:
            request, folder = queued
            if request == message.request:
                self.export(result, folder)
            else:
                self.notify("the export waiting for the run was dropped: another variant was picked since; press e again",
                            title="export", severity="warning", timeout=10)
        self.frame = min(self.frame, result.n_frames - 1)
        self.progress.display = False  # its place goes to the status: the mean in sight
        mean, _ = result.mean_variance
        self.status.show_result(result.variant.label, mean, message.cached)  # times are in Compare
        self.refresh_views()
        if not message.cached:
            self.call_after_refresh(settle_heap)

    def on_study_progress(self, message: StudyProgress) -> None:
        """The count in the status line (in sight in every view) and in Compare, whose table
        gets each variant's row as it finishes."""
        self.status.show_study(message.done, message.total)
        row = message.row if message.row is None or self.adopt_study_runs([message.row], message.scene) else None
        self.query_one(CompareView).show_study_progress(message.done, message.total, row)
        self.refresh_compare()

    def adopt_study_runs(self, rows: list, on: SceneKey) -> bool:
        """The study's runs join the session's (one already run here stays as it is), so that a
        study row pins and shows in the Face view without running it again; False if they are
        of another profile or mask than the one loaded (it changed while the study ran)."""
        scene = self.session.scene
        if on != self.scene_key():
            return False
        self._study_scene = on
        for row in rows:
            run = row.result
            if run is None:  # adopted as it arrived
                continue
            if scene is None or run.scene_name != scene.name:
                return False
            if self.session.cached(run.variant) is None:
                self.session.add(run.relabelled(scene.labels))  # the tier on show, if another was picked
            row.result = None  # the session holds it
        return True

    def on_study_finished(self, message: StudyFinished) -> None:
        self.status.study_done()
        scene = self.session.scene
        if not self.adopt_study_runs(message.rows, message.scene) or scene is None:
            self.notify("the study ran on a profile or mask no longer loaded: its rows are dropped", title="study",
                        severity="warning")
            return
        self.query_one(CompareView).show_study(message.rows)
        self.notify(f"study: {len(message.rows)} variants in {message.seconds:.1f} s", title="study")
        self.refresh_compare()
        self.call_after_refresh(settle_heap)

    # -- views ----------------------------------------------------------------------------------
    def syllable_at(self, frame: int) -> str:
        assert self.result is not None
        t = self.result.times[frame]
        return next((label.text for label in self.scene.labels if label.start - 1e-9 <= t < label.end - 1e-9), "")

    def refresh_views(self) -> None:
        if self.result is None:
            return
        self.query_one(FramesView).show(self.result, self.frame, self.syllable_at(self.frame))
        report = self.session.agreement(self.result)
        scene = self.scene
        self.query_one(SyllablesView).show(self.result, scene.perceptual, report, scene.label_tiers, scene.label_tier)
        self.refresh_compare()
        self.refresh_face()
        self.refresh_landmarks()

    def refresh_frame(self, view: str | None = None) -> None:
        """The current frame in ``view`` (default: the visible one), if it shows frames; the
        Landmarks view, which shows no frame, if it is ``view``."""
        view = view or self.query_one(TabbedContent).active or FRAMES.id
        self.refresh_landmarks(view)
        if self.result is None:
            return
        if view == FRAMES.id:
            self.query_one(FramesView).show(self.result, self.frame, self.syllable_at(self.frame))
        self.refresh_face(view)

    def face_panels(self, result: RunResult) -> list[FacePanel]:
        """Two pinned variants side by side; else the current variant beside the ground truth."""
        pinned = self.pinned_results()
        if len(pinned) == 2:
            return [FacePanel(f"{name}: {r.variant.label}", r.variant, r) for name, r in zip(PIN_NAMES, pinned, strict=True)]
        panels = [FacePanel(result.variant.label, result.variant, result)]
        if self.scene.has_ground_truth:
            panels.append(FacePanel("ground truth", None, None))
        return panels

    def pinned_results(self) -> list[RunResult]:
        """Pinned runs in the order they were run (pin 1 first)."""
        return [r for k, r in self.session.results.items() if k in self.session.pinned]

    def refresh_face(self, view: str | None = None) -> None:
        """The Face view's numbers and pictures, if it is ``view`` (default: the visible one)."""
        if self.result is None or (view or self.query_one(TabbedContent).active) != FACE.id:
            return
        ahead = self.play_step if self.playing is not None else 0
        self.query_one(FaceView).show(self.engine, self.face_panels(self.result), self.frame, ahead)

    @on(TabbedContent.TabActivated)
    def tab_activated(self, event: TabbedContent.TabActivated) -> None:
        filled, self._filled_view = self._filled_view, None
        if filled != self.query_one(TabbedContent).active:  # shown by a click on its tab
            self.refresh_frame()
        self.action_focus_view()

    def refresh_landmarks(self, view: str | None = None) -> None:
        """The Landmarks view, if it is ``view`` (default: the visible one)."""
        scene = self.shown_scene
        if scene is None or (view or self.query_one(TabbedContent).active) != LANDMARKS.id:
            return
        from faceinspect.engine.masks import landmarks_file_for

        self.query_one(LandmarksView).show(scene, landmarks_file_for(scene.profile, self.session.setup_path),
                                           self.query_one(FaceView).images.submit)

    def on_landmarks_view_regenerate(self, message: LandmarksView.Regenerate) -> None:
        """From now on the found mask's numbers are not current: an export waits for the new
        mask's run (the worker's SceneLoaded could come after the next key)."""
        scene = self.shown_scene
        if scene is None:
            return
        variant = self.result.variant if self.result is not None else self._awaited or self.session.profile_variant()
        request = self.next_request()
        self.result, self._awaited = None, variant
        self.regenerate_mask(scene.name, message.path, variant, request)

    def action_focus_view(self) -> None:
        """The visible view takes the keys: the view itself if it takes them (Landmarks: its
        arrows move the landmark), else its table, so that ↑/↓ move its cursor at once; a view
        with neither (Face) leaves them to the app. Esc comes here from any field."""
        pane = self.query_one(TabbedContent).active_pane
        if pane is None or self.screen is not pane.screen:
            return
        views = [w for w in pane.children if w.focusable]
        tables = [t for t in pane.query("TextTable, DataTable")
                  if t.focusable and all(node.display for node in takewhile(lambda n: n is not pane, t.ancestors_with_self))]
        self.screen.set_focus((views + tables)[0] if views or tables else None)

    def refresh_compare(self) -> None:
        self.query_one(CompareView).show(self.session.results, self.session.pinned, self.session.scene)
        self.query_one(PairDiff).show(self.pinned_results())

    # -- events of the views --------------------------------------------------------------------
    def on_pickers_profile_picked(self, message: Pickers.ProfilePicked) -> None:
        self.load_profile(message.profile, self.next_request())

    def on_pickers_variant_picked(self, message: Pickers.VariantPicked) -> None:
        if self.session.scene is not None:
            if self.result is None:
                self._awaited = None  # another variant than the one awaited: its name is known only in the worker
            self.run_variant(message.values, self.next_request())

    def on_compare_view_pin_toggled(self, message: CompareView.PinToggled) -> None:
        self.toggle_pin(message.variant)

    def on_frames_view_frame_picked(self, message: FramesView.FramePicked) -> None:
        self.frame = message.frame
        self.refresh_frame()

    # -- actions --------------------------------------------------------------------------------
    def action_step(self, delta: int) -> None:
        if self.result is not None:
            self.frame = (self.frame + delta) % self.result.n_frames
            self.refresh_frame()

    def action_first(self) -> None:
        if self.result is not None:
            self.frame = 0
            self.refresh_frame()

    def action_last(self) -> None:
        if self.result is not None:
            self.frame = self.result.n_frames - 1
            self.refresh_frame()

    def action_goto(self) -> None:
        """Ask for a frame in a prompt over the view, which stays."""
        if self.result is None:
            return

        def chosen(frame: int | None) -> None:
            if frame is not None and self.result is not None:
                self.frame = frame
                self.refresh_frame()

        self.push_screen(GotoScreen(self.result.n_frames, self.frame), chosen)

    def action_play(self) -> None:
        if self.result is None:
            return
        if self.playing is not None:
            self.playing.stop()
            self.playing = None
            self.refresh_frame()  # the Face view drops the frames it rendered ahead and says it stopped
            return
        fps = self.scene.animation.fps or 25.0
        step = self.play_step = max(1, round(fps * PLAY_INTERVAL))
        self.playing = self.set_interval(PLAY_INTERVAL, lambda: self.action_step(step))

    def action_tab(self, name: str) -> None:
        tabs = self.query_one(TabbedContent)
        if tabs.active != name:
            # the view's frame before its pane appears, so that its pane is laid out once
            self.refresh_frame(name)
            self._filled_view = name
        tabs.active = name
        self.action_focus_view()  # now, not when TabActivated arrives: the next key is the view's

    def action_face(self, what: str) -> None:
        self.query_one(FaceView).toggle(what)
        if self.query_one(TabbedContent).active == FACE.id:
            self.refresh_face()
        else:
            self.action_tab(FACE.id)  # which fills the view in its new mode

    def action_help(self) -> None:
        self.push_screen(HelpScreen(self.help_rows()))

    def action_export(self) -> None:
        """Export the current result; while a new profile's or mask's run is going (no result
        is current), its result once it finishes."""
        result, awaited, scene = self.result, self._awaited, self.shown_scene
        if result is not None:
            variant, scene_name = result.variant, result.scene_name
        elif awaited is not None and scene is not None:
            variant, scene_name = awaited, scene.name
        else:
            self.notify("nothing to export yet: the run is still going", severity="warning")
            return
        request = self._request
        default = f"faceinspect-export/{variant.file_name(scene_name)}"

        def chosen(folder: str | None) -> None:
            if not folder:
                return
            if result is not None:
                self.export(result, folder)
            elif self.result is not None and request == self._request:  # it finished while the dialog was open
                self.export(self.result, folder)
            elif request == self._request:
                self._queued_export = (request, folder)
                self.notify(f"{variant.label}: exported to {folder} when its run finishes", title="export")
            else:
                self.notify("not exported: another variant or mask was asked for while the dialog was open; "
                            "press e again", title="export", severity="warning", timeout=10)

        self.push_screen(ExportScreen(default, waiting=result is None), chosen)

    def action_snapshot(self) -> None:
        if self.result is None:
            self.notify("nothing to render yet: the run is still going", severity="warning")
            return
        self.snapshot(self.result, self.frame)

    def action_pin(self) -> None:
        if self.result is not None:
            self.toggle_pin(self.result.variant)

    def toggle_pin(self, variant: Variant) -> None:
        """Pin or unpin a variant run in this session (the study's runs among them)."""
        if self.session.cached(variant) is None:  # a study row of another scene
            self.notify(f"{variant.label} has no run on this profile: pick it in the pickers to run it",
                        title=COMPARE.id, severity="warning")
            return
        pinned = self.session.toggle_pin(variant)
        self.notify(f"{'pinned' if pinned else 'unpinned'} {variant.label}", title=COMPARE.id)
        self.refresh_compare()
        self.refresh_face()

    def action_study(self) -> None:
        if self.session.scene is None:
            self.notify("load a profile first", severity="warning")
            return
        self.notify("running the study's variants (setups/study.txt) in the background…", title="study")
        self.action_tab(COMPARE.id)
        on = self.scene_key()
        assert on is not None
        self.run_study(on)


def run_tui(setup: Path | None = None, profile: str | None = None, control: Path | None = None,
            sweep: Path | None = None) -> int:
    from faceinspect.engine.processes import prepare_processes

    prepare_processes()  # the study's fork server needs the real stderr, which Textual replaces
    FaceInspectApp(setup, profile, control, sweep=sweep).run()
    return 0
