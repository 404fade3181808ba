"""The independent level: eps = infinity at the top of the ladder samples the uniform density
on primary sample space exactly (every step a fresh point, nothing rejected), and with one
level it is the path tracer's estimator, run by the chains."""
from __future__ import annotations

import math

import numpy as np
import pytest

import mlt_scenes as S
from mlt_stats import chi2_critical, chi2_statistic, mean_and_error
from test_mlt_render import assert_matches, plane, plane_reference, render  # noqa: F401 (fixtures)
from test_mlt_toy import column_integrals, connected_grid, gappy_grid
from tempera import _core
from tempera.renderer import Renderer, RenderSettings
from tempera.scene_data import SceneError

INF = math.inf
SEEDS = range(8)


# -- the maths ---------------------------------------------------------------------------

def test_mixture_density_of_the_independent_level_is_exactly_one():
    # (I + eps)/(b + eps) -> 1: the uniform density, whatever I and b; a ladder with it adds
    # n_inf to the balance heuristic's denominator. Kelemen's large-step weighting is this
    # exactly: N (I/b + p_large).
    rng = np.random.default_rng(0)
    I = np.concatenate([[0.0], rng.exponential(2.0, 1000), [1e-30, 3.4e38]])
    b, N = 0.37, 4096.0
    for p_large in (0.0, 0.3, 1.0):
        got = _core.level_mixture_density(I, b, np.array([0.0, INF]), np.array([N, p_large * N]))
        np.testing.assert_array_equal(np.isfinite(got), True)
        np.testing.assert_allclose(got, N * (I / b + p_large), rtol=1e-12)
    eps = np.array([0.0, 1.0, 4.0, INF]) * np.array([1, b, b, 1])
    got = _core.level_mixture_density(I, b, eps, np.ones(4))
    np.testing.assert_allclose(got, I / b + (I + b) / (2 * b) + (I + 4 * b) / (5 * b) + 1.0, rtol=1e-12)


def test_exchange_with_the_independent_level_preserves_the_product_distribution():
    # The top level's target is uniform over the states; the swap ratio loses its factor.
    I_states = np.array([0.0, 1.0, 4.0])
    eps = np.array([0.0, 1.0, INF])
    levels = [(I_states + e) / (I_states + e).sum() for e in eps[:2]] + [np.full(3, 1 / 3)]
    joint = np.multiply.outer(np.multiply.outer(levels[0], levels[1]), levels[2])
    rng = np.random.default_rng(5)
    N = 200_000
    states = np.stack([rng.choice(3, size=N, p=p) for p in levels], axis=1)
    for parity, seed in ((0, 21), (1, 22), (0, 23), (1, 24)):
        where = _core.exchange_sweep_states(I_states[states], eps, parity, seed)
        states = np.take_along_axis(states, where, axis=1)
    counts = np.zeros((3, 3, 3))
    np.add.at(counts, tuple(states.T), 1)
    stat, df = chi2_statistic(counts, N * joint)
    assert stat < chi2_critical(df, 1e-3), (stat, df)
    # Negative control: treating the top level as eps = 1e3 instead (a finite level) is a
    # different rule, and the same check rejects it.
    states = np.stack([rng.choice(3, size=N, p=p) for p in levels], axis=1)
    for parity, seed in ((0, 21), (1, 22), (0, 23), (1, 24)):
        where = _core.exchange_sweep_states(I_states[states], np.array([0.0, 1.0, 0.5]), parity, seed)
        states = np.take_along_axis(states, where, axis=1)
    counts = np.zeros((3, 3, 3))
    np.add.at(counts, tuple(states.T), 1)
    assert chi2_statistic(counts, N * joint)[0] > chi2_critical(df, 1e-3)


# -- toy targets -------------------------------------------------------------------------

def test_one_independent_level_draws_a_fresh_point_every_step():
    grid = connected_grid()
    toy = _core.ToyMetropolis(grid, seed=1, eps=np.array([INF]), chains=64)
    assert toy.bootstrap()
    toy.run(100)
    s = toy.stats()
    assert s["bootstrap_samples"] == 0                 # no b to estimate
    assert s["acceptance"] == [1.0]
    assert s["large_steps"] == s["proposals"] == [6400]
    assert s["b_samples"] == 6400                      # every step is a uniform sample of I
    est = column_integrals(toy)
    # A plain Monte Carlo mean of independent points: its spread is the known variance.
    truth = grid.mean()
    sigma = math.sqrt(((grid - truth) ** 2).mean() / 6400)
    assert abs(est.sum() - truth) < 4.5 * sigma


@pytest.mark.parametrize("eps", [[INF], [0.0, INF], [0.0, 1.0, 4.0, INF], [0.0, 1e-30, INF]],
                         ids=["alone", "K2", "K4", "eps1e-30"])
