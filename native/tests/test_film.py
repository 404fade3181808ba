"""The splatting film (src/film.h, tempera/film.py) against closed forms and its own noise.

Statistical tolerances are K_SIGMA standard errors measured from the renders (the spread
between seeds); every test renders 16 x 16 images at a few samples per pixel.
"""
import math

import numpy as np
import pytest

import analytic_scenes as A
from tempera import Lobe, Material, SceneError
from tempera.film import blackman_harris, pixel_correlation
from tempera.renderer import Renderer, RenderSettings

K_SIGMA = 4.5
SEEDS = range(16)


def run(data, filt="splat", spp=8, seed=0, threads=2):
    r = Renderer(data, RenderSettings(spp=spp, seed=seed, threads=threads, pixel_filter=filt))
    return r.run(), r


def window_cdf(u, width):
    """The normalised Blackman-Harris window's integral from -width to u (pixels)."""
    t = np.linspace(-width, width, 20001)
    w = blackman_harris((t + width) / (2 * width))
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    return np.interp(u, t, cdf / cdf[-1], left=0.0, right=1.0)


def half_lit(edge_px, size=16):
    """A lamp quad (radiance 1, no bounces) filling the film left of film x = edge_px."""
    t = 0.1  # the camera's half field of view at distance 1 (the quad's plane)
    x_edge = (2 * edge_px / size - 1) * t
    lamp = A.quad((-1.0, -1.0, 0.0), (x_edge + 1.0, 0.0, 0.0), (0.0, 2.0, 0.0))
    glow = Material("Lamp", [], emission=(1.0, 1.0, 1.0))
    cam = A.camera((0, 0, 1.0), (0, 0, 0), size=size, fov_half_tan=t, up=(0, 1, 0))
    return A.scene([("Lamp", lamp, 0)], [glow], cam, max_bounces=0)


def shell(bounces=4):
    """Inside a glowing diffuse shell every pixel's expectation is E sum_k a^k, with path
    noise from the bounces (see test_analytic)."""
    glow = Material("Glow", [Lobe("diffuse", (0.5,) * 3)], emission=(1,) * 3)
    return A.scene([("Shell", A.uv_sphere(radius=2, inward=True), 0)], [glow],
                   A.camera((0.3, -0.5, 0.2), (0, 1, 0), size=16), max_bounces=bounces)


def over_seeds(data, filt, spp=8):
    snaps = [run(data, filt, spp=spp, seed=s)[0] for s in SEEDS]
    return (np.array([s.image[..., 0] for s in snaps], np.float64),
            np.array([s.variance[..., 0] for s in snaps], np.float64))


@pytest.mark.parametrize("filt", ["splat", "importance"])
def test_an_edge_renders_as_the_filtered_image(filt):
    """A sharp edge at film x = 8.3: column i's expectation is the window's integral up to
    the edge, CDF(8.3 - (i + 0.5)), with Cycles' window over 2 x 1.5 px. Splatting must
    give it in expectation (it is unbiased), and the one-pixel filter too."""
    edge = 8.3
    # The one-pixel filter is noisier at the edge: more samples, for the same power.
    images, _ = over_seeds(half_lit(edge), filt, spp=2 if filt == "splat" else 16)
    columns = images.mean(axis=1)                   # (seeds, W): rows are alike
    mean = columns.mean(axis=0)
    se = columns.std(axis=0, ddof=1) / math.sqrt(len(columns))
    centres = np.arange(16) + 0.5
    expected = window_cdf(edge - centres, 1.5)
    # Columns far from the edge are exact (1 or 0): the flat image comes out flat.
    assert np.allclose(mean[:5], 1.0, atol=1e-6) and np.allclose(mean[12:], 0.0, atol=1e-6)
    # The float tables (1024 nodes) stand for the window: 1e-4 of slack.
    assert np.all(np.abs(mean - expected) <= K_SIGMA * se + 1e-4), (mean, expected, se)
    # Negative control: a window 10% narrower is far outside the tolerance.
    narrower = window_cdf(edge - centres, 1.35)
    assert np.any(np.abs(mean - narrower) > K_SIGMA * se + 1e-4)


