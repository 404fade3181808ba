"""The Metropolis chain code on toy targets with known integrals (no scene, no wavefront).

_core.ToyMetropolis drives the same ChainPopulation as the renderer, on a piecewise-constant
density over [0,1]^d; its film has one pixel per grid column, so film / steps estimates
each column's integral.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from mlt_stats import chi2_critical, chi2_statistic, mean_and_error
from tempera import _core

SEEDS = range(8)


def geometric(levels, ratio=4.0):
    return np.array([0.0] + [ratio ** (k - 1) for k in range(1, levels)])


def column_integrals(toy) -> np.ndarray:
    """Each grid column's integral, from the combined film (grey, so channel 0). A pixel's
    value is film * pixels / steps, and a column's integral is that over the pixel count."""
    return toy.film_combined[0, :, 0] / toy.steps_per_level


# Two modes separated by gaps of zero density wider than the largest small step (s2 = 0.1),
# both ways round the torus: A = [0.15, 0.35) at 0.5, B = [0.6, 0.9) at 1.
TWO_MODES = np.zeros((1, 20))
TWO_MODES[0, 3:7] = 0.5
TWO_MODES[0, 12:18] = 1.0
B_COLUMNS = slice(12, 18)
B_MASS = 0.3
START_IN_A = np.array([0.2], np.float32)


def two_modes_run(levels, seed, burn_in=3000, steps=3000, large_step_prob=0.0):
    toy = _core.ToyMetropolis(TWO_MODES, seed=seed, eps=geometric(levels), s2=0.1,
                              large_step_prob=large_step_prob, chains=64 * levels)
    toy.start_at(START_IN_A, b=TWO_MODES.mean())
    toy.run(burn_in)
    toy.clear_estimates()
    toy.run(steps)
    return column_integrals(toy)[B_COLUMNS].sum(), toy.stats()


def test_pssmlt_without_large_steps_misses_a_mode():
    # Every chain starts in mode A; small steps cannot cross the zero gap, so mode B,
    # which holds 3/4 of the integral, is never visited.
    estimates = [two_modes_run(1, seed)[0] for seed in SEEDS]
    assert all(e == 0.0 for e in estimates)
    assert abs(np.mean(estimates) - B_MASS) == B_MASS  # wrong by all of B's mass


def test_pssmlt_with_large_steps_finds_both_modes():
    mean, err = mean_and_error([two_modes_run(1, seed, large_step_prob=0.3)[0] for seed in SEEDS])
    assert abs(mean - B_MASS) < 4 * err + 1e-3 * B_MASS


@pytest.mark.parametrize("levels", [2, 4])
def test_remlt_recovers_the_mode_pssmlt_misses(levels):
    # Same start, same small steps, no large steps: the relaxed levels cross the gaps and
    # exchanges carry their states down to level 0.
    runs = [two_modes_run(levels, seed) for seed in SEEDS]
    mean, err = mean_and_error([r[0] for r in runs])
    assert err > 0
    assert abs(mean - B_MASS) < 4 * err, (mean, err)
    swaps = runs[0][1]["swap_accepts"]
    assert len(swaps) == levels - 1 and min(swaps) > 0


def test_remlt_recovers_a_2d_mode():
    # Two boxes in the unit square, separated by zero-density bands in both coordinates.
    grid = np.zeros((10, 10))
    grid[1:3, 1:3] = 2.0     # mass 0.08
    grid[6:9, 5:9] = 1.0     # mass 0.12
    truth = grid[:, 5:9].sum() / 100

    def run(levels, seed):
        toy = _core.ToyMetropolis(grid, seed=seed, eps=geometric(levels), s2=0.1,
                                  large_step_prob=0.0, chains=64 * levels)
        toy.start_at(np.array([0.2, 0.2], np.float32), b=grid.mean())
        toy.run(3000)
        toy.clear_estimates()
        toy.run(3000)
        return column_integrals(toy)[5:9].sum()

    assert all(run(1, s) == 0.0 for s in range(2))
    mean, err = mean_and_error([run(4, s) for s in SEEDS])
    assert abs(mean - truth) < 4 * err, (mean, err, truth)


# -- the exchange move ------------------------------------------------------------------

def product_distribution(I_states, eps):
    """Each level's exact target over the discrete states, and their product."""
    levels = [(I_states + e) / (I_states + e).sum() for e in eps]
    joint = levels[0]
    for p in levels[1:]:
        joint = np.multiply.outer(joint, p)
    return levels, joint


