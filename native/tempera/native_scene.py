"""Builds the two scenes a render needs from one SceneData: embree's and the core's.

Both use the same arrays, so a triangle's index is its embree primitive id.
"""
from __future__ import annotations

import numpy as np

from . import _core
from .lights import LR_EMISSION, light_power, light_records
from .scene_data import SceneData, SceneError

LOBE_KINDS = {"diffuse": 0, "glossy": 1, "glass": 2, "metal": 3, "plastic": 4}
LOBE_RECORD = 16
MATERIAL_RECORD = 8


def pack_materials(materials) -> tuple[np.ndarray, np.ndarray]:
    """Materials as the core's packed lobe and material records."""
    lobes, records = [], []
    for m in materials:
        first = len(lobes)
        for lobe in m.lobes:
            if lobe.kind not in LOBE_KINDS:
                raise SceneError(f"material '{m.name}': unknown lobe kind '{lobe.kind}'")
            if lobe.weight <= 0 or not any(c > 0 for c in lobe.color):
                continue  # contributes nothing: model only what the scene needs
            r = np.zeros(LOBE_RECORD, np.float32)
            r[0] = LOBE_KINDS[lobe.kind]
            r[1:4] = np.clip(np.asarray(lobe.color, np.float64) * lobe.weight, 0, None)
            roughness = min(max(float(lobe.roughness), 0.0), 1.0)
            r[4] = roughness * roughness  # Cycles: alpha = clamp(roughness, 0, 1)^2
            r[5] = lobe.ior if lobe.ior > 0 else 1.0
            r[6:9] = lobe.tint
            r[9] = lobe.specular
            lobes.append(r)
        rec = np.zeros(MATERIAL_RECORD, np.float32)
        rec[0:3] = np.clip(np.asarray(m.emission, np.float64), 0, None)
        rec[3] = first
        rec[4] = len(lobes) - first
        records.append(rec)
    lobe_arr = np.array(lobes, np.float32).reshape(-1, LOBE_RECORD)
    mat_arr = np.array(records, np.float32).reshape(-1, MATERIAL_RECORD)
    return lobe_arr, mat_arr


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

    def __init__(self, data: SceneData):
        import embreex.mesh_construction as mesh_construction
        import embreex.rtcore_scene as rtcore_scene

        data.validate()
        self.data = data
        lobes, materials = pack_materials(data.materials)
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
        self.core = _core.Scene(
            positions=data.positions, triangles=data.triangles, normals=data.normals,
            material_ids=data.material_ids, lobes=lobes, materials=materials,
            lights=np.ascontiguousarray(records), light_powers=powers,
            camera=camera_record(cam), width=int(cam.width), height=int(cam.height),
            world=np.asarray(data.world, np.float32), max_bounces=int(data.max_bounces))
        self.embree = rtcore_scene.EmbreeScene()
        if data.num_triangles:
            mesh_construction.TriangleMesh(self.embree, data.positions, data.triangles)
        # embree builds its BVH on the first query; do it now, before workers share it.
        probe = np.zeros((1, 3), np.float32)
        self.embree.run(probe, np.array([[0, 0, 1]], np.float32))
        # Something emits: a lamp with power, an emissive triangle (the core appends those
        # to the lamps' records) or the world.
        self.has_light = bool((powers > 0).any() or self.core.num_lights > len(records)
                              or any(c > 0 for c in data.world))

    @property
    def width(self) -> int:
        return int(self.data.camera.width)

    @property
    def height(self) -> int:
        return int(self.data.camera.height)
