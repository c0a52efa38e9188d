"""A picture in Unicode half-blocks, for terminals without graphics (tmux, plain SSH, the
browser's terminal under ``faceinspect serve``): each cell is "▀" with the upper pixel as its
colour and the lower pixel as its background, so a cell shows two pixels.

textual-image draws half-blocks too, as a Rich renderable of one segment and one new style per
cell; Textual then splits and crops those segments line by line on every repaint, which was
about half of each frame step in the Face view. Here the picture becomes strips once, when it
is set (or the widget resized), a run of cells of one colour pair being one segment, and a
repaint hands the strips over. In a terminal with 256 colours the picture is dithered to the
xterm palette then (``faceinspect.tui.colours``), once per picture and size."""

from __future__ import annotations

import numpy as np
from PIL import Image as PILImage
from rich.color import Color, ColorTriplet, ColorType
from rich.segment import Segment
from rich.style import Style
from textual.geometry import Region, Size
from textual.strip import Strip
from textual.widget import Widget

from faceinspect.tui.colours import PALETTE, dither_xterm256

UPPER_HALF = "▀"
TRUECOLOR, EIGHT_BIT = "truecolor", "256"
# colour pair (upper << 24 | lower: RGB, or palette indices) -> its style, shared by all pictures
_styles: dict[tuple[str, int], Style] = {}
MAX_STYLES = 1 << 16


def _palette_colour(index: int) -> Color:
    """Palette entry ``index`` with its RGB: Textual turns a colour without RGB into RGB (its
    ANSI filter), which the console would then map back to a palette entry of Rich's choice,
    for a near-grey often another than the dithering chose."""
    return Color(f"color({index})", ColorType.EIGHT_BIT, number=index, triplet=ColorTriplet(*PALETTE[index - 16].tolist()))


def _style(colours: str, pair: int) -> Style:
    style = _styles.get((colours, pair))
    if style is None:
        if len(_styles) >= MAX_STYLES:
            _styles.clear()
        upper, lower = pair >> 24, pair & 0xFFFFFF
        if colours == EIGHT_BIT:  # palette indices, sent as such: Rich would map RGB to its own choice
            style = Style(color=_palette_colour(upper), bgcolor=_palette_colour(lower))
        else:
            style = Style(color=Color.from_rgb(upper >> 16, (upper >> 8) & 255, upper & 255),
                          bgcolor=Color.from_rgb(lower >> 16, (lower >> 8) & 255, lower & 255))
        _styles[(colours, pair)] = style
    return style


def half_block_strips(image: PILImage.Image, size: Size, colours: str = TRUECOLOR) -> list[Strip]:
    """``image`` averaged down to ``size`` cells (two pixel rows per cell), one strip per row,
    each run of cells with the same two colours one segment. ``colours``: the terminal's colour
    system (Rich's names); with ``256`` the cells are dithered to the xterm palette's 240 fixed
    colours (``dither_xterm256``). A 16-colour terminal gets Rich's nearest colours: its
    palette is the theme's, unknown here."""
    if size.width <= 0 or size.height <= 0:
        return []
    pixels = np.asarray(image.convert("RGB").resize((size.width, 2 * size.height), PILImage.Resampling.BOX),
                        dtype=np.int64)
    if colours == EIGHT_BIT:
        packed = dither_xterm256(pixels)
    else:
        colours, packed = TRUECOLOR, (pixels[..., 0] << 16) | (pixels[..., 1] << 8) | pixels[..., 2]
    pairs = (packed[0::2] << 24) | packed[1::2]  # rows of cells: upper pixel, lower pixel
    strips = []
    for row in pairs:
        starts = np.flatnonzero(np.diff(row, prepend=-1))
        lengths = np.diff(starts, append=len(row))
        strips.append(Strip([Segment(UPPER_HALF * n, _style(colours, pair)) for pair, n in
                             zip(row[starts].tolist(), lengths.tolist(), strict=True)], size.width))
    return strips


class HalfBlockPicture(Widget):
    """``image`` (a PIL image, or None) drawn in half-blocks over the whole widget, in the colours
    the app's console draws with (``App.console.color_system``: what the terminal advertises)."""

    def __init__(self, image: PILImage.Image | None = None, *, id: str | None = None,
                 classes: str | None = None) -> None:
        super().__init__(id=id, classes=classes)
        self._image = image
        self._strips: tuple[Size, list[Strip]] | None = None
        self._blank: Strip | None = None  # during a repaint

    @property
    def image(self) -> PILImage.Image | None:
        return self._image

    @image.setter
    def image(self, value: PILImage.Image | None) -> None:
        self._image, self._strips = value, None
        self.refresh()  # the widget's size does not follow the picture's: no layout pass

    def render_lines(self, crop: Region) -> list[Strip]:
        self._blank = Strip.blank(self.size.width, self.rich_style)  # its style walks the ancestors: once
        try:
            return super().render_lines(crop)
        finally:
            self._blank = None

    def render_line(self, y: int) -> Strip:
        size = self.size
        blank = self._blank or Strip.blank(size.width, self.rich_style)
        if self._image is None:
            return blank
        if self._strips is None or self._strips[0] != size:
            colours = self.app.console.color_system or TRUECOLOR  # None: no terminal (tests)
            self._strips = (size, half_block_strips(self._image, size, colours))
        strips = self._strips[1]
        return strips[y] if y < len(strips) else blank
