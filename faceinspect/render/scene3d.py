"""Render a mesh offscreen with pyrender: smooth shading, three lights, a camera framed from
the mesh's own bounds (pyrender's Scene.bounds fails on numpy 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from faceinspect.errors import unknown_name
from faceinspect.geometry.topology import face_normals, outwardness, vertex_normal_sums, vertex_normals
from faceinspect.render.backend import require_platform
from faceinspect.render.renderer import render_offscreen

VIEWS = ("front", "three-quarter", "lips")
FOV = np.radians(30.0)


@dataclass(frozen=True)
class Framing:
    target: np.ndarray  # point looked at
    radius: float  # half-size of what must fit
    yaw: float = 0.0  # degrees about the vertical, + turns the camera to the head's +x side
    pitch: float = 0.0  # degrees, + looks from above


def framing_for(view: str, vertices: np.ndarray, lips: np.ndarray | None = None) -> Framing:
    """Camera framing from the head's vertices (and its lip points for ``lips``); assumes the
    face looks along +z with +y up, as the default head and CANDIDE-3 do."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre = 0.5 * (lo + hi)
    if view == "front":
        return Framing(centre, 0.5 * max(hi[0] - lo[0], hi[1] - lo[1]) * 0.9)
    if view == "three-quarter":
        return Framing(centre, 0.5 * max(hi[2] - lo[2], hi[1] - lo[1], hi[0] - lo[0]) * 0.9, yaw=35.0, pitch=8.0)
    if view == "lips":
        points = vertices if lips is None or len(lips) == 0 else lips
        plo, phi = points.min(axis=0), points.max(axis=0)
        return Framing(0.5 * (plo + phi), 0.5 * max(phi[0] - plo[0], phi[1] - plo[1]) * 1.15 + 2.0, pitch=4.0)
    raise ValueError(unknown_name("view", view, VIEWS))


def look_at(eye: np.ndarray, target: np.ndarray, up: tuple[float, float, float] = (0.0, 1.0, 0.0)) -> np.ndarray:
    forward = target - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, true_up, -forward, eye
    return pose


def camera_pose(framing: Framing, aspect: float) -> np.ndarray:
    fit = framing.radius / np.tan(FOV / 2) / min(1.0, aspect)
    yaw, pitch = np.radians(framing.yaw), np.radians(framing.pitch)
    direction = np.array([np.sin(yaw) * np.cos(pitch), np.sin(pitch), np.cos(yaw) * np.cos(pitch)])
    return look_at(framing.target + direction * (fit + framing.radius), framing.target)


@dataclass(frozen=True)
class Part:
    """A mesh drawn beside the head (eyes, teeth), in one flat colour."""

    vertices: np.ndarray
    faces: np.ndarray
    color: tuple[float, float, float]


PART_COLORS = {"eyes": (0.93, 0.93, 0.90), "teeth": (0.95, 0.92, 0.82)}


