"""Offscreen snapshots, strips, charts and mesh export. These render for real: without
OpenGL they skip locally and fail in CI."""

import os

import numpy as np
import pytest
import trimesh
from PIL import Image

from faceinspect.cli.main import main
from faceinspect.render.backend import available_platforms

pytestmark = pytest.mark.render


@pytest.fixture(scope="module", autouse=True)
def opengl():
    if not available_platforms() and not os.environ.get("PYOPENGL_PLATFORM"):
        if os.environ.get("CI"):
            pytest.fail("no offscreen OpenGL in CI: .ci/run must install libegl1 libegl-mesa0 libgl1-mesa-dri")
        pytest.skip("no offscreen OpenGL (install libegl1 libegl-mesa0 libgl1-mesa-dri)")


def load(path):
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def shaded_fraction(image):
    return float((np.abs(image - 255).sum(axis=2) > 30).mean())


def test_doctor_renders(tmp_path, capsys):
    assert main(["doctor", "--out", str(tmp_path / "d.png")]) == 0
    assert "PYOPENGL_PLATFORM=" in capsys.readouterr().out
    assert shaded_fraction(load(tmp_path / "d.png")) > 0.1


def test_snapshot_shows_the_head_and_exports_the_mesh(tmp_path, default_engine):
    out, mesh = tmp_path / "f.png", tmp_path / "f.obj"
    assert main(["snapshot", "--frame", "16", "--size", "320x240", "--out", str(out), "--mesh", str(mesh)]) == 0
    image = load(out)
    assert image.shape[:2] == (240, 320)  # --size is the PNG's size, caption band included
    head = image[:180]
    assert 0.15 < shaded_fraction(head) < 0.95
    skin = head[np.abs(head - 255).sum(axis=2) > 30]
    assert skin[:, 0].mean() > skin[:, 2].mean()  # skin tone, reddish
    from faceinspect.engine.variant import Variant

    exported = trimesh.load(mesh, process=False)
    expected = default_engine.deformed(Variant.create(), slice(16, 17))[0]
    assert isinstance(exported, trimesh.Trimesh)
    np.testing.assert_allclose(exported.vertices, expected, atol=1e-5)


def test_views_differ_and_heatmap_is_coloured(tmp_path):
    paths = {}
    for view in ("front", "three-quarter", "lips"):
        paths[view] = tmp_path / f"{view}.png"
        assert main(["snapshot", "--frame", "16", "--size", "200x200", "--view", view, "--out", str(paths[view])]) == 0
    front, quarter, lips = (load(paths[v])[:200] for v in ("front", "three-quarter", "lips"))
    assert np.abs(front - quarter).mean() > 5 and np.abs(front - lips).mean() > 5
    assert shaded_fraction(lips) > shaded_fraction(front)  # the close-up fills the frame
    heat = tmp_path / "heat.png"
    assert main(["snapshot", "--frame", "16", "--size", "300x300", "--view", "lips", "--heatmap", "--out", str(heat)]) == 0
    pixels = load(heat)[:300]
    shaded = pixels[np.abs(pixels - 255).sum(axis=2) > 30]
    skin = lips[np.abs(lips - 255).sum(axis=2) > 30]
    # inferno's low end is purple (blue above red); skin is red above blue
    assert (shaded[:, 2] > shaded[:, 0]).mean() > 0.5 and (skin[:, 2] > skin[:, 0]).mean() < 0.05


def test_ground_truth_and_strip(tmp_path, capsys):
    truth = tmp_path / "t.png"
    assert main(["snapshot", "--ground-truth", "--frame", "16", "--size", "160x160", "--out", str(truth)]) == 0
    strip = tmp_path / "s.png"
    assert main(["strip", "--variants", "A,H,barycentrics2/distance/10", "--frame", "16", "--size", "150x150",
                 "--out", str(strip)]) == 0
    out = capsys.readouterr().out
    assert "ground truth" in out and "H: pointdistance_all" in out and "LVE" in out
    image = load(strip)
    assert image.shape[1] == 4 * 150 + 3 * 8 and image.shape[0] == 150  # ground truth + three variants


