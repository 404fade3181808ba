"""Builds the two scenes a render needs from one SceneData: embree's and the core's.

Both use the same arrays, so a triangle's index is its embree primitive id.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import _core, motion_slices
from .embree_geometry import attach_triangles
from .lights import LR_EMISSION, light_power, light_records
from .scene_data import SceneData, SceneError
from .shading import Program

LOBE_FIELDS = {'color': 3, 'weight': 1, 'roughness': 1, 'ior': 1, 'tint': 3, 'specular': 1,
               'anisotropy': 1, 'rotation': 1, 'diffuse_roughness': 1}


def material_desc(m) -> "_core.MaterialDesc":
    """One material as the core's record: its program, and each lobe parameter a register."""
    program = Program() if m.program is None else m.program
    registers = len(program.registers)
    desc = _core.MaterialDesc()
    desc.name = m.name
    descs = []
    for lobe in m.lobes:
        kind = getattr(_core.LobeKind, lobe.kind, None)
        if kind is None:
            raise SceneError(f"material '{m.name}': unknown lobe kind '{lobe.kind}'")
        d = _core.LobeDesc()
        d.kind = kind
        d.multiscatter = bool(lobe.multiscatter)
        for name, width in LOBE_FIELDS.items():
            setattr(d, name, program.reg(getattr(lobe, name), width).index)
        d.normal = -1 if lobe.normal is None else program.reg(lobe.normal, 3).index
        d.group = int(lobe.group)
        descs.append(d)
    desc.lobes = descs
    desc.emission = program.reg(m.emission, 3).index
    desc.normal = -1 if m.normal is None else program.reg(m.normal, 3).index
    desc.tangent = -1 if m.tangent is None else program.reg(m.tangent, 3).index
    desc.program = program.to_core()
    if m.program is not None:
        # The constants packing added are in the record now; the material stays as it was.
        del program.registers[registers:]
        program.forget_constants_from(registers)
    return desc


def camera_record(cam) -> "_core.Camera":
    """The core's camera record (native/src/camera.h), filled by name from a tempera.Camera."""
    m = np.asarray(cam.to_world, np.float64)
    basis = m[:3, :3]
    # Orthonormalise: scale on a camera object must not skew the view.
    right = basis[:, 0] / np.linalg.norm(basis[:, 0])
    up = basis[:, 1] - right * np.dot(basis[:, 1], right)
    up /= np.linalg.norm(up)
    rec = _core.Camera()
    rec.position, rec.right, rec.up, rec.back = m[:3, 3], right, up, np.cross(right, up)
    try:
        rec.projection = _core.Projection.__members__[cam.projection]
    except KeyError:
        raise SceneError(f"camera '{cam.name}': unknown projection '{cam.projection}'") from None
    # Every other field of tempera.Camera has the same name in the record.
    for f in dataclasses.fields(cam):
        if f.name not in ("to_world", "name", "projection"):
            setattr(rec, f.name, getattr(cam, f.name))
    return rec


def world_record(world) -> "_core.World":
    """The core's world record (native/src/environment.h); its map goes separately."""
    rec = _core.World()
    rec.color = np.clip(np.asarray(world.color, np.float64), 0, None)
    rec.map_scale = np.clip(np.asarray(world.strength, np.float64), 0, None)
    try:
        rec.projection = _core.EnvironmentProjection.__members__[world.projection]
        rec.interpolation = _core.Interpolation.__members__[world.interpolation]
    except KeyError as error:
        raise SceneError(f"world '{world.name}': unknown setting {error}") from None
    rec.to_texture = np.asarray(world.to_texture, np.float64).reshape(12)
    if world.sun is not None:
        rec.sun = world.sun
    rec.visibility = ((_core.WORLD_VISIBLE_CAMERA if world.visible_camera else 0)
                      | (_core.WORLD_VISIBLE_DIFFUSE if world.visible_diffuse else 0)
                      | (_core.WORLD_VISIBLE_GLOSSY if world.visible_glossy else 0)
                      | (_core.WORLD_VISIBLE_TRANSMISSION if world.visible_transmission else 0))
    return rec


