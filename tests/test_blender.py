"""Blender's Surface Deform and Laplacian Deform as peers (docs/algorithms.md, "Blender's deformers"):
what faceinspect computes is what Blender computes, checked against bpy run directly
(tests/blender_oracle.py, in its own process); and without the extra they are listed as
needing it."""

from __future__ import annotations

import csv
import gc
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from test_algorithms import small_scene

from faceinspect.algorithms import REGISTRY, get_algorithm
from faceinspect.algorithms.weights import associate
from faceinspect.engine.run import Engine
from faceinspect.engine.variant import Variant

HERE = Path(__file__).parent
REPO = HERE.parent
PEERS = ("blender_surfacedeform", "blender_laplacian")
ORACLE_FRAMES = [16, 100, 250]


needs_bpy = pytest.mark.usefixtures("blender_extra")


def bind(ctx, name, **params):
    values = {p.name: p.default for p in REGISTRY[name].parameters}
    values.update(params)
    return get_algorithm(name).bind(ctx, associate(ctx, "none", None), values)


def oracle(tmp_path: Path, scene, frames: list[int], cases: list[str]) -> dict[str, np.ndarray]:
    """bpy run directly on the scene's head and control mesh as faceinspect loaded them."""
    source, target = tmp_path / "in.npz", tmp_path / "out.npz"
    np.savez(source, head_vertices=scene.head.vertices, head_faces=scene.head.faces, nape=scene.head.nape,
             control_points=scene.control_points, control_faces=scene.control.faces, control_head=scene.projection,
             displacements=scene.control_displacements(np.asarray(frames)), cases="\n".join(cases))
    subprocess.run([sys.executable, str(HERE / "blender_oracle.py"), str(source), str(target)], check=True,
                   capture_output=True, timeout=300)
    return dict(np.load(target))


@needs_bpy
def test_surface_deform_is_what_blender_computes_on_the_default_head(default_scene, default_engine, tmp_path):
    expected = oracle(tmp_path, default_scene, ORACLE_FRAMES, ["SURFACE_DEFORM 4.0 1.0", "SURFACE_DEFORM 9.0 0.5"])
    control = default_scene.control_displacements(np.asarray(ORACLE_FRAMES))
    for case, params in (("case0", {}), ("case1", {"falloff": 9.0, "strength": 0.5})):
        ours = default_engine.binding(Variant.create("blender_surfacedeform", params=params)).deform(control)
        assert np.abs(expected[case]).max() > 1.0  # the frames move the head by millimetres
        np.testing.assert_allclose(ours, expected[case], atol=1e-5)
    # the parameters reach the modifier: half the strength, another result
    assert np.abs(expected["case0"] - expected["case1"]).max() > 0.1


@needs_bpy
def test_laplacian_deform_is_what_blender_computes_on_the_default_head(default_scene, default_engine, tmp_path):
    frames = ORACLE_FRAMES[:2]
    expected = oracle(tmp_path, default_scene, frames, ["LAPLACIAN 0 0"])["case0"]
    ours = default_engine.binding(Variant.create("blender_laplacian")).deform(
        default_scene.control_displacements(np.asarray(frames)))
    assert np.abs(expected).max() > 1.0
    np.testing.assert_allclose(ours, expected, atol=1e-5)


@needs_bpy
@pytest.mark.parametrize("name", PEERS)
def test_a_translation_of_the_control_mesh_is_reproduced(name):
    ctx = replace(small_scene("none"), movable=np.ones(169, bool))  # nothing held: the whole head follows
    shift = np.array([0.3, -1.2, 0.7])
    out = bind(ctx, name).deform(np.broadcast_to(shift, (2, ctx.n_control, 3)).copy())
    np.testing.assert_allclose(out, np.broadcast_to(shift, out.shape), atol=1e-5)  # Blender's float32


@needs_bpy
def test_laplacian_deform_holds_the_nape_and_follows_the_control_points():
    ctx = small_scene("none")
    motion = np.zeros((1, ctx.n_control, 3))
    motion[0, :, 0] = 0.1
    motion[0, :, 2] = 0.2 * np.arange(ctx.n_control) / ctx.n_control
    held = np.flatnonzero(~ctx.movable)
    anchored = bind(ctx, "blender_laplacian").deform(motion)[0]
    free = bind(replace(ctx, movable=np.ones(ctx.n_head, bool)), "blender_laplacian").deform(motion)[0]
    # the nape's anchors hold it (in the least-squares sense: Blender's anchors are soft)
    assert np.linalg.norm(anchored[held], axis=1).max() < 0.4 * np.linalg.norm(free[held], axis=1).min()
    drivers = ctx.movable[ctx.control_head]
    residual = np.linalg.norm(anchored[ctx.control_head[drivers]] - motion[0, drivers], axis=1)
    size = np.linalg.norm(motion[0, drivers], axis=1)
    assert residual.mean() < 0.1 * size.mean() and residual.max() < 0.4 * size.max()


