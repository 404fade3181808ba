"""The split embree scene answers what one BVH of the same triangles answers."""
import numpy as np

from addon.viewport_bvh import Part, SplitScene, embree_of, part_of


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
    split = SplitScene(Part(embree_of(positions, triangles[static_ids]), static_ids),
                       [Part(*part_of(positions, triangles, moving_ids))])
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


def test_a_moved_part_is_queried_through_its_move():
    """A part built before its object moved answers as a BVH of the moved triangles."""
    rng = np.random.default_rng(11)
    positions, triangles = scattered_triangles(rng, 400)
    ids = np.arange(50, 120)
    part = part_of(positions, triangles, ids)     # built here, then the object moves
    move = np.eye(4)
    move[:3, :3] = [[0.0, -1.3, 0.0], [1.3, 0.0, 0.0], [0.0, 0.0, 0.7]]   # turn, squash
    move[:3, 3] = [0.4, -0.2, 0.3]
    moved = positions.copy()
    vertices = np.unique(triangles[ids])
    moved[vertices] = (positions[vertices].astype(np.float64) @ move[:3, :3].T + move[:3, 3])
    rest = np.setdiff1d(np.arange(len(triangles)), ids)
    split = SplitScene(Part(embree_of(moved, triangles[rest]), rest),
                       [Part(*part, to_local=np.linalg.inv(move))])
    whole = embree_of(moved, triangles)
    origins = rng.uniform(-1.5, 1.5, (4000, 3)).astype(np.float32)
    directions = rng.normal(size=(4000, 3)).astype(np.float32)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    want = whole.run(origins, directions)
    assert np.isin(want, ids).sum() > 50
    assert (split.run(origins, directions) == want).mean() > 0.998
    dists = rng.uniform(0.1, 3.0, 4000).astype(np.float32)
    blocked = whole.run(origins, directions, dists=dists.copy(), query="OCCLUDED")
    assert (split.run(origins, directions, dists=dists, query="OCCLUDED") == blocked).mean() > 0.998
    # Negative control: the part queried without its move answers differently.
    stale = SplitScene(Part(embree_of(moved, triangles[rest]), rest), [Part(*part)])
    assert (stale.run(origins, directions) == want).mean() < 0.99
