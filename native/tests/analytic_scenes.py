"""Small scenes with known answers, built from plain arrays (no Blender needed)."""
from __future__ import annotations

import numpy as np

from tempera import Camera, Light, Lobe, Material, SceneData, World


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """A Blender-style camera matrix: looks along local -Z, +Y up."""
    eye, target, up = (np.asarray(v, np.float64) for v in (eye, target, up))
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    if np.linalg.norm(right) < 1e-9:
        right = np.cross((0.0, 1.0, 0.0), back)
    right /= np.linalg.norm(right)
    true_up = np.cross(back, right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, true_up, back, eye
    return m


def camera(eye, target, size=32, fov_half_tan=0.5, up=(0.0, 0.0, 1.0)) -> Camera:
    return Camera(to_world=look_at(eye, target, up), width=size, height=size,
                  half_width=fov_half_tan, half_height=fov_half_tan)


def uv_sphere(radius=1.0, center=(0, 0, 0), rings=48, segments=96, inward=False):
    """Positions, triangles and smooth normals of a UV sphere."""
    theta = np.linspace(0, np.pi, rings + 1)
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    dirs = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    pos = (dirs * radius + np.asarray(center)).astype(np.float32)
    tris = []
    for i in range(rings):
        for j in range(segments):
            a, b = i * segments + j, i * segments + (j + 1) % segments
            c, d = a + segments, b + segments
            if i > 0:
                tris.append((a, c, b))
            if i < rings - 1:
                tris.append((b, c, d))
    tris = np.array(tris, np.int32)
    if inward:
        tris = tris[:, ::-1].copy()
    normals = dirs[tris].astype(np.float32) * (-1.0 if inward else 1.0)
    return pos, tris, normals


def quad(corner, edge_u, edge_v):
    """Two triangles; the face normal is edge_u x edge_v."""
    c, u, v = (np.asarray(x, np.float64) for x in (corner, edge_u, edge_v))
    pos = np.array([c, c + u, c + u + v, c + v], np.float32)
    tris = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    n = np.cross(u, v)
    n /= np.linalg.norm(n)
    normals = np.broadcast_to(n.astype(np.float32), (2, 3, 3)).copy()
    return pos, tris, normals


def scene(parts, materials, cam, lights=(), world=(0, 0, 0), max_bounces=8) -> SceneData:
    """parts: [(name, (positions, triangles, normals), material index)]."""
    positions, triangles, normals, mat_ids, objects = [], [], [], [], []
    offset = first = 0
    for name, (pos, tris, nrm), mat in parts:
        positions.append(pos)
        triangles.append(tris + offset)
        normals.append(nrm)
        mat_ids.append(np.full(len(tris), mat, np.int32))
        objects.append((name, first, len(tris)))
        offset += len(pos)
        first += len(tris)
    return SceneData(
        positions=np.concatenate(positions) if positions else np.zeros((0, 3), np.float32),
        triangles=np.concatenate(triangles) if triangles else np.zeros((0, 3), np.int32),
        normals=np.concatenate(normals) if normals else np.zeros((0, 3, 3), np.float32),
        material_ids=np.concatenate(mat_ids) if mat_ids else np.zeros(0, np.int32),
        materials=list(materials), camera=cam, lights=list(lights),
        world=world if isinstance(world, World) else tuple(world),
        objects=objects, max_bounces=max_bounces)


def diffuse(albedo, name="diffuse") -> Material:
    return Material(name, [Lobe("diffuse", (albedo,) * 3)])


def point_light(position, watts, name="Point") -> Light:
    m = np.eye(4)
    m[:3, 3] = position
    return Light(name=name, kind="point", to_world=m, color=(1, 1, 1), energy=watts,
                 radius=0.0, soft_falloff=False)
