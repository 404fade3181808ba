"""The benchmark metrics on synthetic images whose answers are known in closed form."""
import importlib.util
import sys

import numpy as np
import pytest

from tempera import metrics as M


def flat(value, shape=(16, 16)):
    """An (H, W, 3) grey image."""
    return np.full(shape + (3,), value, np.float64)


# ----------------------------------------------------------------------------
# relative MSE


def test_relative_mse_of_a_uniform_relative_error():
    r = flat(2.0)
    # (0.1 * 2)^2 / (2^2 + 0.01) everywhere.
    assert M.relative_mse(r * 1.1, r) == pytest.approx(0.04 / 4.01, rel=1e-12)
    assert M.relative_mse(r, r) == 0.0


def test_relative_mse_eps_bounds_the_weight_of_black_pixels():
    r = flat(0.0)
    assert M.relative_mse(flat(0.1), r) == pytest.approx(0.01 / 0.01)
    assert M.relative_mse(flat(0.1), r, eps=1.0) == pytest.approx(0.01)


def test_relative_mse_subtracts_the_reference_noise():
    r = flat(1.0)
    a = r + 0.1                      # squared error 0.01 everywhere
    var_r = np.full_like(r, 0.01)    # ...which the reference's own noise explains
    assert M.relative_mse(a, r, reference_variance=var_r) == pytest.approx(0.0, abs=1e-15)
    half = np.full_like(r, 0.004)
    assert M.relative_mse(a, r, reference_variance=half) == pytest.approx(0.006 / 1.01)


def test_relative_mse_noise_subtraction_is_unbiased():
    """A noisy render against a noisy reference: corrected, the metric estimates the
    error against the noise-free image; uncorrected, it would be twice that here."""
    rng = np.random.default_rng(1)
    truth = rng.uniform(0.5, 2.0, (64, 64, 3))
    sd = 0.05 * truth                # the same noise in the render and the reference
    corrected, exact, uncorrected = [], [], []
    for _ in range(20):
        a = truth + rng.normal(0.0, 1.0, truth.shape) * sd
        r = truth + rng.normal(0.0, 1.0, truth.shape) * sd
        corrected.append(M.relative_mse(a, r, reference_variance=sd ** 2))
        uncorrected.append(M.relative_mse(a, r))
        exact.append(M.relative_mse(a, truth))
    assert np.mean(corrected) == pytest.approx(np.mean(exact), rel=0.03)
    assert np.mean(uncorrected) == pytest.approx(2 * np.mean(exact), rel=0.03)


# ----------------------------------------------------------------------------
# bright spots


def test_bright_spot_threshold_on_a_flat_reference():
    r = flat(1.0)                    # mean 1, so c = 0.1 and a pixel counts above 2.1
    a = r.copy()
    a[0, 0] = 2.2                    # error 1.2 > 1.1: counts
    a[0, 1] = 2.05                   # error 1.05 < 1.1: does not
    a[0, 2] = 0.0                    # a black hole: error 1 < 1.1, never counts for t >= 1
    a[1, 0] = 10.0
    assert M.bright_spot_count(a, r) == 2
    mask = M.bright_spot_mask(a, r)
    assert mask[0, 0] and mask[1, 0] and not mask[0, 1] and not mask[0, 2]
    # A lower threshold also counts errors of the other sign: |0 - 1| > 0.5 * 1.1.
    assert M.bright_spot_count(a, r, threshold=0.5) == 4


def test_bright_spot_floor_comes_from_the_reference_mean():
    r = flat(0.0)
    r[:8] = 1.0                      # half black, half white: mean 0.5, c = 0.05
    a = r.copy()
    a[8, 0] = 0.04                   # faint noise in the black half: not a spot
    a[8, 1] = 0.06                   # a firefly in the black half: a spot
    assert M.bright_spot_count(a, r) == 1
    # Scaling both images (units, exposure) changes nothing.
    assert M.bright_spot_count(a * 1e3, r * 1e3) == 1
    # A larger floor lets the firefly pass.
    assert M.bright_spot_count(a, r, floor=0.2) == 0


def test_bright_spots_use_luminance():
    r = flat(1.0)
    a = r.copy()
    a[0, 0, 2] = 20.0                # blue alone: Y rises by 0.0722 * 19 = 1.37 > 1.1
    a[0, 1, 2] = 15.0                # 0.0722 * 14 = 1.01 < 1.1
    assert M.bright_spot_count(a, r) == 1


def test_bright_spot_parameters_must_be_positive():
    with pytest.raises(ValueError):
        M.bright_spot_count(flat(1.0), flat(1.0), threshold=0.0)
    with pytest.raises(ValueError):
        M.bright_spot_count(flat(1.0), flat(1.0), floor=0.0)


# ----------------------------------------------------------------------------
# bias of the image mean


def test_mean_bias_of_a_constant_offset():
    r = flat(0.5)
    b = M.mean_bias(r + 0.01, r)
    assert b.bias == pytest.approx(0.01)
    assert b.relative == pytest.approx(0.02)
    assert b.stderr == 0.0 and np.isnan(b.z)


