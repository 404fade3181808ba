"""ImageTexture against exact answers: every interpolation x extension on tiny images.

The reference below is written differently from the core on purpose: it sums every texel k
of an unbounded, extended image against the filter kernel centred on texel centre k + 1/2
(box, tent, cubic B-spline), where the core picks 1, 2 or 4 taps with Horner-form weights.
"""
import itertools

import numpy as np
import pytest

from tempera import _core

I, E = _core.Interpolation, _core.Extension


def extended_index(k, n, extension):
    """Texel index k of the image extended past its n texels (None: Clip's transparent black)."""
    if extension == E.Repeat:
        return k % n
    if extension == E.Extend:
        return min(max(k, 0), n - 1)
    if extension == E.Mirror:
        period = k % (2 * n)
        return period if period < n else 2 * n - 1 - period
    return k if 0 <= k < n else None


def kernel(interpolation, d):
    """The filter weight of a texel whose centre is d texels away."""
    d = abs(d)
    if interpolation == I.Linear:
        return max(0.0, 1.0 - d)
    # Uniform cubic B-spline (Cycles' Cubic, and Smart on the CPU).
    if d < 1:
        return 2 / 3 - d * d + d ** 3 / 2
    if d < 2:
        return (2 - d) ** 3 / 6
    return 0.0


def reference(pixels, u, v, interpolation, extension):
    h, w, _ = pixels.shape
    x, y = u * w, v * h
    if interpolation == I.Closest:
        weights = [((int(np.floor(x)), int(np.floor(y))), 1.0)]
    else:
        kx, ky = int(np.floor(x)), int(np.floor(y))
        weights = [((i, j), kernel(interpolation, x - (i + 0.5)) * kernel(interpolation, y - (j + 0.5)))
                   for i in range(kx - 3, kx + 4) for j in range(ky - 3, ky + 4)]
    out = np.zeros(4)
    for (i, j), weight in weights:
        ii, jj = extended_index(i, w, extension), extended_index(j, h, extension)
        if weight and ii is not None and jj is not None:
            out += weight * pixels[jj, ii]
    return out


@pytest.fixture(scope="module")
def image():
    return np.random.default_rng(7).random((3, 5, 4)).astype(np.float32)


@pytest.mark.parametrize("interpolation,extension",
                         list(itertools.product([I.Closest, I.Linear, I.Cubic, I.Smart],
                                                [E.Repeat, E.Extend, E.Clip, E.Mirror])))
def test_lookup_matches_the_kernel_sum(image, interpolation, extension):
    tex = _core.ImageTexture(image, mipmaps=False)
    rng = np.random.default_rng(11)
    # Inside, across every border, and a few periods out (Repeat and Mirror wrap there).
    u = rng.uniform(-2.3, 3.1, 120).astype(np.float32)
    v = rng.uniform(-2.3, 3.1, 120).astype(np.float32)
    got = tex.lookup(u, v, interpolation, extension)
    want = np.array([reference(image, a, b, interpolation, extension) for a, b in zip(u, v)])
    np.testing.assert_allclose(got, want, atol=2e-6)


def test_hand_computed_values():
    # One row of two texels, values 0 and 1 in every channel.
    px = np.zeros((1, 2, 4), np.float32)
    px[0, 1] = 1.0
    tex = _core.ImageTexture(px, mipmaps=False)

    def at(u, interpolation, extension):
        return tex.lookup(np.float32([u]), np.float32([0.5]), interpolation, extension)[0, 0]

    assert at(0.25, I.Closest, E.Repeat) == 0.0 and at(0.75, I.Closest, E.Repeat) == 1.0
    assert at(0.5, I.Linear, E.Repeat) == pytest.approx(0.5)      # halfway between centres
    assert at(0.0, I.Linear, E.Repeat) == pytest.approx(0.5)      # wraps to texel 1
    assert at(0.0, I.Linear, E.Extend) == pytest.approx(0.0)      # clamps to texel 0
    assert at(0.0, I.Linear, E.Clip) == pytest.approx(0.0)
    assert at(1.0, I.Linear, E.Clip) == pytest.approx(0.5)        # half transparent black
    assert at(1.25, I.Closest, E.Mirror) == 1.0                   # mirrored: texel 1 again
    assert at(1.75, I.Closest, E.Mirror) == 0.0
    assert at(1.25, I.Closest, E.Clip) == 0.0
    # B-spline at a texel centre: 1/6 of each neighbour, 2/3 of itself (Repeat: 0 1 0 1).
    assert at(0.75, I.Cubic, E.Repeat) == pytest.approx(2 / 3)
    assert at(0.75, I.Cubic, E.Extend) == pytest.approx(2 / 3 + 1 / 6)


