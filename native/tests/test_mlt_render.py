"""PSSMLT and REMLT through the Renderer on analytic scenes: unbiasedness (tolerances from
the spread over independent seeds), scale invariance, numerical extremes, determinism."""
from __future__ import annotations

import math

import numpy as np
import pytest

import mlt_scenes as S
from mlt_stats import mean_and_error
from tempera import _core
from tempera.renderer import Renderer, RenderSettings
from tempera.scene_data import SceneError

SEEDS = range(8)


def render(data, **settings):
    settings.setdefault("threads", 1)
    settings.setdefault("chains", 256)
    settings.setdefault("spp", 64)
    r = Renderer(data, RenderSettings(**settings))
    snap = r.run()
    return snap.image[..., :3].astype(np.float64), r.stats(), r


@pytest.fixture(scope="module")
def plane():
    return S.lit_plane(size=16)


@pytest.fixture(scope="module")
def plane_reference(plane):
    """The path tracer's image of the lit plane and the variance of each pixel's mean."""
    r = Renderer(plane, RenderSettings(spp=2048, threads=2, seed=99))
    snap = r.run()
    return snap.image[..., :3].astype(np.float64), snap.variance.astype(np.float64)


def assert_matches(runs, reference, reference_var=None, z_mean_sq=2.5):
    """runs: images from independent seeds. Checks the image mean and the per-pixel means
    against the reference, with errors estimated from the runs' own spread."""
    runs = np.asarray(runs)
    assert np.isfinite(runs).all()
    S_ = len(runs)
    ref = np.broadcast_to(np.asarray(reference, np.float64), runs.shape[1:])
    ref_var = np.zeros_like(ref) if reference_var is None else reference_var
    # The image mean: a single number per run.
    mean, err = mean_and_error(runs.mean(axis=(1, 2, 3)))
    ref_mean = ref.mean()
    ref_err = math.sqrt(ref_var.sum()) / ref.size
    assert abs(mean - ref_mean) < 4.5 * math.hypot(err, ref_err) + 1e-7 * abs(ref_mean), (mean, err, ref_mean)
    # Pixels: squared t-scores average about (S-1)/(S-3) when unbiased.
    m = runs.mean(axis=0)
    v = runs.var(axis=0, ddof=1) / S_ + ref_var
    ok = v > 0
    z2 = ((m - ref) ** 2)[ok] / v[ok]
    assert z2.mean() < z_mean_sq, z2.mean()


# -- unbiasedness --------------------------------------------------------------------------

@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
def test_inward_emissive_shell_is_unbiased(algorithm):
    data, radiance = S.shell(emission=1.0, albedo=0.5, max_bounces=3, size=12)
    runs = [render(data, algorithm=algorithm, seed=s, spp=128)[0] for s in SEEDS]
    assert_matches(runs, radiance)


@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
def test_lit_plane_matches_the_path_tracer(algorithm, plane, plane_reference):
    runs = [render(plane, algorithm=algorithm, seed=s, spp=128)[0] for s in SEEDS]
    assert_matches(runs, *plane_reference)


@pytest.mark.parametrize("settings", [
    dict(algorithm="remlt", levels=2, eps=(1e-30,)),
    dict(algorithm="remlt", levels=2, eps=(1e30,)),
    dict(algorithm="remlt", levels=1),
    dict(algorithm="remlt", levels=32, eps_ratio=2.0),
    dict(algorithm="remlt", large_step_prob=0.0),
    dict(algorithm="remlt", large_step_prob=1.0),
    dict(algorithm="pssmlt", large_step_prob=0.0),
    dict(algorithm="pssmlt", large_step_prob=1.0),
    dict(algorithm="remlt", combine="level0"),
    dict(algorithm="remlt", exchange_interval=5, s1=1 / 256, s2=1 / 16),
], ids=["eps1e-30", "eps1e30", "K1", "K32", "remlt-large0", "remlt-large1", "pssmlt-large0",
        "pssmlt-large1", "level0", "interval5"])
def test_extreme_settings_are_finite_and_unbiased(settings, plane, plane_reference):
    runs = []
    for s in range(6):
        img, stats, _ = render(plane, seed=s, spp=128, **settings)
        assert np.isfinite(img).all() and (img >= 0).all()
        assert all(0.0 <= a <= 1.0 for a in stats["acceptance"])
        assert all(0.0 <= a <= 1.0 for a in stats["swap_acceptance"])
        runs.append(img)
    assert_matches(runs, *plane_reference, z_mean_sq=3.0)


def test_tiny_very_bright_light():
    data = S.small_bright_light(size=12)
    r = Renderer(data, RenderSettings(spp=1024, threads=2, seed=98))
    ref = r.run()
    runs = []
    for s in range(6):
        img, stats, _ = render(data, algorithm="remlt", seed=s, spp=128)
        assert stats["rejected_proposals"] == 0
        runs.append(img)
    assert_matches(runs, ref.image[..., :3].astype(np.float64), ref.variance.astype(np.float64), z_mean_sq=3.0)


