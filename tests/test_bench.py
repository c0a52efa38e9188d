"""The benchmark's baselines compute the same things as the engine (so its ratios compare
like with like); no timing is asserted here (targets are the benchmark's, README "Performance")."""

from dataclasses import replace

import numpy as np
import pytest

from faceinspect.bench import (
    brute_force_projection,
    deform_and_roughness_ms,
    reference_speedup,
    subdivided_scene,
    trimesh_roughness,
)
from faceinspect.engine.loading import head_jaw_regions, scene_on_head
from faceinspect.engine.run import Engine
from faceinspect.engine.variant import Variant
from faceinspect.geometry.projection import project_one_to_one
from faceinspect.metrics.roughness import triangle_roughness


def test_brute_force_projection_agrees_with_the_kd_tree(default_scene):
    s = default_scene
    allowed = ~s.head.nape
    points = s.head.vertices[s.projection] + 0.01
    np.testing.assert_array_equal(brute_force_projection(points, s.head.vertices, allowed),
                                  project_one_to_one(points, s.head.vertices, allowed))


def test_trimesh_roughness_is_the_same_quantity(default_scene):
    v, f = default_scene.head.vertices, default_scene.head.faces
    np.testing.assert_allclose(trimesh_roughness(v, f), triangle_roughness(v, f), atol=1e-12)


def test_reference_comparison_checks_equality(default_scene):
    row = reference_speedup(default_scene, Variant.create("barycentrics2", "distance", "10"), 30, [16])
    assert row["vertices"] == 30 and row["max_difference"] < 1e-9 and row["speedup"] > 1


def test_per_frame_timing_runs_every_frame(default_engine, default_result, monkeypatch):
    """What the timed loop computes is the run's own lip roughness, frame for frame: a per-frame
    figure over fewer frames, or over different work, would not be the engine's cost."""
    from faceinspect.metrics.lips import LipRegions

    summaries = []
    measure = LipRegions.statistics

    def recording(self, roughness):
        per_lip, summary = measure(self, roughness)
        summaries.append(summary)
        return per_lip, summary

    monkeypatch.setattr(LipRegions, "statistics", recording)
    bind_s, ms = deform_and_roughness_ms(default_engine, Variant.create())
    timed = np.concatenate(summaries)
    assert len(timed) == default_engine.scene.n_frames
    np.testing.assert_allclose(timed, default_result.summary, rtol=1e-9, atol=1e-12)
    assert bind_s >= 0 and 0 < ms < 1e4


def test_subdivided_head_keeps_the_mask_and_the_ground_truth(default_scene):
    dense = subdivided_scene(default_scene, 1)
    assert 3.9 * default_scene.head.n_vertices < dense.head.n_vertices < 4.1 * default_scene.head.n_vertices
    n = default_scene.head.n_vertices
    np.testing.assert_array_equal(dense.head.vertices[:n], default_scene.head.vertices)
    moved = dense.true_displacements(slice(16, 17))
    assert moved is not None
    truth = moved[0]
    np.testing.assert_allclose(truth[:n], default_scene.true_displacements(slice(16, 17))[0], atol=1e-6)
    r = Engine(dense, chunk=64).run(Variant.create())
    assert np.isfinite(r.summary).all() and r.control_residual.max() < 1e-9
    # built as the loader builds a scene: the jaw regions of its own jawOpen, not the fallback
    # from geodesics to the control points (which a head with blendshapes never takes)
    assert dense.head_region is not None and default_scene.head_region is not None
    own_regions = head_jaw_regions(dense.blendshapes)
    assert own_regions is not None
    np.testing.assert_array_equal(dense.head_region, own_regions)
    np.testing.assert_array_equal(dense.head_region[:n], default_scene.head_region)


def test_a_scene_moves_only_onto_a_refinement_of_its_head(default_scene):
    head = default_scene.head
    moved = replace(head, vertices=head.vertices[::-1].copy())
    with pytest.raises(ValueError, match="first"):
        scene_on_head(default_scene, moved, default_scene.blendshapes)


def test_switch_seconds_cover_every_study_variant(default_scene):
    from faceinspect.bench import own_study, switch_seconds

    rows = switch_seconds(default_scene, rounds=1)
    assert [r["letter"] for r in rows] == [s.letter for s in own_study()]  # Blender's: blender_side_by_side
    assert all(r["seconds"] > 0 and r["rounds_s"] == [r["seconds"]] for r in rows)


def test_every_round_of_switches_binds_again_and_the_figure_is_the_median(default_scene, monkeypatch):
    import statistics

    from faceinspect.bench import core, own_study
    from faceinspect.engine import run

    monkeypatch.setattr(core, "own_study", lambda: own_study()[:2])
    binds = []
    associate = run.associate

    def counted(*args, **kwargs):
        binds.append(args)
        return associate(*args, **kwargs)

    monkeypatch.setattr(run, "associate", counted)
    rows = core.switch_seconds(default_scene, rounds=3)
    assert len(binds) == 2 * 3  # a switch binds: nothing of the round before is kept
    assert all(len(r["rounds_s"]) == 3 and r["seconds"] == statistics.median(r["rounds_s"]) for r in rows)