def test_unassociate_and_srgb_decoding_follow_the_filter():
    # Premultiplied texels (0.5, 0.25, 0.125 | a 0.5) and transparent black.
    px = np.array([[[0.5, 0.25, 0.125, 0.5], [0.0, 0.0, 0.0, 0.0]]], np.float32)
    tex = _core.ImageTexture(px, associated_alpha=True, mipmaps=False)
    u, v = np.float32([0.25, 0.5]), np.float32([0.5, 0.5])
    np.testing.assert_allclose(tex.lookup(u, v, I.Linear, E.Extend),
                               [[0.5, 0.25, 0.125, 0.5], [0.25, 0.125, 0.0625, 0.25]])
    # Divided by the filtered alpha: the colour of the opaque part, without a dark fringe.
    np.testing.assert_allclose(tex.lookup(u, v, I.Linear, E.Extend, unassociate=True),
                               [[1.0, 0.5, 0.25, 0.5], [1.0, 0.5, 0.25, 0.25]])
    # Straight textures ignore the request (Cycles only unassociates associated alpha).
    straight = _core.ImageTexture(px, mipmaps=False)
    np.testing.assert_array_equal(straight.lookup(u, v, I.Linear, E.Extend, unassociate=True),
                                  straight.lookup(u, v, I.Linear, E.Extend))
    # sRGB-encoded texels are decoded after the interpolation, as Cycles decodes bytes.
    enc = np.array([[[0.2, 0.5, 1.0, 1.0], [0.6, 0.04, 0.0, 1.0]]], np.float32)
    srgb = _core.ImageTexture(enc, srgb_encoded=True, mipmaps=False)
    mid = 0.5 * (enc[0, 0] + enc[0, 1])
    decoded = np.where(mid < 0.04045, mid / 12.92, ((mid + 0.055) / 1.055) ** 2.4)
    got = srgb.lookup(np.float32([0.5]), np.float32([0.5]), I.Linear, E.Extend)[0]
    np.testing.assert_allclose(got[:3], decoded[:3], rtol=1e-6)
    assert got[3] == 1.0


def test_mipmaps_filter_by_footprint():
    rng = np.random.default_rng(3)
    px = rng.random((8, 16, 4)).astype(np.float32)
    tex = _core.ImageTexture(px, mipmaps=True)
    assert tex.num_levels == 5                                    # 16x8 ... 1x1
    assert tex.memory_bytes >= px.nbytes * (1 + 1 / 4 + 1 / 16)
    u = rng.random(64).astype(np.float32)
    v = rng.random(64).astype(np.float32)
    # A footprint below one texel is the plain lookup.
    np.testing.assert_array_equal(tex.lookup_filtered(u, v, 1 / 32, I.Linear, E.Repeat),
                                  tex.lookup(u, v, I.Linear, E.Repeat))
    # A footprint of the whole image is its mean (the 1x1 level of a power-of-two image).
    np.testing.assert_allclose(tex.lookup_filtered(u, v, 4.0, I.Linear, E.Repeat),
                               np.broadcast_to(px.mean(axis=(0, 1)), (64, 4)), atol=1e-6)
    # Level 1 exactly: a 2x2 box of level 0, bilinearly interpolated; at its texel centre
    # (u, v) = (1.5/8, 0.5/4) that is the mean of texels x 2..3, y 0..1.
    at = tex.lookup_filtered(np.float32([1.5 / 8]), np.float32([0.5 / 4]), 2 / 16, I.Linear, E.Repeat)
    np.testing.assert_allclose(at[0], px[0:2, 2:4].mean(axis=(0, 1)), atol=1e-6)


