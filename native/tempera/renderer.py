"""Runs a render: one worker thread per core, each driving its own wavefront.

Every worker owns a native integrator and its ray buffers. Its loop alternates native
calls and embree calls, and both release the GIL, so the threads run in parallel.
Films stay per worker and are merged only when a snapshot is taken.
"""
from __future__ import annotations

import os
import threading
import time
from dataclasses import asdict, dataclass

import numpy as np

from . import _core
from . import mlt
from .film import film_mean, film_variance, pixel_correlation
from .native_scene import NativeScene
from .scene_data import SceneData, SceneError

ALGORITHMS = ("pt", "pssmlt", "remlt")
AVAILABLE_ALGORITHMS = ("pt", "pssmlt", "remlt")
PIXEL_FILTERS = ("splat", "importance")


@dataclass
class RenderSettings:
    algorithm: str = "pt"
    spp: int | None = None          # samples per pixel; None with time: a time budget
    time: float | None = None       # seconds
    seed: int = 0
    threads: int = 0                # 0: one per core
    max_bounces: int | None = None  # None: the scene's (Cycles' max_bounces meaning)
    batch: int = 4096               # paths in flight per worker
    # 'splat': each sample adds into every pixel of its filter footprint (lower noise);
    # 'importance': Cycles' importance-sampled filter, one pixel per sample (its noise).
    pixel_filter: str = "splat"
    # Metropolis (pssmlt, remlt); see tempera/mlt.py for the defaults' reasons.
    # For them, spp counts paths per pixel: the bootstrap's and the proposals' of all levels.
    levels: int = 4                 # remlt: K, the ladder's levels
    eps_ratio: float = 4.0          # remlt: eps_k = b * eps_ratio^(k-1), k >= 1
    eps: tuple | None = None        # remlt: explicit eps_1..eps_{K-1} as multiples of b
    exchange_interval: int = 1      # generations between exchange sweeps; 0: never
    large_step_prob: float = 0.3
    s1: float = 1.0 / 1024.0        # Kelemen's smallest and largest small-step sizes
    s2: float = 1.0 / 64.0
    combine: str = "mis"            # 'mis' (balance heuristic over levels) | 'level0'
    chains: int = 4096              # chains per worker, all levels together
    bootstrap: int = 0              # bootstrap paths per worker; 0: a tenth of the budget
                                    # (never fewer than 10 x chains)
    level_images: bool = False      # keep per-level images (Renderer.level_images())

    def validate(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise SceneError(f"unknown algorithm '{self.algorithm}' (choose from {', '.join(ALGORITHMS)})")
        if self.algorithm not in AVAILABLE_ALGORITHMS:
            raise SceneError(f"algorithm '{self.algorithm}' is not available yet")
        if self.spp is not None and self.spp <= 0:
            raise SceneError(f"spp must be positive, got {self.spp}")
        if self.time is not None and not (self.time > 0):
            raise SceneError(f"time must be positive, got {self.time}")
        if self.spp is None and self.time is None:
            raise SceneError("give a sample count (spp) or a time budget")
        if self.threads < 0:
            raise SceneError(f"threads must be 0 (all cores) or positive, got {self.threads}")
        if self.max_bounces is not None and self.max_bounces < 0:
            raise SceneError(f"max bounces must be 0 or more, got {self.max_bounces}")
        if self.batch <= 0:
            raise SceneError("batch must be positive")
        if self.pixel_filter not in PIXEL_FILTERS:
            raise SceneError(f"unknown pixel filter '{self.pixel_filter}' "
                             f"(choose from {', '.join(PIXEL_FILTERS)})")
        mlt.validate(self)

    @property
    def num_threads(self) -> int:
        return self.threads or os.cpu_count() or 1


@dataclass
class Snapshot:
    image: np.ndarray      # (H, W, 4) float32 RGBA, row 0 at the top
    variance: np.ndarray   # (H, W, 3) float32 variance of each pixel's mean
    samples: int           # paths recorded
    # The correlation of neighbouring pixels' estimates by offset (tempera.film.
    # pixel_correlation); None: pixels are independent (or, Metropolis, not known).
    correlation: np.ndarray | None = None


class Renderer:
    """Render one SceneData. Use run() to block, or start()/snapshot()/wait()/cancel()."""

    def __init__(self, data: SceneData, settings: RenderSettings):
        settings.validate()
        if settings.max_bounces is not None:
            data.max_bounces = settings.max_bounces
        self.settings = settings
        self.scene = NativeScene(data, splat_filter=settings.pixel_filter == "splat")
        n = settings.num_threads
        spp = settings.spp or 0
        if settings.algorithm in mlt.MLT_ALGORITHMS:
            self.workers = mlt.make_workers(self.scene.core, settings, n,
                                            self.scene.width * self.scene.height)
        else:
            self.workers = [_core.PathTracer(self.scene.core, seed=settings.seed, worker=w,
                                             num_workers=n, spp=spp, capacity=settings.batch)
                            for w in range(n)]
        self._threads: list[threading.Thread] = []
        self._errors: list[BaseException] = []
        self._start_time = None
        self._end_time = None
        self._cancelled = False

    # -- running ---------------------------------------------------------------------
    def start(self) -> None:
        self._start_time = time.perf_counter()
        self._threads = [threading.Thread(target=self._work, args=(w,), daemon=True,
                                          name=f"tempera-worker-{i}")
                         for i, w in enumerate(self.workers)]
        for t in self._threads:
            t.start()

    def _work(self, worker) -> None:
        try:
            self._drive(worker)
        except BaseException as e:  # surfaced by wait(); other workers are told to stop
            self._errors.append(e)
            self.cancel()

    def _drive(self, worker) -> None:
        embree = self.scene.embree
        o, d = worker.ray_origins, worker.ray_directions
        so, sd, st = worker.shadow_origins, worker.shadow_directions, worker.shadow_tfar
        no_occlusion = np.zeros(0, np.int32)
        deadline = None if self.settings.time is None else self._start_time + self.settings.time
        stopped = False
        n = worker.start()
        while n:
            prim = embree.run(o[:n], d[:n])
            m = worker.intersect_done(prim.astype(np.int32, copy=False))
            if m:
                occluded = embree.run(so[:m], sd[:m], dists=st[:m].copy(), query="OCCLUDED")
                occluded = occluded.astype(np.int32, copy=False)
            else:
                occluded = no_occlusion
            n = worker.occlusion_done(occluded)
            if not stopped and (self._cancelled or
                                (deadline is not None and time.perf_counter() >= deadline)):
                worker.stop()  # paths in flight finish their last bounces
                stopped = True
            if n == 0:
                n = worker.advance()  # Metropolis: the next generation; path tracing: 0

    def wait(self, timeout: float | None = None) -> bool:
        """True when every worker has finished. Re-raises a worker's exception."""
        end = None if timeout is None else time.perf_counter() + timeout
        for t in self._threads:
            t.join(None if end is None else max(0.0, end - time.perf_counter()))
        done = not any(t.is_alive() for t in self._threads)
        if done and self._end_time is None:
            self._end_time = time.perf_counter()
        if self._errors:
            raise self._errors[0]
        return done

    def cancel(self) -> None:
        self._cancelled = True
        for w in self.workers:
            w.stop()

    def run(self, progress=None, interval: float = 0.5) -> Snapshot:
        """Render to the end; progress(fraction, renderer) is called every interval seconds."""
        self.start()
        while not self.wait(interval):
            if progress:
                progress(self.progress(), self)
        if progress:
            progress(1.0, self)
        return self.snapshot()

    # -- results ---------------------------------------------------------------------
    @property
    def is_mlt(self) -> bool:
        return self.settings.algorithm in mlt.MLT_ALGORITHMS

    def snapshot(self) -> Snapshot:
        h, w = self.scene.height, self.scene.width
        if self.is_mlt:
            return self._mlt_snapshot()
        # The film's sums (src/film.h), pooled over workers: every one is linear in samples.
        names = ("film_sum", "film_weight_sum", "film_expected_weight")
        sums = [np.array(getattr(self.workers[0], n), np.float64) for n in names]
        sum_sq = self.workers[0].film_sum_sq  # the one-pixel filter's
        sum_sq = None if sum_sq is None else np.array(sum_sq, np.float64)
        samples = int(np.sum(self.workers[0].film_count))
        for worker in self.workers[1:]:
            for total, n in zip(sums, names):
                total += getattr(worker, n)
            if sum_sq is not None:
                sum_sq += worker.film_sum_sq
            samples += int(np.sum(worker.film_count))
        mean = film_mean(*sums)
        var = film_variance(*sums, sum_sq=sum_sq)
        image = np.empty((h, w, 4), np.float32)
        image[..., :3] = mean
        image[..., 3] = 1.0
        # The guards upstream reject non-finite paths; this keeps the promise absolute.
        np.nan_to_num(image, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        correlation = pixel_correlation(self.scene.data.filter_width, self.workers[0].film_splats)
        return Snapshot(image, var.astype(np.float32), samples, correlation)

    def image(self, out: np.ndarray | None = None) -> np.ndarray:
        """snapshot().image alone, cheap enough to call while rendering (a display refresh).

        out: an (H, W, 4) float32 array to fill, possibly a view (a flipped one, say).
        """
        h, w = self.scene.height, self.scene.width
        if out is None:
            out = np.empty((h, w, 4), np.float32)
        if self.is_mlt:  # splat films: no shortcut yet
            out[...] = self.snapshot().image
            return out
        # snapshot()'s variance makes it 5-20x slower than this mean alone (1080p, measured).
        names = ("film_sum", "film_weight_sum", "film_expected_weight")
        sums = [np.array(getattr(self.workers[0], n), np.float64) for n in names]
        for worker in self.workers[1:]:
            for total, n in zip(sums, names):
                total += getattr(worker, n)
        out[..., :3] = film_mean(*sums)
        out[..., 3] = 1.0
        if not np.isfinite(out).all():
            np.nan_to_num(out, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        return out

    def _mlt_snapshot(self) -> Snapshot:
        h, w = self.scene.height, self.scene.width
        mean, _ = mlt.combined_image(self.workers, w, h)
        image = np.empty((h, w, 4), np.float32)
        image[..., :3] = mean
        image[..., 3] = 1.0
        np.nan_to_num(image, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        # One chain run gives no per-pixel variance; estimate it across seeds instead.
        variance = np.zeros((h, w, 3), np.float32)
        samples = int(sum(wk.stats()["mutations"] for wk in self.workers))
        return Snapshot(image, variance, samples)

    def level_images(self) -> np.ndarray | None:
        """Metropolis only: each level's own estimate (K, H, W, 3) float32, if kept."""
        if not self.is_mlt:
            return None
        levels = mlt.level_images(self.workers, self.scene.width, self.scene.height)
        return None if levels is None else levels.astype(np.float32)

    @property
    def elapsed(self) -> float:
        if self._start_time is None:
            return 0.0
        end = self._end_time if self._end_time is not None else time.perf_counter()
        return end - self._start_time

    def progress(self) -> float:
        s = self.settings
        fractions = []
        if s.time is not None:
            fractions.append(self.elapsed / s.time)
        if s.spp is not None and self.is_mlt:
            fractions.append(mlt.progress(self.workers))
        elif s.spp is not None:
            done = sum(w.stats()["paths"] for w in self.workers)
            cells = self.workers[0].film_count[0].size  # the sample grid, margin included
            fractions.append(done / (s.spp * cells))
        return float(min(1.0, max(fractions)))

    def stats(self) -> dict:
        totals = {"rays": 0, "shadow_rays": 0, "paths": 0, "rejected": 0}
        for w in self.workers:
            for k, v in w.stats().items():
                if k in totals:
                    totals[k] += int(v)
        elapsed = max(self.elapsed, 1e-9)
        traced = totals["rays"] + totals["shadow_rays"]
        pixels = self.scene.width * self.scene.height
        if not self.is_mlt:  # samples per cell of the sample grid (the margin's too)
            pixels = self.workers[0].film_count[0].size
        extra = mlt.stats(self.workers, elapsed) if self.is_mlt else {}
        return {
            **extra,
            "algorithm": self.settings.algorithm,
            "elapsed": self.elapsed,
            "threads": len(self.workers),
            "samples": totals["paths"],
            "spp": totals["paths"] / pixels,
            "rays": traced,
            "camera_and_bounce_rays": totals["rays"],
            "shadow_rays": totals["shadow_rays"],
            "rejected_paths": totals["rejected"],
            "samples_per_second": totals["paths"] / elapsed,
            "rays_per_second": traced / elapsed,
            "cancelled": self._cancelled,
        }

    def settings_dict(self) -> dict:
        d = asdict(self.settings)
        d["max_bounces"] = self.scene.data.max_bounces
        d["threads"] = len(self.workers)
        return d


def render(data: SceneData, settings: RenderSettings, progress=None) -> tuple[Snapshot, dict]:
    r = Renderer(data, settings)
    snap = r.run(progress)
    return snap, r.stats()
