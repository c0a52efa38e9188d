"""Loading a scene from a setup profile: head and blendshapes, control mesh, registration,
projection, animation, labels, perceptual table (load → register → project)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from faceinspect import paths
from faceinspect.engine.heads import resolve_head
from faceinspect.engine.masks import landmark_warnings, mask_for_head
from faceinspect.engine.profiles import check_parameters
from faceinspect.engine.scene import Registration, Scene, jaw_regions
from faceinspect.errors import InputError
from faceinspect.geometry.landmarks import LANDMARK_NAMES, FaceLandmarks, landmarks_from_mapping
from faceinspect.geometry.mask import CANDIDE_LIP_VERTICES
from faceinspect.geometry.projection import project_one_to_one
from faceinspect.geometry.registration import Similarity, fit_shape, fit_similarity
from faceinspect.geometry.topology import rings_across
from faceinspect.io.animation import Animation
from faceinspect.io.animation_files import read_animation
from faceinspect.io.blendshapes import Blendshapes
from faceinspect.io.checks import check_fps
from faceinspect.io.label_files import is_textgrid, read_labels
from faceinspect.io.labels import Label, clip_labels
from faceinspect.io.mesh import HeadMesh
from faceinspect.io.perceptual import PerceptualTable, read_perceptual
from faceinspect.io.registration import read_registration
from faceinspect.io.setup import Profile, SetupFile, read_setup
from faceinspect.io.syllables import syllable_animation
from faceinspect.io.validate import read_json_object, validate_control_sidecar, validate_mesh_arrays
from faceinspect.io.wfm import Wireframe, read_wfm

CANDIDE3_VERTICES = 113
JAW_UNITS = ("jaw drop", "jawopen")
# CANDIDE-3 vertex -> landmark of the default control mask with the same meaning, used to fit
# a CANDIDE-3 wireframe onto the default head without a saved registration.
CANDIDE_EYE_LANDMARKS = {
    23: "eye +x, inner corner", 21: "eye +x, upper lid", 20: "eye +x, outer corner", 22: "eye +x, lower lid",
    56: "eye -x, inner corner", 54: "eye -x, upper lid", 53: "eye -x, outer corner", 55: "eye -x, lower lid",
    5: "nose tip",
}


def _jaw_unit(wireframe: Wireframe) -> np.ndarray | None:
    for unit in wireframe.animation_units:
        if unit.name.strip().lower() in JAW_UNITS:
            return unit.dense(len(wireframe.vertices))
    return None


def _read_sidecar(wfm_path: Path) -> dict:
    sidecar = Path(wfm_path).with_suffix(".json")
    if not sidecar.is_file():
        return {}
    return read_json_object(sidecar, "control mesh's JSON sidecar")


def default_head_landmarks(head: HeadMesh) -> dict[str, int]:
    """Named landmarks of the default head (from the default mask), when ``head`` is it."""
    meta = _read_sidecar(paths.DEFAULT_MASK)
    if not meta or head.path is None or head.path.resolve() != paths.DEFAULT_HEAD.resolve():
        return {}
    return {name: int(v) for name, v in zip(meta["names"], meta["head_vertex"], strict=True)}


def fit_candide(control: Wireframe, head: HeadMesh) -> tuple[Registration, np.ndarray]:
    """Fit a CANDIDE-3 wireframe to the default head from the lip, eye and nose landmarks the
    default mask shares with it; returns the registration and the registered vertices."""
    landmarks = default_head_landmarks(head)
    meta = _read_sidecar(paths.DEFAULT_MASK)
    pairs = {c: meta["names"][i] for i, c in enumerate(CANDIDE_LIP_VERTICES)}
    pairs.update(CANDIDE_EYE_LANDMARKS)
    pairs = {c: n for c, n in pairs.items() if n in landmarks and c < len(control.vertices)}
    source = np.array(sorted(pairs))
    targets = head.vertices[[landmarks[pairs[c]] for c in source]]
    sim, shape = fit_shape(control.vertices, control.su_basis(), source, targets)
    shaped = control.shaped(shape) if len(control.shape_units) else control.vertices
    registered = sim.apply(shaped)
    rms = float(np.sqrt(((registered[source] - targets) ** 2).sum(axis=1).mean()))
    return Registration(sim, shape, rms, "fitted to the default head's landmarks"), registered


def register(control: Wireframe, meta: dict, head: HeadMesh, profile: Profile | None):
    reg_value = profile.path_value("registration", "registration file") if profile else None
    if isinstance(reg_value, Path):
        saved = read_registration(reg_value, len(control.shape_units))
        sim, shape = Similarity(saved.scale, saved.rotation, saved.translation), saved.shape_parameters
        shaped = control.shaped(shape) if len(control.shape_units) else control.vertices
        return Registration(sim, shape, None, str(reg_value)), sim.apply(shaped), None
    head_vertex = meta.get("head_vertex")
    if head_vertex is not None and len(head_vertex) == len(control.vertices):
        hv = np.asarray(head_vertex, int)
        if hv.max() < head.n_vertices:
            # A mask made on this head: its vertices are head vertices, up to the head's placement.
            sim = fit_similarity(control.vertices, head.vertices[hv])
            residual = np.abs(sim.apply(control.vertices) - head.vertices[hv]).max()
            if residual < 1e-3 * max(1.0, float(np.ptp(head.vertices, axis=0).max())) / 100:
                return (Registration(sim, np.zeros(len(control.shape_units)), 0.0, "identity (mask on its own head)"),
                        sim.apply(control.vertices), hv)
    if default_head_landmarks(head) and len(control.vertices) == CANDIDE3_VERTICES:
        reg, registered = fit_candide(control, head)
        return reg, registered, None
    raise InputError(
        profile.path if profile else control.path, profile.line_of("controlpath") if profile else None,
        "this control mesh needs a registration onto this head: add registration=FILE to the profile "
        "(faceinspect register writes one for CANDIDE-3 on the default head)",
    )


def _lip_vertices(control: Wireframe, meta: dict, profile: Profile | None) -> np.ndarray:
    if profile is not None and profile.get("lipvertices") is not None:
        lips = np.asarray(profile.get("lipvertices"), int)
        if lips.max() >= len(control.vertices):
            raise profile.error("lipvertices", f"expected indices below {len(control.vertices)}")
        return lips
    if "lip_vertices" in meta:
        return np.asarray(meta["lip_vertices"], int)
    if len(control.vertices) == CANDIDE3_VERTICES:
        return np.asarray(CANDIDE_LIP_VERTICES)
    raise InputError(profile.path if profile else control.path, None,
                     "lipvertices: expected the control vertices of the lips (e.g. lipvertices=7 8 31 ...)")


def load_scene(
    setup: SetupFile | Path | str | None = None,
    profile_name: str | None = None,
    control_override: Path | str | None = None,
    landmarks_override: Path | None = None,
) -> Scene:
    """Load a setup profile (the default profile of the default setup when nothing is given).
    ``landmarks_override``: a landmarks file that replaces the profile's ``landmarks=``; the
    mask is then generated on them, on any head (the Landmarks view's corrections)."""
    if setup is None:
        setup = paths.DEFAULT_SETUP
    if not isinstance(setup, SetupFile):
        setup = read_setup(setup)
    profile = setup.profile(profile_name)
    check_parameters(profile)  # a mistyped key fails here, with its line, whatever the command
    head, shapes = resolve_head(profile)

    value = profile.path_value("controlpath", "control mesh") if control_override is None else Path(control_override)
    own_head = head.path is None or head.path.resolve() != paths.DEFAULT_HEAD.resolve()
    landmarks = None
    checks: list[str] = []
    if (own_head or landmarks_override is not None) and value in (None, "default", "mask"):
        # The embedded mask belongs to the embedded head: a head of one's own gets its own mask.
        mask, landmarks = mask_for_head(head, shapes, profile, landmarks_file=landmarks_override)
        control, meta = mask.wireframe, mask.sidecar()
        checks = [str(w) for w in landmark_warnings(head, shapes, landmarks)]
    else:
        control_path = value if isinstance(value, Path) else paths.DEFAULT_MASK  # None or a built-in name
        control = read_wfm(control_path)
        validate_mesh_arrays(control.vertices, control.faces, control_path, "control mesh")
        meta = validate_control_sidecar(_read_sidecar(control_path), control_path.with_suffix(".json"), len(control.vertices))
    registration, registered, fixed_projection = register(control, meta, head, profile)

    jaw = _jaw_unit(control)
    control_region = jaw_regions(jaw) if jaw is not None else None
    head_region = head_jaw_regions(shapes)
    if fixed_projection is not None:
        projection = fixed_projection
    else:
        opening = registration.similarity.apply_vectors(jaw) if jaw is not None else None
        movable = int((~head.nape).sum())
        if movable < len(control.vertices):
            raise InputError(head.path, None, f"expected a head with at least {len(control.vertices)} movable vertices "
                                              f"(one per control vertex of the control mesh), got {movable}")
        projection = project_one_to_one(registered, head.vertices, ~head.nape, control_region, head_region, opening,
                                        coincide_at=control.vertices)
    lips = _lip_vertices(control, meta, profile)
    rings = int(profile.get("rings", 2))
    if rings > 2:  # the default is always within reach; only a typed count is measured against the head
        across = rings_across(head.n_vertices, head.faces, projection[lips])
        if rings > across:
            raise profile.error("rings", f"expected at most {across} on this head (its lip regions cover every vertex "
                                         f"they can reach at {across} rings), got {rings}")

    animation = _load_animation(profile, shapes, control)
    labels, label_warning, tiers = load_labels(profile, animation, profile.get("labeltier"))
    perceptual = load_perceptual(profile, labels)
    return Scene(
        name=profile.name, head=head, blendshapes=shapes, control=control, control_meta=meta,
        registration=registration, registered=registered, projection=projection,
        control_region=control_region, head_region=head_region, lip_control=lips,
        animation=animation, labels=labels, perceptual=perceptual, profile=profile,
        rings=rings, reach=float(profile.get("reach", 3.0)),
        warnings=[*head.notices, *checks, *animation.warnings, *([label_warning] if label_warning else [])],
        label_tiers=tiers, label_tier=(profile.get("labeltier") or (tiers[0] if tiers else None)),
        landmarks=landmarks if landmarks is not None else _default_landmarks(head),
    )


def head_jaw_regions(shapes: Blendshapes | None) -> np.ndarray | None:
    """Upper face (0) or lower jaw (1) of each head vertex, from the head's own ``jawOpen``
    blendshape; None without one."""
    if shapes is None:
        return None
    try:
        return jaw_regions(shapes.delta("jawOpen"))
    except KeyError:
        return None


def scene_on_head(scene: Scene, head: HeadMesh, shapes: Blendshapes | None) -> Scene:
    """``scene`` on ``head``, a refinement of its head whose first vertices are the original's,
    in their order (a midpoint subdivision keeps them), with ``shapes`` its blendshapes: the
    control points keep their head vertices (the registration and projection hold), what the
    loader derives from a head is derived again (its jaw regions), and nothing bound or measured
    on the original head carries over."""
    n = scene.head.n_vertices
    if head.n_vertices < n or not np.array_equal(head.vertices[:n], scene.head.vertices):
        raise ValueError(f"expected a head whose first {n} vertices are the scene's own head's")
    return replace(scene, head=head, blendshapes=shapes, head_region=head_jaw_regions(shapes))


def _default_landmarks(head: HeadMesh) -> FaceLandmarks | None:
    named = default_head_landmarks(head)
    if not named or set(LANDMARK_NAMES) - set(named):
        return None
    return landmarks_from_mapping(named, head.n_vertices, "the default mask")


def _load_animation(profile: Profile, shapes: Blendshapes | None, control: Wireframe) -> Animation:
    value = profile.path_value("animation", "animation file")
    fps = profile.get("fps")
    if fps is not None:
        check_fps(fps, profile.path, profile.line_of("fps"))
    if value in (None, "syllables"):
        if shapes is None:
            raise profile.error(
                "animation", "the built-in syllables drive blendshapes; this head has none (set blendshapes=FILE)"
            )
        return syllable_animation(shapes.names, fps=fps or 25.0)
    anim = read_animation(value, shapes.names if shapes else (), tuple(control.au_names) or None, len(control.vertices), fps)
    if anim.kind == "blendshapes" and shapes is None:
        raise profile.error("animation", "a blendshape animation needs a head with blendshapes (blendshapes=FILE)")
    if anim.kind == "au" and not control.animation_units:
        raise profile.error("animation", "an AU track needs a control mesh with animation units")
    return anim


WHOLE_TAKE = "whole take"


def load_labels(profile: Profile, animation: Animation, tier: str | None) -> tuple[list[Label], str | None, tuple[str, ...]]:
    """The profile's labels clipped to the animation, a warning if they had to be, and the
    interval tiers to choose from (a TextGrid's). Without labels: one segment, the whole take."""
    value = profile.path_value("labels", "label file")
    tiers: tuple[str, ...] = ()
    if isinstance(value, Path):
        if is_textgrid(value):
            from faceinspect.io.textgrid import TierNotFound, interval_tier_names, read_textgrid, tier_labels

            grid = read_textgrid(value)
            tiers = interval_tier_names(grid)
            try:
                labels = tier_labels(grid, value, tier)
            except TierNotFound as exc:
                raise profile.error("labeltier", str(exc)) from None
        else:
            if tier is not None:
                raise profile.error("labeltier", f"applies to Praat TextGrid labels only, not {value.name}")
            labels = read_labels(value)
    elif value == "syllables" and animation.labels is None:
        raise profile.error("labels", "labels=syllables only applies to animation=syllables")
    elif animation.labels is not None:
        labels = animation.labels
    else:
        return [Label(float(animation.times[0]), animation.end, WHOLE_TAKE)], None, ()
    try:
        labels, warning = clip_labels(labels, float(animation.times[0]), animation.end)
    except ValueError as exc:
        raise profile.error("labels", f"{value}: {exc}") from None
    if warning:
        warning = f"{value}: {warning}"
    return labels, warning, tiers


def load_perceptual(profile: Profile, labels: list[Label]) -> PerceptualTable | None:
    value = profile.path_value("perceptual", "perceptual table")
    if isinstance(value, Path):
        return read_perceptual(value)
    if value == "thesis" or value is None:
        table = read_perceptual(paths.PERCEPTUAL_TABLE)
        if value == "thesis" or all(label.text in table.syllables for label in labels):
            return table
    return None


def relabel(scene: Scene, tier: str) -> list[Label]:
    """Take the scene's labels from another interval tier of its profile's TextGrid."""
    if tier not in scene.label_tiers:
        raise ValueError(f"no interval tier {tier!r} (tiers: {', '.join(scene.label_tiers)})")
    assert scene.profile is not None  # label tiers come from a profile's TextGrid
    scene.labels, warning, _ = load_labels(scene.profile, scene.animation, tier)
    scene.label_tier = tier
    scene.perceptual = load_perceptual(scene.profile, scene.labels)
    if warning:
        scene.warnings.append(warning)
    return scene.labels
