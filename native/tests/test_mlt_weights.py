"""The weighted balance heuristic (metropolis_weight): the mixture counts each Metropolis
sample as beta independent ones, and a level-k sample adds beta_k f / sum_j beta_j n_j p_j.
For any fixed beta > 0 the weights beta_k n_k p_k / sum_j beta_j n_j p_j are a partition of
unity at every point, so the combined estimate stays unbiased; only its variance changes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from mlt_stats import mean_and_error
from test_mlt_render import assert_matches, plane, plane_reference, render  # noqa: F401 (fixtures)
from test_mlt_toy import column_integrals, connected_grid, gappy_grid
from tempera import _core
from tempera.renderer import Renderer, RenderSettings
from tempera.scene_data import SceneError

INF = math.inf


def toy_totals(grid, weight, seeds=10, steps=300, **config):
    totals, brights = [], []
    for seed in range(seeds):
        toy = _core.ToyMetropolis(grid, seed=seed, chains=256, s2=0.1, extra_dims=2,
                                  eps=np.array([0.0, 1.0, 4.0, INF]), metropolis_weight=weight,
                                  **config)
        assert toy.bootstrap()
        toy.run(steps)
        est = column_integrals(toy)
        assert np.isfinite(est).all() and (est >= 0).all()
        totals.append(est.sum())
        brights.append(est[6:].sum())
    return np.array(totals), np.array(brights)


@pytest.mark.parametrize("weight", [0.02, 0.25, 8.0])
@pytest.mark.parametrize("grid_name", ["connected", "gappy"])
def test_any_metropolis_weight_keeps_the_toy_unbiased(weight, grid_name):
    # The weights are far from 1 both ways, so a factor beta missing from either the
    # splat or the mixture would move the estimate by tens of per cent: with beta = 0.02
    # and beta missing from the splat, a Metropolis sample would count ~30x too much.
    grid = connected_grid() if grid_name == "connected" else gappy_grid()
    totals, brights = toy_totals(grid, weight)
    for values, truth in ((totals, grid.mean()), (brights, grid[:, 6:].sum() / grid.size)):
        mean, err = mean_and_error(values)
        assert abs(mean - truth) < 5 * err + 1e-9, (weight, mean, err, truth)


def test_a_vanishing_weight_leaves_the_independent_level_alone():
    # beta -> 0: every weight goes to the independent level, whose own estimate is the
    # path tracer's; the combined film must then equal that level's own image (a beta
    # missing from the splat would leave the Metropolis samples' share in it).
    grid = gappy_grid()
    toy = _core.ToyMetropolis(grid, seed=2, chains=256, s2=0.1, eps=np.array([0.0, 1.0, 4.0, INF]),
                              metropolis_weight=1e-9, level_images=True)
    assert toy.bootstrap()
    toy.run(100)
    top = np.asarray(toy.film_levels)[-1, 0, :, 0] / toy.steps_per_level
    np.testing.assert_allclose(column_integrals(toy), top, rtol=1e-6, atol=1e-12)
    plain = _core.ToyMetropolis(grid, seed=2, chains=256, s2=0.1, eps=np.array([0.0, 1.0, 4.0, INF]),
                                level_images=True)
    plain.bootstrap()
    plain.run(100)
    assert not np.allclose(column_integrals(plain), top, rtol=1e-3)  # beta = 1 mixes the levels


def test_with_extra_independent_points_the_weight_stays_unbiased():
    grid = gappy_grid()
    totals, _ = toy_totals(grid, 0.2, extra_independent=3)
    mean, err = mean_and_error(totals)
    assert abs(mean - grid.mean()) < 5 * err, (mean, err, grid.mean())


def test_one_level_ignores_the_weight():
    # PSSMLT (one level): beta cancels between the splat and the mixture, bit for bit.
    def run(weight):
        toy = _core.ToyMetropolis(connected_grid(), seed=4, chains=64, eps=np.zeros(1),
                                  metropolis_weight=weight)
        toy.bootstrap()
        toy.run(50)
        return np.array(toy.film_combined)
    np.testing.assert_allclose(run(1.0), run(0.3), rtol=1e-12)


def test_the_weight_is_checked():
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="weight"):
            _core.ToyMetropolis(connected_grid(), eps=np.array([0.0, INF]), metropolis_weight=bad)
        with pytest.raises(SceneError, match="Metropolis weight"):
            from tempera.scene_data import SceneData  # noqa: F401
            import mlt_scenes as S
            Renderer(S.lit_plane(size=8), RenderSettings(algorithm="remlt", spp=4, metropolis_weight=bad))


def test_a_weighted_render_matches_the_path_tracer(plane, plane_reference):
    runs = []
    for seed in range(6):
        img, s, _ = render(plane, algorithm="remlt", levels=4, independent_level=True,
                           metropolis_weight=0.1, independent_share=0.5, seed=seed, spp=128)
        assert np.isfinite(img).all() and (img >= 0).all()
        runs.append(img)
    assert_matches(runs, *plane_reference, z_mean_sq=3.0)


# -- the automatic split (budget_split.h) ------------------------------------------------

def test_the_split_rule_favours_the_path_tracer_where_its_paths_are_even():
    # 64 tiles of even light (I uniform in [0.5, 1.5]: cv2 = 1/12 / 1 = 0.083): the path
    # tracer's paths beat chains worth phi = 0.3 of theirs, so the rule goes to its most.
    n = np.full(64, 1000.0)
    m = np.full(64, 1.0)
    q = m * m * (1 + 1 / 12)
    share, extra = _core.budget_split(m * n, q * n, n, 0.3, 1.0, 4, 26)
    assert share == pytest.approx(0.9) and extra == 26
    # Rare bright paths (one in 200 carries the tile: cv2 ~ 200) and well-mixing chains:
    # the equal split, no extra points.
    q_rare = m * m * 200.0
    share, extra = _core.budget_split(m * n, q_rare * n, n, 0.5, 1.0, 4, 26)
    assert share == pytest.approx(0.25) and extra == 0
    # Both kinds of tile: in between.
    half = np.where(np.arange(64) < 60, q, q_rare)  # 60 even tiles, 4 with rare paths
    share, extra = _core.budget_split(m * n, half * n, n, 0.3, 1.0, 4, 26)
    assert 0.25 < share < 0.9 and 0 < extra < 26
    # Near-black tiles (a thousandth of the mean, cv2 = 2000: neither method finds their
    # light) weigh as little as they count in a relative error with a floor at the mean:
    # beside tiles of rare bright paths they leave the split at the chains'.
    m2 = np.where(np.arange(64) < 60, 1.0, 0.001)
    q2 = m2 * m2 * np.where(np.arange(64) < 60, 200.0, 2000.0)
    b2 = float(m2.mean())
    assert _core.budget_split(m2 * n, q2 * n, n, 0.3, b2, 4, 26) == (0.25, 0)
    # Black or unseen tiles weigh nothing; none at all: the equal split.
    assert _core.budget_split(np.zeros(4), np.zeros(4), np.full(4, 100.0), 0.3, 1.0, 4, 26) == (0.25, 0)
    assert _core.budget_split(m[:4], q[:4], np.full(4, 2.0), 0.3, 1.0, 4, 26) == (0.25, 0)


@pytest.mark.parametrize("grid_name", ["connected", "gappy"])
def test_the_automatic_split_keeps_the_toy_unbiased(grid_name):
    grid = connected_grid() if grid_name == "connected" else gappy_grid()
    totals, shares = [], []
    for seed in range(10):
        toy = _core.ToyMetropolis(grid, seed=seed, chains=256, s2=0.1, extra_dims=2,
                                  eps=np.array([0.0, 1.0, 4.0, INF]), extra_independent=26,
                                  auto_split=True, split_generation=16, level_images=True)
        assert toy.bootstrap()
        toy.run(300)
        est = column_integrals(toy)
        assert np.isfinite(est).all() and (est >= 0).all()
        totals.append(est.sum())
        s = toy.stats()
        assert 0.25 <= s["independent_share"] <= 0.9
        assert s["extra_independent_samples"] > 0 or s["independent_share"] == 0.25
        assert all(0.02 <= w <= 1.0 for w in s["mis_weights"][:3]) and s["mis_weights"][3] == 1.0
        shares.append(s["independent_share"])
    mean, err = mean_and_error(totals)
    assert abs(mean - grid.mean()) < 5 * err, (mean, err, grid.mean(), shares)


def test_the_automatic_split_needs_an_independent_top():
    with pytest.raises(ValueError, match="independent top"):
        _core.ToyMetropolis(connected_grid(), eps=np.array([0.0, 1.0]), auto_split=True)


def test_an_automatic_split_render_matches_the_path_tracer_within_its_budget(plane, plane_reference):
    runs = []
    for seed in range(6):
        img, s, _ = render(plane, algorithm="remlt", levels=4, independent_level=True,
                           auto_split=True, seed=seed, spp=128)
        assert np.isfinite(img).all() and (img >= 0).all()
        # The budget holds after the split, to within one generation of the new size.
        generation = (4096 + 26 * 1024) / (img.shape[0] * img.shape[1])
        assert 128 * 0.95 <= s["spp"] <= 128 + generation
        assert s["independent_share"] is not None
        runs.append(img)
    assert_matches(runs, *plane_reference, z_mean_sq=3.0)


def test_an_explicit_share_or_weight_fixes_the_split(plane):
    # The automatic split is the default, and a setting the user gave is not ignored.
    _, auto, _ = render(plane, algorithm="remlt", seed=0, spp=64, chains=256)  # > 32 generations
    assert auto["independent_share"] is not None
    _, fixed, _ = render(plane, algorithm="remlt", seed=0, spp=32, independent_share=0.5)
    assert fixed["independent_share"] is None and fixed["extra_independent_samples"] > 0
    _, weighted, _ = render(plane, algorithm="remlt", seed=0, spp=32, metropolis_weight=0.3)
    assert weighted["independent_share"] is None
    assert weighted["mis_weights"] == pytest.approx([0.3, 0.3, 0.3, 1.0])
