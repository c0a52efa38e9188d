"""Pictures in half-blocks (the Face view without terminal graphics): two pixel rows per cell,
the upper pixel as the colour of "▀" and the lower as its background, runs of one colour pair
as one segment, the picture averaged down to the cells; in 256 colours dithered to the xterm
palette."""

import numpy as np
import pytest
from PIL import Image
from rich.color import ColorSystem, ColorType
from scipy.ndimage import gaussian_filter
from textual.app import App, ComposeResult
from textual.color import Color as TextualColor
from textual.geometry import Size

from faceinspect.tui.colours import PALETTE, dither_xterm256, nearest_rows
from faceinspect.tui.widgets.halfblocks import HalfBlockPicture, half_block_strips

pytestmark = pytest.mark.tui

RED, BLUE, WHITE = (255, 0, 0), (0, 0, 255), (255, 255, 255)


def picture(rows):
    return Image.fromarray(np.array(rows, dtype=np.uint8))


def cells(strip):
    """(text, colour, background) per segment, colours as RGB triplets."""
    return [(s.text, s.style.color.get_truecolor(), s.style.bgcolor.get_truecolor()) for s in strip]


def test_each_cell_shows_its_upper_pixel_over_its_lower_one_and_runs_are_one_segment():
    image = picture([[RED, RED, RED, WHITE],
                     [BLUE, BLUE, BLUE, WHITE],
                     [WHITE, WHITE, RED, RED],
                     [WHITE, WHITE, RED, RED]])
    strips = half_block_strips(image, Size(4, 2))
    assert len(strips) == 2 and all(strip.cell_length == 4 for strip in strips)
    assert cells(strips[0]) == [("▀▀▀", RED, BLUE), ("▀", WHITE, WHITE)]
    assert cells(strips[1]) == [("▀▀", WHITE, WHITE), ("▀▀", RED, RED)]


def test_a_larger_picture_is_averaged_down_to_the_cells():
    image = picture([[RED] * 4 + [BLUE] * 4] * 8)  # 8×8: left half red, right half blue
    strips = half_block_strips(image, Size(2, 2))
    assert [cells(strip) for strip in strips] == [[("▀", RED, RED), ("▀", BLUE, BLUE)]] * 2
    gray = picture([[(0, 0, 0), (255, 255, 255)]] * 2)  # one cell from two by two pixels
    [[(_, upper, lower)]] = [cells(strip) for strip in half_block_strips(gray, Size(1, 1))]
    assert upper == lower and all(126 <= c <= 129 for c in upper)
    assert half_block_strips(gray, Size(0, 3)) == []


class PictureApp(App[None]):
    CSS = "HalfBlockPicture { width: 6; height: 3; }"

    def compose(self) -> ComposeResult:
        yield HalfBlockPicture(id="picture")


@pytest.mark.asyncio
async def test_the_widget_draws_its_picture_and_redraws_a_new_one():
    app = PictureApp()
    async with app.run_test(size=(20, 6)) as pilot:
        widget = app.query_one(HalfBlockPicture)
        assert widget.render_line(0).text == " " * 6  # no picture yet
        widget.image = picture([[RED] * 6] * 6)
        await pilot.pause()
        assert cells(widget.render_line(2)) == [("▀" * 6, RED, RED)]
        widget.image = picture([[BLUE] * 6] * 6)
        assert cells(widget.render_line(0)) == [("▀" * 6, BLUE, BLUE)]


# -- 256 colours ----------------------------------------------------------------------------------
def floyd_steinberg_reference(pixels):
    """Floyd–Steinberg one pixel at a time, in raster order, to the same nearest colours."""
    work = pixels.astype(float).copy()
    height, width = work.shape[:2]
    out = np.empty((height, width), dtype=int)
    for y in range(height):
        for x in range(width):
            value = np.clip(work[y, x], 0, 255)
            row = int(nearest_rows(value[None])[0])
            out[y, x] = row + 16
            error = value - PALETTE[row]
            for dy, dx, share in ((0, 1, 7 / 16), (1, -1, 3 / 16), (1, 0, 5 / 16), (1, 1, 1 / 16)):
                if y + dy < height and 0 <= x + dx < width:
                    work[y + dy, x + dx] += error * share
    return out


def test_dithering_is_floyd_steinberg_in_raster_order():
    rng = np.random.default_rng(3)
    for height, width in ((1, 1), (1, 9), (7, 1), (6, 11), (13, 5)):
        pixels = rng.integers(0, 256, (height, width, 3))
        assert np.array_equal(dither_xterm256(pixels), floyd_steinberg_reference(pixels)), (height, width)
    grey = np.full((4, 4, 3), 128)  # exactly the ramp's 128: no error to diffuse
    assert set(dither_xterm256(grey).ravel()) == {232 + 12}
    assert np.array_equal(PALETTE[0], [0, 0, 0]) and np.array_equal(PALETTE[215], [255, 255, 255])
    assert np.array_equal(PALETTE[16 + 1 * 36 + 2 * 6 + 3 - 16], [95, 135, 175])  # xterm's index 67