def project_points(points: np.ndarray, framing: Framing, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates ``(n, 2)`` (x right, y down) and camera distance ``(n,)`` of world
    points in the image :func:`render_mesh` makes with the same framing and size (a pinhole
    camera looking along its -z axis, vertical field of view :data:`FOV`)."""
    width, height = size
    pose = camera_pose(framing, width / height)
    rotation, eye = pose[:3, :3], pose[:3, 3]
    local = (np.asarray(points, float) - eye) @ rotation  # camera coordinates
    distance = -local[:, 2]
    focal = 1.0 / np.tan(FOV / 2)
    safe = np.where(np.abs(distance) < 1e-9, 1e-9, distance)
    x_ndc = focal * local[:, 0] / safe / (width / height)
    y_ndc = focal * local[:, 1] / safe
    pixels = np.stack([(x_ndc + 1.0) * 0.5 * width, (1.0 - y_ndc) * 0.5 * height], axis=1)
    return pixels, distance


def render_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    framing: Framing,
    size: tuple[int, int] = (800, 800),
    face_colors: np.ndarray | None = None,
    base_color=(0.80, 0.60, 0.52),
    parts: tuple[Part, ...] = (),
    with_depth: bool = False,
    antialias: bool = True,
):
    """RGB image ``(h, w, 3)`` uint8, the head with ``parts`` (eyes, teeth) beside it, rendered
    by the calling thread's own renderer; with ``with_depth`` also the camera distance of each
    pixel ``(h, w)`` (0 where nothing is). ``face_colors`` ``(f, 3|4)`` uint8 colours the
    triangles flat (the heat map); otherwise the head is smooth-shaded in ``base_color``.
    ``antialias=False`` skips the 4x multisampling, which on a software rasteriser costs
    about a third of the render (the inspector's pictures are scaled to terminal cells)."""
    require_platform()
    import pyrender

    width, height = size
    scene = pyrender.Scene(bg_color=(1.0, 1.0, 1.0, 1.0), ambient_light=(0.12, 0.12, 0.12))
    if face_colors is not None:
        scene.add(pyrender.Mesh([flat_primitive(vertices, faces, face_colors)]))
    else:
        # back faces culled where the winding is known to face out: a fifth less raster work
        sums = vertex_normal_sums(vertices, faces)
        scene.add(pyrender.Mesh([smooth_primitive(vertices, faces, base_color, roughness=0.75,
                                                  double_sided=outwardness(vertices, faces, sums) <= 0,
                                                  normals=vertex_normals(vertices, faces, sums))]))
    for part in parts:
        scene.add(pyrender.Mesh([smooth_primitive(part.vertices, part.faces, part.color, roughness=0.4)]))
    pose = camera_pose(framing, width / height)
    scene.add(pyrender.PerspectiveCamera(yfov=FOV, aspectRatio=width / height,
                                         znear=framing.radius * 0.05, zfar=framing.radius * 40), pose=pose)
    target = framing.target
    # key light above right, fill from the left, a weak one from below: reads the lips' shape
    for offset, intensity in (
        (np.array([0.5, 0.6, 1.0]), 2.2),
        (np.array([-0.9, 0.1, 0.5]), 0.8),
        (np.array([0.1, -0.7, 0.7]), 0.35),
    ):
        scene.add(pyrender.DirectionalLight(intensity=intensity), pose=look_at(target + offset * 100.0, target))
    color, depth = render_offscreen(scene, width, height, antialias)
    image = np.asarray(color[..., :3], np.uint8)
    return (image, np.asarray(depth)) if with_depth else image


def smooth_primitive(vertices: np.ndarray, faces: np.ndarray, color, roughness: float, double_sided: bool = True,
                     normals: np.ndarray | None = None):
    """A smooth-shaded pyrender primitive in one colour, with area-weighted vertex normals
    (``normals``, or computed here: building a trimesh each frame for them cost a fifth of a
    render)."""
    import pyrender

    if normals is None:
        normals = vertex_normals(vertices, faces)

    material = pyrender.MetallicRoughnessMaterial(baseColorFactor=(*color, 1.0), metallicFactor=0.0,
                                                  roughnessFactor=roughness, doubleSided=double_sided)
    return pyrender.Primitive(positions=np.asarray(vertices, np.float32),
                              normals=normals.astype(np.float32),
                              indices=np.asarray(faces, np.uint32), material=material)


def flat_primitive(vertices: np.ndarray, faces: np.ndarray, face_colors: np.ndarray):
    """A flat-shaded, opaque pyrender primitive with one colour per triangle (each triangle
    gets its own three vertices)."""
    import pyrender

    vertices = np.asarray(vertices, float)
    material = pyrender.MetallicRoughnessMaterial(alphaMode="OPAQUE", baseColorFactor=(1.0, 1.0, 1.0, 1.0),
                                                  metallicFactor=0.2, roughnessFactor=0.8)
    colors = np.asarray(face_colors)
    if colors.shape[1] == 3:
        colors = np.column_stack([colors, np.full(len(colors), 255, colors.dtype)])
    return pyrender.Primitive(positions=vertices[faces].reshape(-1, 3).astype(np.float32),
                              normals=np.repeat(face_normals(vertices, faces), 3, axis=0).astype(np.float32),
                              color_0=np.repeat(colors, 3, axis=0), material=material)
