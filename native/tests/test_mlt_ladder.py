"""The self-tuning ladder: a pilot measures each gap's swap rejection (mean acceptance
probabilities) and moves the levels to equal rejection, on a toy whose rejections and
barrier are known in closed form."""
from __future__ import annotations

import math

import numpy as np
import pytest

from mlt_stats import mean_and_error
from test_mlt_toy import column_integrals
from tempera import _core

INF = math.inf
COLS, BRIGHT = 20, 7
P = 1.0 / COLS  # the bright cell's volume


def two_valued_grid():
    g = np.zeros((1, COLS))
    g[0, BRIGHT] = 1.0
    return g


def level_probabilities(w):
    """Level w's normalised density on the dark and bright states, and their masses:
    q = w I/b + (1 - w), b = P."""
    q_bright, q_dark = w / P + 1 - w, 1 - w
    return np.array([q_dark, q_bright]), np.array([(1 - P) * (1 - w), P * q_bright])


def exact_rejection(w, w2):
    """1 - E[min(1, swap ratio)] with the two levels' states drawn from their targets."""
    q1, m1 = level_probabilities(w)
    q2, m2 = level_probabilities(w2)
    r = 0.0
    for x in range(2):          # the state at level w
        for y in range(2):      # the state at level w2
            num, den = q1[y] * q2[x], q1[x] * q2[y]
            a = 1.0 if den == 0 and num > 0 else (0.0 if den == 0 else min(1.0, num / den))
            r += m1[x] * m2[y] * (1 - a)
    return r


def barrier(lo=0.0, n=200_000):
    """Lambda = integral of the local barrier lambda(w) = pi_b pi_d |d/dw log q_b - d/dw log q_d|."""
    w = (np.arange(n) + 0.5) / n * (1 - lo) + lo
    q_b = w / P + 1 - w
    m_b, m_d = P * q_b, (1 - P) * (1 - w)
    lam = m_b * m_d * np.abs((1 / P - 1) / q_b + 1 / (1 - w))
    return float(lam.mean() * (1 - lo))


def w_of(eps):
    return np.where(np.isinf(eps), 0.0, 1.0 / (1.0 + np.asarray(eps, np.float64)))


def run(seed, eps, adapt_rounds, generations=400):
    toy = _core.ToyMetropolis(two_valued_grid(), seed=seed, eps=np.asarray(eps, np.float64),
                              chains=256 * len(eps), s2=0.1, adapt_rounds=adapt_rounds, pilot_round=16)
    assert toy.bootstrap()
    toy.run(generations)
    return toy


def test_equal_rejection_schedule_on_a_toy_with_a_known_barrier():
    K = 8
    start = np.array([0.0] + [4.0 ** (k - 1) for k in range(1, K - 1)] + [INF])
    w0 = w_of(start)
    exact0 = [exact_rejection(w0[i], w0[i + 1]) for i in range(K - 1)]
    # The geometric ladder's gaps reject very differently: the test has something to fix.
    assert max(exact0) / min(exact0) > 3, exact0
    toy = run(1, start, adapt_rounds=5, generations=16 * 31 + 400)
    s = toy.stats()
    assert not s["in_pilot"]
    eps = np.array(s["eps"]) / s["b"]
    w = w_of(eps)
    assert w[0] == 1.0 and w[-1] == 0.0 and (np.diff(w) < 0).all()
    exact = np.array([exact_rejection(w[i], w[i + 1]) for i in range(K - 1)])
    # Every gap now rejects alike, in closed form ...
    assert exact.max() / exact.min() < 1.3, exact
    # ... and as measured after the pilot (mean acceptance probabilities over 400 sweeps).
    measured = 1 - np.array(s["swap_accept_probability_sums"]) / np.array(s["swap_attempts"])
    np.testing.assert_allclose(measured, exact, atol=0.03)
    # The gaps' rejections add up to about the continuous barrier (to first order in the gaps).
    Lam = barrier()
    assert 0.8 * Lam < exact.sum() <= 1.02 * Lam, (exact.sum(), Lam)
    assert s["barrier"] == pytest.approx(measured.sum())
    assert s["recommended_levels"] == max(2, math.ceil(2 * measured.sum()))


def test_the_adapted_ladder_is_unbiased():
    grid = np.full((1, COLS), 0.05)
    grid[0, BRIGHT] = 1.0
    grid[0, 15:18] = 0.0
    truth = grid.mean()
    start = np.array([0.0, 1.0, 4.0, 16.0, INF])
    totals, per_level = [], []
    for seed in range(10):
        toy = _core.ToyMetropolis(grid, seed=seed, eps=start, chains=64 * 5, s2=0.1,
                                  adapt_rounds=3, pilot_round=8, level_images=True)
        assert toy.bootstrap()
        toy.run(8 + 16 + 64 + 300)
        assert toy.steps_per_level == 300 * 64  # the pilot's 88 steps (64 settling) were discarded
        totals.append(column_integrals(toy).sum())
        per_level.append((np.asarray(toy.film_levels)[:, 0, :, 0] / toy.steps_per_level).sum(axis=1))
    mean, err = mean_and_error(totals)
    assert abs(mean - truth) < 5 * err, (mean, err, truth)
    for k, values in enumerate(np.array(per_level).T):
        mean, err = mean_and_error(values)
        assert abs(mean - truth) < 5 * err, (k, mean, err, truth)


