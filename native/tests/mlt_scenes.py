"""Scenes for the Metropolis tests and benchmark, built with analytic_scenes' helpers."""
from __future__ import annotations

import numpy as np

import analytic_scenes as A
from tempera import Lobe, Material, World


def shell(emission=1.0, albedo=0.5, max_bounces=3, size=16, rings=12, segments=24):
    """The camera inside an inward-facing emissive diffuse sphere: every pixel's radiance
    is emission * sum_{k=0}^{B+1} albedo^k (Cycles' bounce count). Flat normals: smooth
    shading normals on a coarse polyhedron do not conserve energy, and the identity fails."""
    pos, tri, nrm = A.uv_sphere(1.0, inward=True, rings=rings, segments=segments)
    nrm = flat_normals(pos, tri, nrm)
    m = Material("shell", [Lobe("diffuse", (albedo,) * 3)], emission=(emission,) * 3)
    data = A.scene([("shell", (pos, tri, nrm), 0)], [m], A.camera((0, 0, 0), (1, 0, 0), size=size),
                   max_bounces=max_bounces)
    return data, emission * sum(albedo ** k for k in range(max_bounces + 2))


def flat_normals(pos, tri, smooth):
    """Per-face geometric normals, turned to the side the smooth normals face."""
    p = pos[tri].astype(np.float64)
    ng = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    ng /= np.linalg.norm(ng, axis=1, keepdims=True)
    ng *= np.sign((ng * smooth.mean(axis=1)).sum(axis=1))[:, None]
    return np.repeat(ng[:, None, :], 3, axis=1).astype(np.float32)


def lit_plane(watts=100.0, size=16, light_height=1.0, albedo=0.8):
    """A diffuse floor under a point light, seen from above; no other geometry, so the
    image is direct light only and varies strongly across the frame."""
    floor = A.quad((-2, -2, 0), (4, 0, 0), (0, 4, 0))
    data = A.scene([("floor", floor, 0)], [A.diffuse(albedo)],
                   A.camera((0.3, -0.4, 2.0), (0, 0, 0), size=size, fov_half_tan=0.6),
                   lights=[A.point_light((0, 0, light_height), watts)], max_bounces=2)
    return data


def small_bright_light(size=16, side=1e-3, strength=1e8):
    """A floor lit only by a tiny, extremely bright emissive square: radiance strength over
    an area of side^2, as bright overall as a lamp of a few watts."""
    floor = A.quad((-2, -2, 0), (4, 0, 0), (0, 4, 0))
    h = 0.5 * side
    lamp = A.quad((-h, -h, 1.0), (0, side, 0), (side, 0, 0))  # faces down
    emitter = Material("tiny", [], emission=(strength,) * 3)
    data = A.scene([("floor", floor, 0), ("lamp", lamp, 1)], [A.diffuse(0.8), emitter],
                   A.camera((0.3, -0.4, 2.0), (0, 0, 0), size=size, fov_half_tan=0.6), max_bounces=2)
    return data


def black(size=8):
    """Geometry but no light at all."""
    floor = A.quad((-2, -2, 0), (4, 0, 0), (0, 4, 0))
    return A.scene([("floor", floor, 0)], [A.diffuse(0.8)],
                   A.camera((0, 0, 2.0), (0, 0, 0), size=size), max_bounces=2)


def overflow(size=16, strength=3.0e38):
    """The camera at the centre of the upper half of an inward emissive diffuse sphere at
    nearly FLT_MAX radiance, with a unit background below: a path that hits the shell adds
    its emission to light reflected from the rest of the shell, which overflows float32 to
    infinity, while the paths that see the background are ordinary."""
    pos, tri, nrm = A.uv_sphere(1.0, inward=True, rings=12, segments=24)
    upper = pos[tri].mean(axis=1)[:, 2] > 0
    wall = Material("wall", [Lobe("diffuse", (0.9,) * 3)], emission=(strength,) * 3)
    cam = A.camera((0, 0, 0), (1, 0, 0), size=size, fov_half_tan=0.5)
    return A.scene([("dome", (pos, tri[upper], nrm[upper]), 0)], [wall], cam, world=(1, 1, 1),
                   max_bounces=2)


def scaled_emitters(data, factor: float):
    """The same scene with every emitter (lamps, emissive materials, world) times factor."""
    import copy
    out = copy.deepcopy(data)
    for m in out.materials:
        m.emission = tuple(float(c) * factor for c in m.emission)
    for light in out.lights:
        light.energy = float(light.energy) * factor
    if isinstance(out.world, World):   # validate() has turned the colour into a World
        out.world.color = tuple(float(c) * factor for c in out.world.color)
        out.world.strength = tuple(float(c) * factor for c in out.world.strength)
    else:
        out.world = tuple(float(c) * factor for c in out.world)
    return out


def cornell_box(size=64, max_bounces=8):
    """A Cornell-like box (unit cube, open at the front) with a small emissive ceiling square."""
    white, red, green = A.diffuse(0.73), A.diffuse(0.65), A.diffuse(0.65)
    red.lobes[0].color = (0.65, 0.05, 0.05)
    green.lobes[0].color = (0.12, 0.45, 0.15)
    light = Material("light", [Lobe("diffuse", (0.78,) * 3)], emission=(17.0, 12.0, 4.0))
    parts = [
        ("floor", A.quad((0, 0, 0), (0, 1, 0), (1, 0, 0)), 0),
        ("ceiling", A.quad((0, 0, 1), (1, 0, 0), (0, 1, 0)), 0),
        ("back", A.quad((0, 1, 0), (0, 0, 1), (1, 0, 0)), 0),
        ("left", A.quad((0, 0, 0), (0, 0, 1), (0, 1, 0)), 1),
        ("right", A.quad((1, 0, 0), (0, 1, 0), (0, 0, 1)), 2),
        ("lamp", A.quad((0.4, 0.4, 0.999), (0.2, 0, 0), (0, 0.2, 0)), 3),
        ("block", A.quad((0.2, 0.3, 0.0), (0.3, 0.0, 0.0), (0.0, 0.0, 0.6)), 0),
    ]
    cam = A.camera((0.5, -1.1, 0.5), (0.5, 1.0, 0.5), size=size, fov_half_tan=0.46)
    return A.scene(parts, [white, red, green, light], cam, max_bounces=max_bounces)


def sphere_on_floor(size=64, rings=160, segments=320):
    """A finely tessellated sphere (about 100k triangles) on a floor under a point light:
    a large-mesh scene where ray coherence matters to embree."""
    sphere = A.uv_sphere(0.5, center=(0, 0, 0.5), rings=rings, segments=segments)
    floor = A.quad((-3, -3, 0), (6, 0, 0), (0, 6, 0))
    cam = A.camera((0.0, -2.5, 1.2), (0, 0, 0.4), size=size, fov_half_tan=0.5)
    return A.scene([("sphere", sphere, 0), ("floor", floor, 1)], [A.diffuse(0.7), A.diffuse(0.5)],
                   cam, lights=[A.point_light((1.0, -1.0, 2.5), 200.0)], world=(0.05, 0.05, 0.05),
                   max_bounces=4)
