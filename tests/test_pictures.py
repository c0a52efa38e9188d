"""Pictures never cover their own data: a chart's legend lies outside its axes, a heat map's
colour bar beside the faces, and bars start at zero (checked on the geometry, not by eye)."""

from __future__ import annotations

import os
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from faceinspect.render.backend import available_platforms
from faceinspect.render.charts import syllable_figure, variant_figure


def overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_the_syllable_charts_legend_covers_no_point_and_no_axis(default_result, default_scene):
    from faceinspect.metrics.agreement import DIFFICULT_BELOW_PCT

    table = default_result.syllables
    fig = syllable_figure(table.syllables, table.mean_roughness, default_scene.perceptual, {"pa"}, "t")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    (legend,) = fig.legends
    box = legend.get_window_extent(renderer)
    assert len(fig.axes) == 2  # roughness and, on the twin axis, recognition
    for ax in fig.axes:
        assert not overlaps(box, ax.get_tightbbox(renderer)), "the legend overlaps an axis, its ticks or labels"
        for line in ax.get_lines():
            xy = ax.transData.transform(np.column_stack(line.get_data()).astype(float))
            xy = xy[np.isfinite(xy).all(axis=1)]
            inside = (xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1)
            assert not inside.any(), f"the legend covers a point of {line.get_label()!r}"
    assert DIFFICULT_BELOW_PCT in fig.axes[1].get_lines()[-1].get_ydata()


def study_rows():
    """Letters A-R with the thesis' figures, then S and T beyond the thesis (none), with
    values far from zero (as the study's means are)."""
    rows = []
    for i, letter in enumerate("ABCDEFGHIJKLMNOPQRST"):
        thesis = letter <= "R"
        rows.append(SimpleNamespace(letter=letter, mean=0.10 + 0.005 * i, variance=3e-5 + 1e-6 * i,
                                    thesis_mean=0.03 + 0.001 * i if thesis else None,
                                    thesis_variance=2e-5 + 1e-6 * i if thesis else None))
    return rows


def test_the_variant_charts_bars_start_at_zero_and_the_thesis_panels_have_no_empty_slots():
    fig = variant_figure(study_rows(), "t")
    fig.canvas.draw()
    titles = {ax.get_title(): ax for ax in fig.axes}
    for ax in titles.values():
        assert ax.get_ylim()[0] == 0.0, ax.get_title()
        tops = [bar.get_height() for bar in ax.patches]
        assert max(tops) <= ax.get_ylim()[1]
    for name in ("mean roughness (ours)", "variance (ours)"):
        assert [t.get_text() for t in titles[name].get_xticklabels()] == list("ABCDEFGHIJKLMNOPQRST")
    for name in ("mean roughness (thesis, fig. 4.3)", "variance (thesis, fig. 4.4)"):
        ax = titles[name]
        assert [t.get_text() for t in ax.get_xticklabels()] == list("ABCDEFGHIJKLMNOPQR")
        assert len(ax.patches) == 18
        assert ax.get_xlim()[1] < 17.5 + 1  # the last bar (R, at 17) and a margin: no room kept for S and T


@pytest.fixture
def opengl():
    if not available_platforms() and not os.environ.get("PYOPENGL_PLATFORM"):
        pytest.skip("no offscreen OpenGL (install libegl1 libegl-mesa0 libgl1-mesa-dri)")


@pytest.mark.render
def test_a_strips_colour_bar_lies_beside_the_last_face(opengl, default_engine, tmp_path):
    from faceinspect.engine.study import read_study
    from faceinspect.engine.variant import Variant
    from faceinspect.render.annotate import caption, colour_bar, image_size_for
    from faceinspect.render.snapshot import heat_range_of, render_panel, render_strip

    study = {s.letter: s.variant for s in read_study()}
    panels: list[tuple[str, Variant | None]] = [("A", study["A"]), ("H", study["H"])]
    size, frame, gap = (200, 220), 100, 8
    out = tmp_path / "strip.png"
    render_strip(default_engine, panels, frame, out, size, "lips", heatmap=True)
    strip = np.asarray(Image.open(out).convert("RGB"))
    heat = heat_range_of(default_engine, [v for _, v in panels], frame)
    bar = colour_bar(size[1], *heat, title="roughness")
    assert strip.shape == (size[1], 2 * size[0] + gap + bar.shape[1], 3)
    summary, errors = default_engine.frame_metrics(study["H"], frame)
    lines = ["H", f"rough {summary[2]:.4f}", f"LVE {errors['lve_mm']:.2f} mm"]
    alone = caption(render_panel(default_engine, study["H"], frame, image_size_for(size, 3), "lips", heat), lines)
    last = strip[:, size[0] + gap: 2 * size[0] + gap]
    # Mesa's software rasteriser is not bit-exact from one render to the next (a pixel or two of
    # a face's 44,000 differ between two renders of the same panel); a colour bar drawn over the
    # face would change thousands.
    differing = np.any(last != alone, axis=2)
    assert differing.sum() <= 0.0005 * differing.size, f"something is drawn over the last face ({differing.sum()} pixels)"
    assert np.array_equal(strip[:, 2 * size[0] + gap:], bar)


@pytest.mark.render
def test_a_snapshots_colour_bar_lies_beside_the_face(opengl, default_engine, tmp_path):
    from faceinspect.engine.variant import Variant
    from faceinspect.render.annotate import colour_bar, image_size_for
    from faceinspect.render.snapshot import heat_range_of, render_frame, render_panel

    size, frame = (400, 400), 100
    out = tmp_path / "snap.png"
    render_frame(default_engine, Variant.create(), frame, out, size, "lips", heatmap=True)
    image = np.asarray(Image.open(out).convert("RGB"))
    assert image.shape == (400, 400, 3)  # --size is the size of the PNG, colour bar included
    width, height = image_size_for(size, 2)
    heat = heat_range_of(default_engine, [Variant.create()], frame)
    bar = colour_bar(height, *heat, title="triangle roughness")
    face = render_panel(default_engine, Variant.create(), frame, (width - bar.shape[1], height), "lips", heat)
    assert np.array_equal(image[:height, : face.shape[1]], face)
    assert np.array_equal(image[:height, face.shape[1]:], bar)
