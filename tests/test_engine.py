import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import HUGE_EPSILON

from faceinspect import paths
from faceinspect.algorithms.base import Binding
from faceinspect.engine.loading import load_scene
from faceinspect.engine.run import Cancelled, Engine, NonFiniteRun, check_finite_chunk, vertex_major
from faceinspect.engine.study import read_study, run_study
from faceinspect.engine.variant import Variant
from faceinspect.geometry.mask import CANDIDE_LIP_VERTICES
from faceinspect.io.syllables import THESIS_SYLLABLES
from faceinspect.metrics.truth import TRUTH_ROUGHNESS


def test_default_profile_runs_every_frame(default_scene, default_result):
    r = default_result
    assert r.n_frames == default_scene.n_frames > 400
    assert r.per_lip.shape == (r.n_frames, 18, 3) and r.summary.shape == (r.n_frames, 3)
    assert np.isfinite(r.per_lip).all() and np.isfinite(r.summary).all()
    lo, hi, mean = r.summary.T
    assert np.all(lo <= mean) and np.all(mean <= hi) and lo.min() >= 0
    assert r.syllables.syllables == list(THESIS_SYLLABLES)
    assert np.all(r.syllables.n_frames > 5)
    mean, var = r.mean_variance
    assert mean > 0 and var > 0


def test_roughness_changes_with_the_animation(default_result):
    summary = default_result.summary[:, 2]
    assert np.ptp(summary) > 0.005  # speech moves the lips; the metric sees it


def test_barycentrics2_follows_its_control_points_and_nape_stays(default_engine, default_result):
    assert default_result.control_residual.max() < 1e-9
    scene = default_engine.scene
    frame = int(np.argmax(scene.animation.weights[:, scene.blendshapes.index("jawOpen")]))
    deformed = default_engine.deformed(Variant.create(), slice(frame, frame + 1))[0]
    np.testing.assert_array_equal(deformed[scene.head.nape], scene.head.vertices[scene.head.nape])
    moved = np.linalg.norm(deformed - scene.head.vertices, axis=1)
    assert moved.max() > 5  # the jaw opens by several millimetres


def test_ground_truth_errors_are_reported(default_result):
    errors = default_result.errors
    assert set(errors) == {"lve_mm2", "lve_mm", "mve_mm", "aperture_ratio"}
    np.testing.assert_allclose(errors["lve_mm2"], errors["lve_mm"] ** 2)
    assert 0 < errors["mve_mm"].mean() < errors["lve_mm"].mean()
    assert 0.3 < errors["aperture_ratio"].mean() < 1.5
    assert default_result.per_lip_error.shape == (default_result.n_frames, 18)
    expected = set(errors) | {"control_residual", TRUTH_ROUGHNESS} | set(default_result.signals)
    assert set(default_result.syllables.extra) == expected


def test_ground_truth_is_the_blendshape_motion(default_scene):
    truth = default_scene.true_displacements(slice(10, 12))
    w = default_scene.animation.weights[10:12]
    expected = np.einsum("fs,svk->fvk", w, default_scene.blendshapes.matrix.toarray().reshape(52, -1, 3))
    np.testing.assert_allclose(truth, expected, atol=1e-9)
    np.testing.assert_allclose(default_scene.control_displacements(slice(10, 12)), truth[:, default_scene.projection], atol=1e-9)


