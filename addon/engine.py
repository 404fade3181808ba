"""The Tempera RenderEngine: export, render on worker threads, and show the image converge.

Blender calls render() once per enabled view layer of each frame. The Renderer's worker
threads do the work in native code and embree, both with the GIL released; this thread
only waits on them in short joins and, between joins, answers Esc, updates the status line
and the progress bar, and copies the image into the RenderResult on the schedule in
refresh.py. The whole frame is copied each time (frame.py), because Metropolis splats land
anywhere.
"""
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import TimeoutError as FuturesTimeout
from dataclasses import dataclass

import bpy
import numpy as np

from .export import ExportCancelled, export_scene
from .frame import Frame, border_region
from . import passes
from .refresh import RefreshSchedule
from .settings import render_settings
from .status import status_line
from . import viewport_engine
from .viewport_properties import preview_settings

POLL = 0.1          # seconds between looks at test_break(): Esc stops well within 0.5 s
STOP_GRACE = 0.3    # how long a cancelled render waits for the workers' last bounces
SLOW_MERGE = 0.25   # on Esc, how long the last merge may take before it is left behind


@dataclass
class Timings:
    """Where one render() call spent its time: the console summary and the benchmark read it."""
    export: float = 0.0     # depsgraph → SceneData
    setup: float = 0.0      # SceneData → native scene and BVH
    render: float = 0.0     # workers running
    refreshes: int = 0      # image copies while rendering
    refresh: float = 0.0    # wall seconds spent on them
    refresh_cpu: float = 0.0  # CPU seconds, which is what they take from the workers
    polls: float = 0.0      # seconds spent on progress and status between joins
    final: float = 0.0      # the last image copy
    total: float = 0.0
    samples: int = 0        # paths (or proposals) recorded
    cancelled: bool = False


