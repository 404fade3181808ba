"""One frame, or many, rendered on a Dask cluster (dask.distributed): the client's side.

A frame is split into shares, one per Dask worker: share i renders workers
first_i .. first_i + threads_i - 1 of a render of sum(threads) workers (tempera.Renderer's
worker numbers), each worker with its own seed stream and share of a sample budget (a time
budget: every share renders for that time). The scene is exported once, by the caller,
and sent as a SceneData (scattered once; workers pass it on among themselves); workers need
the tempera package and neither bpy, Blender nor the .blend. Their sums merge into exactly
the render of all the workers in one process (tempera.cluster_state).

A share is a Dask actor (tempera.cluster_share.Share): the client polls it for progress,
pulls its sums for a preview or at the end, and cancels it. A share whose worker dies is
lost, and only it: the render completes from the others, its last pulled sums (if a preview
pulled any) are kept, and messages says so. Dask is the scheduler and the protocol; nothing
here opens a socket of its own. docs/CLUSTER.md: running it on a real cluster, and sizes.
"""
from __future__ import annotations

import os
import time
from concurrent.futures import TimeoutError as FutureTimeout

import numpy as np

from .cluster_state import RenderState, merge
from .renderer import RenderSettings, Snapshot, run_to_end
from .scene_data import SceneData, SceneError

CONNECT_TIMEOUT = 5.0   # seconds to reach a scheduler before giving up with a clear error
WORKERS_TIMEOUT = 30.0  # seconds to wait for a scheduler's first worker
POLL_TIMEOUT = 30.0     # a share's poll (a few kB) that takes longer: its worker is gone
STATE_TIMEOUT = 600.0   # a pull of a share's films (tens of MB at 1080p, see CLUSTER.md)


class ClusterError(SceneError):
    """The cluster cannot render: unreachable, no workers, or a worker's failure."""