@pytest.mark.parametrize("grid_name", ["connected", "gappy"])
def test_ladders_with_the_independent_level_are_unbiased(eps, grid_name):
    grid = connected_grid() if grid_name == "connected" else gappy_grid()
    K = len(eps)
    truth_total, truth_bright = grid.mean(), grid[:, 6:].sum() / grid.size
    totals, brights, per_level = [], [], []
    for seed in range(10):
        toy = _core.ToyMetropolis(grid, seed=seed, chains=64 * K, s2=0.1, eps=np.array(eps),
                                  level_images=True, extra_dims=2)
        assert toy.bootstrap()
        toy.run(300)
        est = column_integrals(toy)
        assert np.isfinite(est).all() and (est >= 0).all()
        totals.append(est.sum())
        brights.append(est[6:].sum())
        levels = np.asarray(toy.film_levels)[:, 0, :, 0] / toy.steps_per_level
        per_level.append(levels.sum(axis=1))
        s = toy.stats()
        assert s["acceptance"][-1] == 1.0 and s["independent_level"]
        if K > 1:
            assert s["tempered_restarts"] == s["swap_accepts"][-1] > 0
    for values, truth in ((totals, truth_total), (brights, truth_bright)):
        mean, err = mean_and_error(values)
        assert abs(mean - truth) < 5 * err + 1e-9, (mean, err, truth)
    per_level = np.array(per_level)
    for k in range(K):  # every level alone is unbiased, the independent one included
        mean, err = mean_and_error(per_level[:, k])
        assert abs(mean - truth_total) < 5 * err + 1e-9, (k, mean, err, truth_total)


def test_only_the_top_level_may_be_independent():
    with pytest.raises(ValueError, match="last"):
        _core.ToyMetropolis(connected_grid(), eps=np.array([0.0, INF, INF]))
    from tempera.mlt import eps_ladder
    with pytest.raises(SceneError, match="last"):
        eps_ladder(3, 4.0, (INF, 2.0))
    assert list(eps_ladder(3, 4.0, (1.0, INF))) == [0.0, 1.0, INF]
    assert list(eps_ladder(1, 4.0, (INF,))) == [INF]


# -- the renderer ------------------------------------------------------------------------

def test_the_independent_level_alone_is_the_path_tracer(plane, plane_reference):
    # Same estimator: the mean within its noise, the same number of paths (no bootstrap).
    # Both with the one-pixel filter: the splatting path tracer's control variate makes a
    # flat image nearly exact, so its noise is no yardstick for an independent sweep.
    pixels = 16 * 16
    runs = []
    for seed in SEEDS:
        img, s, _ = render(plane, algorithm="remlt", levels=1, eps=(INF,), seed=seed, spp=64,
                           pixel_filter="importance")
        assert s["bootstrap_samples"] == 0 and s["acceptance"] == [1.0]
        assert s["samples"] == 64 * pixels
        runs.append(img)
    pt = Renderer(plane, RenderSettings(spp=64, threads=1, seed=0, pixel_filter="importance"))
    assert pt.run().samples == 64 * pixels
    assert_matches(runs, *plane_reference)
    # Its noise is the path tracer's too: the independent level sweeps the film (a rotated
    # sweep, so every pixel gets its 64 paths here). With pixels drawn at random instead,
    # this ratio was 150: the lit plane's per-pixel noise is mostly the path count's.
    pt_runs = [Renderer(plane, RenderSettings(spp=64, threads=1, seed=s, pixel_filter="importance"))
               .run().image[..., :3] for s in SEEDS]
    ratio = np.var(runs, axis=0, ddof=1).mean() / np.var(pt_runs, axis=0, ddof=1).mean()
    assert 0.6 < ratio < 1.6, ratio
    # With the splatting film (the default) both are unbiased and the sweep still covers it.
    assert_matches([render(plane, algorithm="remlt", levels=1, eps=(INF,), seed=seed, spp=64)[0]
                    for seed in SEEDS], *plane_reference)


def test_remlt_with_an_independent_top_matches_the_path_tracer(plane, plane_reference):
    runs = []
    for seed in range(6):
        img, s, _ = render(plane, algorithm="remlt", levels=4, eps=(1.0, 4.0, INF), seed=seed, spp=128)
        assert np.isfinite(img).all()
        assert s["eps_over_b"][-1] == INF and s["tempered_restarts"] > 0
        runs.append(img)
    assert_matches(runs, *plane_reference, z_mean_sq=3.0)


def test_level_images_with_the_independent_level_are_finite(plane):
    img, s, r = render(plane, algorithm="remlt", levels=3, eps=(1.0, INF), seed=2, level_images=True)
    levels = r.level_images()
    assert np.isfinite(levels).all()
    for k in range(3):
        assert levels[k].mean() == pytest.approx(img.mean(), rel=0.2)


# -- the independent level's share of the paths ------------------------------------------

