"""Builds the two scenes a render needs from one SceneData: embree's and the core's.

Both use the same arrays, so a triangle's index is its embree primitive id.
"""
from __future__ import annotations

import numpy as np

from . import _core
from .lights import light_power, light_records
from .scene_data import SceneData, SceneError
from .shading import Program

LOBE_FIELDS = {'color': 3, 'weight': 1, 'roughness': 1, 'ior': 1, 'tint': 3, 'specular': 1,
               'anisotropy': 1, 'rotation': 1}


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


def camera_record(cam) -> np.ndarray:
    m = np.asarray(cam.to_world, np.float64)
    basis = m[:3, :3]
    # Orthonormalise: scale on a camera object must not skew the view.
    right = basis[:, 0] / np.linalg.norm(basis[:, 0])
    up = basis[:, 1] - right * np.dot(basis[:, 1], right)
    up /= np.linalg.norm(up)
    back = np.cross(right, up)
    rec = np.zeros(16, np.float32)
    rec[0:3], rec[3:6], rec[6:9], rec[9:12] = m[:3, 3], right, up, back
    rec[12:16] = cam.half_width, cam.half_height, cam.shift_x, cam.shift_y
    return rec


def scene_radius(data: SceneData) -> float:
    if data.num_triangles == 0:
        return 1.0
    # All vertices, referenced or not: a bound for light selection needs no more precision.
    lo, hi = data.positions.min(axis=0), data.positions.max(axis=0)
    return float(max(0.5 * np.linalg.norm(hi - lo), 1e-3))


class NativeScene:
    """The embree scene and the core scene of one SceneData, ready for workers."""

    def __init__(self, data: SceneData, splat_filter: bool = True):
        import embreex.mesh_construction as mesh_construction
        import embreex.rtcore_scene as rtcore_scene

        data.validate()
        self.data = data
        materials = [material_desc(m) for m in data.materials]
        radius = scene_radius(data)
        records = light_records(data.lights).reshape(-1, 24).astype(np.float32)
        powers = np.array([light_power(r, radius) for r in records], np.float32)
        cam = data.camera
        uvs = (np.zeros(0, np.float32) if data.uvs is None
               else np.ascontiguousarray(data.uvs, np.float32).reshape(-1))
        self.uvs = uvs    # the core borrows it
        self.core = _core.Scene(
            positions=data.positions, triangles=data.triangles, normals=data.normals,
            material_ids=data.material_ids, uvs=uvs, materials=materials,
            lights=np.ascontiguousarray(records), light_powers=powers,
            camera=camera_record(cam), width=int(cam.width), height=int(cam.height),
            world=np.asarray(data.world, np.float32), max_bounces=int(data.max_bounces),
            filter_width=float(data.filter_width), splat_filter=bool(splat_filter))
        self.embree = rtcore_scene.EmbreeScene()
        if data.num_triangles:
            mesh_construction.TriangleMesh(self.embree, data.positions, data.triangles)
        # embree builds its BVH on the first query; do it now, before workers share it.
        probe = np.zeros((1, 3), np.float32)
        self.embree.run(probe, np.array([[0, 0, 1]], np.float32))
        self.has_light = self.core.num_lights > 0 or any(c > 0 for c in data.world)

    @property
    def width(self) -> int:
        return int(self.data.camera.width)

    @property
    def height(self) -> int:
        return int(self.data.camera.height)
