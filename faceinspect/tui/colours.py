"""Colours in terminals that have only 256: the xterm palette, Floyd–Steinberg dithering of a
picture to it, and what the terminal advertises (for ``faceinspect doctor``).

A 256-colour terminal gets each truecolor cell mapped to its nearest palette colour by Rich,
which posterizes the Face view's half-blocks: the skin is a low-saturation beige that falls
between the 6×6×6 colour cube's levels (steps of 40) and the grey ramp, so its shading breaks
into pink, olive and grey patches and the lips' outline, which is only shading, is lost. Error
diffusion keeps the local mean colour instead, and so the shading."""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
from collections.abc import Mapping

import numpy as np

CUBE_LEVELS = np.array([0, 95, 135, 175, 215, 255])  # xterm's colour cube, indices 16-231
GREY_LEVELS = 8 + 10 * np.arange(24)  # its grey ramp, indices 232-255
FIRST_INDEX = 16  # 0-15 are the terminal theme's own colours: not used, their RGB is unknown
# luma and two opponent-colour axes: the choice of a palette colour weighs lightness, which
# carries the face's shading, twice as much as hue, which is nearly constant on skin
OPPONENT = np.array([[0.299, 0.587, 0.114], [0.5, -0.5, 0.0], [0.25, 0.25, -0.5]])
AXIS_WEIGHTS = np.array([1.0, 0.5, 0.5])
# Floyd–Steinberg: (rows down, columns right, share of the error)
DIFFUSION = ((0, 1, 7 / 16), (1, -1, 3 / 16), (1, 0, 5 / 16), (1, 1, 1 / 16))


def xterm_palette() -> np.ndarray:
    """RGB of the palette entries 16-255 (row ``i`` is index ``16 + i``): the colour cube,
    red major, then the grey ramp."""
    r, g, b = np.meshgrid(CUBE_LEVELS, CUBE_LEVELS, CUBE_LEVELS, indexing="ij")
    cube = np.stack([r.ravel(), g.ravel(), b.ravel()], axis=1)
    return np.concatenate([cube, np.repeat(GREY_LEVELS[:, None], 3, axis=1)]).astype(np.int64)


PALETTE = xterm_palette()


MEASURED = (PALETTE @ OPPONENT.T) * AXIS_WEIGHTS  # the palette where nearness is measured
MEASURED_NORMS = (MEASURED ** 2).sum(axis=1)


def nearest_rows(colours: np.ndarray) -> np.ndarray:
    """Palette rows (0-239) nearest to ``colours`` (n × 3 RGB), lightness weighing twice as
    much as hue (``OPPONENT``, ``AXIS_WEIGHTS``)."""
    measured = (colours @ OPPONENT.T) * AXIS_WEIGHTS
    return (MEASURED_NORMS[None, :] - 2 * measured @ MEASURED.T).argmin(axis=1)  # |a|² is the same for all


@functools.lru_cache(maxsize=8)
def _wavefronts(height: int, width: int) -> tuple[tuple[np.ndarray, tuple[tuple[np.ndarray, np.ndarray, float], ...]], ...]:
    """The pixels of a height × width picture in groups that Floyd–Steinberg can quantise at
    once: pixel (y, x) in group x + 2y. Every pixel that passes it error (left, and the three
    above) is in an earlier group, and no two pixels of a group pass error to the same pixel
    in one direction. Per group: its flat indices, and per direction (source positions within
    the group, flat targets, share)."""
    rows = np.arange(height)
    groups = []
    for t in range(width + 2 * (height - 1)):
        ys = rows[(t - 2 * rows >= 0) & (t - 2 * rows < width)]
        xs = t - 2 * ys
        spreads = []
        for dy, dx, share in DIFFUSION:
            inside = (ys + dy < height) & (xs + dx >= 0) & (xs + dx < width)
            spreads.append((np.flatnonzero(inside), (ys[inside] + dy) * width + xs[inside] + dx, share))
        groups.append((ys * width + xs, tuple(spreads)))
    return tuple(groups)