@pytest.mark.parametrize("grid_name", ["connected", "gappy"])
def test_extra_independent_points_keep_every_estimate_unbiased(grid_name):
    grid = connected_grid() if grid_name == "connected" else gappy_grid()
    truth = grid.mean()
    totals, per_level = [], []
    for seed in range(10):
        toy = _core.ToyMetropolis(grid, seed=seed, chains=64 * 3, s2=0.1, eps=np.array([0.0, 1.0, INF]),
                                  extra_independent=5, level_images=True)
        assert toy.bootstrap()
        toy.run(200)
        s = toy.stats()
        assert s["extra_independent_samples"] == 5 * 64 * 200
        totals.append(column_integrals(toy).sum())
        per_level.append((np.asarray(toy.film_levels)[:, 0, :, 0] / toy.steps_per_level).sum(axis=1))
    mean, err = mean_and_error(totals)
    assert abs(mean - truth) < 5 * err, (mean, err, truth)
    for k, values in enumerate(np.array(per_level).T):  # the top level's image too (n = 6)
        mean, err = mean_and_error(values)
        assert abs(mean - truth) < 5 * err, (k, mean, err, truth)


def test_extra_points_need_an_independent_top():
    with pytest.raises(ValueError, match="independent top"):
        _core.ToyMetropolis(connected_grid(), eps=np.array([0.0, 1.0]), extra_independent=2)
    with pytest.raises(SceneError, match="independent"):
        Renderer(S.lit_plane(size=8), RenderSettings(algorithm="remlt", spp=4, independent_share=0.5,
                                                     independent_level=False))


def test_an_independent_share_renders_the_path_tracers_image(plane, plane_reference):
    runs = []
    for seed in range(6):
        img, s, _ = render(plane, algorithm="remlt", levels=4, independent_level=True,
                           independent_share=0.75, auto_split=False, seed=seed, spp=128)
        assert s["spp"] == pytest.approx(128, rel=0.05)  # the extra paths count in the budget
        runs.append(img)
    assert_matches(runs, *plane_reference, z_mean_sq=3.0)


# -- extremes ----------------------------------------------------------------------------

@pytest.mark.parametrize("settings", [
    dict(levels=32, eps_ratio=2.0, independent_level=True, adapt_rounds=3, chains=32 * 8),
    dict(levels=4, independent_level=True, large_step_prob=0.0, adapt_rounds=2, target_acceptance=0.4),
    dict(levels=4, independent_level=True, large_step_prob=1.0, independent_share=0.9, auto_split=False),
    dict(levels=2, eps=(INF,), exchange_interval=0),
    dict(levels=1, independent_level=True),
], ids=["K32-adapt", "large0-steps", "large1-share", "no-exchange", "alone"])
def test_the_new_settings_at_their_extremes_are_finite_and_unbiased(settings, plane, plane_reference):
    runs = []
    for seed in range(6):
        spp = 512 if settings.get("adapt_rounds") else 128  # room for the pilot
        img, s, _ = render(plane, algorithm="remlt", seed=seed, spp=spp, **settings)
        assert np.isfinite(img).all() and (img >= 0).all()
        assert all(0.0 <= a <= 1.0 for a in s["acceptance"] + s["swap_acceptance"])
        assert math.isfinite(s["b"]) and s["b_interval95"][0] <= s["b"] <= s["b_interval95"][1]
        runs.append(img)
    assert_matches(runs, *plane_reference, z_mean_sq=3.0)


@pytest.mark.parametrize("settings", [dict(levels=1, independent_level=True),
                                      dict(levels=4, independent_level=True, independent_share=0.5, auto_split=False,
                                           adapt_rounds=3, spp=2048)], ids=["alone", "share-adapt"])
def test_a_black_scene_stays_black_and_finite(settings):
    img, s, r = render(S.black(), algorithm="remlt", **settings)
    assert (img == 0).all() and np.isfinite(img).all()
    assert r.progress() == 1.0


def test_settings_that_would_exhaust_memory_are_refused_by_name():
    # The bootstrap no longer grows with the budget; what still could is bounded up front.
    with pytest.raises(SceneError, match="chains"):
        Renderer(S.lit_plane(size=8), RenderSettings(algorithm="remlt", spp=4, chains=100_000_000))
    with pytest.raises(SceneError, match="max bounces"):
        Renderer(S.lit_plane(size=8), RenderSettings(algorithm="remlt", spp=4, threads=1,
                                                     max_bounces=100_000))
    # A budget of 10^6 spp allocates no more than 1 spp does (the old bootstrap: 24 bytes
    # per tenth of a sample, 600 MB here).
    def rss_mb():
        with open("/proc/self/status") as f:
            return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:")) / 1024

    before = rss_mb()
    r = Renderer(S.lit_plane(size=16), RenderSettings(algorithm="remlt", spp=1_000_000, threads=1,
                                                      chains=256))
    assert rss_mb() - before < 50
    assert r.workers[0].stats()["bootstrap_done"] == 0