def test_filtered_lookup_is_continuous_in_the_footprint():
    # Metropolis sees the texture through the footprint too: no jumps between levels.
    px = np.random.default_rng(5).random((32, 32, 4)).astype(np.float32)
    tex = _core.ImageTexture(px, mipmaps=True)
    widths = np.geomspace(1 / 64, 2.0, 2000).astype(np.float32)
    u, v = np.float32([0.3217]), np.float32([0.6123])
    values = np.array([tex.lookup_filtered(u, v, w, I.Cubic, E.Repeat)[0] for w in widths])
    steps = np.abs(np.diff(values, axis=0)).max()
    assert steps < 0.01, steps
    # Negative control: the same sweep across an unfiltered texel edge does jump.
    us = np.linspace(0.3, 0.34, 2000).astype(np.float32)
    closest = tex.lookup(us, np.full_like(us, 0.6123), I.Closest, E.Repeat)
    assert np.abs(np.diff(closest, axis=0)).max() > 0.05


def test_bad_pixels_are_refused():
    with pytest.raises(ValueError, match="NaN"):
        _core.ImageTexture(np.full((2, 2, 4), np.nan, np.float32))
    with pytest.raises(ValueError, match=r"\(H, W, 4\)"):
        _core.ImageTexture(np.zeros((2, 2, 3), np.float32))
    with pytest.raises(ValueError, match="pixels"):
        _core.ImageTexture(np.zeros((0, 2, 4), np.float32))


def test_byte_texels_are_their_values_at_a_quarter_of_the_memory():
    """An 8-bit image kept as bytes looks up exactly what its values as floats give (every
    interpolation and extension; filtered lookups within the byte mipmaps' rounding), in a
    quarter of the memory and a little more with mipmaps."""
    rng = np.random.default_rng(4)
    data = rng.integers(0, 256, (24, 40, 4), dtype=np.uint8)
    values = data.astype(np.float32) / 255.0
    u, v = rng.uniform(-0.3, 1.3, 500).astype(np.float32), rng.uniform(-0.3, 1.3, 500).astype(np.float32)
    for srgb in (False, True):
        as_bytes = _core.ImageTexture(data, srgb_encoded=srgb)
        as_floats = _core.ImageTexture(values, srgb_encoded=srgb)
        assert as_bytes.stores_bytes and not as_floats.stores_bytes
        for interpolation, extension in itertools.product(_core.Interpolation.__members__.values(),
                                                          _core.Extension.__members__.values()):
            np.testing.assert_allclose(as_bytes.lookup(u, v, interpolation, extension),
                                       as_floats.lookup(u, v, interpolation, extension), atol=2e-6)
            np.testing.assert_allclose(
                as_bytes.lookup_filtered(u, v, 0.2, interpolation, extension),
                as_floats.lookup_filtered(u, v, 0.2, interpolation, extension), atol=5e-3)
        ratio = as_bytes.memory_bytes / as_floats.memory_bytes
        assert 0.24 < ratio < 0.27, ratio


@pytest.mark.parametrize("kind", ["float", "bytes"])
def test_pickling_keeps_the_texture(kind):
    """A cluster's workers receive textures pickled: the copy is the same texture (its
    storage, size, mip levels and every lookup), for float images and 8-bit ones."""
    import pickle

    rng = np.random.default_rng(4)
    texels = rng.random((5, 7, 4)).astype(np.float32)
    if kind == "bytes":
        texels = (texels * 255).astype(np.uint8)
    tex = _core.ImageTexture(texels, srgb_encoded=kind == "bytes")
    copy = pickle.loads(pickle.dumps(tex))
    assert (copy.stores_bytes, copy.width, copy.height, copy.num_levels) == (
        tex.stores_bytes, tex.width, tex.height, tex.num_levels)
    assert copy.stores_bytes == (kind == "bytes")
    u, v = rng.random(64).astype(np.float32), rng.random(64).astype(np.float32)
    np.testing.assert_array_equal(copy.lookup(u, v, I.Cubic, E.Repeat), tex.lookup(u, v, I.Cubic, E.Repeat))
