"""Blender's own deformers as peers (docs/algorithms.md, "Blender's deformers"): ``blender_surfacedeform``
(the Surface Deform modifier, the tool a technical animator reaches for to drive a dense mesh
from a sparse one) and ``blender_laplacian`` (the Laplacian Deform modifier). Not in the thesis.

Both run in Blender itself, through bpy (the optional ``blender`` extra): the result is what
Blender computes for the head and control mesh as faceinspect loaded them, in head units (mm).
Binding makes one Blender scene for the variant with the head as a mesh object, binds the
modifier with Blender's own bind operator, and keeps the scene for the binding's lifetime.
Each frame writes the control positions that drive the modifier with ``foreach_set``, evaluates
the scene's dependency graph and reads the evaluated head with ``foreach_get``; the displacement is
the evaluated head minus the head as Blender holds it at rest (float32, as Blender stores it).

- Surface Deform: the control mesh (its projected control points and control triangles) is
  the modifier's target; ``falloff`` and ``strength`` are the modifier's. Its bind records,
  for every head vertex, the nearby control polygons and the vertex's place over them; a frame
  moves the target's vertices.
- Laplacian Deform: the anchors (the modifier's vertex group) are the head vertices of the
  control points (those of some control triangle) and the nape, which faceinspect never
  moves; a frame moves each control point's anchor by a Hook modifier, its empty placed at
  the control displacement. Blender solves the anchors in the least-squares sense, so they
  follow the control points closely but not exactly (the control residual column shows by how
  much). Iterations: the modifier's default.

Discontinuity and the weight systems do not apply: Blender knows neither.
"""

from __future__ import annotations

import itertools
import weakref
from typing import Any, ClassVar

import numpy as np

from faceinspect.algorithms.base import Algorithm, Binding, Parameter, ParamValues
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.harmonic import handles
from faceinspect.algorithms.weights import Pairs
from faceinspect.errors import FaceinspectError
from faceinspect.io.blender import blender, new_mesh, positions, remove_scene, set_positions

FALLOFF = Parameter("falloff", float, 4.0, "Surface Deform's falloff: how much nearby control polygons weigh", minimum=2.0,
                    maximum=16.0)
STRENGTH = Parameter("strength", float, 1.0, "Surface Deform's strength (1: follow the control mesh)", minimum=-100.0,
                     maximum=100.0)
ANCHORS = "anchors"
_names = itertools.count()


class BlenderRig:
    """One Blender scene holding a bound head: ``displacements(frame)`` writes one frame's control
    displacements ``(c, 3)`` and returns the head's ``(n, 3)``. Use it only inside ``blender()``."""

    what: ClassVar[str]

    def __init__(self, bpy: Any, ctx: BindContext):
        self.ctx = ctx
        self.scene = bpy.data.scenes.new(f"faceinspect-{self.what}-{next(_names)}")
        self.head = self.add_object(bpy, "head", ctx.head_vertices, ctx.head_faces)
        self.rest = positions(self.head.data.vertices)  # the head as Blender holds it (float32)
        # the scene goes when the rig does (the engine drops bindings with their engine)
        weakref.finalize(self, _remove, self.scene.name).atexit = False

    def add_object(self, bpy: Any, name: str, vertices: np.ndarray, faces: np.ndarray) -> Any:
        obj = bpy.data.objects.new(name, new_mesh(bpy, name, vertices, faces))
        self.scene.collection.objects.link(obj)
        return obj

    def bind(self, bpy: Any, modifier: Any, operator: Any) -> None:
        with bpy.context.temp_override(scene=self.scene, view_layer=self.scene.view_layers[0], object=self.head,
                                       active_object=self.head):
            operator(modifier=modifier.name)
        self.depsgraph = self.scene.view_layers[0].depsgraph  # made by the bind's evaluation

    def write(self, displacements: np.ndarray) -> None:
        raise NotImplementedError

    def displacements(self, displacements: np.ndarray) -> np.ndarray:
        self.write(displacements)
        self.depsgraph.update()
        return positions(self.head.evaluated_get(self.depsgraph).data.vertices) - self.rest


def _remove(scene_name: str) -> None:
    with blender("removing a bound variant") as bpy:
        scene = bpy.data.scenes.get(scene_name)
        if scene is not None:
            remove_scene(bpy, scene)