def test_ground_truth_errors_and_residual_match_their_definitions_frame_by_frame(default_engine, default_result):
    # the run measures chunks of vertex-major rows of a restricted deformation; here each frame
    # comes from the whole head's deformation and truth, one frame at a time
    engine, run = default_engine, default_result
    s, probe = engine.scene, engine.probe
    frames = [0, 1, s.n_frames // 2, s.n_frames - 1]
    deformed = np.concatenate([engine.deformed(run.variant, slice(f, f + 1)) for f in frames])
    truth = s.head.vertices[None] + np.concatenate([s.true_displacements(slice(f, f + 1)) for f in frames])
    control = s.control_displacements(slice(None))[frames]
    for i, frame in enumerate(frames):
        error = np.linalg.norm(deformed[i] - truth[i], axis=1)
        lve = error[probe.lip_vertices].max()
        np.testing.assert_allclose(run.errors["lve_mm"][frame], lve, rtol=1e-12)
        np.testing.assert_allclose(run.errors["lve_mm2"][frame], lve**2, rtol=1e-12)
        np.testing.assert_allclose(run.errors["mve_mm"][frame], error[probe.animated].mean(), rtol=1e-12)
        regions = [error[members].max() for members in probe.region_vertex_members]
        np.testing.assert_allclose(run.per_lip_error[frame], regions, rtol=1e-12)
        gap = [np.linalg.norm(x[probe.slit_lower] - x[probe.slit_upper], axis=1).mean() for x in (deformed[i], truth[i])]
        np.testing.assert_allclose(run.errors["aperture_ratio"][frame], gap[0] / gap[1], rtol=1e-12)
        moved = deformed[i, s.projection[s.element_vertices]] - s.head.vertices[s.projection[s.element_vertices]]
        residual = np.linalg.norm(moved - control[i, s.element_vertices], axis=1).max()
        np.testing.assert_allclose(run.control_residual[frame], residual, rtol=1e-9, atol=1e-12)


def test_vertex_major_is_a_view_of_a_vertex_major_array_and_a_copy_of_any_other():
    rng = np.random.default_rng(4)
    by_frame = rng.normal(size=(5, 7, 3))
    for displacements in (by_frame, by_frame[:, ::2], np.asfortranarray(by_frame)):
        out = vertex_major(displacements)
        assert out.flags.c_contiguous and not np.shares_memory(out, displacements)
        np.testing.assert_array_equal(out, displacements.transpose(1, 0, 2))
    by_vertex = np.ascontiguousarray(by_frame.transpose(1, 0, 2)).transpose(1, 0, 2)
    out = vertex_major(by_vertex)
    assert np.shares_memory(out, by_vertex)
    np.testing.assert_array_equal(out, by_frame.transpose(1, 0, 2))


def test_bindings_are_cached_and_variants_differ(default_engine, default_result):
    v = Variant.create("barycentrics2", "distance", "10")
    assert default_engine.binding(v) is default_engine.binding(Variant.create("barycentrics2", "distance", 10.0))
    weighted = default_engine.run(v)
    assert not np.allclose(weighted.summary, default_result.summary)


def test_forget_drops_one_variants_bindings_only(default_scene):
    engine = Engine(default_scene)
    kept, dropped = Variant.create("barycentrics2"), Variant.create("barycentrics2", "distance", 10.0)
    kept_binding, dropped_binding = engine.binding(kept), engine.binding(dropped)
    context = default_scene.bind_context()
    engine.forget(dropped)
    assert engine.binding(kept) is kept_binding and default_scene.bind_context() is context
    assert engine.binding(dropped) is not dropped_binding  # bound again


def test_a_scene_made_from_another_builds_its_own_bind_contexts(default_scene):
    """dataclasses.replace with another head (as the bench's subdivided heads) must not reuse
    the contexts bound on the original head."""
    context = default_scene.bind_context()
    assert dataclasses.replace(default_scene).bind_context() is not context


def test_progress_is_reported_and_runs_can_be_cancelled(default_engine):
    seen = []
    default_engine.run(Variant.create(), progress=lambda f, m: seen.append(f))
    assert seen[0] == 0.0 and seen[-1] == 1.0 and seen == sorted(seen)
    with pytest.raises(Cancelled):
        default_engine.run(Variant.create(), cancelled=lambda: True)


def test_chunk_size_does_not_change_results(default_scene, default_result):
    small = Engine(default_scene, chunk=7).run(Variant.create())
    np.testing.assert_allclose(small.per_lip, default_result.per_lip)
    np.testing.assert_allclose(small.errors["lve_mm"], default_result.errors["lve_mm"])
    # the frame-local panel signals are measured chunk by chunk, jitter over the whole run
    assert list(small.signals) == list(default_result.signals)
    for name, values in default_result.signals.items():
        np.testing.assert_array_equal(small.signals[name], values, err_msg=name)


def test_a_run_on_threads_equals_the_serial_run_and_can_be_cancelled(default_scene):
    variant = Variant.create("planarbones", "planarbones", "50%")  # frame-based, with corner regions
    serial = Engine(default_scene, chunk=64).run(variant)
    threaded_engine = Engine(default_scene, chunk=64, threads=2)
    seen = []
    threaded = threaded_engine.run(variant, progress=lambda f, m: seen.append(f))
    assert seen == sorted(seen) and seen[-1] == 1.0 and len(seen) == 1 + -(-default_scene.n_frames // 64)
    np.testing.assert_array_equal(threaded.per_lip, serial.per_lip)
    np.testing.assert_array_equal(threaded.summary, serial.summary)
    for name, values in serial.errors.items():
        np.testing.assert_array_equal(threaded.errors[name], values)
    for name, values in serial.signals.items():
        np.testing.assert_array_equal(threaded.signals[name], values, err_msg=name)
    asked = []

    def cancel_after_two_chunks():
        asked.append(1)
        return len(asked) > 2

    with pytest.raises(Cancelled):
        threaded_engine.run(variant, cancelled=cancel_after_two_chunks)


def test_real_candide3_on_the_default_head(candide_scene):
    s = candide_scene
    assert s.lip_control.tolist() == list(CANDIDE_LIP_VERTICES)
    assert s.registration.rms < 10  # mm over the lip, eye and nose landmarks
    assert len(set(s.projection.tolist())) == 113
    # the inner-lip pairs coincide in CANDIDE-3 but land on their own lips
    for upper, lower in ((81, 83), (82, 84), (87, 40)):
        assert s.head_region[s.projection[upper]] == 0 and s.head_region[s.projection[lower]] == 1
    # the lip vertices land on the default head's lips
    lips = set(s.head.groups["lip_upper"]) | set(s.head.groups["lip_lower"])
    on_lips = sum(int(v) in lips for v in s.projection[s.lip_control])
    assert on_lips >= 14
    r = Engine(s).run(Variant.create())
    assert np.isfinite(r.per_lip).all() and r.lip_labels.tolist() == list(CANDIDE_LIP_VERTICES)
    assert r.control_residual.max() < 1e-9


def test_scene_from_an_au_track_drives_candide(tmp_path, candide_path):
    fau = tmp_path / "talk.fau"
    fau.write_text("".join(f"{k / 25:.2f} 0 0 0 {0.5 * np.sin(k / 4) ** 2:.4f}\n" for k in range(30)))
    setup = tmp_path / "setup.txt"
    setup.write_text(f"name=au\nmeshpath=default\ncontrolpath={candide_path}\nanimation=talk.fau\n")
    scene = load_scene(setup)
    assert scene.animation.kind == "au" and not scene.has_ground_truth
    assert len(scene.labels) == 1 and scene.perceptual is None
    d = scene.control_displacements(slice(None))
    jaw = scene.control.animation_units[3]
    assert np.abs(d[:, jaw.vertices]).max() > 1  # mm: the jaw drop moves its vertices
    r = Engine(scene).run(Variant.create())
    assert r.errors == {} and np.isfinite(r.summary).all()


def test_a_control_mesh_without_registration_is_a_clear_error(tmp_path):
    from faceinspect.errors import InputError

    (tmp_path / "tri.wfm").write_text("# VERTEX LIST:\n3\n0 0 0\n1 0 0\n0 1 0\n\n# FACE LIST:\n1\n0 1 2\n\n# END OF FILE\n")
    setup = tmp_path / "setup.txt"
    setup.write_text("name=t\nmeshpath=default\ncontrolpath=tri.wfm\nlipvertices=0 1 2\n")
    with pytest.raises(InputError) as info:
        load_scene(setup)
    assert info.value.line == 3 and "registration" in str(info.value)


def test_head_placement_moves_mask_and_blendshapes_with_it(tmp_path, default_result):
    setup = tmp_path / "setup.txt"
    setup.write_text("name=placed\nmeshpath=default\ncontrolpath=default\nposition=10 -650 40\nrotation=0 110 0\n")
    scene = load_scene(setup)
    assert scene.registration.source.startswith("identity")
    r = Engine(scene).run(Variant.create())
    # a rigid placement changes nothing the metrics measure
    np.testing.assert_allclose(r.summary, default_result.summary, atol=1e-9)
    np.testing.assert_allclose(r.errors["lve_mm"], default_result.errors["lve_mm"], atol=1e-6)
    assert r.control_residual.max() < 1e-9


def test_profile_reach_sets_the_geodesic_test(tmp_path, default_scene):
    setup = tmp_path / "setup.txt"
    setup.write_text("name=strict\nmeshpath=default\ncontrolpath=default\nreach=1.0\n")
    strict = load_scene(setup)
    assert strict.bind_context().reach_factor == 1.0 and default_scene.bind_context().reach_factor == 3.0
    loose, tight = default_scene.bind_context().closest, strict.bind_context().closest
    assert len(tight.vertex) <= len(loose.vertex)
    assert not (np.array_equal(loose.vertex, tight.vertex) and np.array_equal(loose.element, tight.element))


def test_extreme_but_valid_numbers_give_finite_tables(tmp_path, default_result):
    from faceinspect.reports.exports import export_run

    # the head near the edge of the coordinate range, turned almost all the way round, at 9999 fps;
    # then a control-point animation with 10 m displacements over 0..86000 s
    (tmp_path / "s.txt").write_text("name=far\nposition=900000 -900000 900000\nrotation=359 -179 90\nfps=9999\n\n"
                                    "name=wild\nanimation=a.npz\n")
    rng = np.random.default_rng(0)
    np.savez(tmp_path / "a.npz", displacements=rng.uniform(-1e4, 1e4, (4, 111, 3)), times=np.array([0, 1e-6, 2e-6, 86000.0]))
    far = load_scene(tmp_path / "s.txt", "far")
    result = Engine(far).run(Variant.create())
    # roughness does not depend on where the head is: the default placement's numbers, up to the
    # rounding of coordinates near 1e6 (measured: 2e-5 at most on values about 0.1-0.3)
    np.testing.assert_allclose(result.summary, default_result.summary, rtol=1e-3, atol=1e-6)
    assert result.times[-1] == pytest.approx((far.n_frames - 1) / 9999)
    wild = Engine(load_scene(tmp_path / "s.txt", "wild"))
    for variant in (
        Variant.create(),
        Variant.create("renato1", "distance", "1e5"),
        Variant.create("rbf", params={"smoothing": 1e6}),
    ):
        r = wild.run(variant)
        for values in (r.per_lip, r.summary, r.syllables.mean_roughness, r.control_residual):
            assert np.all(np.isfinite(values)), variant.label
        folder = export_run(r, tmp_path / "out")
        assert "nan" not in (folder / "dataMetrics.txt").read_text() and "inf" not in (folder / "syllables.csv").read_text()


def test_the_finite_check_finds_the_first_bad_frame_and_passes_huge_finite_numbers():
    # the check sums first (NaN and infinity reach the sum); a sum that overflows is looked at value by value
    huge = np.full((4, 5, 3), 1e308)
    check_finite_chunk("X", slice(10, 14), {"the deformed head": huge})
    for bad in (np.nan, np.inf, -np.inf):
        values = np.ones((4, 5, 3))
        values[2, 3, 1] = bad
        with pytest.raises(NonFiniteRun, match="X: the deformed head is not finite from frame 12"):
            check_finite_chunk("X", slice(10, 14), {"the deformed head": values})


def test_a_variant_of_non_finite_numbers_is_refused_at_its_first_chunk(tmp_path):
    # was: study wrote nan into lve, lve_mm, mve, aperture_ratio and control_residual, exit 0
    study_file = tmp_path / "study.txt"
    study_file.write_text(HUGE_EPSILON)
    (variant,) = read_study(study_file)
    engine = Engine(load_scene(paths.DEFAULT_SETUP), chunk=32)
    assert engine.scene.n_frames > 2 * engine.chunk
    done: list[float] = []
    with pytest.raises(NonFiniteRun, match=r"epsilon=1e\+308.*not finite from frame 0"):
        engine.run(variant.variant, progress=lambda fraction, _: done.append(fraction))
    assert done == [0.0]  # refused before any chunk was reported done
    with pytest.raises(NonFiniteRun):
        run_study(variants=[variant], workers=1)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_non_finite_deformed_vertex_is_named_at_its_first_frame(default_scene, bad, monkeypatch):
    # the run skips summing the deformed head when the errors are finite; when they are not,
    # the head is still the quantity named, at the first frame it goes wrong
    engine = Engine(default_scene, chunk=32)
    variant = Variant.create()
    probe, full = engine.probe, engine.binding(variant)
    assert probe is not None
    row = int(np.searchsorted(engine.measured_vertices, probe.lip_vertices[0]))

    class Broken(Binding):
        def __init__(self, binding: Binding):
            self.binding = binding

        def deform(self, control_displacements):
            out = self.binding.deform(control_displacements)
            if len(out) > 8:
                out[8, row, 1] = bad  # the ninth frame of every chunk
            return out

    restricted = full.restricted
    monkeypatch.setattr(full, "restricted", lambda rows: Broken(restricted(rows)))
    with pytest.raises(NonFiniteRun, match=r"the deformed head is not finite from frame 8 "):
        engine.run(variant)


def test_an_engine_keeps_blas_to_one_thread_serial_or_on_threads():
    code = ("import sys, json; sys.path.insert(0, sys.argv[1]); import numpy, scipy.linalg\n"
            "from helpers import blas_threads\n"
            "from faceinspect.engine.run import Engine\n"
            "before = blas_threads(); Engine(None, threads=2)\n"
            "print(json.dumps([before, blas_threads()]))")
    out = subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent)], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent)}, check=True)
    before, after = json.loads(out.stdout)
    if not before or max(before) == 1:
        pytest.skip("no OpenBLAS with more than one thread here")
    assert set(after) == {1}
