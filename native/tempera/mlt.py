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

Defaults (issue 5 tuned the ladder, issue 11 the independent level and the pilot, from
bench/ladder_compare.py; docs/BENCHMARKS.md has the numbers):
- levels = 4 with a geometric ladder eps_k = b * eps_ratio^(k-1), eps_ratio = 4, whose top
  level is the independent one (independent_level): eps = b*(0, 1, 4, inf). At 5 s it beat
  the all-Metropolis ladder b*(0, 1, 4, 16) on cornell_area, caustic, indirect_door and
  glossy_interreflection (not on veach-mis).
- no pilot (adapt_rounds = 0). A 4-round pilot that placed the middle levels at equal swap
  rejection won on 4 of 5 scenes at 5 s, but it was measured with an 8-generation settling
  round that left the levels biased low (-7% on indirect_door at 32 spp); the settling round
  is now 64 generations, and the pilot stays opt-in until it is measured again. Step sizes
  are not adapted (target_acceptance = 0: a target of 0.5 lost on 3 of 5 scenes);
  the independent level takes one path per ladder step (independent_share = 0: shares of
  0.5 and 0.75 lost on 3 of 3 scenes at 5 s).
- the automatic split (auto_split = True, budget_split.h): after 32 generations the render
  chooses the independent level's share (0.25 .. 0.9) and weighs each Metropolis level's
  samples by its effective-sample fraction. At 5 CPU seconds (6-12 seeds) it rendered
  cornell_area 2.2x and veach-mis 1.4x better than the equal split and tied it on caustic
  and indirect_door. An explicit independent_share or metropolis_weight (1: the plain
  balance heuristic) fixes the split instead.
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
MAX_CHAINS = _core.MAX_CHAINS
MAX_ADAPT_ROUNDS = 20
# The pilot that places the levels (adapt_rounds > 0): rounds of doubling length whose
# total is about PILOT_SHARE of a sample budget (PILOT_ROUND_FOR_TIME generations in the
# first round with a time budget: 1 + 2 + 4 generations and 64 to settle for 4 rounds,
# about 290000 paths per worker at 4096 chains). Its splats are discarded.
PILOT_SHARE = 0.05
PILOT_ROUND_FOR_TIME = 1
COMBINE = ("mis", "level0")


def eps_ladder(levels: int, eps_ratio: float, eps=None, independent: bool = False) -> np.ndarray:
    """eps_k / b for k = 0..levels-1; eps_0 = 0.

    eps: explicit values for levels 1..K-1 (or all K values, the first being 0); inf as the
    last is the independent level. Otherwise geometric: eps_k = eps_ratio^(k-1) for k >= 1,
    and with `independent` the last level is eps = inf instead (one level: that level alone).
    """
    if independent and eps is None:
        base = eps_ladder(levels, eps_ratio)
        base[-1] = np.inf
        return base
    if levels < 1:
        raise SceneError(f"levels must be at least 1, got {levels}")
    if eps is not None:
        values = [float(v) for v in eps]
        if levels == 1 and values == [np.inf]:
            # The independent level alone: the path tracer's estimator, run by the chains.
            return np.array([np.inf])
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
    if np.isnan(arr).any() or (arr[1:] <= 0).any():
        raise SceneError(f"eps values must be positive, got {ladder[1:]}")
    if np.isinf(arr[:-1]).any():
        raise SceneError(f"only the last (hottest) eps may be infinite (the independent level), got {ladder[1:]}")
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
    if not (0 < s.chains <= MAX_CHAINS):
        raise SceneError(f"chains must lie in 1..{MAX_CHAINS} per worker, got {s.chains}")
    if s.bootstrap < 0:
        raise SceneError(f"bootstrap samples must be 0 (10 x chains) or positive, got {s.bootstrap}")
    if not (0 <= s.adapt_rounds <= MAX_ADAPT_ROUNDS):
        raise SceneError(f"adapt rounds must lie in 0..{MAX_ADAPT_ROUNDS}, got {s.adapt_rounds}")
    if not (0.0 <= s.target_acceptance < 1.0):
        raise SceneError(f"target acceptance must lie in [0, 1), got {s.target_acceptance}")
    if not (0.0 < s.metropolis_weight <= 1e6 and np.isfinite(s.metropolis_weight)):
        raise SceneError(f"Metropolis weight must be positive and finite, got {s.metropolis_weight}")
    if not (0.0 <= s.independent_share < 1.0):
        raise SceneError(f"independent share must lie in [0, 1), got {s.independent_share}")
    if s.algorithm in MLT_ALGORITHMS:
        eps = ladder(s)
        if s.independent_share > 0 and not np.isinf(eps[-1]):
            raise SceneError("an independent share needs the independent top level "
                             "(independent_level, or --eps ending in inf)")


