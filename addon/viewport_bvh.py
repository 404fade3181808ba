"""embree's scene split while objects are being moved: the rest, and one part per moved object.

embreex builds a BVH only from scratch, holding the GIL (500k triangles: 0.5 s of the
calling thread's CPU, 1.5 s wall on this loaded 2-core machine), so a rebuild per move would
stall Blender's Python on every step of a drag. Instead, an object's first move rebuilds the
rest without it (once) and builds the object's own BVH from its vertices as they are then;
every later move of that object builds nothing: the rays are carried into the space its BVH
was built in (by the inverse of its move since then), as an instance would be. An affine map
keeps the ray parameter t, so hit distances and distance limits agree across parts.

Rays query the rest first, with the hit distance (run(output=1), about 12% dearer than the
plain query), then each moved object's part limited to the nearest hit so far, so a part's
hit wins only where it is nearer. Shadow rays are blocked if any part blocks them. Every part
reports global triangle ids, as the core expects, so SplitScene stands in for an
EmbreeScene wherever run() is called.
"""
from dataclasses import dataclass

import numpy as np

MISS = -1


def embree_of(positions, triangles):
    """An EmbreeScene of `triangles` (rows into positions), its BVH built."""
    import embreex.mesh_construction as mesh_construction
    import embreex.rtcore_scene as rtcore_scene

    scene = rtcore_scene.EmbreeScene()
    if len(triangles):
        mesh_construction.TriangleMesh(scene, positions, np.ascontiguousarray(triangles))
    # embree builds its BVH on the first query; do it now, before workers share it.
    scene.run(np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32))
    return scene


def part_of(positions, triangles, ids):
    """(EmbreeScene, ids) of the triangles `ids`, from only the vertices they use (embree
    copies what it is given)."""
    used, corners = np.unique(triangles[ids], return_inverse=True)
    return embree_of(positions[used], corners.reshape(-1, 3).astype(np.int32)), ids


@dataclass
class Part:
    scene: object               # EmbreeScene
    ids: np.ndarray             # its primID -> global triangle id
    to_local: np.ndarray = None  # (4, 4) world now -> the space it was built in; None: same

    def rays(self, origins, directions):
        if self.to_local is None:
            return origins, directions
        m = self.to_local
        o = (origins.astype(np.float64) @ m[:3, :3].T + m[:3, 3]).astype(np.float32)
        d = (directions.astype(np.float64) @ m[:3, :3].T).astype(np.float32)
        return o, d


class SplitScene:
    def __init__(self, static: Part, moved: list):
        self.static, self.moved = static, moved

    def run(self, origins, directions, dists=None, query="INTERSECT", output=None):
        if output is not None:
            raise ValueError("SplitScene answers primitive ids and occlusion only")
        if query == "OCCLUDED":
            blocked = self.static.scene.run(origins, directions, dists=dists.copy(),
                                            query="OCCLUDED")
            for part in self.moved:
                o, d = part.rays(origins, directions)
                blocked = np.maximum(blocked, part.scene.run(o, d, dists=dists.copy(),
                                                             query="OCCLUDED"))
            return blocked
        ids, limit = self._hits(self.static, origins, directions, dists)
        for part in self.moved:
            o, d = part.rays(origins, directions)
            near, distance = self._hits(part, o, d, limit)
            closer = near >= 0
            ids = np.where(closer, near, ids)
            limit = np.where(closer, distance, limit).astype(np.float32)
        return ids.astype(np.int32)

    @staticmethod
    def _hits(part, origins, directions, dists):
        """(global ids or MISS, the distance limit for later parts) of one part's hits."""
        hit = part.scene.run(origins, directions,
                             dists=None if dists is None else np.array(dists, np.float32),
                             output=1)
        prim = np.asarray(hit["primID"])
        found = prim >= 0
        ids = (np.where(found, part.ids[np.where(found, prim, 0)], MISS) if len(part.ids)
               else np.full(len(prim), MISS, np.int64))
        limit = np.array(hit["tfar"], np.float32)
        if dists is not None:
            limit = np.where(found, limit, dists).astype(np.float32)
        return ids, limit