# -- scale invariance, determinism, K = 1 ----------------------------------------------------

@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
@pytest.mark.parametrize("factor", [1e-6, 1e6])
def test_scaling_every_emitter_scales_the_image(algorithm, factor, plane):
    base, base_stats, _ = render(plane, algorithm=algorithm, seed=5)
    scaled, stats, _ = render(S.scaled_emitters(plane, factor), algorithm=algorithm, seed=5)
    # Same seed, same decisions: only float rounding of the scaled radiance differs.
    floor = 1e-3 * base.max()
    np.testing.assert_array_less(np.abs(scaled / factor - base), 1e-5 * np.maximum(base, floor))
    assert stats["b"] == pytest.approx(base_stats["b"] * factor, rel=1e-6)
    assert stats["acceptance"] == pytest.approx(base_stats["acceptance"], rel=1e-4)


@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
def test_same_seed_and_threads_give_a_bit_identical_image(algorithm, plane, tmp_path):
    a, sa, _ = render(plane, algorithm=algorithm, seed=11, threads=2)
    b, sb, _ = render(plane, algorithm=algorithm, seed=11, threads=2)
    c, _, _ = render(plane, algorithm=algorithm, seed=12, threads=2)
    assert np.array_equal(a, b)
    assert sa["acceptance"] == sb["acceptance"] and sa["swap_acceptance"] == sb["swap_acceptance"]
    assert not np.array_equal(a, c)
    try:
        from tempera import image_io
        image_io.openimageio()
    except ImportError:
        return
    paths = []
    for name, img in (("a", a), ("b", b)):
        rgba = np.concatenate([img, np.ones(img.shape[:2] + (1,))], axis=2).astype(np.float32)
        path = tmp_path / f"{name}.exr"
        image_io.write_exr(str(path), rgba)
        paths.append(path)
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_k1_remlt_equals_pssmlt_to_the_bit(plane):
    for seed in (0, 1):
        p, ps, _ = render(plane, algorithm="pssmlt", seed=seed, threads=2)
        r, rs, _ = render(plane, algorithm="remlt", levels=1, seed=seed, threads=2,
                          exchange_interval=3, eps_ratio=10.0, independent_level=False)
        assert np.array_equal(p, r)
        assert ps["acceptance"] == rs["acceptance"]


# -- guards -------------------------------------------------------------------------------

@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
def test_all_black_scene_gives_a_black_image_and_a_message(algorithm):
    img, stats, r = render(S.black(), algorithm=algorithm)
    assert (img == 0).all()
    assert stats["b"] == 0.0 and stats["b_stderr"] == 0.0
    assert "no light" in stats["message"] and "black" in stats["message"]
    assert stats["mutations"] == 0
    assert r.progress() == 1.0
    assert all(math.isfinite(v) for v in stats["acceptance"])


@pytest.mark.filterwarnings("ignore:overflow encountered")  # the path tracer's variance
@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
def test_paths_that_overflow_float32_are_rejected_and_counted(algorithm):
    data = S.overflow(size=12)
    img, stats, _ = render(data, algorithm=algorithm, spp=64)
    assert np.isfinite(img).all()
    assert stats["rejected_proposals"] > 0 and stats["bootstrap_rejected"] > 0
    assert stats["rejected_paths"] == stats["rejected_proposals"] + stats["bootstrap_rejected"]
    assert math.isfinite(stats["b"]) and stats["b"] > 0
    # The path tracer zeroes the same paths: both estimate the image without them.
    assert np.isfinite(render(data, algorithm="pt", spp=16)[0]).all()


# -- the renderer API ---------------------------------------------------------------------