def test_mean_bias_standard_error_from_the_variances():
    shape = (16, 16)
    r = flat(1.0, shape)
    n = shape[0] * shape[1]
    var = np.full(shape + (3,), 0.04)      # sd 0.2 in every channel, so sd(Y) = 0.2
    assert M.mean_luminance_stderr(var) == pytest.approx(0.2 / np.sqrt(n))
    b = M.mean_bias(r + 0.05, r, var_a=var, var_r=var)
    assert b.stderr == pytest.approx(np.sqrt(2) * 0.2 / np.sqrt(n))
    assert b.z == pytest.approx(0.05 / b.stderr)


def test_mean_bias_channels_are_summed_as_correlated():
    var = np.zeros((4, 4, 3))
    var[..., 1] = 1.0                      # green only: sd(Y) = 0.7152
    assert M.mean_luminance_stderr(var) == pytest.approx(0.7152 / 4)
    var = np.ones((4, 4, 3))               # sd 1 in each: sd(Y) = 1 (perfectly correlated)
    assert M.mean_luminance_stderr(var) == pytest.approx(1.0 / 4)


def test_mean_bias_z_is_standard_normal_for_unbiased_noise():
    rng = np.random.default_rng(7)
    truth = rng.uniform(0.2, 1.0, (32, 32, 1)) * np.ones(3)
    sd = 0.3 * truth
    zs = []
    for _ in range(400):
        noise = rng.normal(0.0, 1.0, truth.shape[:2] + (1,))   # the same in R, G, B
        zs.append(M.mean_bias(truth + noise * sd, truth, var_a=sd ** 2).z)
    assert abs(np.mean(zs)) < 0.2
    assert np.std(zs) == pytest.approx(1.0, abs=0.1)


# ----------------------------------------------------------------------------
# HDR-FLIP


def test_hdr_flip_raises_a_clear_import_error_without_the_package(monkeypatch):
    monkeypatch.setitem(sys.modules, "flip_evaluator", None)   # makes the import fail
    with pytest.raises(ImportError, match="pip install flip-evaluator"):
        M.mean_hdr_flip(flat(1.0), flat(1.0))


needs_flip = pytest.mark.skipif(importlib.util.find_spec("flip_evaluator") is None,
                                reason="flip-evaluator is not installed")


def textured(seed=0, shape=(64, 64)):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.05, 2.0, shape + (3,)).astype(np.float32)


@needs_flip
def test_hdr_flip_is_zero_for_identical_images():
    r = textured()
    value, error_map = M.hdr_flip(r, r)
    assert value == 0.0
    assert error_map.shape == r.shape[:2] and not error_map.any()


@needs_flip
def test_hdr_flip_grows_with_the_error_and_stays_in_range():
    r = textured()
    values = [M.mean_hdr_flip(r * (1 + k), r) for k in (0.02, 0.1, 0.5)]
    assert 0.0 < values[0] < values[1] < values[2] <= 1.0


@needs_flip
def test_hdr_flip_mean_is_the_mean_of_its_map():
    r = textured(1)
    a = textured(2)
    value, error_map = M.hdr_flip(a, r)
    assert value == pytest.approx(float(error_map.mean()), rel=1e-4)


@needs_flip
def test_hdr_flip_exposure_range_comes_from_the_reference_alone():
    """The same reference judges every render at the same exposures."""
    import flip_evaluator as flip
    r = textured(3)
    a = r * 1.2
    automatic = M.mean_hdr_flip(a, r)
    _, _, used = flip.evaluate(np.ascontiguousarray(r), np.ascontiguousarray(a), "HDR",
                               applyMagma=False)
    explicit = M.mean_hdr_flip(a, r, start_exposure=used["startExposure"],
                               stop_exposure=used["stopExposure"],
                               num_exposures=used["numExposures"])
    assert explicit == pytest.approx(automatic, rel=1e-6)


@needs_flip
def test_hdr_flip_rejects_what_would_make_flip_exit():
    r = textured()
    for kwargs in (dict(start_exposure=2.0, stop_exposure=1.0), dict(start_exposure=1.0),
                   dict(num_exposures=1), dict(pixels_per_degree=0.0)):
        with pytest.raises(ValueError):
            M.mean_hdr_flip(r, r, **kwargs)
    with pytest.raises(ValueError, match="black"):
        M.mean_hdr_flip(r, np.zeros_like(r))
    bad = r.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        M.mean_hdr_flip(bad, r)
    with pytest.raises(ValueError, match="shapes"):
        M.mean_hdr_flip(r[:32], r)


# ----------------------------------------------------------------------------
# everything at once


@needs_flip
def test_image_errors_combines_the_four_metrics():
    r = textured(4).astype(np.float64)
    a = r.copy()
    a[5, 5] = 50.0
    var = np.full_like(r, 1e-4)
    e = M.image_errors(a, r, var_a=var, var_r=var)
    assert e.bright_spots == 1
    assert e.relative_mse == pytest.approx(M.relative_mse(a, r, reference_variance=var))
    assert e.mean_bias.bias == pytest.approx(M.mean_bias(a, r).bias)
    assert 0.0 < e.mean_flip <= 1.0
    assert M.image_errors(a, r, flip=False).mean_flip is None