def test_control_overlay_draws_the_mask_and_red_lip_landmarks(tmp_path):
    plain, drawn = tmp_path / "plain.png", tmp_path / "overlay.png"
    common = ["snapshot", "--frame", "16", "--size", "300x300", "--view", "lips"]
    assert main([*common, "--out", str(plain)]) == 0
    assert main([*common, "--control-overlay", "--out", str(drawn)]) == 0
    a, b = load(plain), load(drawn)
    assert a.shape == b.shape == (300, 300, 3)
    changed = np.abs(a - b).sum(axis=2) > 60
    assert 0.01 < changed.mean() < 0.5
    red = (b[..., 0] > 200) & (b[..., 1] < 60) & (b[..., 2] < 60)
    blue = (b[..., 2] > 200) & (b[..., 0] < 60)
    assert red.sum() > 100 and blue.sum() > 100  # lip landmarks and wireframe edges
    strip = tmp_path / "strip.png"
    assert main(["strip", "--variants", "B", "--size", "160x200", "--control-overlay", "--out", str(strip)]) == 0
    assert load(strip).shape[:2] == (200, 2 * 160 + 8)


def test_a_size_too_small_for_its_caption_is_an_input_error(tmp_path):
    assert main(["snapshot", "--size", "400x40", "--out", str(tmp_path / "x.png")]) == 2