def test_stats_report_the_metropolis_rates(plane):
    img, s, r = render(plane, algorithm="remlt", levels=3, seed=1, chains=300, threads=2,
                       independent_level=False, adapt_rounds=0)  # the geometric ladder as given
    K = 3
    for key in ("acceptance", "effective_samples", "large_steps"):
        assert len(s[key]) == K
    assert len(s["swap_acceptance"]) == K - 1 and len(s["swap_attempts"]) == K - 1
    assert all(0 < a < 1 for a in s["acceptance"] + s["swap_acceptance"])
    assert s["mutations"] > 0 and s["mutations_per_second"] > 0
    assert s["b"] > 0 and 0 < s["b_stderr"] < s["b"]
    assert s["bootstrap_samples"] >= 10 * s["chains"]
    assert s["ladders"] == 2 * (300 // K) and s["chains"] == 2 * K * (300 // K)
    assert all(0 < e <= s["mutations"] / K + 1e-9 for e in s["effective_samples"])
    assert s["eps_over_b"] == pytest.approx([0.0, 1.0, 4.0])
    assert s["rejected_proposals"] == 0
    assert r.progress() == 1.0


def test_level_images_and_level0_combination(plane):
    settings = dict(algorithm="remlt", levels=3, seed=2, level_images=True)
    img, _, r = render(plane, combine="level0", **settings)
    levels = r.level_images()
    assert levels.shape == (3, 16, 16, 3)
    np.testing.assert_allclose(levels[0], img, rtol=1e-6)  # two roundings of one estimate
    mis, _, r2 = render(plane, combine="mis", **settings)
    levels2 = r2.level_images()
    assert np.array_equal(levels, levels2)  # combining changes only the combined film
    assert np.isfinite(mis).all() and not np.array_equal(mis, img)
    for k in range(3):  # each level's own estimate is an image of the same scene
        assert levels[k].mean() == pytest.approx(img.mean(), rel=0.2)
    assert render(plane, algorithm="remlt")[2].level_images() is None


def test_time_budget_stops_every_worker(plane):
    r = Renderer(plane, RenderSettings(algorithm="remlt", spp=None, time=0.3, threads=2, chains=256))
    snap = r.run()
    s = r.stats()
    assert np.isfinite(snap.image).all() and snap.image[..., :3].mean() > 0
    assert 0.25 < s["elapsed"] < 5.0
    # On a loaded machine the budget can end inside the bootstrap: the image is then the
    # bootstrap's own estimate (not black), and the message says so.
    assert s["mutations"] > 0 or "bootstrap's path-traced estimate" in s["message"]


def test_path_tracer_still_has_one_generation(plane):
    r = Renderer(plane, RenderSettings(spp=4, threads=1))
    assert r.workers[0].advance() == 0
    snap = r.run()
    assert snap.samples == 4 * 18 * 18  # the 16 x 16 image and the filter's one-cell margin
    assert isinstance(r.workers[0], _core.PathTracer)


@pytest.mark.parametrize("bad", [
    dict(algorithm="remlt", levels=0),
    dict(algorithm="remlt", levels=3, eps=(1.0,)),
    dict(algorithm="remlt", levels=3, eps=(4.0, 1.0)),
    dict(algorithm="remlt", eps_ratio=0.0),
    dict(algorithm="remlt", combine="best"),
    dict(algorithm="pssmlt", large_step_prob=-0.1),
    dict(algorithm="pssmlt", s1=0.1, s2=0.01),
    dict(algorithm="pssmlt", chains=0),
    dict(algorithm="pssmlt", exchange_interval=-1),
])
def test_bad_settings_are_refused(bad, plane):
    with pytest.raises(SceneError):
        Renderer(plane, RenderSettings(spp=1, **bad))


def test_explicit_eps_ladder_may_include_level_zero(plane):
    a, _, _ = render(plane, algorithm="remlt", levels=3, eps=(0.0, 2.0, 8.0), seed=3)
    b, _, _ = render(plane, algorithm="remlt", levels=3, eps=(2.0, 8.0), seed=3)
    assert np.array_equal(a, b)


# -- refining b with the large steps -----------------------------------------------------

def test_pssmlt_image_mean_is_the_refined_b(plane):
    # Level 0's estimate is linear in b, and on a grey scene each path's luminance is its
    # value: the image mean is b exactly, now b pooled from the bootstrap and large steps.
    # (With the one-pixel filter: a splat near the edge puts part of its mass outside.)
    img, s, _ = render(plane, algorithm="pssmlt", seed=4, threads=2, pixel_filter="importance")
    assert s["b_samples"] > s["bootstrap_samples"]  # the large steps added samples
    # The snapshot is float32: its pixels are rounded to about 3e-8 each.
    assert img.mean() == pytest.approx(s["b"], rel=1e-7)
    # The refined error shrinks with the sample count (the batch-means estimate of it, over
    # 32 batches, is itself uncertain by about 13%).
    shrink = math.sqrt(s["bootstrap_samples"] / s["b_samples"])
    assert 0.6 * shrink < s["b_stderr"] / s["b_bootstrap_stderr"] < 1.4 * shrink


def test_refining_b_shrinks_the_brightness_error(plane):
    from tempera import mlt
    means = {True: [], False: []}
    for seed in SEEDS:
        r = Renderer(plane, RenderSettings(algorithm="pssmlt", spp=128, threads=1, seed=seed, chains=256,
                                           pixel_filter="importance"))  # the mean is b alone
        r.run()
        for refine in (True, False):
            means[refine].append(mlt.combined_image(r.workers, 16, 16, refine_b=refine)[0].mean())
    assert np.std(means[True]) < 0.7 * np.std(means[False])


def test_level_images_follow_the_refined_b(plane):
    img, s, r = render(plane, algorithm="remlt", levels=2, combine="level0", level_images=True, seed=6,
                       pixel_filter="importance")  # the image mean is b exactly
    np.testing.assert_allclose(r.level_images()[0], img, rtol=1e-6)
    assert img.mean() == pytest.approx(s["b"], rel=1e-6)
