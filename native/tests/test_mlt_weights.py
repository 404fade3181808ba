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
