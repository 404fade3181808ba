"""PSSMLT and REMLT in the renderer: settings checks, the eps ladder, workers, images, stats.

The native MltIntegrator (src/mlt_integrator.h) does the work; this module only turns
RenderSettings into its arguments and merges the workers' films. Each worker has its own
bootstrap (its own b) and its own chains. Its film holds sums whose normalisation is
area / steps-per-level (area: the pixels that film positions are uniform over, the image
and, when splatting, the filter's margin), so the merged image is area * sum(films) /
sum(steps): the workers' estimates averaged with their step counts as weights.

b, the integral of I, normalises every level, and its error is a global brightness error.
The films carry their derivative with respect to b, and every large-step proposal is one
more uniform sample of I, so images are corrected to b pooled from all workers' bootstrap
and large-step samples (src/splat_film.h): that error keeps shrinking as the render runs.

Defaults (issue 5 tunes them from measurements):
- levels = 4 with a geometric ladder eps_k = b * eps_ratio^(k-1), eps_ratio = 4: eps = b*(0, 1, 4, 16).
  Level 1 puts half its mass on the uniform part, level 3 about 94%: the top level
  explores almost uniformly, and the constant ratio keeps adjacent levels' overlaps alike.
- exchange every generation (it traces no rays), alternating even and odd pairs.
- large steps with probability 0.3 (Kelemen's and pbrt's usual value); s1 = 1/1024, s2 = 1/64.
- 4096 chains per worker, so that a generation's first batches hold thousands of rays.
- the bootstrap: a tenth of the path budget (at least 10 x chains), see budget().
"""
from __future__ import annotations

import numpy as np

from . import _core
from .scene_data import SceneError

MLT_ALGORITHMS = ("pssmlt", "remlt")
COMBINE = ("mis", "level0")


def eps_ladder(levels: int, eps_ratio: float, eps=None) -> np.ndarray:
    """eps_k / b for k = 0..levels-1; eps_0 = 0.

    eps: explicit values for levels 1..K-1 (or all K values, the first being 0).
    Otherwise geometric: eps_k = eps_ratio^(k-1) for k >= 1.
    """
    if levels < 1:
        raise SceneError(f"levels must be at least 1, got {levels}")
    if eps is not None:
        values = [float(v) for v in eps]
        if len(values) == levels and values and values[0] == 0.0:
            values = values[1:]
        if len(values) != levels - 1:
            raise SceneError(f"--eps needs {levels - 1} values (levels 1..{levels - 1}), got {len(values)}")
        ladder = [0.0] + values
    else:
        if not (eps_ratio > 0 and np.isfinite(eps_ratio)):
            raise SceneError(f"eps ratio must be positive and finite, got {eps_ratio}")
        ladder = [0.0] + [float(eps_ratio) ** (k - 1) for k in range(1, levels)]
    arr = np.asarray(ladder, np.float64)
    if not np.isfinite(arr).all() or (arr[1:] <= 0).any():
        raise SceneError(f"eps values must be positive and finite, got {ladder[1:]}")
    if (np.diff(arr) < 0).any():
        raise SceneError(f"eps values must not decrease with the level, got {ladder[1:]}")
    return arr


def validate(settings) -> None:
    """Checks the Metropolis settings of a RenderSettings (any algorithm may carry them)."""
    s = settings
    if s.combine not in COMBINE:
        raise SceneError(f"combine must be one of {', '.join(COMBINE)}, got '{s.combine}'")
    if not (0.0 <= s.large_step_prob <= 1.0):
        raise SceneError(f"large-step probability must lie in [0, 1], got {s.large_step_prob}")
    if not (0.0 < s.s1 <= s.s2 <= 0.5):
        raise SceneError(f"mutation sizes need 0 < s1 <= s2 <= 0.5, got s1={s.s1}, s2={s.s2}")
    if s.exchange_interval < 0:
        raise SceneError(f"exchange interval must be 0 (never) or positive, got {s.exchange_interval}")
    if s.chains <= 0:
        raise SceneError(f"chains must be positive, got {s.chains}")
    if s.bootstrap < 0:
        raise SceneError(f"bootstrap samples must be 0 (10 x chains) or positive, got {s.bootstrap}")
    if s.algorithm in MLT_ALGORITHMS:
        ladder(s)


def ladder(settings) -> np.ndarray:
    if settings.algorithm == "pssmlt":
        return np.zeros(1)  # PSSMLT: the one-level ladder, eps_0 = 0
    return eps_ladder(settings.levels, settings.eps_ratio, settings.eps)


# The bootstrap's error in b is a global brightness error that no number of mutations
# removes, so by default it gets a tenth of the path budget (and at least 10 x chains paths;
# with a time budget, at least BOOTSTRAP_FOR_TIME). Bootstrap paths count towards spp, so
# PT and MLT at the same spp trace about as many paths.
BOOTSTRAP_SHARE = 0.1
BOOTSTRAP_FOR_TIME = 65536


def budget(settings, pixels: int, num_workers: int) -> tuple[int, int]:
    """(bootstrap samples per worker, mutation proposals over all workers; 0: unlimited)."""
    floor = 10 * settings.chains
    total = (settings.spp or 0) * pixels
    if settings.bootstrap:
        n_boot = max(settings.bootstrap, floor)
    elif total:
        n_boot = max(floor, int(np.ceil(BOOTSTRAP_SHARE * total / num_workers)))
    else:
        n_boot = max(floor, BOOTSTRAP_FOR_TIME)
    proposals = max(total - n_boot * num_workers, num_workers * settings.chains) if total else 0
    return n_boot, proposals


