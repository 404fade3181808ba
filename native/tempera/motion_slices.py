"""Moving objects for a ray tracer without motion blur (embreex has none): time slices.

Each moving object gets K copies of its triangles, placed where its interpolated transform
puts them at the slice times tau_j = j / (K - 1), appended after the scene's triangles;
slice j's embree scene holds every static triangle and copy j. A ray at shutter time tau
(a primary-sample coordinate, so Metropolis mutates it too) is traced against the slice
nearest to tau. Slices spanning the whole shutter make the blur a trapezoid-rule
quadrature of Cycles' continuous one: its mean position is exact for uniform motion and
its extent (the second moment) is off by O(1/K^2); for motion of L pixels, a moving edge
shows as K steps L/(K-1) pixels apart.

The copies keep the original's material, UVs, per-triangle flags and per-vertex data, and
are listed in data.objects under the original's name; only positions, normals and
tangents move. The originals stay in the arrays (no slice holds them), so triangle indices
of static geometry, and errors naming objects, are unchanged.
"""
from __future__ import annotations

import math

import numpy as np

DEFAULT_SLICES = 32
# Triangles over all slice scenes (each holds the static ones too); past it K shrinks.
SLICE_TRIANGLE_BUDGET = 8_000_000


def slice_count(static_triangles: int, moving_triangles: int, warnings: list) -> int:
    if moving_triangles == 0:
        return 0
    k = DEFAULT_SLICES
    per_slice = static_triangles + moving_triangles
    if k * per_slice > SLICE_TRIANGLE_BUDGET:
        k = max(3, SLICE_TRIANGLE_BUDGET // per_slice)
        warnings.append(f"Motion Blur: {per_slice} triangles per time slice; {k} slices "
                        f"instead of {DEFAULT_SLICES} to stay in memory (moving edges step "
                        f"further between slices)")
    return k


def add_time_slices(data, moving, transforms_at):
    """Append K moved copies of each moving object's triangles to `data` (a SceneData) and
    set data.motion_slices. moving: [(first triangle, count)]; transforms_at(i, tau) gives
    the world-space transform (4x4) that moves object i from where it is baked to where it
    is at tau."""
    total = sum(count for _, count in moving)
    k = slice_count(data.num_triangles - total, total, data.warnings)
    if k == 0:
        return
    T, V = data.num_triangles, data.positions.shape[0]
    tri_ids = np.concatenate([np.arange(first, first + count) for first, count in moving])
    static = np.setdiff1d(np.arange(T, dtype=np.int64), tri_ids)
    # Each object's vertices, renumbered per copy.
    new_positions, new_triangles, new_normals = [data.positions], [data.triangles], [data.normals]
    copy_ids = []
    copies = []     # objects entries of the copies: errors and the Object Index pass name them
    next_vertex, next_triangle = V, T
    per_object = []
    for i, (first, count) in enumerate(moving):
        tris = data.triangles[first:first + count]
        verts, local = np.unique(tris, return_inverse=True)
        per_object.append((first, count, verts, local.reshape(tris.shape)))
    extra = {name: [] for name in ("material_ids", "uvs", "texture_coords", "triangle_instance", "corner_colors",
                                   "triangle_flags", "corner_tangents")}
    for j in range(k):
        tau = j / (k - 1)
        ids = []
        for i, (first, count, verts, local) in enumerate(per_object):
            m = np.asarray(transforms_at(i, tau), np.float64)
            p = data.positions[verts].astype(np.float64) @ m[:3, :3].T + m[:3, 3]
            normal_matrix = np.linalg.inv(m[:3, :3]).T
            n = data.normals[first:first + count].reshape(-1, 3).astype(np.float64) @ normal_matrix.T
            n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
            new_positions.append(p.astype(np.float32))
            new_triangles.append((local + next_vertex).astype(np.int32))
            new_normals.append(n.astype(np.float32).reshape(-1, 3, 3))
            for name in extra:
                array = getattr(data, name)
                if array is None:
                    continue
                if name == "texture_coords":
                    extra[name].append(array[verts])
                elif name == "corner_tangents":   # world-space tangents turn with the object
                    t = array[first:first + count].astype(np.float64)
                    xyz = t[..., :3] @ m[:3, :3].T
                    xyz /= np.maximum(np.linalg.norm(xyz, axis=-1, keepdims=True), 1e-30)
                    extra[name].append(np.concatenate([xyz, t[..., 3:]], axis=-1).astype(np.float32))
                else:
                    extra[name].append(array[first:first + count])
            ids.append(np.arange(next_triangle, next_triangle + count))
            copies.append((data.object_of_triangle(first), next_triangle, count))
            next_vertex += len(verts)
            next_triangle += count
        copy_ids.append(np.concatenate(ids))
    data.positions = np.ascontiguousarray(np.concatenate(new_positions), np.float32)
    data.triangles = np.ascontiguousarray(np.concatenate(new_triangles), np.int32)
    data.normals = np.ascontiguousarray(np.concatenate(new_normals), np.float32)
    for name, parts in extra.items():
        array = getattr(data, name)
        if array is not None:
            setattr(data, name, np.ascontiguousarray(np.concatenate([array] + parts)))
    data.objects = list(data.objects) + copies
    data.motion_slices = np.stack([np.concatenate([static, ids]) for ids in copy_ids]).astype(np.int32)


def quaternion(r) -> np.ndarray:
    """(x, y, z, w) of a rotation matrix."""
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    if trace > 0:
        s = 2 * math.sqrt(1 + trace)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax([r[0, 0], r[1, 1], r[2, 2]]))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2 * math.sqrt(max(1 + r[i, i] - r[j, j] - r[k, k], 1e-30))
        q = [0.0] * 4
        q[i] = s / 4
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
        q[3] = (r[k, j] - r[j, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q)


def slerp(qa, qb, f):
    c = float(np.dot(qa, qb))
    if c < 0:
        qb, c = -qb, -c
    if c > 0.9995:
        q = qa * (1 - f) + qb * f
    else:
        theta = math.acos(c)
        q = (math.sin((1 - f) * theta) * qa + math.sin(f * theta) * qb) / math.sin(theta)
    return q / np.linalg.norm(q)


def rotation_matrix(q) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def decompose(matrix):
    """Translation, rotation (a quaternion) and the remaining scale/shear (3x3) of an
    affine matrix, by the polar decomposition, as Cycles decomposes motion transforms."""
    m = np.asarray(matrix, np.float64)
    u, s, vt = np.linalg.svd(m[:3, :3])
    r = u @ vt
    if np.linalg.det(r) < 0:           # a mirror: keep it in the stretch
        u[:, -1] = -u[:, -1]
        r = u @ vt
    return m[:3, 3].copy(), quaternion(r), r.T @ m[:3, :3]


def interpolate(steps, tau: float) -> np.ndarray:
    """The 4x4 transform at normalised time tau from decomposed steps equally spaced over
    [0, 1]: translation and stretch linearly, rotation by slerp."""
    x = min(max(tau, 0.0), 1.0) * (len(steps) - 1)
    i = min(int(x), len(steps) - 2)
    f = x - i
    (ta, qa, sa), (tb, qb, sb) = steps[i], steps[i + 1]
    m = np.eye(4)
    m[:3, :3] = rotation_matrix(slerp(qa, qb, f)) @ (sa * (1 - f) + sb * f)
    m[:3, 3] = ta * (1 - f) + tb * f
    return m



def apply(data) -> None:
    """Time slices for data.object_motion (after data.validate(), whose drops renumber
    triangles). A moving emitter stays where it is at the current frame, with a warning:
    its light would be sampled at other times than the paths that see it."""
    if not data.object_motion:
        return
    ranges = {name: (first, count) for name, first, count in data.objects}
    emissive = np.array([any(c > 0 for c in m.emission) for m in data.materials], bool)
    moving, steps = [], []
    for name, current, matrices in data.object_motion:
        if name not in ranges:
            continue
        first, count = ranges[name]
        if count == 0:
            continue
        if emissive[data.material_ids[first:first + count]].any():
            data.warnings.append(f"object '{name}': a moving emitter is not supported by motion "
                                 f"blur; rendered where it is at the current frame")
            continue
        moving.append((first, count))
        steps.append((np.linalg.inv(np.asarray(current, np.float64)), [decompose(m) for m in matrices]))
    if moving:
        add_time_slices(data, moving, lambda i, tau: interpolate(steps[i][1], tau) @ steps[i][0])


def build_slice_scenes(data, rtcore_scene, mesh_construction, keep=None):
    """One embree scene per time slice, and its primitive-to-triangle map; keep: a mask of
    the triangles to hold (the shadow casters), or None for all."""
    scenes, maps = [], []
    probe = np.zeros((1, 3), np.float32)
    for ids in data.motion_slices:
        if keep is not None:
            ids = ids[keep[ids]]
        scene = rtcore_scene.EmbreeScene()
        if len(ids):
            mesh_construction.TriangleMesh(scene, data.positions, np.ascontiguousarray(data.triangles[ids]))
        scene.run(probe, np.array([[0, 0, 1]], np.float32))   # build now, before workers share it
        scenes.append(scene)
        maps.append(np.ascontiguousarray(ids, np.int32))
    return scenes, maps


class TimeSlicedTracer:
    """embreex's run() for one worker, tracing each ray against its time's slice."""

    def __init__(self, scenes, maps, worker):
        self.scenes, self.maps, self.worker = scenes, maps, worker
        self.k = len(scenes)

    def run(self, origins, directions, dists=None, query="INTERSECT"):
        n = origins.shape[0]
        # Only shadow rays come with a tfar (occlusion, or the closest-hit steps of
        # transparent shadows); the worker's bounce rays never do.
        times = (self.worker.ray_times if dists is None else self.worker.shadow_times)[:n]
        slot = np.rint(times * (self.k - 1)).astype(np.int64)
        np.clip(slot, 0, self.k - 1, out=slot)
        # One gather into slice order, contiguous runs per slice (embree takes the views as
        # they are), one scatter back: the per-slice cost is the embree call alone.
        order = np.argsort(slot, kind="stable")
        ends = np.cumsum(np.bincount(slot, minlength=self.k))
        o, d = origins[order], directions[order]
        t = None if dists is None else dists[order]
        sorted_out = np.empty(n, np.int32)
        start = 0
        for j in range(self.k):
            end = int(ends[j])
            if end == start:
                continue
            if query == "INTERSECT":
                prim = (self.scenes[j].run(o[start:end], d[start:end]) if t is None else
                        self.scenes[j].run(o[start:end], d[start:end], dists=t[start:end]))
                sorted_out[start:end] = np.where(prim >= 0, self.maps[j][prim], -1)
            else:
                sorted_out[start:end] = self.scenes[j].run(o[start:end], d[start:end],
                                                           dists=t[start:end], query=query)
            start = end
        out = np.empty(n, np.int32)
        out[order] = sorted_out
        return out


class SliceTracer:
    """embreex's run() against one time slice, for rays without shutter times of their own
    (the pass tracer's camera rays, at mid-shutter)."""

    def __init__(self, scene, ids):
        self.scene, self.ids = scene, ids

    def run(self, origins, directions, dists=None, query="INTERSECT"):
        if query != "INTERSECT":
            return self.scene.run(origins, directions, dists=dists, query=query)
        prim = (self.scene.run(origins, directions) if dists is None
                else self.scene.run(origins, directions, dists=dists))
        return np.where(prim >= 0, self.ids[prim], -1).astype(np.int32)
