"""An interactive session over one setup file: the scene of the current profile, an engine,
results cached per variant and the variants pinned for comparison. No UI here: the TUI drives
it from worker threads, a script can drive it directly."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from pathlib import Path

from faceinspect import paths
from faceinspect.engine.loading import load_scene, relabel
from faceinspect.engine.processes import interactive_threads
from faceinspect.engine.profiles import variant_from_profile
from faceinspect.engine.run import Engine, Progress, RunResult
from faceinspect.engine.scene import Scene
from faceinspect.engine.variant import Variant
from faceinspect.io.setup import SetupFile, read_setup


@dataclass
class Session:
    setup_path: Path = paths.DEFAULT_SETUP
    setup: SetupFile | None = None
    scene: Scene | None = None
    engine: Engine | None = None
    landmarks: Path | None = None  # the file the scene's mask was generated on, when not the profile's own
    results: dict[tuple, RunResult] = field(default_factory=dict)  # variant key -> result, run order
    pinned: set[tuple] = field(default_factory=set)
    threshold: str = "mean"
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def read(self) -> SetupFile:
        """Read leniently: a profile with an error is set aside (``setup.broken``), the others
        stay usable."""
        self.setup = read_setup(self.setup_path, lenient=True)
        return self.setup

    def load(self, profile: str | None = None, control: Path | None = None, landmarks: Path | None = None) -> Scene:
        """Load a profile's scene (the setup's default when None); ``landmarks``: a landmarks
        file to generate the mask on. Results of another scene, or of the same profile on
        another mask, are dropped: they describe a different head, animation or mask."""
        setup = self.setup or self.read()
        scene = load_scene(setup, profile, control, landmarks)
        with self._lock:
            if self.scene is None or scene.name != self.scene.name or landmarks is not None:
                self.results.clear()
                self.pinned.clear()
            self.scene, self.engine = scene, Engine(scene, threads=interactive_threads())
            self.landmarks = landmarks
        return scene

    def forget_scene(self) -> None:
        """After a profile failed to load: no scene, no results (they belong to another one)."""
        with self._lock:
            self.scene, self.engine, self.landmarks = None, None, None
            self.results.clear()
            self.pinned.clear()

    def _loaded(self) -> tuple[Scene, Engine]:
        if self.scene is None or self.engine is None:
            raise RuntimeError("no scene loaded (Session.load first)")
        return self.scene, self.engine

    def profile_variant(self, **overrides) -> Variant:
        return variant_from_profile(self.scene.profile if self.scene else None, **overrides)

    def cached(self, variant: Variant) -> RunResult | None:
        return self.results.get(variant.key)

    def run(self, variant: Variant, progress: Progress | None = None, cancelled=None) -> RunResult:
        hit = self.cached(variant)
        if hit is not None:
            return hit
        result = self._loaded()[1].run(variant, progress=progress, cancelled=cancelled)
        with self._lock:
            self.results[variant.key] = result
        return result

    def relabel(self, tier: str) -> None:
        """Label tables from another TextGrid tier, for the scene and every cached result."""
        labels = relabel(self._loaded()[0], tier)
        with self._lock:
            self.results = {key: result.relabelled(labels) for key, result in self.results.items()}

    def add(self, result: RunResult) -> None:
        with self._lock:
            self.results[result.variant.key] = result

    def toggle_pin(self, variant: Variant) -> bool:
        with self._lock:
            if variant.key in self.pinned:
                self.pinned.discard(variant.key)
                return False
            self.pinned.add(variant.key)
            return True

    def agreement(self, result: RunResult) -> dict | None:
        scene, _ = self._loaded()  # a result exists only once its scene is loaded
        return result.agreement(scene.perceptual, self.threshold)