def scene_radius(data: SceneData) -> float:
    if data.num_triangles == 0:
        return 1.0
    # All vertices, referenced or not: a bound for light selection needs no more precision.
    lo, hi = data.positions.min(axis=0), data.positions.max(axis=0)
    return float(max(0.5 * np.linalg.norm(hi - lo), 1e-3))


def light_path_settings(core, data: SceneData) -> None:
    """Cycles' Light Paths settings and per-triangle flags into the core scene
    (native/src/light_paths.h), before any integrator is made."""
    record = _core.LightPaths()
    for name, value in data.light_paths.items():
        if not hasattr(record, name):
            raise SceneError(f"unknown light path setting '{name}'")
        setattr(record, name, value)
    core.light_paths = record
    if data.triangle_flags is not None:
        core.set_triangle_flags(data.triangle_flags)


class NativeScene:
    """The embree scene and the core scene of one SceneData, ready for workers."""

    def __init__(self, data: SceneData, splat_filter: bool = True, embree=None,
                 material_descs=None):
        """embree: the EmbreeScene of an earlier NativeScene of the same triangles, to reuse
        (an interactive edit of materials, lamps, world or camera); material_descs: the
        material_desc() of each of data.materials, made ahead (only the edited ones anew)."""
        data.validate()
        if data.motion_slices is None:  # a reused SceneData (the viewport) has its slices
            motion_slices.apply(data)   # after validate(): its drops renumber triangles
        self.data = data
        materials = (material_descs if material_descs is not None
                     else [material_desc(m) for m in data.materials])
        radius = scene_radius(data)
        with np.errstate(over="ignore", invalid="ignore"):  # checked just below
            records = light_records(data.lights, data.warnings).reshape(-1, 24).astype(np.float32)
            powers = np.array([light_power(r, radius) for r in records], np.float32)
        for i, light in enumerate(data.lights):
            if not (np.isfinite(records[i]).all() and np.isfinite(powers[i])):
                data.warnings.append(f"light '{light.name}' emits nothing: its radiance is beyond "
                                     "float32's range (a lamp far too small or too strong)")
                records[i, LR_EMISSION:LR_EMISSION + 3] = 0.0
                records[i] = np.nan_to_num(records[i], nan=0.0, posinf=0.0, neginf=0.0)
                powers[i] = 0.0
        cam = data.camera
        uvs = (np.zeros(0, np.float32) if data.uvs is None
               else np.ascontiguousarray(data.uvs, np.float32).reshape(-1))
        self.uvs = uvs    # the core borrows it
        has_info = data.instance_info is not None
        self.triangle_instance = (np.ascontiguousarray(data.triangle_instance, np.int32) if has_info
                                  else np.zeros(0, np.int32))
        self.instance_info = (np.ascontiguousarray(data.instance_info, np.float32).reshape(-1)
                              if has_info else np.zeros(0, np.float32))
        self.corner_colors = (np.zeros(0, np.float32) if data.corner_colors is None
                              else np.ascontiguousarray(data.corner_colors, np.float32).reshape(-1))
        self.corner_tangents = (np.zeros(0, np.float32) if data.corner_tangents is None
                                else np.ascontiguousarray(data.corner_tangents, np.float32).reshape(-1))
        self.texture_coords = (np.zeros(0, np.float32) if data.texture_coords is None
                               else np.ascontiguousarray(data.texture_coords, np.float32).reshape(-1))
        self.core = _core.Scene(
            positions=data.positions, triangles=data.triangles, normals=data.normals,
            material_ids=data.material_ids, uvs=uvs, texture_coords=self.texture_coords,
            triangle_instance=self.triangle_instance, instance_info=self.instance_info,
            corner_colors=self.corner_colors, corner_tangents=self.corner_tangents,
            materials=materials,
            lights=np.ascontiguousarray(records), light_powers=powers,
            camera=camera_record(cam), world=world_record(data.world),
            world_texture=data.world.texture,
            max_bounces=int(data.max_bounces), scene_radius=radius,
            filter_width=float(data.filter_width), splat_filter=bool(splat_filter))
        light_path_settings(self.core, data)
        self.embree = embree if embree is not None else embree_scene(data)
        self.slices = None
        if data.motion_slices is not None:
            import embreex.mesh_construction as mesh_construction
            import embreex.rtcore_scene as rtcore_scene
            self.slices = motion_slices.build_slice_scenes(data, rtcore_scene, mesh_construction)
        # Occlusion rays test only the triangles that cast shadows (Cycles' Shadow
        # visibility): a BVH of those alone, per time slice with motion blur. (The closest-hit
        # steps of transparent shadows trace everything; the core passes the others.)
        self.shadow_embree, self.shadow_slices = self.embree, self.slices
        casts = (None if data.triangle_flags is None
                 else (data.triangle_flags & _core.TRI_VISIBLE_SHADOW) != 0)
        if casts is not None and not casts.all():
            if self.slices is None:
                self.shadow_embree = EmbreeMesh(data.positions, data.triangles[casts])
            else:
                self.shadow_embree = None
                self.shadow_slices = motion_slices.build_slice_scenes(
                    data, rtcore_scene, mesh_construction, keep=casts)
        # Something emits: a lamp with power, an emissive triangle (the core appends those
        # to the lamps' records) or the world.
        self.has_light = bool((powers > 0).any() or self.core.num_lights > len(records)
                              or not data.world.is_black())

    def tracer_for(self, worker):
        """What a worker traces with: embree's scene, or with moving objects the time slices
        (tempera/motion_slices.py), which read the worker's per-ray shutter times."""
        if self.slices is None:
            return self.embree
        return motion_slices.TimeSlicedTracer(*self.slices, worker)

    def still_tracer(self):
        """What rays at mid-shutter trace with (the pass tracer's, whose camera rays carry no
        time): embree's scene, or with moving objects the slice nearest mid-shutter."""
        if self.slices is None:
            return self.embree
        scenes, maps = self.slices
        mid = int(round(0.5 * (len(scenes) - 1)))
        return motion_slices.SliceTracer(scenes[mid], maps[mid])

    def shadow_tracer_for(self, worker):
        """What a worker's occlusion rays trace with: tracer_for(), but of the triangles that
        cast shadows only."""
        if self.shadow_slices is None:
            return self.shadow_embree
        return motion_slices.TimeSlicedTracer(*self.shadow_slices, worker)

    @property
    def width(self) -> int:
        return int(self.data.camera.width)

    @property
    def height(self) -> int:
        return int(self.data.camera.height)


class EmbreeMesh:
    """embree's scene of triangles (indices into positions), its BVH built, with what must
    outlive it: embree reads its own copy of the arrays in place (embree_geometry.py says
    why not embreex's TriangleMesh)."""

    def __init__(self, positions: np.ndarray, triangles: np.ndarray):
        import embreex.rtcore_scene as rtcore_scene

        if len(triangles):
            self.scene, self._buffers = attach_triangles(positions, triangles)
        else:
            self.scene, self._buffers = rtcore_scene.EmbreeScene(), None
        self.run = self.scene.run   # the bound method: no wrapper call per batch
        # embree builds its BVH on the first query; do it now, before workers share it.
        probe = np.zeros((1, 3), np.float32)
        self.run(probe, np.array([[0, 0, 1]], np.float32))


def embree_scene(data: SceneData) -> EmbreeMesh:
    """embree's scene of data's triangles, its BVH built (anything with embreex's run())."""
    return EmbreeMesh(data.positions, data.triangles)