class SurfaceDeformRig(BlenderRig):
    what = "surfacedeform"

    def __init__(self, bpy: Any, ctx: BindContext, falloff: float, strength: float):
        super().__init__(bpy, ctx)
        self.control = self.add_object(bpy, "control", ctx.control_points, ctx.control_faces)
        modifier = self.head.modifiers.new("SurfaceDeform", "SURFACE_DEFORM")
        modifier.target, modifier.falloff, modifier.strength = self.control, falloff, strength
        self.bind(bpy, modifier, bpy.ops.object.surfacedeform_bind)
        if not modifier.is_bound:
            raise FaceinspectError("Blender's Surface Deform could not bind the head to the control mesh (it refuses "
                                   "concave polygons, edges of more than two triangles and overlapping vertices)")

    def write(self, displacements: np.ndarray) -> None:
        set_positions(self.control.data.vertices, self.ctx.control_points + displacements)
        self.control.data.update()


class LaplacianRig(BlenderRig):
    what = "laplacian"

    def __init__(self, bpy: Any, ctx: BindContext):
        super().__init__(bpy, ctx)
        self.points, handle_vertices = handles(ctx)
        group = self.head.vertex_groups.new(name=ANCHORS)
        group.add(np.union1d(handle_vertices, np.flatnonzero(~ctx.movable)).tolist(), 1.0, "REPLACE")
        # Each control point moves its anchor through a Hook modifier (an empty at the origin
        # moves its vertex by its location), as an animator rigs the anchors. Moving the
        # head's own vertices instead would make Blender rebuild the whole Laplacian system on
        # every frame (about 30 times slower), for the same result.
        self.hooks = bpy.data.collections.new(f"{self.scene.name}-hooks")
        self.scene.collection.children.link(self.hooks)
        self.empties = []
        for k, vertex in enumerate(handle_vertices):  # once per control point, at bind time
            empty = bpy.data.objects.new(f"hook{k:05d}", None)
            self.hooks.objects.link(empty)
            hook = self.head.modifiers.new(empty.name, "HOOK")
            hook.object, hook.falloff_type = empty, "NONE"
            hook.vertex_indices_set([int(vertex)])
            self.empties.append(empty)
        if [o.name for o in self.hooks.objects] != [e.name for e in self.empties]:
            raise FaceinspectError("Blender listed the hooks' empties out of order")  # foreach_set relies on it
        modifier = self.head.modifiers.new("LaplacianDeform", "LAPLACIANDEFORM")
        modifier.vertex_group = ANCHORS
        self.bind(bpy, modifier, bpy.ops.object.laplaciandeform_bind)
        if not modifier.is_bind:
            raise FaceinspectError("Blender's Laplacian Deform could not bind the head to its anchors")

    def write(self, displacements: np.ndarray) -> None:
        self.hooks.objects.foreach_set("location", np.ascontiguousarray(displacements[self.points], np.float32).ravel())
        for empty in self.empties:  # foreach_set does not tell the dependency graph
            empty.update_tag(refresh={"OBJECT"})


class BlenderBinding(Binding):
    """Head displacements from a Blender rig, frame by frame (Blender evaluates the whole head;
    ``restricted`` keeps the rig and reads fewer rows)."""

    def __init__(self, rig: BlenderRig, rows: np.ndarray | None = None):
        self.rig = rig
        self.rows = np.arange(rig.ctx.n_head) if rows is None else np.asarray(rows)

    def deform(self, control_displacements: np.ndarray) -> np.ndarray:
        out = np.empty((len(control_displacements), len(self.rows), 3))
        with blender(self.rig.what):
            for frame, displacements in enumerate(control_displacements):
                out[frame] = self.rig.displacements(displacements)[self.rows]
        return out

    def restricted(self, rows: np.ndarray) -> BlenderBinding:
        return BlenderBinding(self.rig, self.rows[rows])


class BlenderSurfaceDeform(Algorithm):
    name = "blender_surfacedeform"
    title = "Blender's Surface Deform modifier (bpy)"
    weightable = False
    parameters = (FALLOFF, STRENGTH)
    equation = "none (Blender's Surface Deform; a peer, not in the thesis)"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        with blender(self.name) as bpy:
            return BlenderBinding(SurfaceDeformRig(bpy, ctx, float(params["falloff"]), float(params["strength"])))


class BlenderLaplacian(Algorithm):
    name = "blender_laplacian"
    title = "Blender's Laplacian Deform modifier (bpy)"
    weightable = False
    equation = "none (Blender's Laplacian Deform, anchored at the control points; a peer, not in the thesis)"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        with blender(self.name) as bpy:
            return BlenderBinding(LaplacianRig(bpy, ctx))


BLENDER_ALGORITHMS: tuple[type[Algorithm], ...] = (BlenderSurfaceDeform, BlenderLaplacian)