@needs_bpy
@pytest.mark.parametrize("name", PEERS)
def test_a_control_point_of_no_triangle_drives_nothing(name):
    from test_weights import with_stray_point

    ctx, stray = with_stray_point()
    binding = bind(ctx, name)
    still = np.zeros((1, ctx.n_control, 3))
    moved = still.copy()
    moved[0, stray] = [3.0, -1.0, 2.0]
    assert np.array_equal(binding.deform(moved), binding.deform(still))


@needs_bpy
def test_runs_on_threads_match_and_each_binding_keeps_its_own_scene_until_dropped(default_scene):
    import bpy

    variant = Variant.create("blender_surfacedeform")
    before = len(bpy.data.scenes)
    one, two = Engine(default_scene, chunk=64), Engine(default_scene, chunk=64, threads=2)
    results = [one.run(variant), two.run(variant)]
    assert len(bpy.data.scenes) == before + 2  # one per bound variant, per engine
    np.testing.assert_array_equal(results[0].summary, results[1].summary)
    assert results[0].errors["lve_mm"].mean() > 0
    del one, two
    gc.collect()
    assert len(bpy.data.scenes) == before


def test_without_the_extra_the_peers_are_listed_as_needing_it_and_picking_one_says_how_to_install(tmp_path):
    hide = "import sys; sys.modules['bpy'] = None; from faceinspect.cli.main import main; sys.exit(main(sys.argv[1:]))"
    listed = subprocess.run([sys.executable, "-c", hide, "algorithms"], capture_output=True, text=True, cwd=REPO,
                            timeout=120, env={**os.environ, "COLUMNS": "250"})
    assert listed.returncode == 0, listed.stderr
    for name in PEERS:
        assert name in listed.stdout
    assert "needs the 'blender' extra" in listed.stdout and "pip install 'faceinspect[blender]'" in listed.stdout
    picked = subprocess.run([sys.executable, "-c", hide, "run", "--algorithm", "blender_laplacian",
                             "--export", str(tmp_path)], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert picked.returncode == 2
    assert "algorithm 'blender_laplacian' needs Blender as a Python module: pip install 'faceinspect[blender]'" in picked.stderr
    assert "Traceback" not in picked.stderr


def test_bpy_is_not_imported_with_faceinspect():
    code = ("import sys; import faceinspect.cli.main, faceinspect.engine.study, faceinspect.algorithms, "
            "faceinspect.io.mesh; print('bpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=120, check=True)
    assert out.stdout.strip() == "False"


@needs_bpy
def test_a_process_that_loaded_bpy_starts_its_workers_without_forking_itself():
    code = ("import bpy; from faceinspect.engine.processes import process_context; "
            "print(process_context(threaded=False).get_start_method())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=120, check=True)
    assert out.stdout.strip().splitlines()[-1] in ("forkserver", "spawn")


@needs_bpy
def test_the_bench_times_surface_deform_beside_our_fastest_linear_variant_and_planar_bones(default_scene):
    from faceinspect.bench import blender_side_by_side

    peers = blender_side_by_side(default_scene, frames=12)
    assert peers["frames"] == 12 and peers["vertices"] == default_scene.head.n_vertices
    assert peers["planarbones"]["letter"] == "J"
    assert peers["fastest_linear"]["variant"] not in PEERS
    assert peers["surfacedeform_vs_linear"] == pytest.approx(peers["surfacedeform_ms"] / peers["fastest_linear"]["ms"])
    assert peers["surfacedeform_vs_planarbones"] == pytest.approx(peers["surfacedeform_ms"] / peers["planarbones"]["ms"])
    from faceinspect.bench import blender_rows

    rows = blender_rows(peers)
    assert [r[0] for r in rows] == ["Blender's Surface Deform per frame", "Blender's Laplacian Deform per frame"]
    assert f"x Planar Bones (J, {peers['planarbones']['ms']:.3f} ms); whole head, 12 frames" in str(rows[0][2])


STUDY_BU = "name=B\ninterpolation=barycentrics2\n\nname=U\nvariant=Surface Deform\ninterpolation=blender_surfacedeform\n"


@needs_bpy
def test_the_study_runs_blenders_rows_with_ground_truth_errors(tmp_path):
    study = tmp_path / "study.txt"
    study.write_text(STUDY_BU)
    out = tmp_path / "study.csv"
    # its own process, as a user runs it: this one has loaded bpy, so it would not fork its workers
    done = subprocess.run([sys.executable, "-m", "faceinspect", "study", "--variants", str(study), "--workers", "2",
                           "--csv", str(out)], capture_output=True, text=True, cwd=REPO, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "not run" not in done.stdout
    rows = {r["letter"]: r for r in csv.DictReader(out.open())}
    assert set(rows) == {"B", "U"} and rows["U"]["algorithm"] == "blender_surfacedeform"
    assert float(rows["U"]["lve"]) > 0 and float(rows["U"]["lve"]) != float(rows["B"]["lve"])


def test_without_the_extra_the_study_says_which_rows_it_leaves_out(tmp_path):
    study = tmp_path / "study.txt"
    study.write_text(STUDY_BU)
    hide = "import sys; sys.modules['bpy'] = None; from faceinspect.cli.main import main; sys.exit(main(sys.argv[1:]))"
    done = subprocess.run([sys.executable, "-c", hide, "study", "--variants", str(study), "--workers", "1"],
                          capture_output=True, text=True, cwd=REPO, timeout=300, env={**os.environ, "COLUMNS": "250"})
    assert done.returncode == 0, done.stderr
    assert "thesis study: 1 variants" in done.stdout
    assert ("U (Surface Deform) not run: algorithm 'blender_surfacedeform' needs Blender as a Python module: "
            "pip install 'faceinspect[blender]'") in done.stdout


@needs_bpy
def test_a_dask_worker_runs_blenders_peers_as_this_process_does(default_engine, tmp_path, capsys):
    import pyarrow.parquet as pq
    from test_sweep import Cluster

    from faceinspect.cli.main import main

    cluster = Cluster(1)
    try:
        assert main(["sweep", "--algorithms", "blender_surfacedeform", "--param", "falloff=4,8", "--scheduler",
                     cluster.address, "--out", str(tmp_path / "dask")]) == 0
    finally:
        cluster.close()
    assert f"running 2 cells on Dask cluster {cluster.address}" in capsys.readouterr().out
    rows = {r["params"]: r for r in pq.read_table(tmp_path / "dask" / "sweep.parquet").to_pylist()}
    for falloff in (4.0, 8.0):
        local = default_engine.run(Variant.create("blender_surfacedeform", params={"falloff": falloff}))
        row = next(r for p, r in rows.items() if f'"falloff": {falloff}' in p)
        assert row["mean_roughness"] == pytest.approx(local.mean_variance[0], rel=1e-12)
        assert row["lve_mm"] == pytest.approx(local.errors["lve_mm"].mean(), rel=1e-12)


WORKER_SCRIPT = """
import multiprocessing

from faceinspect.io.blender import blender


def version(_):
    with blender("a worker") as bpy:
        return bpy.app.version_string


if __name__ == "__main__":
    import bpy  # the parent loads Blender, which puts its script folders on sys.path

    for method in ("forkserver", "spawn"):
        with multiprocessing.get_context(method).Pool(1) as pool:
            print(method, pool.map(version, [0])[0])
"""


@needs_bpy
def test_workers_of_a_process_that_loaded_bpy_load_bpy_too(tmp_path):
    script = tmp_path / "workers.py"
    script.write_text(WORKER_SCRIPT)
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=REPO, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["forkserver", "5.0.1", "spawn", "5.0.1"]


@needs_bpy
@pytest.mark.tui
@pytest.mark.asyncio
async def test_the_inspector_picks_surface_deform_and_shows_its_parameters(default_app):
    from textual.widgets import Select
    from tui_helpers import run_algorithm, until

    app = default_app
    async with app.run_test(size=(100, 32)) as pilot:
        options = [str(value) for _, value in app.query_one("#algorithm", Select)._options]
        assert set(PEERS) <= set(options)  # the picker is the registry
        _, result = await run_algorithm(pilot, "blender_surfacedeform")  # bound and run on a worker thread
        assert result.variant.algorithm == "blender_surfacedeform" and result.errors["lve_mm"].mean() > 0
        assert app.query_one("#weights", Select).disabled  # Blender knows no weight systems
        await until(pilot, lambda: {"param-falloff", "param-strength"} <= {w.id for w in app.query(".param")})