def ladder(settings) -> np.ndarray:
    if settings.algorithm == "pssmlt":
        return np.zeros(1)  # PSSMLT: the one-level ladder, eps_0 = 0
    return eps_ladder(settings.levels, settings.eps_ratio, settings.eps, settings.independent_level)


# The bootstrap's error in b is a global brightness error that no number of mutations
# removes, so by default it gets a tenth of the path budget (and at least 10 x chains paths;
# with a time budget, at least BOOTSTRAP_FOR_TIME). Bootstrap paths count towards spp, so
# PT and MLT at the same spp trace about as many paths.
BOOTSTRAP_SHARE = 0.1
BOOTSTRAP_FOR_TIME = 65536


def budget(settings, pixels: int, num_workers: int) -> tuple[int, int]:
    """(bootstrap samples per worker, mutation proposals over all workers; 0: unlimited)."""
    total = (settings.spp or 0) * pixels
    if np.isinf(ladder(settings)).all():  # one independent level: no b to estimate
        return 0, total
    floor = 10 * settings.chains
    if settings.bootstrap:
        n_boot = max(settings.bootstrap, floor)
    elif total:
        n_boot = max(floor, int(np.ceil(BOOTSTRAP_SHARE * total / num_workers)))
    else:
        n_boot = max(floor, BOOTSTRAP_FOR_TIME)
    proposals = max(total - n_boot * num_workers, num_workers * settings.chains) if total else 0
    return n_boot, proposals


def make_workers(core_scene, settings, num_workers: int, pixels: int, first: int = 0,
                 total: int | None = None) -> list:
    """Workers first .. first + num_workers - 1 of a render of total (default: all)."""
    total = num_workers if total is None else total
    eps = ladder(settings)
    n_boot, proposals = budget(settings, pixels, total)
    try:
        return [_make_worker(core_scene, settings, w, total, proposals, eps, n_boot)
                for w in range(first, first + num_workers)]
    except ValueError as e:  # e.g. chains x max bounces beyond the memory bound
        raise SceneError(str(e)) from None


SETTLE_GENERATIONS = 64  # the pilot's last round lasts at least this long (metropolis.h)


def pilot_generations(rounds: int, first: int) -> int:
    """The pilot's length: rounds of first, 2 first, ..., the last at least SETTLE_GENERATIONS."""
    if rounds <= 0:
        return 0
    return first * (2 ** (rounds - 1) - 1) + max(first * 2 ** (rounds - 1), SETTLE_GENERATIONS)


def pilot_round(settings, proposals: int, num_workers: int) -> int:
    """Generations in the pilot's first round, so that the pilot takes about PILOT_SHARE of
    a sample budget. A pilot longer than a quarter of the budget is refused: its splats are
    discarded, and too short a rest would leave the image to the settling chains."""
    rounds = settings.adapt_rounds
    if rounds <= 0 or not proposals:
        return PILOT_ROUND_FOR_TIME
    generations = proposals / num_workers / settings.chains
    first = max(1, int(PILOT_SHARE * generations / (2 ** rounds - 1)))
    if pilot_generations(rounds, first) > generations / 4:
        raise SceneError(
            f"the ladder pilot ({pilot_generations(rounds, first)} generations) would take more "
            f"than a quarter of this budget ({int(generations)} generations per worker): raise "
            f"spp, lower chains or set adapt_rounds to 0")
    return first


