"""embree's scene split in two while objects are being moved: the rest, and those objects.

embreex builds a BVH only from scratch, holding the GIL (500k triangles: 0.5 s of the
calling thread's CPU, 1.5 s wall on this loaded 2-core machine), so a rebuild per move
would stall Blender's Python for that long on every step of a drag. Instead, the first move
of an object rebuilds the static part without it (once), and every later move rebuilds only
the small BVH of the moved objects. Rays query both: the static part first, with the hit
distance (run(output=1), about 12% dearer than the plain query), then the moved objects'
part limited to that distance, so its hit wins only where it is nearer. Shadow rays are
blocked if either part blocks them. Both parts report global triangle ids, as the core
expects, so SplitScene stands in for an EmbreeScene wherever run() is called.
"""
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


class SplitScene:
    def __init__(self, static, static_ids, moving, moving_ids):
        self.static, self.moving = static, moving
        self.static_ids = np.asarray(static_ids, np.int32)   # part's primID -> triangle id
        self.moving_ids = np.asarray(moving_ids, np.int32)

    def run(self, origins, directions, dists=None, query="INTERSECT", output=None):
        if output is not None:
            raise ValueError("SplitScene answers primitive ids and occlusion only")
        if query == "OCCLUDED":
            blocked = self.static.run(origins, directions, dists=dists.copy(), query="OCCLUDED")
            if len(self.moving_ids):
                blocked = np.maximum(blocked, self.moving.run(
                    origins, directions, dists=dists.copy(), query="OCCLUDED"))
            return blocked
        hit = self.static.run(origins, directions,
                              dists=None if dists is None else dists.copy(), output=1)
        prim = np.asarray(hit["primID"])
        found = prim >= 0
        ids = np.where(found, self.static_ids[np.where(found, prim, 0)], MISS) \
            if len(self.static_ids) else np.full(len(prim), MISS, np.int32)
        if not len(self.moving_ids):
            return ids
        limit = np.array(hit["tfar"], np.float32)
        if dists is not None:
            limit = np.where(found, limit, dists)
        near = np.asarray(self.moving.run(origins, directions, dists=limit))
        closer = near >= 0
        return np.where(closer, self.moving_ids[np.where(closer, near, 0)], ids).astype(np.int32)
