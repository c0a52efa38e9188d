"""The faceinspect app: pick a variant, run it in a worker, browse frames, syllables and the
comparison of everything run in the session; export and snapshot (README, "What it does")."""

from __future__ import annotations

from pathlib import Path

from textual import on, work
from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.widgets import DataTable, Footer, Header, Input, Label, ProgressBar, Select, TabbedContent, TabPane
from textual.worker import get_current_worker

from faceinspect import paths
from faceinspect.engine.run import Cancelled, RunResult
from faceinspect.engine.session import Session
from faceinspect.errors import FaceinspectError
from faceinspect.tui.messages import (
    FileWritten,
    ProfileFailed,
    RunFinished,
    RunProgress,
    SceneLoaded,
    StudyFinished,
    StudyProgress,
    WorkFailed,
)
from faceinspect.tui.widgets.compare import CompareView
from faceinspect.tui.widgets.dialogs import ExportScreen, HelpScreen
from faceinspect.tui.widgets.face import FacePanel, FaceView
from faceinspect.tui.widgets.frames import FramesView
from faceinspect.tui.widgets.pairdiff import PairDiff
from faceinspect.tui.widgets.pickers import Pickers
from faceinspect.tui.widgets.syllables import SyllablesView

PLAY_INTERVAL = 0.08  # seconds between playback updates


def message_of(exc: BaseException) -> str:
    return str(exc) if isinstance(exc, (FaceinspectError, ValueError, KeyError)) else f"{type(exc).__name__}: {exc}"


