"""A render's estimator as sums that add across machines, and the merge of such sums.

Renders of one scene and settings whose workers have disjoint numbers (Renderer's
first_worker and total_workers) are the parts of one render: each worker has its own seed
stream and its own share of a sample budget. Every quantity the images are made from is a
sum over workers, so the parts' sums add up to the sums of the whole render in one process:

- path tracing: the film's per-group sums (s, w, d), the sums of squares and the counts
  (tempera.film); the mean and the variance channel come from the added sums;
- Metropolis: each worker's film F_w, normalised by the steps per level, and corrected from
  its bootstrap's b_w to b pooled over all workers' uniform samples (tempera.mlt.
  combined_image): sum_w F_w + (b* - b_w) dF_w/db = sum_w (F_w - b_w dF_w) + b* sum_w dF_w.
  A part therefore sends sum (F_w - b_w dF_w) and sum dF_w (float64: the difference can
  cancel to a small fraction of F), and every worker's statistics, from which b* (b_sum over
  b_samples, with its batch means) is pooled over all parts, bootstrap and large steps alike.

A RenderState is one part's sums at one moment of each of its workers (read under the
workers' locks), or the merge of several parts; snapshot() and stats() turn it into what a
Renderer of all the workers would give. It holds only numpy arrays and plain values, for
pickling across a cluster (docs/CLUSTER.md lists the sizes).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from . import mlt
from .renderer import RenderSettings, Snapshot, pt_snapshot, render_stats


class WorkerRecord:
    """One native worker's statistics, as render_stats and tempera.mlt read them."""

    def __init__(self, stats: dict):
        self._stats = stats

    def stats(self) -> dict:
        return self._stats