def test_every_switch_to_planar_bones_computes_the_features_its_variants_share_again(default_scene, monkeypatch):
    from faceinspect.algorithms import planarbones
    from faceinspect.bench import core, own_study

    computed = []
    deformed_blocks = planarbones.deformed_blocks

    def counted(*args, **kwargs):
        computed.append(len(args[1]))  # the frames of a batch
        return deformed_blocks(*args, **kwargs)

    monkeypatch.setattr(planarbones, "deformed_blocks", counted)
    monkeypatch.setattr(core, "own_study", lambda: [s for s in own_study() if s.letter == "I"])
    core.switch_seconds(default_scene, rounds=1)
    one_switch = sum(computed)
    assert one_switch == default_scene.n_frames  # every frame's features, once
    computed.clear()
    monkeypatch.setattr(core, "own_study", lambda: [s for s in own_study() if s.letter in "IJ"])
    core.switch_seconds(default_scene, rounds=2)
    assert sum(computed) == 4 * one_switch  # none kept from the switch before (I's for J, J's for I)


def test_the_cold_study_runs_the_study_but_blenders_variants(tmp_path):
    from faceinspect.bench import own_study
    from faceinspect.bench.peers import PEER_ALGORITHMS, write_own_study
    from faceinspect.engine.study import read_study
    from faceinspect.io.setup import read_setup

    written = write_own_study(tmp_path / "study.txt")
    profiles = read_setup(written).profiles
    assert [p.name for p in profiles] == [s.letter for s in own_study()]
    assert not {p.get("interpolation") for p in profiles} & set(PEER_ALGORITHMS)
    kept = {s.letter: s.variant for s in read_study(written)}
    assert kept == {s.letter: s.variant for s in own_study()}  # each block whole: the same variants


def test_face_render_timing_covers_every_mode(default_engine):
    import os

    from faceinspect.bench.face_renders import face_render_ms
    from faceinspect.render.backend import available_platforms

    if not available_platforms() and not os.environ.get("PYOPENGL_PLATFORM"):
        import pytest

        pytest.skip("no offscreen OpenGL (the bench reports the render as unavailable)")
    row = face_render_ms(default_engine, Variant.create(), [0, 16])
    assert row["size"] == "320x320" and row["frames"] == 2
    assert all(row[f"{m}_ms"] > 0 for m in ("plain", "heatmap", "overlay"))


def test_the_blender_figures_are_skipped_with_the_reason_without_the_extra(default_scene, monkeypatch):
    from faceinspect.algorithms import NEEDS_EXTRA
    from faceinspect.bench import blender_rows, blender_side_by_side

    monkeypatch.setitem(NEEDS_EXTRA, "blender_surfacedeform", "blender")
    assert str(blender_rows(blender_side_by_side(default_scene))[0][2]).endswith("CPython 3.11 only)")
    assert blender_side_by_side(default_scene) == {
        "skipped": "algorithm 'blender_surfacedeform' needs Blender as a Python module: pip install 'faceinspect[blender]' "
                   "(bpy 5.0.1, which exists for CPython 3.11 only)"}


def test_each_target_says_whether_the_run_met_it():
    from faceinspect.bench import check_targets

    report = {"study_seconds": 2.5, "switch_seconds_max": 0.41, "speedup_vs_reference": 150.0,
              "face_render": {"plain_ms": 60.0, "target_ms": 50.0}, "keystrokes": {"unavailable": "no pty"},
              "bench_seconds": 170.0}
    rows = {row["figure"]: row for row in check_targets(report)}
    assert rows["study_seconds"]["met"] and rows["study_seconds"]["target"] == "<= 3 s"
    assert not rows["switch_seconds_max"]["met"]  # 0.41 > 0.4
    assert rows["speedup_vs_reference"]["met"] and rows["speedup_vs_reference"]["target"] == ">= 100 x"
    assert not rows["face_render.plain_ms"]["met"] and rows["face_render.plain_ms"]["target"] == "<= 50 ms"
    assert "per_frame_ms" not in rows and "keystrokes.frames_step_ms" not in rows  # not measured: no verdict
    assert rows["bench_seconds"]["met"] and "bench_seconds" not in {r["figure"] for r in check_targets(report, full=True)}



def test_quick_and_full_are_refused_together(capsys):
    from faceinspect.cli.main import main

    assert main(["bench", "--quick", "--full"]) == 2
    assert "--quick and --full" in capsys.readouterr().err


def test_the_stage_clock_records_each_announced_stage_until_the_next():
    from faceinspect.bench.core import StageClock

    said: list[str] = []
    clock = StageClock(said.append)
    clock("study…")
    clock("scene…")
    seconds = clock.stop()
    assert said == ["study…", "scene…"] and list(seconds) == ["study", "scene"]
    assert clock.stop() == seconds  # stopped: nothing more is added
