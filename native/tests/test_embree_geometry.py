"""The shared-buffer embree mesh (tempera.embree_geometry) against embreex's TriangleMesh:
the same hits, primitive for primitive, on a random soup and on rays that graze its edges."""
import numpy as np

import embreex.mesh_construction as mesh_construction
import embreex.rtcore_scene as rtcore_scene

from tempera import embree_geometry


def soup(rng, n=500):
    positions = rng.normal(size=(3 * n, 3)).astype(np.float32)
    triangles = rng.permutation(3 * n).reshape(n, 3).astype(np.int32)
    return positions, triangles


def test_shared_mesh_hits_what_triangle_mesh_hits():
    rng = np.random.default_rng(5)
    positions, triangles = soup(rng)
    shared_scene, buffers = embree_geometry.attach_triangles(positions, triangles)
    assert isinstance(buffers, embree_geometry.SharedTriangles), "the fast path was not taken"
    reference = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(reference, positions, triangles)
    origins = (rng.normal(size=(20000, 3)) * 3).astype(np.float32)
    # Half the rays aim at triangle corners and centroids: edge and vertex cases.
    targets = rng.normal(size=(20000, 3)).astype(np.float32)
    corners = positions[triangles[rng.integers(0, len(triangles), 10000)]]
    targets[:5000] = corners[:5000].mean(axis=1)
    targets[5000:10000] = corners[5000:, 0]
    directions = targets - origins
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    hits = shared_scene.run(origins, directions)
    expected = reference.run(origins, directions)
    assert (hits >= 0).mean() > 0.3
    np.testing.assert_array_equal(hits, expected)
    dists = np.full(len(origins), 2.0, np.float32)
    occluded = shared_scene.run(origins, directions, dists=dists.copy(), query="OCCLUDED")
    np.testing.assert_array_equal(
        occluded, reference.run(origins, directions, dists=dists.copy(), query="OCCLUDED"))


def test_layout_check_refuses_a_foreign_object():
    import embreex.rtcore as rtcore
    lib = embree_geometry._loaded_embree()
    assert lib is not None
    device = rtcore.EmbreeDevice()
    other = rtcore.EmbreeDevice()
    scene = rtcore_scene.EmbreeScene(other)
    # The scene was built on another device: the handles must not be taken.
    assert embree_geometry._handles(scene, device, lib) is None
    assert embree_geometry._handles(scene, other, lib) is not None
