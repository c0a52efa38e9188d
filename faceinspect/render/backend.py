"""Which offscreen OpenGL platform to use (Mesa EGL first, OSMesa as fallback), chosen before
PyOpenGL is imported, and what to install when neither is there."""

from __future__ import annotations

import ctypes.util
import os

DEBIAN_PACKAGES = {
    "egl": "libegl1 libegl-mesa0 libgl1-mesa-dri",
    "osmesa": "libosmesa6",
}


def available_platforms() -> list[str]:
    found = []
    if ctypes.util.find_library("EGL"):
        found.append("egl")
    if ctypes.util.find_library("OSMesa"):
        found.append("osmesa")
    return found


def choose_platform() -> str | None:
    """Set ``PYOPENGL_PLATFORM`` (unless the user did) and return it; None when no offscreen
    platform is installed. Must run before anything imports OpenGL."""
    chosen = os.environ.get("PYOPENGL_PLATFORM")
    if chosen:
        return chosen
    found = available_platforms()
    if not found:
        return None
    os.environ["PYOPENGL_PLATFORM"] = found[0]
    return found[0]


class RenderUnavailable(RuntimeError):
    """No offscreen OpenGL here; the message says what to install."""


def require_platform() -> str:
    platform = choose_platform()
    if platform is None:
        raise RenderUnavailable(
            "offscreen rendering needs Mesa EGL or OSMesa: apt-get install "
            f"{DEBIAN_PACKAGES['egl']} (or {DEBIAN_PACKAGES['osmesa']})"
        )
    return platform