def test_exchange_preserves_the_product_distribution():
    I_states = np.array([0.0, 1.0, 4.0])
    eps = np.array([0.0, 1.0, 10.0])
    levels, joint = product_distribution(I_states, eps)
    rng = np.random.default_rng(7)
    N = 200_000
    states = np.stack([rng.choice(3, size=N, p=p) for p in levels], axis=1)  # exact draws
    for parity, seed in ((0, 11), (1, 12), (0, 13), (1, 14)):  # even, odd, even, odd sweeps
        where = _core.exchange_sweep_states(I_states[states], eps, parity, seed)
        assert where.shape == states.shape
        moved = (where != np.arange(3)).any(axis=1).mean()
        assert 0.05 < moved < 0.95  # swaps happen, and not always
        states = np.take_along_axis(states, where, axis=1)
    counts = np.zeros((3, 3, 3))
    np.add.at(counts, tuple(states.T), 1)
    stat, df = chi2_statistic(counts, N * joint)
    assert stat < chi2_critical(df, 1e-3), (stat, df)


def test_the_chi_square_check_detects_a_wrong_exchange():
    # The same test would catch an exchange that always swaps: level 0 then receives
    # states of zero density there.
    I_states = np.array([0.0, 1.0, 4.0])
    eps = np.array([0.0, 1.0, 10.0])
    levels, joint = product_distribution(I_states, eps)
    rng = np.random.default_rng(3)
    N = 200_000
    states = np.stack([rng.choice(3, size=N, p=p) for p in levels], axis=1)
    states[:, [0, 1]] = states[:, [1, 0]]
    counts = np.zeros((3, 3, 3))
    np.add.at(counts, tuple(states.T), 1)
    stat, df = chi2_statistic(counts, N * joint)
    assert stat > chi2_critical(df, 1e-3)


def test_exchange_ratio_is_finite_at_extreme_eps():
    # eps from 1e-30 to 1e30 (times b ~ 1) and I up to float32's maximum: only states of
    # zero density at both levels could give NaN, and those are rejected.
    I = np.array([[0.0, 3.4e38], [1e-30, 1e-30], [3.4e38, 0.0], [5.0, 5.0]])
    for eps in ([0.0, 1e-30], [0.0, 1e30], [1e-30, 1e30]):
        where = _core.exchange_sweep_states(I, np.array(eps), 0, 1)
        assert ((where == 0) | (where == 1)).all()
        assert (np.sort(where, axis=1) == [0, 1]).all()


# -- the balance heuristic and Kelemen's weighting ---------------------------------------

def test_kelemen_large_step_weighting_is_the_mixture_special_case():
    # Kelemen weights a sample by f / (N (I/b + p_large)): the balance heuristic over two
    # strategies, the chain (N samples of I/b) and the large steps (p_large N uniform
    # samples). A level with eps -> infinity is exactly uniform, p = (I + eps)/(b + eps) -> 1.
    rng = np.random.default_rng(0)
    I = np.concatenate([[0.0], rng.exponential(2.0, 1000), [1e-30, 3.4e38]])
    b, N = 0.37, 4096.0
    for p_large in (0.0, 0.3, 1.0):
        mixture = _core.level_mixture_density(I, b, np.array([0.0, 1e30 * b]), np.array([N, p_large * N]))
        kelemen = N * (I / b + p_large)
        np.testing.assert_allclose(mixture, kelemen, rtol=1e-12)


def test_mixture_density_with_equal_counts_sums_the_level_densities():
    rng = np.random.default_rng(1)
    I = rng.exponential(1.0, 100)
    b = 2.5
    eps = b * geometric(5, ratio=3.0)
    got = _core.level_mixture_density(I, b, eps, np.ones(5))
    want = sum((I + e) / (b + e) for e in eps)
    np.testing.assert_allclose(got, want, rtol=1e-13)


# -- unbiasedness and extremes on a connected target ------------------------------------

# Strictly positive with a bright corner: every chain is ergodic with small steps alone.
def connected_grid():
    g = np.full((6, 8), 0.2)
    g[4:, 6:] = 5.0
    g[0, 0] = 2.0
    return g


# Zero cells, where the extra coordinates are not read: relaxed levels wander through them,
# so coordinates come back owing many small steps (and, past 16, the Gaussian stand-in).
def gappy_grid():
    g = connected_grid()
    g[:, 2:5] = 0.0
    return g


