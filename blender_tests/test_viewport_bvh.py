"""The split embree scene answers what one BVH of the same triangles answers."""
import numpy as np

from addon.viewport_bvh import SplitScene, embree_of


def scattered_triangles(rng, count):
    centres = rng.uniform(-1.0, 1.0, (count, 1, 3))
    corners = centres + rng.normal(0.0, 0.15, (count, 3, 3))
    positions = corners.reshape(-1, 3).astype(np.float32)
    return positions, np.arange(3 * count, dtype=np.int32).reshape(-1, 3)


def test_split_scene_matches_one_bvh():
    rng = np.random.default_rng(7)
    positions, triangles = scattered_triangles(rng, 600)
    whole = embree_of(positions, triangles)
    moving = np.zeros(len(triangles), bool)
    moving[100:180] = True              # one "object"
    static_ids, moving_ids = np.flatnonzero(~moving), np.flatnonzero(moving)
    split = SplitScene(embree_of(positions, triangles[static_ids]), static_ids,
                       embree_of(positions, triangles[moving_ids]), moving_ids)
    origins = rng.uniform(-1.5, 1.5, (4000, 3)).astype(np.float32)
    directions = rng.normal(size=(4000, 3)).astype(np.float32)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    want = whole.run(origins, directions)
    got = split.run(origins, directions)
    assert (want >= 0).mean() > 0.1 and np.isin(want, moving_ids).sum() > 50  # both parts hit
    assert (got == want).mean() > 0.999     # ties at shared distances may differ
    dists = rng.uniform(0.1, 3.0, 4000).astype(np.float32)
    np.testing.assert_array_equal(split.run(origins, directions, dists=dists),
                                  whole.run(origins, directions, dists=dists.copy()))
    blocked = whole.run(origins, directions, dists=dists.copy(), query="OCCLUDED")
    np.testing.assert_array_equal(split.run(origins, directions, dists=dists, query="OCCLUDED"),
                                  blocked)
    assert 0.1 < (blocked >= 0).mean() < 0.9
