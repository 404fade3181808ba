"""Motion blur, as Cycles defines it: the shutter (Render > Motion Blur: position, shutter
time in frames, the shutter curve) and the transforms of the camera and of moving objects
at Cycles' motion steps, read by re-evaluating the render depsgraph at those subframes
(RenderEngine.frame_set, as Cycles does).

- The shutter becomes a table of its inverse CDF over normalised time (0 at opening,
  1 at closing), 256 entries as Cycles' shutter table; a camera ray's time is a
  primary-sample coordinate mapped through it (native/src/shutter_motion.h).
- The camera moves continuously: its rigid frame is interpolated between steps (position
  linearly, rotation by slerp) for each ray's time.
- Objects: see tempera/motion_slices.py for how moving geometry is traced.

Not supported, with a warning: rolling shutter, deformation motion (a mesh whose vertices
change over the shutter renders with its transform motion only), moving emitters and moving
instances (rendered where they are at the current frame).
"""
from __future__ import annotations

import math

import numpy as np

from tempera.motion_slices import quaternion

SHUTTER_TABLE = 256


def shutter_table(curve_mapping) -> list:
    """Inverse CDF of the shutter curve, at SHUTTER_TABLE uniform steps of the sample."""
    curve_mapping.initialize()
    curve = curve_mapping.curves[0]
    fine = 4 * SHUTTER_TABLE
    x = (np.arange(fine) + 0.5) / fine
    density = np.array([max(curve_mapping.evaluate(curve, float(t)), 0.0) for t in x])
    if not density.sum() > 0:
        density[:] = 1.0                       # a closed shutter: Cycles falls back to a box
    cdf = np.concatenate([[0.0], np.cumsum(density)])
    cdf /= cdf[-1]
    edges = np.linspace(0.0, 1.0, fine + 1)
    u = np.linspace(0.0, 1.0, SHUTTER_TABLE)
    return np.interp(u, cdf, edges).tolist()


def step_count(ob) -> int:
    """Cycles' motion step count for an object, (2 << (motion_steps - 1)) + 1 (3 by
    default); 0 when the object's own motion blur is off."""
    settings = getattr(ob, "cycles", None)
    if settings is not None and not getattr(settings, "use_motion_blur", True):
        return 0
    steps = max(1, int(getattr(settings, "motion_steps", 1))) if settings is not None else 1
    return (2 << (steps - 1)) + 1


def step_subframes(scene, steps: int) -> list:
    """(frame, subframe) of each motion step, spanning the shutter at its position."""
    shutter = float(scene.render.motion_blur_shutter)
    position = scene.render.motion_blur_position
    start = {'START': 0.0, 'CENTER': -0.5, 'END': -1.0}[position] * shutter
    result = []
    for i in range(steps):
        t = scene.frame_current + start + shutter * i / (steps - 1)
        frame = math.floor(t)
        result.append((int(frame), float(t - frame)))
    return result


def rigid_step(matrix) -> list:
    """Position and unit quaternion (x, y, z, w) of a camera matrix, its axes
    orthonormalised as camera_record does."""
    m = np.asarray(matrix, np.float64)
    right = m[:3, 0] / np.linalg.norm(m[:3, 0])
    up = m[:3, 1] - right * np.dot(m[:3, 1], right)
    up /= np.linalg.norm(up)
    back = np.cross(right, up)
    return [*m[:3, 3], *quaternion(np.stack([right, up, back], axis=1))]


class Motion:
    """What the exporter gathered: the shutter table, the camera's rigid steps (empty when
    it does not move) and, per moving mesh object, its world matrices at the steps."""

    def __init__(self, shutter, camera_steps, objects):
        self.shutter = shutter
        self.camera_steps = camera_steps
        self.objects = objects    # [(name, matrix at the current frame, (M, 4, 4) steps)]


def collect_motion(depsgraph, frame_set, log):
    """Motion over the shutter, or None without motion blur (or when nothing moves)."""
    scene = depsgraph.scene
    render = scene.render
    if not render.use_motion_blur:
        return None
    cycles = getattr(scene, "cycles", None)
    if cycles is not None and getattr(cycles, "rolling_shutter_type", 'NONE') != 'NONE':
        log.add("Motion Blur: the rolling shutter is not supported; the whole frame is "
                "exposed at once")
    if frame_set is None:
        log.add("Motion Blur needs a render to evaluate other subframes; rendered without blur")
        return None
    camera = scene.camera
    mesh_steps = {}
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type == 'MESH' and not inst.is_instance and inst.show_self:
            mesh_steps[ob.name] = step_count(ob.original)
    steps = max([step_count(camera)] + list(mesh_steps.values()) + [3])
    times = step_subframes(scene, steps)
    current = scene.frame_current
    matrices = {}               # name -> [matrix per step]
    camera_matrices = []
    deform = {}                 # name -> vertex positions per step (first step's count)
    instanced = {}              # instancer name -> {persistent id: [matrix per step]}
    try:
        for frame, subframe in times:
            frame_set(frame, subframe)
            camera_matrices.append(np.array(camera.evaluated_get(depsgraph).matrix_world, np.float64))
            for inst in depsgraph.object_instances:
                ob = inst.object
                if ob.name in mesh_steps and not inst.is_instance and inst.show_self:
                    matrices.setdefault(ob.name, []).append(np.array(inst.matrix_world, np.float64))
                    if ob.modifiers or (ob.data.shape_keys is not None):
                        v = np.empty(3 * len(ob.data.vertices), np.float32)
                        ob.data.vertices.foreach_get("co", v)
                        deform.setdefault(ob.name, []).append(v)
                elif inst.is_instance and ob.type == 'MESH':
                    parent = inst.parent.name if inst.parent is not None else ob.name
                    per_id = instanced.setdefault(parent, {})
                    per_id.setdefault(tuple(inst.persistent_id), []).append(
                        np.array(inst.matrix_world, np.float64))
    finally:
        frame_set(current, 0.0)
    for name, positions in deform.items():
        if any(p.shape != positions[0].shape or not np.array_equal(p, positions[0]) for p in positions[1:]):
            log.add(f"object '{name}': deformation motion blur is not supported; rendered with "
                    f"its transform motion only")
    for parent, per_id in instanced.items():
        if any(len(ms) != len(times) or any(not np.allclose(m, ms[0], atol=0, rtol=1e-7) for m in ms[1:])
               for ms in per_id.values()):
            log.add(f"object '{parent}': motion blur of instances (collection, particle or "
                    f"geometry-nodes instances) is not supported; they render where they are "
                    f"at the current frame")
    current_matrix = {inst.object.name: np.array(inst.matrix_world, np.float64)
                      for inst in depsgraph.object_instances
                      if inst.object.name in mesh_steps and not inst.is_instance}
    objects = []
    for name, ms in matrices.items():
        if len(ms) == len(times) and mesh_steps[name] and any(not np.allclose(m, ms[0], atol=0, rtol=1e-7) for m in ms):
            objects.append((name, current_matrix[name], np.stack(ms)))
    moving_camera = any(not np.allclose(m, camera_matrices[0], atol=0, rtol=1e-7) for m in camera_matrices)
    camera_steps = [v for m in camera_matrices for v in rigid_step(m)] if moving_camera and step_count(camera) else []
    if not camera_steps and not objects:
        return None            # nothing moves: the same image without sampling time
    return Motion(shutter_table(render.motion_blur_shutter_curve), camera_steps, objects)