def test_the_two_valued_toy_barrier_is_one_minus_the_bright_volume():
    # lambda(w) is constant on this toy: Lambda = 1 - P, in closed form.
    assert barrier() == pytest.approx(1 - P, rel=1e-6)


def test_the_renderer_adapts_within_its_budget(tmp_path):
    import mlt_scenes as S
    from tempera.renderer import Renderer, RenderSettings
    data = S.lit_plane(size=16)
    r = Renderer(data, RenderSettings(algorithm="remlt", levels=5, eps=(1.0, 4.0, 16.0, INF),
                                      adapt_rounds=3, spp=1024, threads=2, chains=320, seed=1))
    snap = r.run()
    s = r.stats()
    assert np.isfinite(snap.image).all()
    assert s["eps_over_b"][1:4] != pytest.approx([1.0, 4.0, 16.0])  # the levels moved
    assert s["eps_over_b"][-1] == INF
    # The pilot's generations count against the sample budget: spp stays what was asked.
    assert s["spp"] == pytest.approx(1024, rel=0.05)
    rej = 1 - np.array([p / a for p, a in zip(
        [sum(w.stats()["swap_accept_probability_sums"][k] for w in r.workers) for k in range(4)],
        s["swap_attempts"])])
    # (Without the pilot the same ladder spreads 0.15 .. 0.02.)
    assert rej.max() - rej.min() < 0.05, rej


def test_step_sizes_move_toward_the_target_acceptance_and_stay_unbiased():
    grid = np.full((4, COLS), 0.3)
    grid[:, BRIGHT] = 4.0
    truth = grid.mean()
    eps = np.array([0.0, 1.0, 4.0, INF])
    plain = _core.ToyMetropolis(grid, seed=0, eps=eps, chains=64 * 4, s2=1 / 64)
    assert plain.bootstrap()
    plain.run(200)
    before = plain.stats()["acceptance"]
    totals = []
    for seed in range(10):
        toy = _core.ToyMetropolis(grid, seed=seed, eps=eps, chains=64 * 4, s2=1 / 64,
                                  adapt_rounds=5, pilot_round=8, target_acceptance=0.5)
        assert toy.bootstrap()
        toy.run(8 * 31 + 300)
        s = toy.stats()
        totals.append(column_integrals(toy).sum())
    # Small steps on a smooth target accept nearly everything; larger ones bring every
    # finite level nearer the target. This target is too smooth to reach it: even the
    # largest steps the torus allows (scale 0.5 / s2 = 32) accept 0.64 at level 0.
    # (The independent level accepts all, by construction, and keeps its scale.)
    assert min(before[:3]) > 0.8, before
    assert s["acceptance"][0] < before[0] - 0.15, (s["acceptance"], before)
    assert all(abs(a - 0.5) < abs(b - 0.5) - 0.05 for a, b in zip(s["acceptance"][:3], before)), \
        (s["acceptance"], before)
    assert all(sc > 1.0 for sc in s["step_scale"][:3]) and s["step_scale"][3] == 1.0
    mean, err = mean_and_error(totals)
    assert abs(mean - truth) < 5 * err, (mean, err, truth)


def test_a_pilot_that_would_eat_the_budget_is_refused():
    import mlt_scenes as S
    from tempera.renderer import Renderer, RenderSettings
    from tempera.scene_data import SceneError
    with pytest.raises(SceneError, match="pilot"):
        Renderer(S.lit_plane(size=16), RenderSettings(algorithm="remlt", adapt_rounds=4, spp=64,
                                                      threads=1, chains=256))


def test_the_pilot_settles_before_the_image_begins():
    # A short pilot moves the middle levels a lot; splatting right after the last move
    # biased levels 1-3 low (-5% with 8 settling steps, measured at 10 standard errors
    # here). With the settling round (64 steps) every level is unbiased at 42 steps.
    from test_mlt_toy import gappy_grid
    grid = gappy_grid()
    truth = grid.mean()
    runs = []
    for seed in range(40):
        toy = _core.ToyMetropolis(grid, seed=seed, chains=256 * 4, s2=1 / 64, extra_dims=2,
                                  eps=np.array([0.0, 1.0, 4.0, 16.0]), adapt_rounds=4,
                                  pilot_round=1, level_images=True)
        assert toy.bootstrap()
        toy.run(1 + 2 + 4 + 64 + 42)
        assert toy.steps_per_level == 42 * 256
        runs.append((np.asarray(toy.film_levels)[:, 0, :, 0] / toy.steps_per_level).sum(axis=1))
    eps = np.array(toy.stats()["eps"]) / toy.stats()["b"]
    assert eps[1] < 0.6 and eps[2] < 2.5  # the pilot did move the levels
    for k, values in enumerate(np.array(runs).T):
        mean, err = mean_and_error(values)
        assert abs(mean - truth) < 4 * err, (k, mean / truth, err / truth)
