"""The procedural textures against exact answers (no Blender here; test_procedural_cycles.py
compares them with Cycles itself).

Exact answers come from special cases whose value is known in closed form: Perlin noise
vanishes on the lattice, octaves are sums of single-octave evaluations, Voronoi without
randomness puts every feature point on the integer lattice, and the hashes are re-derived
here in Python from their published definitions (lookup3, PCG).
"""
import struct

import numpy as np
import pytest

from tempera import _core

P = _core.procedural
M32 = 0xFFFFFFFF


def points(n=400, spread=6.0, seed=1):
    return (np.random.default_rng(seed).uniform(-spread, spread, (n, 4))).astype(np.float32)


def noise(p, dims, detail=0.0, roughness=0.5, lacunarity=2.0, kind=P.NoiseType.FBM,
          normalize=False, scale=1.0, offset=0.0, gain=1.0, distortion=0.0):
    return P.noise(p, dims, kind, normalize, scale, detail, roughness, lacunarity, offset, gain,
                   distortion)[:, 0]


# ---- the hashes, from their definitions ----------------------------------------------------

def rot(x, k):
    return ((x << k) | (x >> (32 - k))) & M32


def lookup3_final(a, b, c):
    for x, y, z, k in [("c", "b", None, 14), ("a", "c", None, 11), ("b", "a", None, 25),
                       ("c", "b", None, 16), ("a", "c", None, 4), ("b", "a", None, 14),
                       ("c", "b", None, 24)]:
        v = {"a": a, "b": b, "c": c}
        v[x] = ((v[x] ^ v[y]) - rot(v[y], k)) & M32
        a, b, c = v["a"], v["b"], v["c"]
    return c


def hash_floats(*xs):
    """Cycles' hash_floatN_to_float for N <= 3: lookup3 of the float bit patterns."""
    words = [struct.unpack("<I", struct.pack("<f", x))[0] for x in xs]
    init = (0xDEADBEEF + (len(words) << 2) + 13) & M32
    abc = [init] * 3
    for i, w in enumerate(words):
        abc[i] = (abc[i] + w) & M32
    return np.float32(lookup3_final(*abc)) * np.float32(1.0 / 0xFFFFFFFF)


def pcg3d(v):
    def i32(x):
        x &= M32
        return x - (1 << 32) if x >> 31 else x
    v = [(x * 1664525 + 1013904223) & M32 for x in v]

    def rounds(v):
        x, y, z = v
        x = (x + y * z) & M32
        y = (y + z * x) & M32
        z = (z + x * y) & M32
        return [x, y, z]
    v = rounds(v)
    v = [(x ^ (i32(x) >> 16)) & M32 for x in v]
    v = rounds(v)
    return [np.float32(x & 0x7FFFFFFF) * np.float32(1.0 / 0x7FFFFFFF) for x in v]


def test_1d_cell_colours_are_lookup3_hashes():
    # Randomness 0: the feature point of cell k is k itself; the colour hashes the cell.
    w = np.float32([0.2, 1.3, -2.4, 7.1])
    xyzw = np.zeros((4, 4), np.float32)
    xyzw[:, 3] = w
    out = P.voronoi(xyzw, 1, P.VoronoiFeature.F1, P.VoronoiMetric.EUCLIDEAN, False, 1.0, 0.0, 0.5,
                    2.0, 1.0, 0.5, 0.0)
    for row, x in zip(out, w):
        cell = np.float32(np.round(x))
        want = [hash_floats(cell), hash_floats(cell, 1.0), hash_floats(cell, 2.0)]
        np.testing.assert_array_equal(row[1:4], want)


def test_2d_cell_colours_are_pcg_hashes():
    xy = np.float32([[0.2, 0.1], [3.1, -4.2], [-7.4, 2.8]])
    xyzw = np.zeros((3, 4), np.float32)
    xyzw[:, :2] = xy
    out = P.voronoi(xyzw, 2, P.VoronoiFeature.F1, P.VoronoiMetric.EUCLIDEAN, False, 1.0, 0.0, 0.5,
                    2.0, 1.0, 0.5, 0.0)
    for row, (x, y) in zip(out, xy):
        cell = [int(np.round(x)), int(np.round(y)), 0]
        np.testing.assert_array_equal(row[1:4], pcg3d(cell))


