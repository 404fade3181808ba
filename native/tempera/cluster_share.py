"""What a cluster's worker runs: one share of a frame, or a whole frame (tempera.cluster).

It needs the tempera package and its core, and neither bpy nor Blender nor the .blend: the
scene arrives as a SceneData (numpy arrays and plain records, textures included), exported
once on the machine that holds the .blend. Nothing here imports Dask either; the client
runs these through it (a Share is a Dask actor, render_frame a Dask task).
"""
from __future__ import annotations

import dataclasses
import os

from .cluster_state import RenderState, state_of
from .renderer import Renderer, RenderSettings
from .scene_data import SceneData


def worker_threads() -> int:
    """The render threads a share takes by default: the Dask worker's own thread count
    (dask worker --nthreads), or this machine's cores outside a Dask worker."""
    try:
        from distributed import get_worker
        return int(get_worker().state.nthreads)
    except (ImportError, ValueError, AttributeError):
        return os.cpu_count() or 1


class Share:
    """Workers first .. first + threads - 1 of a render of total_workers, on one machine.

    Built stopped (start() starts it), so that a share rebuilt elsewhere after its machine
    died renders nothing unless asked. Every method returns at once; the client polls."""

    def __init__(self, data: SceneData, settings: RenderSettings, first_worker: int,
                 total_workers: int):
        self.renderer = Renderer(data, settings, first_worker=first_worker,
                                 total_workers=total_workers)
        self.warnings = list(data.warnings)
        self.has_light = self.renderer.scene.has_light
        self.error: str | None = None

    def info(self) -> tuple[list, bool]:
        """The scene's warnings (the core's lamp checks add to the exporter's), and whether
        anything emits."""
        return self.warnings, self.has_light

    def start(self) -> None:
        self.renderer.start()

    def poll(self) -> RenderState:
        """Statistics and progress (a few kB); error names a worker thread's failure."""
        return self._report(films=False)

    def state(self) -> RenderState:
        """The share's sums now (films: 56 bytes a pixel for path tracing, 48 Metropolis)."""
        return self._report(films=True)

    def _report(self, films: bool) -> RenderState:
        self._check()
        state = state_of(self.renderer, films=films)
        state.error, state.warnings = self.error, self.warnings
        return state

    def cancel(self) -> None:
        self.renderer.cancel()

    def close(self) -> None:
        """Stop and wait for the threads, before the actor (and the native state) is freed."""
        self.renderer.cancel()
        self._check(wait=None)

    def _check(self, wait: float | None = 0.0) -> None:
        if self.error is not None or not self.renderer._threads:
            return
        try:
            self.renderer.wait(wait)
        except Exception as e:  # noqa: BLE001 - reported to the client, which stops the rest
            self.error = f"{type(e).__name__}: {e}"


def render_frame(data: SceneData, settings: RenderSettings) -> RenderState:
    """One whole frame on this worker, its threads the worker's unless settings name them.
    A worker thread's failure raises here, and the client reports it for that frame."""
    if not settings.threads:
        settings = dataclasses.replace(settings, threads=worker_threads())
    renderer = Renderer(data, settings)
    renderer.run()
    state = state_of(renderer)
    state.warnings = list(data.warnings)
    return state