def test_strip_rejects_unknown_variants(tmp_path, capsys):
    out = tmp_path / "x.png"
    assert main(["strip", "--variants", "A,Z", "--out", str(out)]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "unknown algorithm 'Z' (known: barycentrics1, " in error[0]
    assert "Traceback" not in error[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []  # nothing rendered, nothing half-written


@pytest.mark.parametrize("argv", [["snapshot", "--frame", "9999"], ["snapshot", "--frame", "492", "--ground-truth"],
                                  ["strip", "--variants", "A", "--frame", "600"]])
def test_a_frame_beyond_the_animation_names_the_valid_range(tmp_path, capsys, argv):
    out = tmp_path / "x.png"
    assert main([*argv, "--out", str(out)]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    given = argv[argv.index("--frame") + 1]
    assert error == [f"faceinspect: error: --frame: expected 0..491 (the animation's 492 frames), got {given}"]
    assert not out.exists()


def test_a_frame_beyond_the_animation_is_a_value_error_in_the_engine(default_engine):
    with pytest.raises(ValueError, match=r"^frame: expected 0\.\.491 .*got 492$"):
        default_engine.frame_metrics(None, 492)


def test_syllable_chart(tmp_path):
    out = tmp_path / "c.png"
    assert main(["chart", "syllables", "--out", str(out)]) == 0
    image = load(out)
    assert image.shape[0] > 300 and shaded_fraction(image) > 0.02


@pytest.mark.asyncio
async def test_tui_snapshot_key_renders_the_current_frame(tmp_path, monkeypatch):
    from test_tui import until

    from faceinspect.tui.app import FaceInspectApp

    monkeypatch.chdir(tmp_path)
    app = FaceInspectApp()
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        await pilot.press("right", "right")
        await pilot.press("n")
        # not the hidden temporary file the atomic write renames into place
        await until(pilot, lambda: any((tmp_path / "faceinspect-snapshots").glob("[!.]*.png")), timeout=30)
        files = list((tmp_path / "faceinspect-snapshots").glob("[!.]*.png"))
        assert files[0].name.endswith("f0002.png")
        await until(pilot, lambda: any("wrote" in n.message for n in app._notifications), timeout=10)


def test_face_view_pictures_skip_multisampling_and_snapshots_keep_it(default_engine):
    from faceinspect.render.scene3d import framing_for, render_mesh

    head = default_engine.scene.head
    framing = framing_for("front", head.vertices)
    smooth = render_mesh(head.vertices, head.faces, framing, (200, 200)).astype(int)
    aliased = render_mesh(head.vertices, head.faces, framing, (200, 200), antialias=False).astype(int)
    again = render_mesh(head.vertices, head.faces, framing, (200, 200)).astype(int)
    np.testing.assert_array_equal(smooth, again)  # two renderers in one thread, each keeps its samples
    difference = np.abs(smooth - aliased).max(axis=2)
    assert 0 < (difference > 40).mean() < 0.05  # the same picture, its silhouette's edges stepped
    # multisampling blends edge pixels with the white background: more intermediate shades
    assert len(np.unique(smooth.reshape(-1, 3), axis=0)) > len(np.unique(aliased.reshape(-1, 3), axis=0))


def test_back_faces_are_culled_only_for_a_head_wound_outward(default_engine):
    from faceinspect.geometry.topology import outwardness
    from faceinspect.render.scene3d import framing_for, render_mesh

    head = default_engine.scene.head
    inward = head.faces[:, ::-1]
    assert outwardness(head.vertices, head.faces) > 0 > outwardness(head.vertices, inward)
    framing = framing_for("front", head.vertices)
    _, outward_depth = render_mesh(head.vertices, head.faces, framing, (160, 160), with_depth=True, antialias=False)
    _, inward_depth = render_mesh(head.vertices, inward, framing, (160, 160), with_depth=True, antialias=False)
    # drawn double-sided, the inward-wound head still shows its front surface, not the inside of its back
    covered = (outward_depth > 0) & (inward_depth > 0)
    assert covered.mean() > 0.2
    np.testing.assert_allclose(np.median(inward_depth[covered]), np.median(outward_depth[covered]), rtol=0.01)


def test_closing_one_render_thread_leaves_the_other_renderers_working(default_engine):
    from faceinspect.render.renderer import RenderThread
    from faceinspect.render.scene3d import framing_for, render_mesh

    head = default_engine.scene.head
    framing = framing_for("front", head.vertices)
    # this thread's two renderers (with and without multisampling): one of them is not current
    before = [render_mesh(head.vertices, head.faces, framing, (96, 96), antialias=a) for a in (True, False)]
    thread = RenderThread()
    other = thread.submit(render_mesh, head.vertices, head.faces, framing, (96, 96)).result()
    thread.close()  # frees that thread's renderer
    np.testing.assert_array_equal(other, before[0])
    for antialias, image in zip((True, False), before, strict=True):
        np.testing.assert_array_equal(render_mesh(head.vertices, head.faces, framing, (96, 96), antialias=antialias),
                                      image)


def test_doctor_says_what_the_terminal_advertises_and_how_to_get_truecolor(monkeypatch, capsys):
    from faceinspect.tui.colours import terminal_report

    for name in ("COLORTERM", "TEXTUAL_COLOR_SYSTEM", "TMUX", "SSH_CONNECTION"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("TERM", "tmux-256color")  # plain tmux, or SSH, which does not forward COLORTERM
    assert main(["doctor"]) == 0
    out = capsys.readouterr().out
    assert "TERM=tmux-256color COLORTERM=(not set)" in out and "colours: 256 (" in out and "dithered" in out
    assert "set -as terminal-features ',*:RGB'" in out and "SendEnv COLORTERM" in out and "AcceptEnv COLORTERM" in out
    monkeypatch.setenv("COLORTERM", "truecolor")
    assert main(["doctor"]) == 0
    out = capsys.readouterr().out
    assert "colours: truecolor" in out and "SendEnv" not in out
    tmux_without_rgb = terminal_report({"TERM": "tmux-256color", "COLORTERM": "truecolor", "TMUX": "/tmp/x"}, tmux_rgb=False)
    assert any("maps every colour to 256 itself" in line for line in tmux_without_rgb)
    assert terminal_report({"TERM": "xterm", "TEXTUAL_COLOR_SYSTEM": "truecolor"})[1].startswith("colours: truecolor")
    assert terminal_report({"TERM": "xterm"})[1].startswith("colours: standard (16: ")