# ---- Perlin noise and its octaves -----------------------------------------------------------

@pytest.mark.parametrize("dims", [1, 2, 3, 4])
def test_perlin_noise_vanishes_on_the_lattice(dims):
    lattice = np.random.default_rng(dims).integers(-50, 50, (64, 4)).astype(np.float32)
    assert np.all(noise(lattice, dims) == 0.0)
    # ... and not between lattice points (a noise that is identically 0 fails here).
    assert np.abs(noise(lattice + 0.37, dims)).max() > 0.05


@pytest.mark.parametrize("dims", [1, 2, 3, 4])
def test_fbm_octaves_are_scaled_single_octaves(dims):
    p = points()
    one = lambda q: noise(q, dims)                                     # noqa: E731
    r, lac = 0.6, 2.3
    two = noise(p, dims, detail=1.0, roughness=r, lacunarity=lac)
    np.testing.assert_allclose(two, one(p) + r * one(p * lac), atol=2e-6)
    # A fractional detail blends in the next octave linearly.
    half = noise(p, dims, detail=1.5, roughness=r, lacunarity=lac)
    three = two + r * r * one(p * lac * lac)
    np.testing.assert_allclose(half, two + 0.5 * (three - two), atol=2e-6)
    # Normalised fBM is the sum over the total amplitude, mapped to [0, 1].
    norm = noise(p, dims, detail=1.0, roughness=r, lacunarity=lac, normalize=True)
    np.testing.assert_allclose(norm, 0.5 * two / (1 + r) + 0.5, atol=2e-6)


def test_fractal_types_reduce_to_one_octave():
    p = points()
    base = noise(p, 3)
    for kind, want in [(P.NoiseType.MULTIFRACTAL, base + 1.0),
                       (P.NoiseType.HETERO_TERRAIN, base + 0.25),
                       (P.NoiseType.HYBRID_MULTIFRACTAL, base + 0.25),
                       (P.NoiseType.RIDGED_MULTIFRACTAL, (0.25 - np.abs(base)) ** 2)]:
        got = noise(p, 3, kind=kind, offset=0.25, gain=1.0)
        np.testing.assert_allclose(got, want, atol=2e-6, err_msg=str(kind))


def test_noise_colour_channels_are_offset_evaluations():
    p = points(50)
    out = P.noise(p, 3, P.NoiseType.FBM, True, 1.0, 2.0, 0.5, 2.0, 0.0, 1.0, 0.0)
    np.testing.assert_array_equal(out[:, 0], out[:, 1])                # Fac is Color.r
    assert np.abs(out[:, 2] - out[:, 1]).mean() > 0.02                 # G, B decorrelated


# ---- Voronoi without randomness: the integer lattice ----------------------------------------

def lattice(dims, **kw):
    q = dict(feature=P.VoronoiFeature.F1, metric=P.VoronoiMetric.EUCLIDEAN, exponent=0.5)
    q.update(kw)
    p = points(300, 4.0, seed=dims)
    coords = p[:, 3:4] if dims == 1 else p[:, :dims]
    out = P.voronoi(p, dims, q["feature"], q["metric"], False, 1.0, 0.0, 0.5, 2.0, 1.0,
                    q["exponent"], 0.0)
    return coords.astype(np.float64), out


@pytest.mark.parametrize("dims", [1, 2, 3, 4])
def test_voronoi_f1_is_the_distance_to_the_nearest_lattice_point(dims):
    x, out = lattice(dims)
    d = x - np.round(x)
    np.testing.assert_allclose(out[:, 0], np.sqrt((d * d).sum(axis=1)), atol=2e-6)
    position = np.concatenate([out[:, 4:4 + min(dims, 3)], out[:, 7:8]], axis=1)
    want = np.round(x)
    got = position[:, -1:] if dims == 1 else position[:, :dims]
    np.testing.assert_allclose(got, want, atol=1e-6)


@pytest.mark.parametrize("metric,norm", [(P.VoronoiMetric.MANHATTAN, 1), (P.VoronoiMetric.CHEBYCHEV, np.inf),
                                         (P.VoronoiMetric.MINKOWSKI, 3.0)])