def shown_in_256_colours(strips):
    """The cells' colours as a 256-colour terminal shows them (Rich maps truecolor to its nearest
    palette colour there), as an (2 rows per strip) × width × 3 RGB array."""
    rows: list[list[tuple[int, int, int]]] = []
    for strip in strips:
        upper: list[tuple[int, int, int]] = []
        lower: list[tuple[int, int, int]] = []
        for segment in strip:
            assert segment.style is not None and segment.style.color and segment.style.bgcolor
            for colour, into in ((segment.style.color, upper), (segment.style.bgcolor, lower)):
                rgb = colour.downgrade(ColorSystem.EIGHT_BIT).get_truecolor()
                into += [(rgb.red, rgb.green, rgb.blue)] * len(segment.text)
        rows += [upper, lower]
    return np.array(rows, dtype=float)


def blurred(pixels):
    """As the eye sees half-blocks: each colour over about a cell."""
    return np.stack([gaussian_filter(pixels[..., c], 1.0) for c in range(3)], axis=-1)


@pytest.fixture(scope="module")
def lips_picture(default_engine):
    from faceinspect.engine.variant import Variant
    from faceinspect.render.backend import RenderUnavailable
    from faceinspect.render.faces import FaceMode, render_face

    try:
        picture = render_face(default_engine, Variant.create(), 16, FaceMode(view="lips"))  # "pa": the mouth opens
    except RenderUnavailable as exc:
        pytest.skip(f"no offscreen rendering here: {exc}")
    return Image.fromarray(picture.image)


@pytest.mark.parametrize("cells", [Size(26, 13), Size(47, 24)])  # the Face view at 80×24, and at 120×40
def test_in_256_colours_the_lips_keep_their_mean_colour_and_shading(lips_picture, cells):
    truth = np.asarray(lips_picture.resize((cells.width, 2 * cells.height), Image.Resampling.BOX), dtype=float)
    height, width = truth.shape[:2]
    mouth = (slice(int(0.35 * height), int(0.75 * height)), slice(int(0.15 * width), int(0.85 * width)))
    luma = np.array([0.299, 0.587, 0.114])

    def errors(shown):
        seen, true = blurred(shown)[mouth], blurred(truth)[mouth]
        mean_error = np.abs(seen.mean(axis=(0, 1)) - true.mean(axis=(0, 1))).max()
        shading_error = np.sqrt((((seen - true) @ luma) ** 2).mean())  # lightness, where the lips' outline is
        return mean_error, shading_error

    dithered = shown_in_256_colours(half_block_strips(lips_picture, cells, "256"))
    mean_error, shading_error = errors(dithered)
    assert mean_error < 1.5 and shading_error < 1.5, (mean_error, shading_error)
    assert len({tuple(c) for c in dithered.reshape(-1, 3)}) > 12  # many palette colours, not a few patches
    # the truecolor cells Rich maps to its nearest colours: posterized (what 256-colour terminals showed)
    posterized = errors(shown_in_256_colours(half_block_strips(lips_picture, cells, "truecolor")))
    assert posterized[0] > 4 and posterized[1] > 2.5, posterized


@pytest.mark.asyncio
async def test_the_widget_dithers_when_the_terminal_advertises_256_colours(monkeypatch):
    monkeypatch.setenv("TERM", "xterm-256color")
    monkeypatch.delenv("COLORTERM", raising=False)
    app = PictureApp()  # its console reads the environment now
    assert app.console.color_system == "256"
    async with app.run_test(size=(20, 6)) as pilot:
        widget = app.query_one(HalfBlockPicture)
        widget.image = picture([[(210, 185, 178)] * 6] * 6)  # skin: between the cube's levels
        await pilot.pause()
        styles = [s.style for y in range(3) for s in widget.render_line(y)]
        colours = {(style.color.type, style.color.number) for style in styles if style and style.color}
        assert all(kind == ColorType.EIGHT_BIT for kind, _ in colours) and len(colours) > 1, colours
        # and so they leave the app: its line filters (Textual's ANSI one) keep the palette entries
        sent = []
        for y in range(3):
            segments = list(widget.render_line(y))
            for line_filter in app.get_line_filters():
                segments = line_filter.apply(segments, TextualColor(0, 0, 0))
            sent += [s.style for s in segments]
        assert {(style.color.type, style.color.number) for style in sent if style and style.color} == colours