def extra_independent(settings, levels: int) -> int:
    """Extra independent points per ladder step for the independent level's share s of
    the paths: n_top / (K - 1 + n_top) = s, n_top = 1 + extra."""
    share = settings.independent_share
    if share <= 0 or levels < 2:
        return 0
    n_top = share * (levels - 1) / (1 - share)
    return max(0, int(round(n_top)) - 1)


# The automatic split may give the independent level up to this share of the paths
# (budget_split.h: kMaxShare), so the integrator keeps slots for that many extra points.
AUTO_SPLIT_MAX_SHARE = 0.9
# Generations at the equal split before the automatic split decides (its statistics: the
# chains' autocorrelation over 16-step batches needs 32).
SPLIT_GENERATION = 32


def auto_split(settings, eps) -> bool:
    """The automatic split applies to a ladder whose top level is the independent one, unless
    the settings fix the split themselves: an explicit independent_share or metropolis_weight
    wins over it (so that neither is ignored)."""
    fixed = settings.independent_share > 0 or settings.metropolis_weight != 1.0
    return bool(settings.auto_split and not fixed and len(eps) > 1 and np.isinf(eps[-1]))


def _make_worker(core_scene, settings, w, num_workers, proposals, eps, n_boot):
    automatic = auto_split(settings, eps)
    if automatic:
        share = AUTO_SPLIT_MAX_SHARE
        extra = max(0, int(round(share * (len(eps) - 1) / (1 - share))) - 1)
    else:
        extra = extra_independent(settings, len(eps))
    return _core.MltIntegrator(core_scene, seed=settings.seed, worker=w, num_workers=num_workers,
                                proposals=proposals, eps=eps,
                                large_step_prob=settings.large_step_prob, s1=settings.s1,
                                s2=settings.s2, exchange_interval=settings.exchange_interval,
                                combine=settings.combine, level_images=settings.level_images,
                                chains=settings.chains, bootstrap=n_boot,
                                adapt_rounds=settings.adapt_rounds,
                                pilot_round=pilot_round(settings, proposals, num_workers),
                                target_acceptance=settings.target_acceptance,
                                extra_independent=extra,
                                metropolis_weight=settings.metropolis_weight,
                                auto_split=automatic, split_generation=SPLIT_GENERATION)


def pooled_b(per_stats) -> tuple[float, float, int]:
    """b from every worker's uniform samples of I (the bootstrap's and the large-step
    proposals'), its standard error, and how many samples there are.

    The error comes from batch means over independent streams (each worker's samples in
    kBBatches batches, see ChainPopulation::b_batch_sums), not from the sample variance
    under an independence assumption alone; with fewer than two batches, the latter."""
    n = sum(int(p["b_samples"]) for p in per_stats)
    if n == 0:
        return 0.0, 0.0, 0
    s = sum(p["b_sum"] for p in per_stats)
    b = s / n
    sums = np.concatenate([np.asarray(p.get("b_batch_sums", []), np.float64) for p in per_stats])
    counts = np.concatenate([np.asarray(p.get("b_batch_counts", []), np.float64) for p in per_stats])
    keep = counts > 0
    B = int(keep.sum())
    if B >= 2 and counts[keep].sum() == n:
        m = sums[keep] / counts[keep]
        var = float((counts[keep] ** 2 * (m - b) ** 2).sum()) / n ** 2 * B / (B - 1)
        return b, float(np.sqrt(var)), n
    sq = sum(p["b_sum_sq"] for p in per_stats)
    var = max(sq / n - b * b, 0.0)
    return b, (float(np.sqrt(var / (n - 1))) if n > 1 else 0.0), n