@dataclass
class RenderState:
    settings: RenderSettings
    width: int
    height: int
    cells: int                       # what spp counts over: the sample grid (PT), the pixels
    worker_stats: list = field(default_factory=list)  # every native worker's stats()
    elapsed: float = 0.0
    progress: float = 0.0
    done: bool = False
    cancelled: bool = False
    error: str | None = None         # a part's worker thread failed (its message)
    warnings: list = field(default_factory=list)  # the scene's, as the part's core saw it
    # Path tracing: the film's sums (s, w, d), the one-pixel filter's sums of squares.
    sums: tuple | None = None
    sum_sq: np.ndarray | None = None
    samples: int = 0
    filter_width: float = 1.5
    splats: bool = True
    # Metropolis: sum (F_w - b_w dF_w/db), sum dF_w/db, the steps per level, the sample area;
    # before any mutation, the bootstrap's radiance sums and how many samples they hold.
    film: np.ndarray | None = None
    film_db: np.ndarray | None = None
    steps: float = 0.0
    film_area: float = 0.0
    bootstrap_sum: np.ndarray | None = None
    bootstrap_recorded: int = 0

    @property
    def is_mlt(self) -> bool:
        return self.settings.algorithm in mlt.MLT_ALGORITHMS

    @property
    def has_films(self) -> bool:
        return self.sums is not None or self.film is not None

    @property
    def nbytes(self) -> int:
        """The bytes of its arrays: what a transfer of it costs, less a few kB of stats."""
        arrays = [*(self.sums or ()), self.sum_sq, self.film, self.film_db, self.bootstrap_sum]
        return int(sum(a.nbytes for a in arrays if a is not None))

    def snapshot(self) -> Snapshot:
        if not self.has_films:
            raise ValueError("this state carries statistics only (films=False)")
        if not self.is_mlt:
            return pt_snapshot(self.sums, self.sum_sq, self.samples, self.filter_width,
                               self.splats)
        h, w = self.height, self.width
        with np.errstate(over="ignore", invalid="ignore"):
            if self.steps > 0:
                b_star = mlt.pooled_b(self.worker_stats)[0]
                mean = (self.film + b_star * self.film_db) * (self.film_area / self.steps)
            elif self.bootstrap_recorded:
                mean = self.bootstrap_sum * (self.film_area / self.bootstrap_recorded)
            else:
                mean = np.zeros((h, w, 3))
            image = np.empty((h, w, 4), np.float32)
            image[..., :3] = mean
        image[..., 3] = 1.0
        np.nan_to_num(image, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        # As one process: a chain run gives no per-pixel variance.
        variance = np.zeros((h, w, 3), np.float32)
        samples = int(sum(p["mutations"] for p in self.worker_stats))
        return Snapshot(image, variance, samples)

    def stats(self, elapsed: float | None = None) -> dict:
        return render_stats([WorkerRecord(p) for p in self.worker_stats], self.settings,
                            self.elapsed if elapsed is None else elapsed, self.cells,
                            self.cancelled)


def state_of(renderer, films: bool = True) -> RenderState:
    """A Renderer's sums now (films=False: its statistics alone, for progress)."""
    s = renderer.settings
    width, height = renderer.scene.width, renderer.scene.height
    mlt_render = renderer.is_mlt
    frozen = renderer._frozen(films=films and mlt_render)
    cells = width * height if mlt_render else renderer.workers[0].film_count[0].size
    state = RenderState(settings=s, width=width, height=height, cells=cells,
                        worker_stats=[f.stats() for f in frozen], elapsed=renderer.elapsed,
                        progress=renderer.progress(), cancelled=renderer._cancelled,
                        done=not any(t.is_alive() for t in renderer._threads))
    if not films:
        return state
    if not mlt_render:
        sums, state.sum_sq, state.samples = renderer._film_sums(squares=True)
        state.sums = tuple(sums)
        state.filter_width = float(renderer.scene.data.filter_width)
        state.splats = bool(renderer.workers[0].film_splats)
        return state
    state.film = np.zeros((height, width, 3))
    state.film_db = np.zeros((height, width, 3))
    state.film_area = float(frozen[0].film_area)
    for f in frozen:
        b = f.stats()["b"]
        state.film += f.film_combined
        if b > 0:  # as combined_image: a worker without a bootstrap b is not corrected
            db = np.asarray(f.film_combined_db, np.float64)
            state.film -= b * db
            state.film_db += db
        state.steps += f.steps_per_level
    if state.steps <= 0:
        state.bootstrap_sum = sum(np.asarray(f.bootstrap_image, np.float64) for f in frozen)
        state.bootstrap_recorded = sum(int(f.stats()["bootstrap_recorded"]) for f in frozen)
    return state


def merge(states: list) -> RenderState:
    """The render of all the parts' workers, from their states (each with films, or all
    without). The parts must render one scene with one algorithm."""
    if not states:
        raise ValueError("nothing to merge")
    first = states[0]
    merged = dataclasses.replace(first, worker_stats=[], elapsed=0.0, progress=1.0,
                                 done=True, cancelled=False, error=None, sums=None, sum_sq=None,
                                 samples=0, film=None, film_db=None, steps=0.0,
                                 bootstrap_sum=None, bootstrap_recorded=0)
    films = all(s.has_films for s in states)
    for s in states:
        if (s.settings.algorithm, s.width, s.height, s.cells) != (
                first.settings.algorithm, first.width, first.height, first.cells):
            raise ValueError("the parts do not render the same scene and algorithm")
        merged.worker_stats += list(s.worker_stats)
        merged.elapsed = max(merged.elapsed, s.elapsed)
        merged.progress = min(merged.progress, s.progress)
        merged.done &= s.done
        merged.cancelled |= s.cancelled
        merged.error = merged.error or s.error
        if not films:
            continue
        merged.samples += s.samples
        merged.steps += s.steps
        merged.bootstrap_recorded += s.bootstrap_recorded
        merged.sums = _add(merged.sums, s.sums)
        merged.sum_sq = _add(merged.sum_sq, s.sum_sq)
        merged.film = _add(merged.film, s.film)
        merged.film_db = _add(merged.film_db, s.film_db)
        merged.bootstrap_sum = _add(merged.bootstrap_sum, s.bootstrap_sum)
    if films and merged.is_mlt and merged.steps > 0:
        merged.bootstrap_sum, merged.bootstrap_recorded = None, 0  # the films take over
    return merged


def _add(total, part):
    """total + part for arrays or tuples of arrays; None stays out of the sum. A new array
    the first time, so that no part's arrays are changed."""
    if part is None:
        return total
    if isinstance(part, tuple):
        return tuple(_add(t, p) for t, p in zip(total or (None,) * len(part), part))
    return np.array(part, np.float64) if total is None else total + part
