"""b's error, honestly: the interval the statistics report for b = integral of I covers the
truth at its nominal rate on a heavy-tailed toy, over many seeds."""
from __future__ import annotations

import numpy as np

from tempera import _core, mlt

COLS = 4096


def heavy_tailed_grid(gamma=0.6):
    """Cell averages of u^-gamma over [0, 1): the integral is 1/(1 - gamma) exactly, the
    brightest cell is about 300 x the mean and holds 2.5% of the integral in 1/4096 of the
    volume, like a caustic's rare bright paths."""
    edges = np.arange(COLS + 1) / COLS
    return (np.diff(edges ** (1 - gamma) / (1 - gamma)) * COLS)[None, :]


def intervals(grid, seeds, bootstrap):
    out = []
    for seed in seeds:
        toy = _core.ToyMetropolis(grid, seed=seed, eps=np.zeros(1), chains=64, bootstrap=bootstrap)
        assert toy.bootstrap()
        s = toy.stats()
        b, se, n = mlt.pooled_b([s])
        assert n == bootstrap and se > 0
        out.append((b, se, *mlt.b_interval([s])))
    return np.array(out)


def test_b_interval_covers_the_truth_on_a_heavy_tailed_toy():
    grid = heavy_tailed_grid()
    truth = grid.mean()  # float32 cells: the toy evaluates the grid in single precision
    r = intervals(grid.astype(np.float32).astype(np.float64), range(400), bootstrap=10240)
    b, se, lo, hi = r.T
    covered = ((lo <= truth) & (truth <= hi)).mean()
    # 400 runs: a true 95% rate gives 0.95 +- 0.011; 0.90 is 4.5 standard deviations below.
    assert covered >= 0.90, covered
    # The interval leans upwards (the truth is more often above b than below): its upper
    # side is the longer one.
    assert ((hi - b) > (b - lo)).mean() > 0.95
    # Negative control: an interval of +-1 standard error, too narrow by a factor of two,
    # fails the same criterion.
    assert (np.abs(b - truth) < se).mean() < 0.8
    # The batch-means error agrees with the spread of b over the seeds.
    assert 0.8 < np.median(se) / b.std() < 1.2


def test_batch_means_error_matches_the_independent_formula_on_a_smooth_target():
    grid = np.linspace(0.5, 1.5, 64)[None, :]
    r = intervals(grid, range(20), bootstrap=8192)
    b, se, lo, hi = r.T
    iid = np.sqrt(((grid - grid.mean()) ** 2).mean() / 8192)
    assert 0.6 < np.median(se) / iid < 1.4
    # Without skew the interval is symmetric: about t(15) * se on each side.
    np.testing.assert_allclose((hi - lo) / (2 * se), mlt.student_t_quantile(0.975, 15), rtol=0.05)
