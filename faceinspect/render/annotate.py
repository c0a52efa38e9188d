"""Labels, legends and side-by-side strips on rendered images (Pillow)."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from faceinspect.io.atomic import atomic_output


def font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        return ImageFont.load_default()


def heat_colors(values: np.ndarray, vmin: float, vmax: float) -> np.ndarray:
    """RGBA uint8 colours of the inferno map for ``values``."""
    from matplotlib import colormaps

    scaled = np.clip((values - vmin) / max(vmax - vmin, 1e-12), 0.0, 1.0)
    return (colormaps["inferno"](scaled) * 255).astype(np.uint8)


def colour_bar(height: int, vmin: float, vmax: float, title: str = "roughness") -> np.ndarray:
    """A white panel ``height`` pixels tall holding a vertical colour bar of the heat map's
    range, its title and its two ends: it goes beside a picture (:func:`with_colour_bar`),
    never over it, so that no face is hidden behind it."""
    size = max(12, height // 45)
    f = font(size)
    measure = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    labels = (f"{vmax:.3g}", f"{vmin:.3g}")
    text_w = int(max(measure.textlength(t, font=f) for t in labels)) + 1
    title_w = int(measure.textlength(title, font=f)) + 1
    pad, bar_w, bar_h = size // 2 + 2, max(12, size), max(1, height // 2)
    width = max(title_w, bar_w + 6 + text_w) + 2 * pad
    img = Image.new("RGB", (width, height), (255, 255, 255))
    y0 = height // 4
    ramp = heat_colors(np.linspace(vmax, vmin, bar_h), vmin, vmax)[:, :3]
    img.paste(Image.fromarray(np.repeat(ramp[:, None, :], bar_w, axis=1)), (pad, y0))
    draw = ImageDraw.Draw(img)
    draw.text((pad + bar_w + 6, y0 - size // 2), labels[0], fill=(0, 0, 0), font=f)
    draw.text((pad + bar_w + 6, y0 + bar_h - size // 2), labels[1], fill=(0, 0, 0), font=f)
    draw.text((pad, max(0, y0 - 2 * size)), title, fill=(0, 0, 0), font=f)
    return np.asarray(img)


def with_colour_bar(image: np.ndarray, vmin: float, vmax: float, title: str = "roughness") -> np.ndarray:
    """``image`` with :func:`colour_bar` to its right (the result is wider than ``image``)."""
    return side_by_side([image, colour_bar(image.shape[0], vmin, vmax, title)], gap=0)


def caption_font_size(width: int) -> int:
    return max(12, width // 28)


def caption_height(width: int, n_lines: int) -> int:
    """Height of the white band :func:`caption` adds under an image ``width`` pixels wide."""
    size = caption_font_size(width)
    return int(size * 1.35 * n_lines + size * 0.6)


def image_size_for(size: tuple[int, int], n_lines: int) -> tuple[int, int]:
    """The rendered image's size so that it plus its caption is ``size`` (what ``--size``
    promises: the size of the PNG)."""
    width, height = size
    band = caption_height(width, n_lines)
    if height - band < 16:
        raise ValueError(f"--size: {width}x{height} leaves no room for the image under a {band}-pixel caption")
    return width, height - band


def caption(image: np.ndarray, lines: list[str]) -> np.ndarray:
    """Text lines under the image on a white band of :func:`caption_height`."""
    img = Image.fromarray(image)
    w, h = img.size
    size = caption_font_size(w)
    band = caption_height(w, len(lines))
    out = Image.new("RGB", (w, h + band), (255, 255, 255))
    out.paste(img, (0, 0))
    draw = ImageDraw.Draw(out)
    f = font(size)
    for i, line in enumerate(lines):
        draw.text((size // 2, h + size // 3 + i * size * 1.35), line, fill=(0, 0, 0), font=f)
    return np.asarray(out)


def side_by_side(panels: list[np.ndarray], gap: int = 8) -> np.ndarray:
    height = max(p.shape[0] for p in panels)
    width = sum(p.shape[1] for p in panels) + gap * (len(panels) - 1)
    out = np.full((height, width, 3), 255, np.uint8)
    x = 0
    for p in panels:
        out[: p.shape[0], x : x + p.shape[1]] = p
        x += p.shape[1] + gap
    return out


def save_png(image: np.ndarray, path, text: dict[str, str] | None = None) -> None:
    """``image`` as a PNG; ``text`` goes into its metadata (iTXt chunks: UTF-8), where an image
    viewer or ``PIL.Image.open(path).text`` finds it."""
    from PIL.PngImagePlugin import PngInfo

    info = PngInfo()
    for key, value in (text or {}).items():
        info.add_itxt(key, value)
    with atomic_output(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG", pnginfo=info)
