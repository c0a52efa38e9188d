"""Pictures in half-blocks (the Face view without terminal graphics): two pixel rows per cell,
the upper pixel as the colour of "▀" and the lower as its background, runs of one colour pair
as one segment, the picture averaged down to the cells."""

import numpy as np
import pytest
from PIL import Image
from textual.app import App, ComposeResult
from textual.geometry import Size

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
