"""Runs a render: one worker thread per core, each driving its own wavefront.

Every worker owns a native integrator and its ray buffers. Its loop alternates native
calls and embree calls, and both release the GIL, so the threads run in parallel.
Films stay per worker and are merged only when a snapshot is taken.
"""
from __future__ import annotations

import os
import threading
import time
import dataclasses
from dataclasses import asdict, dataclass

import numpy as np

from . import _core
from . import mlt
from .film import film_mean, film_variance, pixel_correlation
from .image_io import finite_float32
from .native_scene import NativeScene
from .scene_data import SceneData, SceneError, World

ALGORITHMS = ("pt", "bdpt", "pssmlt", "remlt")
AVAILABLE_ALGORITHMS = ("pt", "bdpt", "pssmlt", "remlt")
MIS_HEURISTICS = ("power", "balance")
PIXEL_FILTERS = ("splat", "importance")

# What settings may ask for. Past these a render cannot be useful on any machine, and the
# numbers would overflow the core's integers (a seed is 64 bits, counts are int64) or its
# allocations long before they finished; memory_needed() checks the rest against the machine.
MAX_SEED = 2**64 - 1
MAX_SPP = 2**31 - 1
MAX_TIME = 1e7                  # seconds: about 4 months
MAX_THREADS = 1024
MAX_BOUNCES = 1024              # Cycles' own limit
MAX_CHAINS = 2**22              # per worker
MAX_LEVELS = 32                 # REMLT's ladder, as the add-on's Levels property allows
MAX_BATCH = 2**22
MEMORY_SHARE = 0.5              # a render may plan to use at most this share of the RAM
STATS_WAIT = 0.02               # seconds a statistics read waits for a worker's lock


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
    # Bidirectional path tracing (bdpt): the heuristic that weights its strategies, and
    # whether to keep each strategy's own image (Renderer.strategy_images()).
    mis: str = "power"
    strategy_images: bool = False
    # Tests: 'light_tracing' or 'camera_hits' keeps one family of strategies at weight 1
    # (each is unbiased alone where it can carry all the light); 'mis' renders.
    bdpt_strategies: str = "mis"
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
    independent_level: bool = True  # remlt: the hottest level is eps = inf (mlt.py)
    independent_share: float = 0.0  # remlt: its share of the paths; 0: one per ladder step
    adapt_rounds: int = 0           # remlt: pilot rounds that place the levels (mlt.py)
    target_acceptance: float = 0.0  # with a pilot: per-level step sizes toward it; 0: off
    metropolis_weight: float = 1.0  # remlt: a Metropolis sample's MIS weight vs an independent one
    auto_split: bool = True         # remlt: the independent share and weights from the render (mlt.py)

    def validate(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise SceneError(f"unknown algorithm '{self.algorithm}' (choose from {', '.join(ALGORITHMS)})")
        if self.algorithm not in AVAILABLE_ALGORITHMS:
            raise SceneError(f"algorithm '{self.algorithm}' is not available yet")
        if self.spp is not None and not 0 < self.spp <= MAX_SPP:
            raise SceneError(f"spp must be positive, got {self.spp}" if self.spp <= 0 else
                             f"spp must be at most {MAX_SPP}, got {self.spp}")
        if self.time is not None and not (0 < self.time <= MAX_TIME):
            raise SceneError(f"time must be positive, got {self.time}" if not self.time > 0 else
                             f"time must be finite and at most {MAX_TIME:g} s, got {self.time}")
        if self.spp is None and self.time is None:
            raise SceneError("give a sample count (spp) or a time budget")
        if not 0 <= self.seed <= MAX_SEED:
            raise SceneError(f"seed must lie in 0 .. 2^64-1, got {self.seed}")
        if not 0 <= self.threads <= MAX_THREADS:
            raise SceneError(f"threads must be 0 (all cores) or positive, got {self.threads}"
                             if self.threads < 0 else
                             f"threads must be at most {MAX_THREADS}, got {self.threads}")
        if self.max_bounces is not None and not 0 <= self.max_bounces <= MAX_BOUNCES:
            raise SceneError(f"max bounces must be 0 or more, got {self.max_bounces}"
                             if self.max_bounces < 0 else
                             f"max bounces must be at most {MAX_BOUNCES}, got {self.max_bounces}")
        if not 0 < self.batch <= MAX_BATCH:
            raise SceneError(f"batch must lie in 1 .. {MAX_BATCH}, got {self.batch}")
        if self.chains > MAX_CHAINS:
            raise SceneError(f"chains must be at most {MAX_CHAINS} per worker, got {self.chains}")
        if self.algorithm == "remlt" and self.levels > MAX_LEVELS:
            raise SceneError(f"levels must be at most {MAX_LEVELS}, got {self.levels}")
        try:
            mlt.validate(self)
        except OverflowError:  # eps_ratio ** (levels - 2) past the largest float
            raise SceneError(f"the eps ladder overflows: eps ratio {self.eps_ratio} over "
                             f"{self.levels} levels") from None
        if self.mis not in MIS_HEURISTICS:
            raise SceneError(f"unknown MIS heuristic '{self.mis}' (choose from {', '.join(MIS_HEURISTICS)})")
        if self.pixel_filter not in PIXEL_FILTERS:
            raise SceneError(f"unknown pixel filter '{self.pixel_filter}' "
                             f"(choose from {', '.join(PIXEL_FILTERS)})")

    @property
    def num_threads(self) -> int:
        return self.threads or os.cpu_count() or 1


# Bytes per pixel of one worker's film: the path tracer's sum, sum of squares and count; the
# Metropolis film's sums and their derivative in b, and one more sum per level if kept.
PT_FILM_BYTES = 7 * 8
MLT_FILM_BYTES = 6 * 8
MLT_LEVEL_FILM_BYTES = 3 * 8
# Per worker slot of the wavefront (rays, shadow rays, path state), measured generously.
SLOT_BYTES = 256
# Bidirectional paths: light tracing's splat sums (4 groups, the total, its derivative
# the Metropolis film keeps) per pixel; a subpath vertex, generously; the core's cap on a
# worker's vertices (bdpt_integrator.cpp, kVertexBudget).
BDPT_SPLAT_BYTES = 6 * 3 * 8
BDPT_VERTEX_BYTES = 256
BDPT_VERTEX_BUDGET = 512 << 20
# Metropolis: one primary-sample coordinate (value, stamp and their backups); a bootstrap
# sample (radiance, pixel, I).
COORDINATE_BYTES = 16
BOOTSTRAP_SAMPLE_BYTES = 24


def memory_needed(settings: RenderSettings, pixels: int, max_bounces: int) -> int:
    """Bytes the workers' films, batches and (Metropolis) chain states and bootstraps take."""
    n = settings.num_threads
    if settings.algorithm == "bdpt":  # the camera film, light tracing's splats, two subpaths
        vertices = min(settings.batch * (2 * max_bounces + 5) * BDPT_VERTEX_BYTES, BDPT_VERTEX_BUDGET)
        return n * (pixels * (PT_FILM_BYTES + BDPT_SPLAT_BYTES) + vertices)
    if settings.algorithm not in mlt.MLT_ALGORITHMS:
        return n * (pixels * PT_FILM_BYTES + settings.batch * SLOT_BYTES)
    levels = len(mlt.ladder(settings))
    chains = max(settings.chains // levels, 1) * levels
    # As the core sizes it: the camera block, then one block per scattering (B + 2 of them).
    dims = 6 + (max_bounces + 2) * 7
    film = pixels * (MLT_FILM_BYTES + (levels * MLT_LEVEL_FILM_BYTES if settings.level_images else 0))
    bootstrap = mlt.budget(settings, pixels, n)[0]
    return n * (film + chains * (dims * COORDINATE_BYTES + SLOT_BYTES)
                + bootstrap * BOOTSTRAP_SAMPLE_BYTES)


def physical_memory() -> int:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 0


def check_memory(settings: RenderSettings, pixels: int, max_bounces: int) -> None:
    """SceneError, naming the settings to lower, when a render would need more than
    MEMORY_SHARE of this machine's memory (before anything is allocated)."""
    total = physical_memory()
    need = memory_needed(settings, pixels, max_bounces)
    if total and need > MEMORY_SHARE * total:
        what = ("threads and resolution" if settings.algorithm not in mlt.MLT_ALGORITHMS else
                "chains, threads, max bounces or spp (the bootstrap keeps a tenth of the paths)")
        raise SceneError(f"the render would need {need / 2**30:.1f} GiB, more than "
                         f"{MEMORY_SHARE:.0%} of this machine's {total / 2**30:.1f} GiB: "
                         f"lower the {what}")


@dataclass
class Snapshot:
    image: np.ndarray      # (H, W, 4) float32 RGBA, row 0 at the top
    variance: np.ndarray   # (H, W, 3) float32 variance of each pixel's mean
    samples: int           # paths recorded
    # The correlation of neighbouring pixels' estimates by offset (tempera.film.
    # pixel_correlation); None: pixels are independent (or, Metropolis, not known).
    correlation: np.ndarray | None = None


class Renderer:
    """Render one SceneData. Use run() to block, or start()/snapshot()/wait()/cancel().

    scene: a NativeScene already built from `data` (the viewport reuses parts of the last
    one across edits); None builds it here.
    first_worker, total_workers: this render's workers are numbers first_worker ..
    first_worker + threads - 1 of total_workers, each with its own seed stream and share of
    a sample budget, so that renders of disjoint ranges merge into the render of all of
    them in one process (tempera.cluster). By default: all of them, 0 .. threads - 1."""

    def __init__(self, data: SceneData, settings: RenderSettings, scene: NativeScene = None,
                 first_worker: int = 0, total_workers: int | None = None):
        settings.validate()
        if settings.max_bounces is not None:
            data.max_bounces = settings.max_bounces
            # Tempera's own limit replaces all of Cycles' Light Paths limits.
            for name in ("diffuse_bounces", "glossy_bounces", "transmission_bounces",
                         "transparent_bounces"):
                data.light_paths.pop(name, None)
        self.settings = settings
        pixels = int(data.camera.width) * int(data.camera.height) if data.camera else 0
        check_memory(settings, pixels, int(data.max_bounces))
        if settings.algorithm == "bdpt":
            limits = [f"{k} {v}" for k, v in sorted(data.light_paths.items())
                      if k.endswith("_bounces") and v < int(data.max_bounces)]
            if limits:
                data.warnings.append(f"bdpt: the per-type bounce limits ({', '.join(limits)}) are "
                                     "not followed by bidirectional paths; Max Bounces alone "
                                     "limits them")
            missing = bdpt_unsupported(data)
            if missing:
                data.warnings.append(f"bdpt: {', '.join(missing)} not supported by bidirectional "
                                     "paths yet; rendered with path tracing")
                settings = dataclasses.replace(settings, algorithm="pt", strategy_images=False)
                self.settings = settings
        splat = settings.pixel_filter == "splat"
        if settings.algorithm == "bdpt" and not splat:
            # Light tracing lands anywhere on the film: only the splatting film can take it.
            data.warnings.append("bdpt: the importance-sampled pixel filter is not supported "
                                 "(light tracing needs the splatting film); splatting instead")
            splat = True
        self.scene = scene if scene is not None else NativeScene(data, splat_filter=splat)
        # Shadow rays pass transparent surfaces (Transparent BSDF, Principled Alpha) by
        # closest-hit queries; a scene without any keeps the one occlusion query per ray.
        self._transparent_shadows = any(lobe.kind == 'transparent' for m in data.materials
                                        for lobe in m.lobes)
        n = settings.num_threads
        total = n if total_workers is None else total_workers
        if not 0 <= first_worker <= total - n:
            raise SceneError(f"workers {first_worker} .. {first_worker + n - 1} are not "
                             f"among the render's {total}")
        spp = settings.spp or 0
        if settings.algorithm in mlt.MLT_ALGORITHMS:
            self.workers = mlt.make_workers(self.scene.core, settings, n,
                                            self.scene.width * self.scene.height,
                                            first=first_worker, total=total)
        elif settings.algorithm == "bdpt":
            self.workers = [_core.BdptIntegrator(self.scene.core, seed=settings.seed, worker=w,
                                                 num_workers=total, spp=spp, capacity=settings.batch,
                                                 mis=settings.mis,
                                                 strategy_images=settings.strategy_images,
                                                 strategies=settings.bdpt_strategies)
                            for w in range(first_worker, first_worker + n)]
        else:
            self.workers = [_core.PathTracer(self.scene.core, seed=settings.seed, worker=w,
                                             num_workers=total, spp=spp, capacity=settings.batch)
                            for w in range(first_worker, first_worker + n)]
        # A worker's native state changes only inside its calls, each made holding its lock;
        # a read takes the same lock, so it sees the state between two calls (_frozen).
        self._locks = [threading.Lock() for _ in self.workers]
        self._last_frozen = [None] * len(self.workers)
        self._threads: list[threading.Thread] = []
        self._errors: list[BaseException] = []
        self._start_time = None
        self._end_time = None
        self._cancelled = False

    # -- running ---------------------------------------------------------------------
    def start(self) -> None:
        self._start_time = time.perf_counter()
        self._threads = [threading.Thread(target=self._work, args=(w, lock), daemon=True,
                                          name=f"tempera-worker-{i}")
                         for i, (w, lock) in enumerate(zip(self.workers, self._locks))]
        for t in self._threads:
            t.start()

    def _work(self, worker, lock) -> None:
        try:
            self._drive(worker, lock)
        except BaseException as e:  # surfaced by wait(); other workers are told to stop
            self._errors.append(e)
            self.cancel()

    def _drive(self, worker, lock) -> None:
        """The wavefront loop. Only the worker's own calls write its state (embree reads its
        ray buffers, which nothing else reads), and they hold its lock; stop() is atomic."""
        embree = self.scene.tracer_for(worker)     # embree, or its time slices (motion blur)
        shadow_embree = self.scene.shadow_tracer_for(worker)   # the shadow casters only
        o, d = worker.ray_origins, worker.ray_directions
        so, sd, st = worker.shadow_origins, worker.shadow_directions, worker.shadow_tfar
        no_occlusion = np.zeros(0, np.int32)
        deadline = None if self.settings.time is None else self._start_time + self.settings.time
        stopped = False
        # Bidirectional paths may still have connections queued when no ray is in flight.
        bidirectional = isinstance(worker, _core.BdptIntegrator)
        with lock:
            n = worker.start()
        # embreex returns int32 hits and occlusion flags and only reads the shadow rays'
        # tfar (an OCCLUDED query never writes it), so the buffers go in as they are: no
        # casts, no copies.
        while n or (bidirectional and worker.busy):
            prim = embree.run(o[:n], d[:n]) if n else no_occlusion
            with lock:
                m = worker.intersect_done(prim)
            if m and self._transparent_shadows:
                # Closest hits, transparent surface by surface (the copy: tfar is written);
                # every triangle, as the core passes those that cast no shadow.
                while m:
                    hits = embree.run(so[:m], sd[:m], dists=st[:m].copy())
                    with lock:
                        m = worker.shadow_hits_done(hits)
                occluded = no_occlusion
            else:
                occluded = (shadow_embree.run(so[:m], sd[:m], dists=st[:m], query="OCCLUDED") if m
                            else no_occlusion)
            with lock:
                n = worker.occlusion_done(occluded)
            if not stopped and (self._cancelled or
                                (deadline is not None and time.perf_counter() >= deadline)):
                worker.stop()  # paths in flight finish their last bounces
                stopped = True
            if n == 0 and not (bidirectional and worker.busy):
                with lock:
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
        return run_to_end(self, progress, interval)

    # -- results ---------------------------------------------------------------------
    @property
    def is_mlt(self) -> bool:
        return self.settings.algorithm in mlt.MLT_ALGORITHMS

    def _frozen(self, films: bool = False, levels: bool = False) -> list:
        """Each worker's statistics (and films, if asked), copied under its lock: one state
        of that worker, between two of its calls. Reading a running worker directly mixes
        moments: a film read while it grows, normalised by a step count read later (see
        native/tests/test_concurrent_reads.py).

        Statistics alone (the status line, progress) wait at most STATS_WAIT for a worker
        in a long call (the end of a large bootstrap takes seconds) and then use its last
        copy, so that a poll never stalls the thread that answers Esc."""
        out = []
        for i, (worker, lock) in enumerate(zip(self.workers, self._locks)):
            last = self._last_frozen[i]
            if not (films or levels) and last is not None:
                if not lock.acquire(timeout=STATS_WAIT):
                    out.append(last)
                    continue
            else:
                lock.acquire()
            try:
                frozen = FrozenWorker(worker, films and self.is_mlt, levels)
            finally:
                lock.release()
            self._last_frozen[i] = frozen
            out.append(frozen)
        return out

    def snapshot(self) -> Snapshot:
        if self.is_mlt:
            return self._mlt_snapshot()
        # The film's sums (src/film.h), pooled over workers: every one is linear in samples.
        sums, sum_sq, samples = self._film_sums(squares=True)
        return pt_snapshot(sums, sum_sq, samples, self.scene.data.filter_width,
                           self.workers[0].film_splats)

    def _film_sums(self, squares: bool = False):
        """The path tracers' film sums pooled over workers, each worker's read under its
        lock (one moment of it); with squares, also the one-pixel filter's sums of squares
        (None when the film splats) and the sample count."""
        names = ("film_sum", "film_weight_sum", "film_expected_weight", "film_count")
        bidirectional = self.settings.algorithm == "bdpt"
        if bidirectional:
            names += ("splat_sum",)
        sums, sum_sq, samples = None, None, 0
        for worker, lock in zip(self.workers, self._locks):
            with lock:
                parts = [np.array(getattr(worker, n), np.float64) for n in names]
                sq = worker.film_sum_sq if squares else None
                sq = None if sq is None else np.array(sq, np.float64)
                samples += int(np.sum(worker.film_count))
            if sums is None:
                sums, sum_sq = parts, sq
                continue
            for total, part in zip(sums, parts):
                total += part
            if sum_sq is not None:
                sum_sq += sq
        # (sum of w L, sum of w, expected sum of w, light tracing's splats per group and
        # its samples per group, or None)
        counts = sums[3].reshape(sums[3].shape[0], -1).sum(axis=1)
        sums = sums[:3] + ([sums[4], counts] if bidirectional else [None, None])
        return sums, sum_sq, samples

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
        sums, _, _ = self._film_sums()
        with np.errstate(over="ignore", invalid="ignore"):
            mean = film_mean(*sums[:3])
            if sums[3] is not None:
                mean, _ = add_light_tracing(mean, sums)
            out[..., :3] = mean
        out[..., 3] = 1.0
        if not np.isfinite(out).all():
            np.nan_to_num(out, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        return out

    def _mlt_snapshot(self) -> Snapshot:
        h, w = self.scene.height, self.scene.width
        frozen = self._frozen(films=True)
        with np.errstate(over="ignore", invalid="ignore"):
            mean, steps = mlt.combined_image(frozen, w, h)
            if steps <= 0:  # stopped (or still) in the bootstrap: show what it has found
                mean = bootstrap_image(frozen, w, h)
            image = np.empty((h, w, 4), np.float32)
            image[..., :3] = mean
        image[..., 3] = 1.0
        np.nan_to_num(image, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        # One chain run gives no per-pixel variance; estimate it across seeds instead.
        variance = np.zeros((h, w, 3), np.float32)
        samples = int(sum(f.stats()["mutations"] for f in frozen))
        return Snapshot(image, variance, samples)

    def level_images(self) -> np.ndarray | None:
        """Metropolis only: each level's own estimate (K, H, W, 3) float32, if kept."""
        if not self.is_mlt:
            return None
        frozen = self._frozen(films=True, levels=True)
        with np.errstate(over="ignore", invalid="ignore"):
            levels = mlt.level_images(frozen, self.scene.width, self.scene.height)
        return None if levels is None else finite_float32(levels)

    def strategy_images(self) -> dict | None:
        """bdpt with strategy_images: each strategy's own image {(s, t): (H, W, 3) float32},
        an unbiased estimate of the part of the image its MIS weights give it, for paths of
        up to 5 segments; their sum over s at one length is the image's paths of that length."""
        if self.settings.algorithm != "bdpt" or not self.settings.strategy_images:
            return None
        total, samples = None, 0
        for worker, lock in zip(self.workers, self._locks):
            with lock:
                sums = np.array(worker.strategy_sums, np.float64)
                samples += int(worker.stats()["paths"])
            total = sums if total is None else total + sums
        if not samples:
            total[...] = 0.0
        else:
            total /= samples
        return {st: finite_float32(total[i]) for i, st in enumerate(_core.bdpt_strategies())}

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
            fractions.append(mlt.progress(self._frozen()))
        elif s.spp is not None:
            done = sum(f.stats()["paths"] for f in self._frozen())
            cells = self.workers[0].film_count[0].size  # the sample grid, margin included
            fractions.append(done / (s.spp * cells))
        return float(min(1.0, max(fractions)))

    def stats(self) -> dict:
        pixels = self.scene.width * self.scene.height
        if not self.is_mlt:  # samples per cell of the sample grid (the margin's too)
            pixels = self.workers[0].film_count[0].size
        return render_stats(self._frozen(), self.settings, self.elapsed, pixels, self._cancelled)

    def settings_dict(self) -> dict:
        d = asdict(self.settings)
        d["max_bounces"] = self.scene.data.max_bounces
        d["threads"] = len(self.workers)
        return d


def run_to_end(render, progress=None, interval: float = 0.5) -> Snapshot:
    """start(), wait() with progress(fraction, render) every interval seconds, snapshot():
    for a Renderer, or anything with its interface (tempera.cluster.ClusterRender)."""
    render.start()
    while not render.wait(interval):
        if progress:
            progress(render.progress(), render)
    if progress:
        progress(1.0, render)
    return render.snapshot()


def bdpt_unsupported(data: SceneData) -> list:
    """What of the scene bidirectional path tracing does not model yet (its light
    subpaths and connections would get it wrong), named for the warning."""
    from .shading import is_varying

    missing = []
    if data.object_motion or (data.camera is not None and data.camera.motion):
        missing.append("motion blur")
    if any(is_varying(m.emission) for m in data.materials):
        missing.append("emission that varies over a surface")
    if any(lobe.kind == 'transparent' for m in data.materials for lobe in m.lobes):
        missing.append("transparent surfaces (Transparent BSDF, alpha)")
    defaults = _core.LightPaths()
    changed = sorted(k for k, v in data.light_paths.items()
                     if not k.endswith("_bounces") and getattr(defaults, k) != v)
    if changed:
        missing.append("the Light Paths and Film settings " + ", ".join(changed))
    if data.triangle_flags is not None and (data.triangle_flags != _core.TRI_DEFAULT).any():
        missing.append("per-object ray visibility and holdout")
    if any(m.holdout > 0 for m in data.materials):
        missing.append("the Holdout shader")
    if any(not light.cast_shadow for light in data.lights):
        missing.append("a lamp without Cast Shadow")
    w = data.world
    if isinstance(w, World):  # (not a bare colour)
        if w.sun is not None:
            missing.append("the Sky Texture's sun disc")
        if not (w.visible_camera and w.visible_diffuse and w.visible_glossy and w.visible_transmission):
            missing.append("the world's ray visibility")
    return missing


def pt_snapshot(sums, sum_sq, samples: int, filter_width: float, splats: bool) -> Snapshot:
    """The path tracer's Snapshot from its film sums (s, w, d), pooled over workers, and
    the one-pixel filter's sums of squares (None when the film splats)."""
    h, w = sums[0].shape[1:3]
    with np.errstate(over="ignore", invalid="ignore"):  # the guards below clean up
        mean = film_mean(*sums[:3])
        if len(sums) > 3 and sums[3] is not None:  # bdpt: light tracing's splats, per group
            mean, sums = add_light_tracing(mean, sums)
        var = film_variance(*sums[:3], sum_sq=sum_sq)
    image = np.empty((h, w, 4), np.float32)
    with np.errstate(over="ignore"):
        image[..., :3] = mean
    image[..., 3] = 1.0
    # The guards upstream reject non-finite paths; this keeps the promise absolute.
    np.nan_to_num(image, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
    return Snapshot(image, finite_float32(var), samples, pixel_correlation(filter_width, splats))


def render_stats(frozen, settings: RenderSettings, elapsed: float, pixels: int,
                 cancelled: bool) -> dict:
    """A render's statistics from its workers' (anything with stats(): FrozenWorker, or a
    merged cluster render's records); pixels: the cells that spp is counted over."""
    totals = {"rays": 0, "shadow_rays": 0, "paths": 0, "rejected": 0}
    for f in frozen:
        for k, v in f.stats().items():
            if k in totals:
                totals[k] += int(v)
    seconds = max(elapsed, 1e-9)
    traced = totals["rays"] + totals["shadow_rays"]
    is_mlt = settings.algorithm in mlt.MLT_ALGORITHMS
    extra = mlt.stats(frozen, seconds, settings.s2) if is_mlt else {}
    return {
        **extra,
        "algorithm": settings.algorithm,
        "elapsed": elapsed,
        "threads": len(frozen),
        "samples": totals["paths"],
        "spp": totals["paths"] / pixels,
        "rays": traced,
        "camera_and_bounce_rays": totals["rays"],
        "shadow_rays": totals["shadow_rays"],
        "rejected_paths": totals["rejected"],
        "samples_per_second": totals["paths"] / seconds,
        "rays_per_second": traced / seconds,
        "cancelled": cancelled,
    }


class FrozenWorker:
    """What tempera.mlt reads of a worker (stats(), films, steps, progress flags), copied
    in one go while the worker is between calls, so that every part is from one moment."""

    def __init__(self, worker, films: bool, levels: bool):
        self._stats = worker.stats()
        if isinstance(worker, (_core.PathTracer, _core.BdptIntegrator)):
            return
        self.steps_per_level = worker.steps_per_level
        self.generation_budget = worker.generation_budget
        self.done = worker.done
        self.in_bootstrap = worker.in_bootstrap
        self.film_area = worker.film_area
        if films:
            self.film_combined = np.array(worker.film_combined)
            self.film_combined_db = np.array(worker.film_combined_db)
            # Before the first mutation the image is the bootstrap's (see bootstrap_image).
            self.bootstrap_image = (np.array(worker.bootstrap_image)
                                    if self.steps_per_level <= 0 else None)
        if levels:
            self.film_levels = np.array(worker.film_levels)

    def stats(self) -> dict:
        return self._stats


def add_light_tracing(mean, sums):
    """Bidirectional path tracing's image: the camera film's estimate plus light tracing's
    splats over the number of samples (each sample traced one light subpath). For the
    variance, each group's light tracing estimate joins that group's film sums, so that
    film_variance's batch means see the sum of both."""
    s, w, d, splats, counts = sums
    total = counts.sum()
    if total <= 0:
        return mean, sums
    mean = mean + splats.sum(axis=0) / total
    per_group = np.where(counts > 0, 1.0 / np.maximum(counts, 1), 0.0)
    s = s + w[..., None] * (splats * per_group[:, None, None, None])
    return mean, (s, w, d, splats, counts)


def bootstrap_image(frozen, width: int, height: int) -> np.ndarray:
    """The path tracer's estimate from every worker's bootstrap samples so far: each is a
    uniform point of the film's sample area (the image, and the splatting film's margin), so
    a pixel's mean is that area * (its radiance sum) / samples."""
    n = sum(int(f.stats()["bootstrap_recorded"]) for f in frozen)
    total = np.zeros((height, width, 3))
    for f in frozen:
        total += f.bootstrap_image
    return total * (frozen[0].film_area / n) if n else total


def render(data: SceneData, settings: RenderSettings, progress=None) -> tuple[Snapshot, dict]:
    r = Renderer(data, settings)
    snap = r.run(progress)
    return snap, r.stats()