def b_interval(per_stats, level: float = 0.95) -> tuple[float, float]:
    """A confidence interval for b that allows for the right-skewed, heavy-tailed path
    contributions of hard scenes: Hall's (1992) skewness-corrected t, inverted in closed
    form, around the batch-means standard error. A symmetric interval puts the truth above
    it far more often than below when the rare bright paths are under-sampled; on a toy
    with contributions u^-0.6 (measured over 2000 runs of 2560 samples) it covers 86% at a
    nominal 95%, Hall's 89%, and both reach 95% by 40960 samples."""
    b, se, n = pooled_b(per_stats)
    if n < 2 or not se > 0:
        return b, b
    s2 = sum(p["b_sum_sq"] for p in per_stats) / n
    s3 = sum(p.get("b_sum_cube", 0.0) for p in per_stats) / n
    var = max(s2 - b * b, 0.0)
    m3 = s3 - 3 * b * s2 + 2 * b ** 3
    gamma = m3 / var ** 1.5 if var > 0 else 0.0
    batches = sum(int((np.asarray(p.get("b_batch_counts", [])) > 0).sum()) for p in per_stats)
    z = student_t_quantile(0.5 + level / 2, max(batches - 1, 1))
    a = gamma / (3 * np.sqrt(n))

    def inverse(h):  # T with T + aT^2 + a^2 T^3/3 + a/2 = h, i.e. ((1 + aT)^3 - 1)/(3a) = h - a/2
        if abs(a) < 1e-12:
            return h - a / 2
        return (np.cbrt(1 + 3 * a * (h - a / 2)) - 1) / a

    # T = (b - mu) / se: mu = b - se T, over T in [inverse(-z), inverse(z)].
    return float(b - se * inverse(z)), float(b - se * inverse(-z))


def student_t_quantile(p: float, dof: int) -> float:
    """The p-quantile of Student's t (Cornish-Fisher in 1/dof; within 0.3% for dof >= 8)."""
    from statistics import NormalDist
    z = NormalDist().inv_cdf(p)
    g1 = (z ** 3 + z) / 4
    g2 = (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96
    g3 = (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384
    return z + g1 / dof + g2 / dof ** 2 + g3 / dof ** 3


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
            with np.errstate(invalid="ignore"):  # the independent level: c = infinity, factor 1
                factor = np.where(np.isinf(eps), 1.0, (b_star + eps) / (p["b"] + eps))
            levels *= factor[:, None, None, None]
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


def stats(workers, elapsed: float, s2: float = 1.0 / 64.0) -> dict:
    """Metropolis statistics merged over workers; see the native population_stats.
    s2: the settings' largest small step, for the per-level step sizes."""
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
    b_lo, b_hi = b_interval(per)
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
        "b_interval95": [b_lo, b_hi],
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
        "independent_level": bool(per[0]["independent_level"]),
        # Lambda from the frozen ladder's mean swap acceptance probabilities, and ~2 Lambda.
        "barrier": (lam := float(sum(1 - p / a if a else 0.0 for p, a in
                                     zip(per_pair("swap_accept_probability_sums"), attempts)))),
        "recommended_levels": max(2, int(np.ceil(2 * lam))) if K > 1 else 1,
        # Each level's largest small step (s2 times its adapted scale), averaged over workers.
        "step_size": [float(np.mean([p["step_scale"][k] for p in per])) * s2 for k in range(K)],
        "tempered_restarts": total("tempered_restarts"),
        "round_trips_per_second": total("round_trips") / elapsed,
        "extra_independent_samples": total("extra_independent_samples"),
        # The automatic split's choice (None before it is made or without it): the
        # independent level's share of the paths and each level's balance-heuristic weight.
        "independent_share": (None if not np.isfinite(sh := float(np.mean([p["independent_share"] for p in per])))
                              else sh),
        "mis_weights": [float(np.mean([p["mis_weights"][k] for p in per])) if per[0]["mis_weights"] else 1.0
                        for k in range(K)],
        "bootstrap_rejected": total("bootstrap_rejected"),
        "message": "; ".join(messages),
    }
