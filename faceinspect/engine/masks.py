"""The control mask on a profile's own head: its landmarks (found from the ARKit shapes, or read
from ``landmarks=FILE.json``) and the mask generated on them. Only the head matters here: the
profile's control mesh is ignored, even the default mask made for another head."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from faceinspect.errors import InputError
from faceinspect.geometry.landmarks import (
    LANDMARK_NAMES,
    FaceLandmarks,
    LandmarkShapes,
    LandmarkWarning,
    MissingLandmarks,
    MouthSlit,
    check_landmarks,
    find_landmarks,
    landmarks_from_mapping,
    slit_from_shapes,
)
from faceinspect.geometry.mask import ControlMask, MaskOptions, build_default_mask
from faceinspect.io.blendshapes import Blendshapes
from faceinspect.io.landmarks import read_landmarks
from faceinspect.io.mesh import HeadMesh
from faceinspect.io.setup import Profile


def head_landmarks(head: HeadMesh, arkit: Blendshapes | None, profile: Profile | None,
                   override: Path | None = None) -> FaceLandmarks:
    """The landmarks file (``override``, else the profile's ``landmarks=``) when there is one,
    else those found from the shapes (ARKit, or the VRoid/VRM mouth and blink presets standing
    in); a file naming only some landmarks corrects those found."""
    shapes: LandmarkShapes | None = LandmarkShapes(arkit, head.shapes, head.vertices)
    if arkit is None and head.shapes is None:
        shapes = None
    value = override if override is not None else (
        profile.path_value("landmarks", "landmarks file") if profile is not None else None)
    where = head.path if head.path is not None else (profile.path if profile else None)
    if isinstance(value, Path):
        given = read_landmarks(value)
        unknown = sorted(set(given) - set(LANDMARK_NAMES))
        if unknown:
            raise InputError(value, None, f"unknown landmark names {unknown} (known: {', '.join(LANDMARK_NAMES)})")
        mapping = {}
        for name, file_vertex in given.items():
            vertex = head.from_file_vertex(file_vertex)
            if vertex is None:
                raise InputError(value, None, f"{name}: vertex {file_vertex} is not on the head "
                                              f"(the head file has vertices 0..{_file_vertex_count(head) - 1})")
            mapping[name] = vertex
        if shapes is not None and set(LANDMARK_NAMES) - set(mapping):
            try:
                found = find_landmarks(head.vertices, head.faces, shapes, head.groups)
            except MissingLandmarks as exc:
                raise InputError(value, None, f"the mask needs these landmarks too: {exc}") from None
            merged = landmarks_from_mapping({**found.named(), **mapping}, head.n_vertices, "")
            return replace(merged, lip_upper=found.lip_upper, lip_lower=found.lip_lower,
                           source=f"{value.name} over {found.source}")
        try:
            return landmarks_from_mapping(mapping, head.n_vertices, value.name)
        except MissingLandmarks as exc:
            raise InputError(value, None, f"the mask needs these landmarks too: {exc}") from None
    try:
        return find_landmarks(head.vertices, head.faces, shapes, head.groups)
    except MissingLandmarks as exc:
        raise InputError(where, profile.line_of("meshpath") if profile and where == profile.path else None,
                         f"the control mask needs landmarks this head lacks: {exc} "
                         "(give landmarks=FILE.json; docs/heads.md lists the names)") from None


def head_slit(head: HeadMesh, arkit: Blendshapes | None) -> MouthSlit | None:
    """The head's mouth slit from its shapes (``geometry.landmarks.mouth_slit``), if they find one."""
    if arkit is None and head.shapes is None:
        return None
    try:
        return slit_from_shapes(head.vertices, head.faces, LandmarkShapes(arkit, head.shapes, head.vertices))
    except MissingLandmarks:
        return None


def landmark_warnings(head: HeadMesh, arkit: Blendshapes | None, landmarks: FaceLandmarks,
                      slit: MouthSlit | None = None) -> list[LandmarkWarning]:
    """The checks the landmarks fail (``geometry.landmarks.check_landmarks``); the mouth corners
    are checked against the slit (``slit``, else the one the shapes find)."""
    return check_landmarks(head.vertices, landmarks, slit if slit is not None else head_slit(head, arkit))


def landmarks_file_for(profile: Profile | None, setup_path: Path) -> Path:
    """Where corrected landmarks go: the profile's ``landmarks=`` file, else
    ``<profile>.landmarks.json`` beside the setup file."""
    value = profile.path_value("landmarks", "landmarks file") if profile is not None else None
    if isinstance(value, Path):
        return value
    return setup_path.parent / f"{profile.name if profile is not None else 'default'}.landmarks.json"


def landmarks_json(head: HeadMesh, landmarks: FaceLandmarks) -> str:
    """The landmarks as a ``landmarks=`` file: name -> vertex number in the head file."""
    return json.dumps({name: head.to_file_vertex(v) for name, v in landmarks.named().items()}, indent=1) + "\n"


def _file_vertex_count(head: HeadMesh) -> int:
    return head.n_vertices if head.file_vertex is None else int(head.file_vertex.max()) + 1


def mask_for_head(head: HeadMesh, shapes: Blendshapes | None, profile: Profile | None,
                  options: MaskOptions = MaskOptions(), landmarks_file: Path | None = None,
                  ) -> tuple[ControlMask, FaceLandmarks]:
    landmarks = head_landmarks(head, shapes, profile, landmarks_file)
    return build_default_mask(head, shapes, options, landmarks), landmarks