def test_voronoi_metrics(metric, norm):
    x, out = lattice(3, metric=metric, exponent=3.0)
    d = np.abs(x - np.round(x))
    np.testing.assert_allclose(out[:, 0], np.linalg.norm(d, ord=norm, axis=1), atol=3e-6)


@pytest.mark.parametrize("dims", [2, 3, 4])
def test_voronoi_edges_and_spheres_of_the_cube_lattice(dims):
    x, edge = lattice(dims, feature=P.VoronoiFeature.DISTANCE_TO_EDGE)
    # Cells are unit cubes around lattice points: the nearest face is half a unit away
    # from the centre along the axis the point is furthest out on.
    np.testing.assert_allclose(edge[:, 0], 0.5 - np.abs(x - np.round(x)).max(axis=1), atol=2e-6)
    _, sphere = lattice(dims, feature=P.VoronoiFeature.N_SPHERE_RADIUS)
    np.testing.assert_allclose(sphere[:, 8], 0.5, atol=1e-6)


def test_voronoi_f2_is_the_second_nearest_lattice_point():
    x, out = lattice(2, feature=P.VoronoiFeature.F2)
    base = np.floor(x)
    cand = np.array([[i, j] for i in range(-1, 3) for j in range(-1, 3)], np.float64)
    dist = np.sort(np.linalg.norm(x[:, None, :] - (base[:, None, :] + cand[None]), axis=2), axis=1)
    np.testing.assert_allclose(out[:, 0], dist[:, 1], atol=2e-6)


# ---- Checker, Gradient, Wave -----------------------------------------------------------------

def test_checker_alternates_by_cell_parity():
    p = points(500, 5.0)
    p = p[np.all(np.abs(p[:, :3] - np.round(p[:, :3])) > 1e-3, axis=1)]
    got = P.checker(p, 1.0)[:, 0]
    want = (np.floor(p[:, :3]).astype(int).sum(axis=1) % 2 == 1).astype(np.float32)
    np.testing.assert_array_equal(got, want)


def test_gradient_types():
    p = points(500, 1.5).astype(np.float64)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    r = np.sqrt(x * x + y * y + z * z)
    e = np.clip(x, 0, 1)
    cases = {
        P.GradientType.LINEAR: x,
        P.GradientType.QUADRATIC: np.maximum(x, 0) ** 2,
        P.GradientType.EASING: 3 * e ** 2 - 2 * e ** 3,
        P.GradientType.DIAGONAL: (x + y) / 2,
        P.GradientType.RADIAL: np.arctan2(y, x) / (2 * np.pi) + 0.5,
        P.GradientType.SPHERICAL: np.maximum(0.999999 - r, 0),
        P.GradientType.QUADRATIC_SPHERE: np.maximum(0.999999 - r, 0) ** 2,
    }
    for kind, want in cases.items():
        np.testing.assert_allclose(P.gradient(p.astype(np.float32), kind)[:, 0],
                                   np.clip(want, 0, 1), atol=2e-6, err_msg=str(kind))


def test_wave_profiles():
    p = points(300, 2.0)
    scale = 3.0
    x = (p[:, 0].astype(np.float64) * scale + 1e-6) * 0.999999
    n = x * 20 + 0.4
    saw = n / (2 * np.pi) - np.floor(n / (2 * np.pi))
    want = {P.WaveProfile.SIN: 0.5 + 0.5 * np.sin(n - np.pi / 2), P.WaveProfile.SAW: saw,
            P.WaveProfile.TRI: np.abs(n / (2 * np.pi) - np.floor(n / (2 * np.pi) + 0.5)) * 2}
    for profile, expected in want.items():
        got = P.wave(p, P.WaveType.BANDS, P.WaveBandsDirection.X, P.WaveRingsDirection.X, profile,
                     scale, 0.0, 2.0, 1.0, 0.5, 0.4)[:, 0]
        ok = np.abs(saw - np.round(saw)) > 1e-4             # away from the saw's jumps
        np.testing.assert_allclose(got[ok], expected[ok], atol=5e-5, err_msg=str(profile))


def test_bad_points_are_refused():
    with pytest.raises(ValueError, match=r"\(n, 4\)"):
        P.gradient(np.zeros((3, 3), np.float32), P.GradientType.LINEAR)