class FaceInspectApp(App):
    TITLE = "faceinspect"
    CSS_PATH = "app.tcss"
    BINDINGS = [
        Binding("ctrl+q", "quit", "quit", priority=True),
        Binding("question_mark,f1", "help", "help"),
        Binding("space", "play", "play/pause"),
        Binding("left", "step(-1)", "prev", show=False),
        Binding("right", "step(1)", "next", show=False),
        Binding("home", "first", "first", show=False),
        Binding("end", "last", "last", show=False),
        Binding("g", "goto", "go to frame", show=False),
        Binding("e", "export", "export"),
        Binding("n", "snapshot", "snapshot"),
        Binding("p", "pin", "pin"),
        Binding("S", "study", "study"),
        Binding("1", "tab('frames')", "frames", show=False),
        Binding("2", "tab('syllables')", "syllables", show=False),
        Binding("3", "tab('compare')", "compare", show=False),
        Binding("4", "tab('face')", "face", show=False),
        Binding("h", "face('heatmap')", "heat map", show=False),
        Binding("c", "face('overlay')", "control mesh", show=False),
        Binding("v", "face('view')", "face view", show=False),
    ]
    HELP = [
        ("←/→", "previous / next frame"), ("Home/End", "first / last frame"), ("g", "go to a frame"),
        ("space", "play / pause"), ("1 2 3 4", "frames / syllables / compare / face view"),
        ("h c v", "face view: heat map / control mesh overlay / front, lips, three-quarter"),
        ("e", "export the current variant (dataMetrics.txt, resultados.txt, syllables.csv, segments.csv)"),
        ("n", "snapshot of the current frame (PNG)"), ("p", "pin / unpin the variant for comparison"),
        ("S", "run the study (setups/study.txt) in the background"), ("?", "this help"), ("ctrl+q", "quit"),
    ]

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
        self.frame = 0
        self.playing = None
        self._suspend_pickers = False
        self.profiles: list[str] = []
        self.setup_error: str | None = None
        try:
            setup = self.session.read()
            self.profiles = setup.names() + list(setup.broken)  # a broken one shows its error when picked
        except FaceinspectError as exc:
            self.setup_error = str(exc)

    # -- layout ---------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        yield Header(show_clock=False)
        with Horizontal(id="main"):
            yield Pickers(self.profiles, id="pickers")
            with Vertical(id="views"):
                with Horizontal(id="status-bar"):
                    yield Label("starting…", id="status")
                    yield ProgressBar(total=1.0, show_eta=False, show_percentage=False, id="progress")
                with TabbedContent(id="tabs", initial="frames"):
                    with TabPane("Frames", id="frames"):
                        yield FramesView(id="frames-view")
                    with TabPane("Syllables", id="syllables"):
                        yield SyllablesView(id="syllables-view")
                    with TabPane("Compare", id="compare"):
                        if self.sweep is not None:
                            from faceinspect.tui.widgets.sweep_compare import SweepCompareView

                            yield SweepCompareView(self.sweep, id="sweep-view")
                        yield CompareView(id="compare-view")
                        yield PairDiff(id="pair-diff")
                    with TabPane("Face", id="face"):
                        yield FaceView(id="face-view")
        yield Footer()

    def on_mount(self) -> None:
        import asyncio
        import signal

        try:  # SIGTERM (kill, systemd, textual-serve closing a session) quits cleanly, like ctrl+q
            asyncio.get_running_loop().add_signal_handler(signal.SIGTERM, self.exit)
        except (NotImplementedError, RuntimeError, ValueError):  # not the main thread, or not POSIX
            pass
        for error in self.session.setup.broken.values() if self.session.setup else ():
            self.notify(f"{error} (the other profiles are usable)", title="setup", severity="error", timeout=15)
        if self.sweep is not None:
            self.query_one(CompareView).display = False  # the sweep's cells take the view
            self.action_tab("compare")
        if self.setup_error:
            self.notify(self.setup_error, title="setup", severity="error", timeout=15)
            self.query_one("#status", Label).update("no setup loaded")
            return
        if self.start_profile and self.start_profile in self.profiles:
            self.query_one("#profile", Select).value = self.start_profile
        self.request_profile(self.start_profile)

    def request_profile(self, profile: str | None) -> None:
        """Load a profile; the picker's own change event for it is then not a second request."""
        self._wanted_profile = profile
        self.load_profile(profile)

    # -- workers --------------------------------------------------------------------------------
    @work(thread=True, exclusive=True, group="run")
    def load_profile(self, profile: str | None) -> None:
        self.post_message(RunProgress(0.0, f"loading profile {profile or '(default)'}…"))
        try:
            if self._preloaded:
                self._preloaded, scene = False, self.session.scene
            else:
                scene = self.session.load(profile, self.control)
            variant = self.session.profile_variant()
        except Exception as exc:
            self.post_message(ProfileFailed(profile, message_of(exc)))
            return
        self.post_message(SceneLoaded(scene))
        self._run(variant)

    @work(thread=True, exclusive=True, group="run")
    def run_variant(self, values: dict) -> None:
        try:
            variant = self.session.profile_variant(**values)
        except Exception as exc:
            self.post_message(WorkFailed("variant", message_of(exc)))
            return
        self._run(variant)

    def _run(self, variant) -> None:
        worker = get_current_worker()
        cached = self.session.cached(variant) is not None
        try:
            result = self.session.run(variant, progress=lambda f, m: self.post_message(RunProgress(f, m)),
                                      cancelled=lambda: worker.is_cancelled)
        except Cancelled:
            return
        except Exception as exc:
            self.post_message(WorkFailed("run", message_of(exc)))
            return
        if not worker.is_cancelled:
            self.post_message(RunFinished(result, cached))

    @work(thread=True, exclusive=True, group="study")
    def run_study(self) -> None:
        from faceinspect.engine.study import read_study, run_study

        worker = get_current_worker()
        try:
            variants = read_study()
            rows, seconds = run_study(self.session.setup_path, self.session.scene.name, self.control, variants,
                                      progress=lambda i, n, row: self.post_message(StudyProgress(i, n, row.letter)),
                                      cancelled=lambda: worker.is_cancelled)  # quitting ends the pool
        except Cancelled:
            return
        except Exception as exc:
            self.post_message(WorkFailed("study", message_of(exc)))
            return
        self.post_message(StudyFinished(rows, seconds))

    @work(thread=True, group="export")
    def export(self, folder: str) -> None:
        from faceinspect.reports.exports import EXPORT_FILES, export_run

        result = self.result
        try:
            written = export_run(result, Path(folder).expanduser(), self.session.scene.perceptual,
                                 self.session.agreement(result))
        except Exception as exc:
            self.post_message(WorkFailed("export", message_of(exc)))
            return
        self.post_message(FileWritten("export", [written / name for name in EXPORT_FILES]))

    def snapshot(self, frame: int) -> None:
        """Render the current frame to a PNG on the render thread (after any queued face image,
        never two at once), in the Face view's modes; in a browser the PNG is also downloaded."""
        try:
            from faceinspect.render.snapshot import render_frame, snapshot_path
        except ImportError:
            self.notify("snapshots need the render package (faceinspect[render]); "
                        "see 'faceinspect doctor'", title="snapshot", severity="warning")
            return
        result, engine, mode = self.result, self.session.engine, self.query_one(FaceView).mode
        self._snapshot_paths = getattr(self, "_snapshot_paths", set())
        path = snapshot_path(result, frame, reserved=self._snapshot_paths)  # queued ones are not on disk yet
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
                if path.suffix == ".png":
                    self.deliver_binary(path, save_filename=path.name, mime_type="image/png")
                else:
                    self.deliver_text(path, save_filename=path.name, mime_type="text/plain")

    # -- messages from workers ------------------------------------------------------------------
    def on_run_progress(self, message: RunProgress) -> None:
        self.query_one("#status", Label).update(message.text)
        self.query_one("#progress", ProgressBar).update(progress=message.fraction)

    def on_profile_failed(self, message: ProfileFailed) -> None:
        """The previous profile's numbers must not stay on screen (nor be exported under the
        new profile's name): the session forgets its scene and the views are emptied."""
        self.session.forget_scene()
        self.result = None
        self.study_rows = {}
        if self.playing is not None:
            self.playing.stop()
            self.playing = None
        self.query_one(FramesView).clear()
        self.query_one(SyllablesView).clear()
        self.query_one(FaceView).clear()
        self.refresh_compare()
        self.sub_title = f"{message.profile or 'default profile'}: not loaded"
        self.query_one("#status", Label).update(f"profile {message.profile or '(default)'} failed: pick another")
        self.notify(message.error, title="profile", severity="error", timeout=15)

    async def on_scene_loaded(self, message: SceneLoaded) -> None:
        scene = message.scene
        self._wanted_profile = scene.name
        if scene.name in self.profiles and self.query_one("#profile", Select).value != scene.name:
            self.query_one("#profile", Select).value = scene.name
        self.sub_title = f"{scene.name}: {scene.head.n_vertices} head vertices, {len(scene.control.vertices)} control, {scene.n_frames} frames"
        variant = self.session.profile_variant()
        self._suspend_pickers = True
        try:
            self.query_one("#algorithm", Select).value = variant.algorithm
            self.query_one("#weights", Select).value = variant.weights
            self.query_one("#discontinuity", Select).value = variant.discontinuity
            self.query_one("#radius", Input).value = "" if variant.radius is None else str(variant.radius)
            await self.query_one(Pickers).show_parameters(variant.algorithm, variant.param_values())
        finally:
            self.call_after_refresh(self._release_pickers)

        for warning in scene.warnings:
            self.notify(warning, title="input", severity="warning", timeout=10)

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

    def _release_pickers(self) -> None:
        self._suspend_pickers = False

    def on_run_finished(self, message: RunFinished) -> None:
        result = message.result
        self.result = result
        self.frame = min(self.frame, result.n_frames - 1)
        self.query_one("#progress", ProgressBar).update(progress=1.0)
        mean, var = result.mean_variance
        cached = " (cached)" if message.cached else ""  # times are in the compare view
        self.query_one("#status", Label).update(f"{result.variant.label}: mean {mean:.5f}{cached}")
        self.refresh_views()

    def on_work_failed(self, message: WorkFailed) -> None:
        self.query_one("#status", Label).update(f"{message.what} failed")
        self.notify(message.error, title=message.what, severity="error", timeout=10)

    def on_study_progress(self, message: StudyProgress) -> None:
        bar = self.query_one("#study-progress", ProgressBar)
        bar.display = True
        bar.update(total=message.total, progress=message.done)

    def on_study_finished(self, message: StudyFinished) -> None:
        self.study_rows = {r.variant.key: r for r in message.rows}
        self.query_one("#study-progress", ProgressBar).display = False
        self.notify(f"study: {len(message.rows)} variants in {message.seconds:.1f} s", title="study")
        self.refresh_compare()

    # -- views ----------------------------------------------------------------------------------
    def syllable_at(self, frame: int) -> str:
        t = self.result.times[frame]
        return next((l.text for l in self.session.scene.labels if l.start - 1e-9 <= t < l.end - 1e-9), "")

    def refresh_views(self) -> None:
        if self.result is None:
            return
        self.query_one(FramesView).show(self.result, self.frame, self.syllable_at(self.frame))
        report = self.session.agreement(self.result)
        scene = self.session.scene
        self.query_one(SyllablesView).show(self.result, scene.perceptual, report, scene.label_tiers, scene.label_tier)
        self.refresh_compare()
        self.refresh_face()

    def refresh_frame(self) -> None:
        if self.result is None:
            return
        if self.query_one(TabbedContent).active in ("frames", ""):  # the others do not show the frame's table
            self.query_one(FramesView).show(self.result, self.frame, self.syllable_at(self.frame))
        self.refresh_face()

    def face_panels(self) -> list[FacePanel]:
        """Two pinned variants side by side; else the current variant beside the ground truth."""
        pinned = self.pinned_results()
        if len(pinned) == 2:
            return [FacePanel(f"A: {r.variant.label}", r.variant, r) for r in pinned[:1]] + \
                   [FacePanel(f"B: {r.variant.label}", r.variant, r) for r in pinned[1:]]
        panels = [FacePanel(self.result.variant.label, self.result.variant, self.result)]
        if self.session.scene.has_ground_truth:
            panels.append(FacePanel("ground truth", None, None))
        return panels

    def pinned_results(self) -> list[RunResult]:
        """Pinned runs in the order they were run (A first)."""
        return [r for k, r in self.session.results.items() if k in self.session.pinned]

    def refresh_face(self) -> None:
        if self.result is None or self.query_one(TabbedContent).active != "face":
            return  # rendered only while visible
        ahead = 0
        if self.playing is not None:
            ahead = self.play_step
        self.query_one(FaceView).show(self.session.engine, self.face_panels(), self.frame, ahead)

    @on(TabbedContent.TabActivated)
    def tab_activated(self, event: TabbedContent.TabActivated) -> None:
        if self.query_one(TabbedContent).active == "frames":
            self.refresh_frame()
        else:
            self.refresh_face()

    def study_letters(self) -> dict:
        """Variant key -> letter of the thesis' study; read once."""
        if not hasattr(self, "_study_letters"):
            from faceinspect.engine.study import read_study

            self._study_letters = {s.variant.key: s.letter for s in read_study()}
        return self._study_letters

    def refresh_compare(self) -> None:
        from faceinspect.engine.study import StudyVariant, row_from_result

        letters = self.study_letters()
        rows = dict(getattr(self, "study_rows", {}))
        for key, result in self.session.results.items():  # runs of this session win over the study's
            study = StudyVariant(letters.get(key, ""), result.variant.label, result.variant)
            rows[key] = row_from_result(study, result, self.session.scene)
        entries = [{
            "key": repr(key), "pin": "★" if key in self.session.pinned else "", "#": row.letter,
            "variant": row.variant.label, "mean": row.mean, "var": row.variance,
            "LVE mm²": row.errors.get("lve_mm2"), "MVE": row.errors.get("mve_mm"),
            "aper": row.errors.get("aperture_ratio"), "s": row.seconds,
            "thesis": row.thesis_mean, "th.var": row.thesis_variance,
        } for key, row in rows.items()]
        entries.sort(key=lambda e: e["pin"] != "★")  # pinned first
        self.query_one(CompareView).show(entries)
        self.query_one(PairDiff).show(self.pinned_results())

    # -- picker events --------------------------------------------------------------------------
    @on(Select.Changed, "#profile")
    def profile_changed(self, event: Select.Changed) -> None:
        if event.value != event.select.value:
            return  # a change event that arrives after a newer change (set at mount, then picked)
        if event.value != Select.BLANK and event.value != getattr(self, "_wanted_profile", None):
            self.request_profile(str(event.value))

    @on(Select.Changed, "#algorithm")
    async def algorithm_changed(self, event: Select.Changed) -> None:
        if self._suspend_pickers or self.session.scene is None:
            return
        await self.query_one(Pickers).show_parameters(str(event.value))
        self.apply_pickers()

    @on(Select.Changed, "#weights")
    @on(Select.Changed, "#discontinuity")
    @on(Select.Changed, ".param")
    def select_changed(self, event: Select.Changed) -> None:
        if not self._suspend_pickers and self.session.scene is not None:
            self.apply_pickers()

    @on(Input.Submitted, "#radius")
    @on(Input.Submitted, ".param")
    def input_submitted(self, event: Input.Submitted) -> None:
        if event.validation_result is not None and not event.validation_result.is_valid:
            self.notify(f"{event.input.id}: {'; '.join(event.validation_result.failure_descriptions)}",
                        severity="error", title="input")
            return
        self.apply_pickers()

    @on(Input.Submitted, "#goto")
    def goto_submitted(self, event: Input.Submitted) -> None:
        if self.result is None or not event.value.strip():
            return
        try:
            frame = int(event.value)
        except ValueError:
            self.notify(f"frame: expected a whole number, got {event.value!r}", severity="error")
            return
        if not 0 <= frame < self.result.n_frames:
            self.notify(f"frame: expected 0..{self.result.n_frames - 1}, got {frame}", severity="error")
            return
        self.frame = frame
        self.refresh_frame()
        self.query_one("#lips", DataTable).focus()

    def apply_pickers(self) -> None:
        values = self.query_one(Pickers).values()
        if values["weights"] != "none" and not values["radius"]:
            self.notify("weights need a radius: type one (e.g. 10 or 50%) and press Enter", title="radius", severity="warning")
            return
        self.run_variant(values)

    def on_data_table_row_highlighted(self, event: DataTable.RowHighlighted) -> None:
        if event.data_table.id == "lips" and self.result is not None:
            self.query_one(FramesView).show_vertex(self.result, self.frame)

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
        self.action_tab("frames")
        self.query_one("#goto", Input).focus()

    def action_play(self) -> None:
        if self.result is None:
            return
        if self.playing is not None:
            self.playing.stop()
            self.playing = None
            return
        fps = self.session.scene.animation.fps or 25.0
        step = self.play_step = max(1, round(fps * PLAY_INTERVAL))
        self.playing = self.set_interval(PLAY_INTERVAL, lambda: self.action_step(step))

    def action_tab(self, name: str) -> None:
        self.query_one(TabbedContent).active = name

    def action_face(self, what: str) -> None:
        self.query_one(FaceView).toggle(what)
        self.action_tab("face")
        self.refresh_face()

    def action_help(self) -> None:
        self.push_screen(HelpScreen(self.HELP))

    def action_export(self) -> None:
        if self.result is None:
            self.notify("nothing to export yet: the run is still going", severity="warning")
            return
        default = f"faceinspect-export/{self.session.scene.name}-{self.result.variant.algorithm}"

        def chosen(folder: str | None) -> None:
            if folder:
                self.export(folder)

        self.push_screen(ExportScreen(default), chosen)

    def action_snapshot(self) -> None:
        if self.result is None:
            self.notify("nothing to render yet: the run is still going", severity="warning")
            return
        self.snapshot(self.frame)

    def action_pin(self) -> None:
        if self.result is None:
            return
        pinned = self.session.toggle_pin(self.result.variant)
        self.notify(f"{'pinned' if pinned else 'unpinned'} {self.result.variant.label}", title="compare")
        self.refresh_compare()

    def action_study(self) -> None:
        if self.session.scene is None:
            self.notify("load a profile first", severity="warning")
            return
        self.notify("running the study's variants (setups/study.txt) in the background…", title="study")
        self.action_tab("compare")
        self.run_study()


def run_tui(setup: Path | None = None, profile: str | None = None, control: Path | None = None,
            sweep: Path | None = None) -> int:
    from faceinspect.engine.processes import prepare_processes

    prepare_processes()  # the study's fork server needs the real stderr, which Textual replaces
    FaceInspectApp(setup, profile, control, sweep=sweep).run()
    return 0