def connect(scheduler: str | None = None, workers: int | None = None,
            threads_per_worker: int | None = None, timeout: float = CONNECT_TIMEOUT):
    """A distributed.Client: to the scheduler at an address, or to a new LocalCluster of
    `workers` processes (threads_per_worker each; default, the cores shared out). The
    caller closes it (and its cluster: client.cluster, when it made one)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ClusterError("cluster rendering needs Dask: pip install dask distributed") from None
    if scheduler:
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as e:
            raise ClusterError(f"cannot reach the Dask scheduler at {scheduler} within "
                               f"{timeout:g} s ({type(e).__name__}: {e})") from None
        try:
            client.wait_for_workers(1, timeout=WORKERS_TIMEOUT)
        except (TimeoutError, OSError):
            client.close()
            raise ClusterError(f"the Dask scheduler at {scheduler} has no workers "
                               f"(waited {WORKERS_TIMEOUT:g} s)") from None
        return client
    if not workers or workers < 1:
        raise ClusterError("give a scheduler address or a number of local workers")
    threads = threads_per_worker or max(1, (os.cpu_count() or 1) // workers)
    cluster = LocalCluster(n_workers=workers, threads_per_worker=threads, processes=True,
                           dashboard_address=None)
    return Client(cluster)


def _workers(client) -> dict:
    """Address -> thread count of every worker the scheduler knows now, in a fixed order."""
    info = client.scheduler_info(n_workers=-1)["workers"]
    return {a: int(w["nthreads"]) for a, w in sorted(info.items())}


class ClusterRender:
    """Render one SceneData on a Dask cluster, with Renderer's interface: run() to block,
    or start() / wait() / snapshot() / image() / progress() / stats() / cancel().

    client: a distributed.Client (connect() makes one); the render uses every worker it
    has at start(). settings.threads, if set, is each share's thread count; otherwise each
    takes its Dask worker's thread count."""

    def __init__(self, data: SceneData, settings: RenderSettings, client):
        settings.validate()
        if settings.level_images:
            raise ClusterError("level images are not merged across a cluster: render them "
                               "in one process")
        data.validate()  # the scene's errors here, before anything travels
        self.data, self.settings, self.client = data, settings, client
        self.shares: list[_ShareHandle] = []
        self.messages: list[str] = []
        self.timings = {}         # seconds: transfer (scene out, shares built), gather, merge
        self.bytes_per_state = 0  # one share's films, as pulled
        self.has_light = True
        self._start = self._end = None
        self._cancelled = False
        self._error: str | None = None
        self._final: RenderState | None = None

    # -- running ---------------------------------------------------------------------
    def prepare(self) -> None:
        """Send the scene and build every share (a scene the core refuses fails here);
        start() does it first when not done yet."""
        if self.shares:
            return
        t0 = time.perf_counter()
        workers = _workers(self.client)
        if not workers:
            raise ClusterError("the cluster has no workers")
        threads = {a: self.settings.threads or n for a, n in workers.items()}
        total = sum(threads.values())
        scene = self.client.scatter(self.data, hash=False)
        from .cluster_share import Share

        first = 0
        for address, n in threads.items():
            settings = _with_threads(self.settings, n)
            future = self.client.submit(Share, scene, settings, first, total, actor=True,
                                        workers=[address], allow_other_workers=False,
                                        pure=False)
            self.shares.append(_ShareHandle(address, first, n, future))
            first += n
        for share in self.shares:
            try:
                share.actor = share.future.result()
            except Exception as e:  # noqa: BLE001 - a bad scene fails every share alike
                self._release()
                raise ClusterError(f"worker {share.address} cannot render the scene: "
                                   f"{type(e).__name__}: {e}") from None
        warnings, has_light = self.shares[0].actor.info().result()
        self.data.warnings += [w for w in warnings if w not in self.data.warnings]
        self.has_light = bool(has_light)
        self.timings["transfer"] = time.perf_counter() - t0

    def start(self) -> None:
        if self._start is not None:
            raise ClusterError("this render has started already")
        self.prepare()
        self._start = time.perf_counter()
        for f in [s.actor.start() for s in self.shares]:
            f.result()

    def wait(self, timeout: float | None = None) -> bool:
        """True when every share has finished (or is lost). Raises ClusterError, after every
        share has stopped, when a share's worker thread failed (the others' sums are kept)."""
        end = None if timeout is None else time.perf_counter() + timeout
        while True:
            self._poll()
            live = [s for s in self.shares if s.alive and not s.done]
            if not live:
                break
            if end is not None and time.perf_counter() >= end:
                return False
            time.sleep(0.05 if end is None else min(0.05, max(0.0, end - time.perf_counter())))
        if self._final is None:
            self._finish()
        if self._error:
            raise ClusterError(self._error)
        return True

    def _poll(self) -> None:
        live = [s for s in self.shares if s.alive and not s.done]
        calls = [(s, s.actor.poll()) for s in live]
        for share, call in calls:
            try:
                share.last_poll = call.result(timeout=POLL_TIMEOUT)
            except Exception as e:  # noqa: BLE001 - the worker, or the way to it, is gone
                self._lose(share, e)
                continue
            share.done = share.last_poll.done
            if share.last_poll.error and not self._error:
                self._error = f"worker {share.address}: {share.last_poll.error}"
                self.cancel()

    def _lose(self, share, error) -> None:
        share.alive = False
        kept = (f"its last preview ({share.last_state.samples or sum(int(p['paths']) for p in share.last_state.worker_stats)} "
                f"samples) is kept" if share.last_state is not None else "nothing of it is kept")
        self.messages.append(
            f"worker {share.address} was lost ({type(error).__name__}); its share of the "
            f"render ({share.threads} of {self._total_threads()} threads) is missing and "
            f"{kept}; the image is from the other {sum(s.alive for s in self.shares)} "
            f"share(s)")

    def _total_threads(self) -> int:
        return sum(s.threads for s in self.shares)

    def _finish(self) -> None:
        self._end = time.perf_counter()
        t0 = time.perf_counter()
        self._pull()
        self.timings["gather"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        self._final = self._merged()
        self.timings["merge"] = time.perf_counter() - t1
        self._release()

    def _pull(self) -> None:
        """Every live share's films now (kept per share, for a lost share's sake)."""
        calls = [(s, s.actor.state()) for s in self.shares if s.alive]
        for share, call in calls:
            try:
                share.last_state = call.result(timeout=STATE_TIMEOUT)
                self.bytes_per_state = max(self.bytes_per_state, share.last_state.nbytes)
            except Exception as e:  # noqa: BLE001
                self._lose(share, e)

    def _merged(self) -> RenderState | None:
        states = [s.last_state for s in self.shares if s.last_state is not None]
        if not states:
            return None
        merged = merge(states)
        merged.cancelled = self._cancelled
        return merged

    def _release(self) -> None:
        closes = []
        for s in self.shares:
            if s.alive and s.actor is not None:
                try:
                    closes.append(s.actor.close())
                except Exception:  # noqa: BLE001 - already gone
                    pass
        for c in closes:
            try:
                c.result(timeout=POLL_TIMEOUT)
            except Exception:  # noqa: BLE001
                pass
        for s in self.shares:
            s.actor = None
            s.future.release()

    def cancel(self) -> None:
        self._cancelled = True
        calls = []
        for s in self.shares:
            if s.alive and s.actor is not None and not s.done:
                try:
                    calls.append(s.actor.cancel())
                except Exception:  # noqa: BLE001
                    pass
        for c in calls:
            try:
                c.result(timeout=POLL_TIMEOUT)
            except Exception:  # noqa: BLE001 - a lost worker shows in the next poll
                pass

    def run(self, progress=None, interval: float = 0.5) -> Snapshot:
        return run_to_end(self, progress, interval)

    # -- results ---------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """The merged image: final after wait(), otherwise a preview pulled from every
        share now (each share's films travel: see bytes_per_state)."""
        if self._final is None and any(s.alive for s in self.shares):
            self._pull()
        state = self._final or self._merged()
        if state is None:
            h, w = int(self.data.camera.height), int(self.data.camera.width)
            return Snapshot(np.zeros((h, w, 4), np.float32), np.zeros((h, w, 3), np.float32), 0)
        return state.snapshot()

    def image(self, out: np.ndarray | None = None) -> np.ndarray:
        image = self.snapshot().image
        if out is None:
            return image
        out[...] = image
        return out

    def _latest(self) -> RenderState | None:
        if self._final is not None:
            return self._final
        states = [s.last_poll if s.alive or s.last_state is None else s.last_state
                  for s in self.shares]
        states = [s for s in states if s is not None]
        return merge(states) if states else None  # a poll has no films: statistics alone

    @property
    def elapsed(self) -> float:
        if self._start is None:
            return 0.0
        return (self._end or time.perf_counter()) - self._start

    def progress(self) -> float:
        states = [s.last_poll for s in self.shares if s.alive and s.last_poll is not None]
        if not states:
            return 1.0 if self._final is not None else 0.0
        live = [1.0 if s.done else s.progress for s in states]
        if self.settings.spp is not None and self.settings.algorithm == "pt":
            # Each share's own fraction of its part of the sample budget.
            mine = sum(s.threads for s in self.shares if s.alive)
            paths = sum(int(p["paths"]) for st in states for p in st.worker_stats)
            cells = states[0].cells
            total = self.settings.spp * cells * mine / max(self._total_threads(), 1)
            return float(min(1.0, paths / total)) if total else 0.0
        return float(min(live))

    def stats(self) -> dict:
        state = self._latest()
        if state is None:
            return {"algorithm": self.settings.algorithm, "elapsed": self.elapsed, "spp": 0.0,
                    "samples": 0, "rays_per_second": 0.0, "samples_per_second": 0.0,
                    "rays": 0, "rejected_paths": 0, "threads": 0, "cancelled": self._cancelled}
        stats = state.stats(self.elapsed)
        stats["cancelled"] = self._cancelled
        stats["cluster_shares"] = len(self.shares)
        stats["cluster_lost_shares"] = sum(not s.alive for s in self.shares)
        stats["cluster_seconds"] = dict(self.timings)
        if self.messages:
            stats["cluster_message"] = "; ".join(self.messages)
        return stats

    def settings_dict(self) -> dict:
        from dataclasses import asdict
        d = asdict(self.settings)
        d["max_bounces"] = self.data.max_bounces if self.settings.max_bounces is None \
            else self.settings.max_bounces
        d["threads"] = self._total_threads()
        return d

    def close(self) -> None:
        if self._final is None and self.shares:
            self.cancel()
            self._release()


class _ShareHandle:
    def __init__(self, address, first, threads, future):
        self.address, self.first, self.threads, self.future = address, first, threads, future
        self.actor = None
        self.alive = True
        self.done = False
        self.last_poll: RenderState | None = None
        self.last_state: RenderState | None = None


def _with_threads(settings: RenderSettings, threads: int) -> RenderSettings:
    import dataclasses
    return dataclasses.replace(settings, threads=threads)


def render_frames(client, frames, on_frame=None) -> list:
    """Whole frames spread over the cluster, one Dask task each (a frame whose worker dies is
    run again on another, as Dask does for any task). frames: an iterable of (frame,
    SceneData, RenderSettings), each sent as soon as it is exported. on_frame(frame,
    RenderState) is called in the order the frames finish; returns the failures as
    (frame, message)."""
    from distributed import as_completed

    from .cluster_share import render_frame

    pending = {}
    done = as_completed()
    failures = []
    for frame, data, settings in frames:
        settings.validate()
        data.validate()
        future = client.submit(render_frame, client.scatter(data, hash=False), settings,
                               pure=False, key=f"tempera-frame-{frame}-{id(data)}")
        pending[future.key] = frame
        done.add(future)
    for future in done:
        frame = pending[future.key]
        try:
            state = future.result()
        except Exception as e:  # noqa: BLE001 - that frame fails, the others go on
            failures.append((frame, f"{type(e).__name__}: {e}"))
            continue
        finally:
            future.release()
        if on_frame:
            on_frame(frame, state)
    return failures