def dither_xterm256(pixels: np.ndarray) -> np.ndarray:
    """xterm palette indices (16-255), h × w, for an h × w × 3 RGB picture: Floyd–Steinberg
    error diffusion (Floyd & Steinberg 1976, raster order, the 7/16, 3/16, 5/16, 1/16 shares)
    to the nearest colour of ``nearest_rows``. Vectorised over the anti-diagonals of
    ``_wavefronts``, which gives the raster scan's result exactly."""
    height, width = pixels.shape[:2]
    work = pixels.reshape(-1, 3).astype(np.float64)  # a copy: it accumulates the diffused error
    rows = np.empty(height * width, dtype=np.int64)
    for flat, spreads in _wavefronts(height, width):
        value = np.clip(work[flat], 0.0, 255.0)
        chosen = nearest_rows(value)
        rows[flat] = chosen
        error = value - PALETTE[chosen]
        for source, target, share in spreads:
            work[target] += error[source] * share
    return (rows + FIRST_INDEX).reshape(height, width)


# -- what the terminal advertises ------------------------------------------------------------------
def colour_system(environ: Mapping[str, str] | None = None) -> str:
    """The colours Textual will draw with in this environment, as Rich detects them for a
    terminal: ``truecolor``, ``256``, ``standard`` (16); ``TEXTUAL_COLOR_SYSTEM`` overrides."""
    from rich.console import Console

    env = dict(os.environ if environ is None else environ)
    forced = env.get("TEXTUAL_COLOR_SYSTEM", "auto")
    if forced in ("truecolor", "256", "standard"):
        return forced
    console = Console(force_terminal=True, color_system="auto", _environ=env)
    return console.color_system or "standard"


def tmux_has_rgb() -> bool | None:
    """Whether the tmux client we run in tells tmux its terminal takes RGB colour (the
    ``RGB`` terminal feature); None outside tmux or when tmux does not say."""
    if not os.environ.get("TMUX") or shutil.which("tmux") is None:
        return None
    try:
        features = subprocess.run(["tmux", "display-message", "-p", "#{client_termfeatures}"], capture_output=True,
                                  text=True, timeout=3).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return "RGB" in features.split(",") if features.strip() else None


TRUECOLOR_HOWTO = (
    "for truecolor (the Face view exact, not dithered):",
    "  a terminal with truecolor says so in COLORTERM: export COLORTERM=truecolor where it is not set",
    "  tmux: add  set -as terminal-features ',*:RGB'  to ~/.tmux.conf (tmux 3.2+; older:"
    "  set -as terminal-overrides ',*:Tc'), restart the tmux server, and export COLORTERM=truecolor in it",
    "  SSH does not forward COLORTERM: 'SendEnv COLORTERM' in ~/.ssh/config and 'AcceptEnv COLORTERM'"
    " in the server's sshd_config, or export COLORTERM=truecolor on the server",
)


def terminal_report(environ: Mapping[str, str] | None = None, tmux_rgb: bool | None = None) -> list[str]:
    """What ``faceinspect doctor`` says about colours: what the terminal advertises, what the
    inspector will draw with, and how to get truecolor when it has fewer."""
    env = os.environ if environ is None else environ
    system = colour_system(env)
    lines = [f"terminal: TERM={env.get('TERM') or '(not set)'} COLORTERM={env.get('COLORTERM') or '(not set)'}"
             + (" (in tmux)" if env.get("TMUX") else "") + (" (over SSH)" if env.get("SSH_CONNECTION") else "")]
    if system == "truecolor":
        lines.append("colours: truecolor (the Face view's half-blocks are exact)")
        if tmux_rgb is False:
            lines.append("  but this tmux does not know its terminal takes RGB and maps every colour to 256 itself: "
                         "add  set -as terminal-features ',*:RGB'  to ~/.tmux.conf and restart the tmux server")
        return lines
    if system == "256":
        lines.append("colours: 256 (the Face view's half-blocks are dithered to the xterm palette)")
    else:
        lines.append(f"colours: {system} (16: the Face view's half-blocks get the nearest of the theme's colours; "
                     "a TERM ending in -256color gives 256)")
    return lines + list(TRUECOLOR_HOWTO)