def make_workers(core_scene, settings, num_workers: int, pixels: int) -> list:
    eps = ladder(settings)
    n_boot, proposals = budget(settings, pixels, num_workers)
    return [_core.MltIntegrator(core_scene, seed=settings.seed, worker=w, num_workers=num_workers,
                                proposals=proposals, eps=eps,
                                large_step_prob=settings.large_step_prob, s1=settings.s1,
                                s2=settings.s2, exchange_interval=settings.exchange_interval,
                                combine=settings.combine, level_images=settings.level_images,
                                chains=settings.chains, bootstrap=n_boot)
            for w in range(num_workers)]


def pooled_b(per_stats) -> tuple[float, float, int]:
    """b and its standard error from every worker's uniform samples of I (the bootstrap's
    and the large-step proposals'), and how many there are."""
    n = sum(int(p["b_samples"]) for p in per_stats)
    if n == 0:
        return 0.0, 0.0, 0
    s = sum(p["b_sum"] for p in per_stats)
    sq = sum(p["b_sum_sq"] for p in per_stats)
    b = s / n
    var = max(sq / n - b * b, 0.0)
    return b, (float(np.sqrt(var / (n - 1))) if n > 1 else 0.0), n


def combined_image(workers, width: int, height: int, refine_b: bool = True) -> tuple[np.ndarray, float]:
    """The merged estimate (H, W, 3) float64, and the steps per level behind it.
    refine_b: correct each worker's film from its bootstrap b to the pooled b."""
    per = [w.stats() for w in workers]
    b_star = pooled_b(per)[0]
    total = np.zeros((height, width, 3))
    steps = 0.0
    for w, p in zip(workers, per):
        total += w.film_combined
        if refine_b and p["b"] > 0:
            total += (b_star - p["b"]) * np.asarray(w.film_combined_db)
        steps += w.steps_per_level
    if steps <= 0:
        return total, 0.0
    # The sample area: the image, and the filter's margin when the film splats.
    return total * (workers[0].film_area / steps), steps


def level_images(workers, width: int, height: int) -> np.ndarray | None:
    """Each level's own estimate, (K, H, W, 3) float64; None unless level_images was set."""
    total = None
    steps = 0.0
    per = [w.stats() for w in workers]
    b_star = pooled_b(per)[0]
    for w, p in zip(workers, per):
        levels = np.array(w.film_levels)
        if levels.shape[0] == 0:
            return None
        if p["b"] > 0:  # each level's estimate is linear in c_k = b + eps_k: exact
            eps = np.asarray(p["eps"], np.float64)
            levels *= ((b_star + eps) / (p["b"] + eps))[:, None, None, None]
        total = levels if total is None else total + levels
        steps += w.steps_per_level
    if total is None:
        return None
    return total * (workers[0].film_area / steps) if steps > 0 else total


def progress(workers) -> float:
    fractions = []
    for w in workers:
        budget = w.generation_budget
        if w.done:
            fractions.append(1.0)
        elif budget <= 0:
            return 0.0
        else:
            fractions.append(0.0 if w.in_bootstrap else min(1.0, w.stats()["generations"] / budget))
    return float(min(fractions)) if fractions else 0.0


def stats(workers, elapsed: float) -> dict:
    """Metropolis statistics merged over workers; see the native population_stats."""
    per = [w.stats() for w in workers]
    K = per[0]["levels"]
    elapsed = max(elapsed, 1e-9)

    def total(key):
        return sum(int(p[key]) for p in per)

    def per_level(key):
        return [sum(p[key][k] for p in per) for k in range(K)]

    def per_pair(key):
        return [sum(p[key][k] for p in per) for k in range(max(K - 1, 0))]

    proposals = per_level("proposals")
    acceptance = [sum(p["acceptance"][k] * p["proposals"][k] for p in per) / max(proposals[k], 1)
                  for k in range(K)]
    attempts, accepts = per_pair("swap_attempts"), per_pair("swap_accepts")
    # b as the images use it: pooled over all uniform samples; and the bootstraps' alone.
    b, b_stderr, b_samples = pooled_b(per)
    n_boot = np.array([p["bootstrap_samples"] for p in per], np.float64)
    bs = np.array([p["b"] for p in per])
    se = np.array([p["b_stderr"] for p in per])
    pooled_n = n_boot.sum()
    b_boot = float((bs * n_boot).sum() / pooled_n) if pooled_n else 0.0
    b_boot_err = float(np.sqrt(((se * n_boot) ** 2).sum()) / pooled_n) if pooled_n else 0.0
    mutations = total("mutations")
    messages = sorted({p["message"] for p in per if p["message"]})
    return {
        "levels": K,
        "chains": total("chains"),
        "ladders": total("ladders"),
        "generations": [p["generations"] for p in per],
        "eps_over_b": [float(e) / p0 if (p0 := per[0]["b"]) else 0.0 for e in per[0]["eps"]],
        "b": b,
        "b_stderr": b_stderr,
        "b_samples": b_samples,
        "b_bootstrap": b_boot,
        "b_bootstrap_stderr": b_boot_err,
        "bootstrap_samples": int(pooled_n),
        "mutations": mutations,
        "mutations_per_second": mutations / elapsed,
        "acceptance": acceptance,
        "large_steps": per_level("large_steps"),
        "swap_attempts": attempts,
        "swap_acceptance": [a / t if t else 0.0 for a, t in zip(accepts, attempts)],
        # None: the run was too short to measure the chains' autocorrelation.
        "effective_samples": [None if not np.isfinite(e) else float(e)
                              for e in per_level("effective_samples")],
        "rejected_proposals": total("rejected_proposals"),
        "bootstrap_rejected": total("bootstrap_rejected"),
        "message": "; ".join(messages),
    }