def test_splatting_is_unbiased_to_the_image_edges():
    """With path noise: every pixel, the image's border ones included (their footprints
    reach the margin cells), has expectation E (1 + a + ... + a^(B+1))."""
    images, _ = over_seeds(shell(), "splat", spp=4)
    expected = sum(0.5 ** k for k in range(6))
    border = np.zeros((16, 16), bool)
    border[[0, -1], :] = border[:, [0, -1]] = True
    for region in (border, ~border):
        per_seed = images[:, region].mean(axis=1)
        se = per_seed.std(ddof=1) / math.sqrt(len(per_seed))
        assert abs(per_seed.mean() - expected) < K_SIGMA * se, (per_seed.mean(), expected, se)


def test_expected_weights_are_the_sample_count():
    """At a fixed spp every grid cell (margin included) holds spp samples, and the cell
    weights sum to the window's integral, 1: each pixel's expected weight is spp."""
    _, r = run(shell(), spp=3, threads=1)
    worker = r.workers[0]
    assert worker.film_count.shape == (4, 18, 18)
    assert np.all(worker.film_count.sum(axis=0) == 3)
    np.testing.assert_allclose(worker.film_expected_weight.sum(axis=0), 3.0, rtol=1e-5)


def spread_and_se(images):
    """Mean over pixels of the between-seed variance, and its standard error: pixels are
    correlated by the splat, so they count as pixels / sum(rho^2) independent ones."""
    per_pixel = images.var(axis=0, ddof=1)
    effective = per_pixel.size / np.sum(pixel_correlation(1.5, True) ** 2)
    return per_pixel.mean(), per_pixel.std(ddof=1) / math.sqrt(effective)


def test_splatting_at_least_halves_the_variance():
    """At equal samples, splatting's per-pixel variance (the spread of each pixel between
    16 seeds) is at least 1.8x lower than the one-pixel filter's, with the ratio's own
    uncertainty taken off. Predicted: 1 / (integral of w^2) = 2.2 for this filter."""
    data = shell()
    v_splat, se_splat = spread_and_se(over_seeds(data, "splat")[0])
    v_one, se_one = spread_and_se(over_seeds(data, "importance")[0])
    ratio = v_one / v_splat
    rel_se = math.hypot(se_splat / v_splat, se_one / v_one)
    print(f"variance ratio {ratio:.3f} +- {ratio * rel_se:.3f}")
    assert ratio * (1 - 3 * rel_se) >= 1.8, (ratio, rel_se)


@pytest.mark.parametrize("filt", ["splat", "importance"])
def test_the_variance_channels_match_the_spread_between_seeds(filt):
    """The EXR's per-pixel variance (splatting: batch means over the film's four sample
    groups) is what the pixels' spread between seeds shows, on average."""
    images, variances = over_seeds(shell(), filt)
    spread, se_spread = spread_and_se(images)
    predicted = variances.mean()
    se_predicted = variances.mean(axis=(1, 2)).std(ddof=1) / math.sqrt(len(variances))
    assert abs(predicted - spread) < K_SIGMA * math.hypot(se_spread, se_predicted), (
        predicted, spread, se_spread, se_predicted)
    # Negative control: the variance a film without the correlation's share would report
    # is off by the factor splatting changes it by (about 2), far beyond the tolerance.
    assert abs(2 * predicted - spread) > K_SIGMA * math.hypot(se_spread, 2 * se_predicted)


def test_metropolis_splats_too():
    """PSSMLT's chains splat through the same footprint: the edge profile holds."""
    edge = 8.3
    data = half_lit(edge)
    r = Renderer(data, RenderSettings(algorithm="pssmlt", spp=256, seed=1, threads=1, chains=256))
    column = r.run().image[..., 0].mean(axis=0)
    centres = np.arange(16) + 0.5
    expected = window_cdf(edge - centres, 1.5)
    # Metropolis noise (about 3% per column here, measured): a loose bound; the PT tests
    # above are the precise ones. Without the filter (pixel centres), column 8 would be 0.
    assert np.all(np.abs(column - expected) < 0.08), (column, expected)
    assert column[8] > 0.16 and expected[8] > 0.3


def test_a_bad_filter_width_names_the_setting():
    data = shell()
    data.filter_width = 0.0
    with pytest.raises(SceneError, match="pixel filter width"):
        Renderer(data, RenderSettings(spp=1))
    with pytest.raises(SceneError, match="pixel filter 'box'"):
        Renderer(shell(), RenderSettings(spp=1, pixel_filter="box"))