class TemperaRenderEngine(bpy.types.RenderEngine):
    bl_idname = "TEMPERA"
    bl_label = "Tempera"
    bl_use_preview = True                # material, light and world previews (a small budget)
    bl_use_shading_nodes_custom = False  # Cycles/EEVEE shader nodes, as the exporter reads them
    bl_use_eevee_viewport = True         # Material Preview uses EEVEE; Rendered is Tempera's

    last_timings = None  # of the latest render() call

    def __init__(self, *args, **kwargs):
        # Blender may make two engines per job: heavy state waits for render().
        super().__init__(*args, **kwargs)

    # The viewport's Rendered mode (viewport_engine.py); Blender frees the engine when the
    # view leaves that mode or closes, and the session's workers stop then.
    def view_update(self, context, depsgraph):
        viewport_engine.view_update(self, context, depsgraph)

    def view_draw(self, context, depsgraph):
        viewport_engine.view_draw(self, context, depsgraph)

    def __del__(self):
        viewport_engine.free(self)

    # bpy looks up RNA functions (test_break, update_result) before Python attributes, so
    # nothing can wrap them on the class; tests and benchmarks wrap these two instead.
    def _test_break(self) -> bool:
        return self.test_break()

    def _display(self, result, pixels: np.ndarray) -> None:
        result.layers[0].passes["Combined"].rect.foreach_set(pixels)
        self.update_result(result)

    def update_render_passes(self, scene=None, renderlayer=None):
        passes.register_passes(self, scene, renderlayer)

    def render(self, depsgraph):
        # Blender only logs an exception raised here: report it so the render fails for real.
        self._result_given = False
        try:
            self._render(depsgraph)
        except Exception as error:  # noqa: BLE001
            traceback.print_exc()
            self.report({'ERROR'}, f"Tempera: {type(error).__name__}: {error}")
        finally:
            if not self._result_given:
                self._empty_result(depsgraph)

    def _empty_result(self, depsgraph):
        """A black RenderResult for a render() that stopped before it had an image.

        Blender writes the frame after render() returns (write_still, animations) even when
        render() produced nothing, and writing a result without pixels crashes it
        (BKE_image_render_write_exr); end_result(cancel=True) crashes it the same way. A
        result begun and ended has its pixels (zeros), which Blender writes or, after an
        error report or a real Esc (G.is_break), discards.
        """
        result = self.begin_result(0, 0, self.resolution_x, self.resolution_y,
                                   layer=depsgraph.view_layer.name)
        self.end_result(result)
        self._result_given = True

    def _render(self, depsgraph):
        from tempera.renderer import Renderer
        from tempera.scene_data import SceneError

        start = time.perf_counter()
        timings = TemperaRenderEngine.last_timings = Timings()
        scene = depsgraph.scene
        self.update_stats("", "Tempera: exporting")
        try:
            settings = (preview_settings(scene) if self.is_preview else
                        render_settings(scene.tempera, frame=scene.frame_current))
            data = export_scene(depsgraph, test_break=self._test_break, frame_set=self.frame_set)
        except ExportCancelled:
            timings.cancelled = True
            self.report({'WARNING'}, "Tempera: stopped during the export, before any sample: "
                                     "the image is black")
            return
        except SceneError as error:
            self.report({'ERROR'}, str(error))
            return
        timings.export = time.perf_counter() - start
        self.update_stats("", "Tempera: building the scene")
        try:
            renderer = Renderer(data, settings)  # validates the data and builds the BVH
        except SceneError as error:
            self._warn(data.warnings)
            self.report({'ERROR'}, str(error))
            return
        self._warn(data.warnings)
        if not renderer.scene.has_light:
            self.report({'WARNING'}, "the scene has no lights: the image is black")
        timings.setup = time.perf_counter() - start - timings.export

        passes.add_passes(self, depsgraph.view_layer)
        result = self.begin_result(0, 0, self.resolution_x, self.resolution_y,
                                   layer=depsgraph.view_layer.name)
        self._result_given = True
        try:
            self._run(renderer, result, scene.render, timings)
            region = border_region(scene.render, renderer.scene.width, renderer.scene.height)
            self._warn(passes.finish_result(result, renderer, depsgraph.view_layer, region,
                                            trace=not timings.cancelled))
        finally:
            self.end_result(result)
            passes.stamp_metadata(self, renderer, bpy.path.basename(bpy.data.filepath) or
                                  "untitled", timings.export)
            timings.total = time.perf_counter() - start
            if bpy.app.background:
                print(f"Tempera: {depsgraph.view_layer.name}, frame {scene.frame_current}: "
                      f"{status_line(renderer.stats(), 1.0)} (export {timings.export:.2f} s, "
                      f"setup {timings.setup:.2f} s, {timings.refreshes} refreshes "
                      f"{timings.refresh:.2f} s)")

    def _run(self, renderer, result, render, timings):
        width, height = renderer.scene.width, renderer.scene.height
        frame = Frame(width, height, border_region(render, width, height))
        schedule = RefreshSchedule()
        spp = renderer.settings.spp
        # Films are merged on a helper thread (numpy releases the GIL), so that this thread
        # keeps answering Esc while a merge takes long (Metropolis films at 1080p: ~1 s).
        merger = ThreadPoolExecutor(1, thread_name_prefix="tempera-refresh")
        merging = None      # the merge in progress: a Future of (pixels, cpu s, wall s)
        merge_began = 0.0   # renderer.elapsed when it began
        shown = False       # whether any refresh reached Blender
        finished = False
        renderer.start()
        try:
            while not renderer.wait(POLL):  # a join: the GIL is free for the workers
                if self._test_break():
                    renderer.cancel()
                    timings.cancelled = True
                    renderer.wait(STOP_GRACE)
                    break
                t = time.perf_counter()
                progress = renderer.progress()
                self.update_progress(progress)
                self.update_stats("", status_line(renderer.stats(), progress, spp))
                timings.polls += time.perf_counter() - t
                if merging is not None and merging.done():
                    pixels, cpu, wall = merging.result()
                    t, display_cpu = time.perf_counter(), time.thread_time()
                    self._display(result, pixels)
                    schedule.done(merge_began, cpu + time.thread_time() - display_cpu)
                    timings.refresh += wall + time.perf_counter() - t
                    shown, merging = True, None
                elif merging is None and schedule.due(renderer.elapsed):
                    merge_began = renderer.elapsed
                    merging = merger.submit(frame.fill_measured, renderer)
            finished = True
        finally:
            if not finished:  # an error: stop the workers too
                renderer.cancel()
            stopped = timings.cancelled or not finished
            timings.render = renderer.elapsed
            timings.samples = int(renderer.stats().get("samples", 0))
            t = time.perf_counter()
            self._finish(result, frame, renderer, merger, merging, stopped and shown)
            merger.shutdown(wait=False)
            timings.final = time.perf_counter() - t
            timings.refreshes, timings.refresh_cpu = schedule.count, schedule.cpu
        self.update_progress(1.0)
        self.update_stats("", status_line(renderer.stats(), 1.0, spp))

    def _finish(self, result, frame, renderer, merger, merging, hurry):
        """Hand Blender the render's last image. In a `hurry` (Esc or an error, after a
        refresh was shown) a merge gets SLOW_MERGE seconds, and one that needs longer is
        left behind (it writes only the frame's buffer): the Render Result then keeps the
        last refresh, and the stop stays well within half a second."""
        if merging is not None:  # a refresh in flight
            try:
                pixels = merging.result(timeout=SLOW_MERGE if hurry else None)[0]
            except FuturesTimeout:
                return
            if hurry:  # as fresh as a new merge would be
                self._display(result, pixels)
                return
        if not hurry:
            self._display(result, frame.fill(renderer))
            return
        try:
            self._display(result, merger.submit(frame.fill, renderer).result(timeout=SLOW_MERGE))
        except FuturesTimeout:
            pass

    def _warn(self, messages):
        for message in messages:
            self.report({'WARNING'}, message)