@pytest.mark.parametrize("config", [
    dict(eps=np.zeros(1)),                                    # PSSMLT
    dict(eps=geometric(4)),                                   # REMLT defaults
    dict(eps=geometric(4), combine="level0"),
    dict(eps=geometric(32, ratio=2.0), chains=32 * 16),       # K = 32
    dict(eps=np.array([0.0, 1e-30])),                         # eps = 1e-30 b
    dict(eps=np.array([0.0, 1e30])),                          # eps = 1e30 b
    dict(eps=geometric(4), large_step_prob=0.0),
    dict(eps=geometric(4), large_step_prob=1.0),
    dict(eps=np.zeros(1), large_step_prob=1.0),
    dict(eps=geometric(2), extra_dims=3),                     # lazily read extra coordinates
    dict(eps=geometric(4), exchange_interval=0),              # no exchanges: levels apart
    dict(eps=geometric(4, ratio=16.0), extra_dims=3, grid="gappy"),
], ids=["pssmlt", "remlt", "level0", "K32", "eps1e-30", "eps1e30", "large0", "large1",
        "pssmlt-large1", "extra-dims", "no-exchange", "owed-steps"])
def test_toy_estimates_are_unbiased(config):
    config = dict(config)
    grid = gappy_grid() if config.pop("grid", None) == "gappy" else connected_grid()
    truth_total = grid.mean()
    truth_bright = grid[:, 6:].sum() / grid.size
    chains = config.pop("chains", 256)
    totals, brights = [], []
    for seed in range(10):
        toy = _core.ToyMetropolis(grid, seed=seed, chains=chains, s2=0.1, **config)
        assert toy.bootstrap()
        toy.run(400)
        est = column_integrals(toy)
        assert np.isfinite(est).all() and (est >= 0).all()
        totals.append(est.sum())
        brights.append(est[6:].sum())
        stats = toy.stats()
        assert all(0.0 <= a <= 1.0 for a in stats["acceptance"])
        assert stats["b"] > 0 and math.isfinite(stats["b_stderr"])
    for values, truth in ((totals, truth_total), (brights, truth_bright)):
        mean, err = mean_and_error(values)
        assert abs(mean - truth) < 5 * err + 1e-9 * truth, (mean, err, truth)


def test_bootstrap_sizes_b_and_its_error():
    grid = connected_grid()
    toy = _core.ToyMetropolis(grid, seed=3, eps=np.zeros(1), chains=128, bootstrap=100)
    assert toy.bootstrap()
    s = toy.stats()
    assert s["bootstrap_samples"] == 10 * 128   # raised to 10 x chains
    # b is a plain Monte Carlo mean: within a few of its own standard errors of the truth.
    assert abs(s["b"] - grid.mean()) < 4 * s["b_stderr"]


def test_all_zero_target_is_a_black_result_with_a_message():
    toy = _core.ToyMetropolis(np.zeros((1, 4)), seed=0, eps=geometric(3), chains=30)
    assert not toy.bootstrap()
    toy.run(10)  # does nothing
    assert (toy.film_combined == 0).all()
    s = toy.stats()
    assert s["b"] == 0.0 and "black" in s["message"]
    assert s["mutations"] == 0


def test_same_seed_same_result_different_seed_different_result():
    grid = connected_grid()

    def run(seed):
        toy = _core.ToyMetropolis(grid, seed=seed, eps=geometric(3), chains=96)
        toy.bootstrap()
        toy.run(50)
        return np.array(toy.film_combined)

    assert np.array_equal(run(5), run(5))
    assert not np.array_equal(run(5), run(6))


def test_k1_remlt_is_pssmlt():
    # A one-level ladder is PSSMLT whatever the REMLT settings say.
    grid = connected_grid()
    films = []
    for interval, combine in ((1, "mis"), (0, "level0"), (7, "mis")):
        toy = _core.ToyMetropolis(grid, seed=2, eps=np.zeros(1), chains=64,
                                  exchange_interval=interval, combine=combine)
        toy.bootstrap()
        toy.run(100)
        films.append(np.array(toy.film_combined))
    assert all(np.array_equal(films[0], f) for f in films[1:])


def test_settings_are_checked():
    g = connected_grid()
    with pytest.raises(ValueError):
        _core.ToyMetropolis(g, eps=np.array([0.0, -1.0]))
    with pytest.raises(ValueError):
        _core.ToyMetropolis(g, eps=np.array([0.0, np.nan]))
    with pytest.raises(ValueError):
        _core.ToyMetropolis(g, eps=np.zeros(1), large_step_prob=1.5)
    with pytest.raises(ValueError):
        _core.ToyMetropolis(g, eps=np.zeros(1), s1=0.1, s2=0.01)
    with pytest.raises(ValueError):
        _core.ToyMetropolis(g, eps=np.zeros(1), combine="max")
    with pytest.raises(ValueError):
        _core.ToyMetropolis(np.full((2, 2), -1.0), eps=np.zeros(1))
