"""The viewport's render: one session per Rendered view, driven by view_update and view_draw.

Blender's thread only reads what changed (viewport_edits.py) and queues it; it never waits
for the render. The session's own thread stops the workers, applies the queued edits to the
scene (viewport_scene.py), rebuilds only what they invalidate, and restarts the
accumulation: first quick passes of one sample per pixel at 1/divider of the resolution and
then at twice the pixels along each side, up to half of it, then the progressive pass to the viewport's sample count or time. Images are merged (and put through
the display transform) on a merge thread of their own, so that a change is seen at once
even while a full-size merge takes long, and handed over whole (take_image): drawing
copies nothing but the finished pixels.

Each change's latency (from the moment Blender hands it over to the first image that shows
it) and the time Blender's thread spent in each call are recorded for the tests and
docs/ENGINE.md.
"""
import threading
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

from tempera import SceneError
from tempera.color_management import DisplayView

from .refresh import RefreshSchedule
from .viewport_edits import FullExport, full_export, read_edits
from .viewport_image import display_pixels
from .viewport_scene import ViewportScene
from .viewport_updates import classify
from .viewport_view import camera_key, divided

# Refreshes of the progressive pass: soon, then at a growing interval (refresh.py). The
# first waits for half a second: the 1/2 pass is on screen by then, and while the user drags
# (a change every few tens of ms) no full-size merge (960x540: 4 films of 4 groups, 0.1-0.3 s
# of CPU) competes with the quick passes.
FIRST_REFRESH = 0.5
REFRESH_GROWTH = 1.5
REFRESH_CAP = 2.0
REFRESH_BUDGET = 0.05   # of one core
POLL = 0.01             # seconds the session thread sleeps between looks at its renderer


@dataclass
class ViewportImage:
    pixels: object          # flat float32 RGBA, bottom row first (viewport_image.py)
    width: int
    height: int
    placement: object       # viewport_view.Placement in the region
    generation: int         # which restart it belongs to
    samples: float          # samples per pixel in it
    final: bool             # the progressive pass has finished


@dataclass
class Pass:
    camera: object
    settings: object        # RenderSettings


class ViewportSession:
    def __init__(self, settings, divider: int = 1, display=None):
        """display: (OCIO config path, tempera ViewSettings) of the view transform, or None
        for scene-linear pixels."""
        self._lock = threading.Condition()
        self._pending = []          # ("data", ...), ("edits", [...]), ("view", ...), ("settings", ...)
        self._closed = False
        self._image = None          # the latest ViewportImage, not yet taken
        self._generation = 0
        self._changed_at = None     # perf_counter of the oldest change the next image answers
        self._change_kinds = set()
        self.settings, self.divider, self.display = settings, divider, display
        self._display_view = None
        self.catalog = None
        self._export_key = None
        self.camera = self.placement = None
        self.error = None           # the last SceneError or failure, for the status line
        self.warnings = []
        self.latencies = []         # (kinds, seconds from change to its first image)
        self.restarts = []          # per restart, seconds: stop, edits, native, first image
        self.ui_seconds = []        # (call, seconds) spent on Blender's thread
        self.status = "Tempera: waiting for the scene"
        self.samples = 0.0
        self.finished = False
        self._thread = threading.Thread(target=self._run, name="tempera-viewport", daemon=True)
        self._thread.start()

    # -- Blender's thread ------------------------------------------------------------
    def sync(self, depsgraph) -> None:
        """view_update: queue what the depsgraph says changed (everything, the first time)."""
        start = time.perf_counter()
        key = export_key(depsgraph.scene)
        if self.catalog is None or key != self._export_key:
            self._export_key = key
            self._full(depsgraph, start, "export")
        else:
            changes = classify(depsgraph)
            if not changes.empty:
                self._apply(changes, depsgraph, start)
        self.ui_seconds.append(("sync", time.perf_counter() - start))

    def _apply(self, changes, depsgraph, start):
        try:
            edits, warnings = read_edits(changes, depsgraph, self.catalog)
        except FullExport:
            self._full(depsgraph, start, "export")
            return
        except Exception:  # noqa: BLE001 (a bug in an in-place edit: a full export is right)
            traceback.print_exc()
            self._full(depsgraph, start, "export")
            return
        kinds = {edit[0] for edit in edits}
        if changes.camera:
            kinds.add("camera")   # the scene camera: view_draw reads it with the view
        if edits:
            for message in set(warnings) - set(self.warnings):
                print(f"Tempera viewport: {message}")
            self.warnings = list(dict.fromkeys(self.warnings + warnings))
            self._queue(("edits", edits), start, kinds)

    def _full(self, depsgraph, start, kind):
        try:
            data, self.catalog, matrices = full_export(depsgraph)
        except SceneError as error:
            self.error = str(error)
            return
        self.warnings = list(data.warnings)
        for message in self.warnings:   # the viewport has no report(): the console has them
            print(f"Tempera viewport: {message}")
        self._queue(("data", data, matrices), start, {kind})

    def set_view(self, camera, placement) -> None:
        """view_draw: the view's camera now; a different one restarts the accumulation."""
        start = time.perf_counter()
        if camera_key(camera) != camera_key(self.camera) or placement != self.placement:
            self.camera, self.placement = camera, placement
            self._queue(("view", camera, placement), start, {"view"})
        self.ui_seconds.append(("view", time.perf_counter() - start))

    def set_settings(self, settings, divider: int, display=None) -> None:
        """New viewport settings (a Scene update): restart only if they differ."""
        start = time.perf_counter()
        if (settings, divider, display) != (self.settings, self.divider, self.display):
            self.settings, self.divider, self.display = settings, divider, display
            self._queue(("settings", settings, divider, display), start, {"settings"})

    def take_image(self):
        """The newest image not taken yet, or None."""
        with self._lock:
            image, self._image = self._image, None
        return image

    @property
    def has_new_image(self) -> bool:
        return self._image is not None

    @property
    def rendering(self) -> bool:
        """Whether more images are coming without a change."""
        return self._renderer is not None or bool(self._pending) or bool(self._merges)

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """The view closed: stop at once (the thread joins the workers on its own)."""
        with self._lock:
            self._closed = True
            renderer = self._renderer
            self._lock.notify()
        if renderer is not None:
            renderer.cancel()

    def join(self, timeout=None) -> bool:
        self._thread.join(timeout)
        return not self._thread.is_alive()

    def _queue(self, item, start, kinds):
        with self._lock:
            self._pending.append(item)
            if self._changed_at is None:
                self._changed_at = start
            self._change_kinds |= kinds
            self._lock.notify()

    # -- the session's thread --------------------------------------------------------
    _renderer = None
    _merges = ()
    _retiring = ()

    def _run(self):
        self._scene = None
        self._merger = ThreadPoolExecutor(1, thread_name_prefix="tempera-viewport-merge")
        self._merges = []           # (Future of (image, stats, cpu s), elapsed, scheduled)
        self._retiring = []         # cancelled renderers whose workers are still winding down
        self._settings = (self.settings, self.divider, self.display)
        self._display_key = None
        self._passes = []
        self._schedule = None
        try:
            while True:
                with self._lock:
                    if not self._pending and not self._closed:
                        busy = self._renderer is not None or self._merges or self._retiring
                        self._lock.wait(POLL if busy else None)
                    if self._closed:
                        break
                    pending, self._pending = self._pending, []
                    changed_at, kinds = self._changed_at, self._change_kinds
                    self._changed_at, self._change_kinds = None, set()
                if pending:
                    self._restart(pending, changed_at, kinds)
                if self._renderer is not None:
                    self._advance()
                self._collect()
                self._reap()
        except Exception as error:  # noqa: BLE001 (a bug: say so, stop rendering)
            traceback.print_exc()
            self.error = f"{type(error).__name__}: {error}"
        finally:
            self._stop()
            self._merger.shutdown(wait=True, cancel_futures=True)
            self._merges = []
            self._scene = None   # the native records go with the thread

    def _stop(self):
        """Stop every renderer and wait for its workers (the session ends)."""
        self._retire()
        for renderer in self._retiring:
            try:
                renderer.wait()
            except Exception:  # noqa: BLE001 (its error no longer matters)
                pass
        self._retiring = []

    def _retire(self):
        """Tell the running renderer to stop, without waiting: its workers finish the paths
        in flight (10-90 ms here) while the next pass is being built. They read only what
        they were built with: the arrays an edit replaces stay referenced by their
        NativeScene (ViewportScene.native), and an in-place move changes only vertex
        values under them, in an image nobody will see."""
        renderer, self._renderer = self._renderer, None
        if renderer is not None:
            renderer.cancel()
            self._retiring.append(renderer)

    def _reap(self):
        """Forget the retired renderers whose workers have ended."""
        alive = []
        for renderer in self._retiring:
            try:
                if not renderer.wait(0.0):
                    alive.append(renderer)
            except Exception:  # noqa: BLE001 (a retired render's error no longer matters)
                pass
        self._retiring = alive

    def _restart(self, pending, changed_at, kinds):
        t0 = time.perf_counter()
        self._retire()
        t1 = time.perf_counter()
        self._timing = {"stop": t1 - t0}
        self.restarts.append(self._timing)
        for item in pending:
            if item[0] == "data":
                self._scene = ViewportScene(item[1], item[2])
            elif item[0] == "edits" and self._scene is not None:
                for name, *args in item[1]:
                    getattr(self._scene, name)(*args)
            elif item[0] == "view":
                self._view = item[1:]
            elif item[0] == "settings":
                self._settings = item[1:]
        self._generation += 1
        self._timing["edits"] = time.perf_counter() - t1
        self._latency = (sorted(kinds), changed_at)
        camera = getattr(self, "_view", (None, None))[0]
        if self._scene is None or camera is None:
            return      # the first view_draw brings the camera
        settings, divider, display = self._settings
        if display != self._display_key:
            self._display_view = None if display is None else DisplayView(*display)
            self._display_key = display
        self._passes = first_passes(camera, settings, divider) + [Pass(camera, settings)]
        self.error = None
        self._next_pass()

    def _next_pass(self):
        from tempera.renderer import Renderer

        if not self._passes:
            return
        step = self._passes.pop(0)
        start = time.perf_counter()
        try:
            if step.settings.max_bounces is not None:
                self._scene.data.max_bounces = step.settings.max_bounces
            native = self._scene.native(step.camera, step.settings.pixel_filter == "splat")
            self._renderer = Renderer(self._scene.data, step.settings, scene=native)
        except SceneError as error:
            self.error, self._passes = str(error), []
            return
        self._schedule = RefreshSchedule(FIRST_REFRESH, REFRESH_GROWTH, REFRESH_CAP,
                                         REFRESH_BUDGET)
        self._timing.setdefault("native", time.perf_counter() - start)
        self._renderer.start()

    def _advance(self):
        renderer = self._renderer
        try:
            finished = renderer.wait(0.0)
        except Exception as error:  # noqa: BLE001 (a worker failed: show it, keep Blender)
            self.error, self._renderer, self._passes = f"{type(error).__name__}: {error}", None, []
            return
        if finished and self._passes:
            # The quick pass: small, so merged here and shown before the next pass is built.
            self._renderer = None
            image, stats, _ = self._merge_now(renderer, False)
            self._publish(image, stats)
            self._next_pass()
        elif finished:
            self._merge(renderer, final=True, scheduled=False)
            self._renderer = None
            self._scene.merge_bvh()   # idle now: the next accumulation gets one BVH
        elif not self._merges and self._schedule.due(renderer.elapsed):
            self._merge(renderer, final=False, scheduled=True)

    def _merge(self, renderer, final, scheduled):
        """Merge the films into display pixels on the merge thread, so that this thread
        sees the next change at once even while a full-size merge takes long."""
        # What the image belongs to is taken now: a restart may come before the merge runs.
        future = self._merger.submit(self._merge_now, renderer, final, self._generation,
                                     self._view[1], self._display_view)
        self._merges.append((future, renderer.elapsed, scheduled))

    def _merge_now(self, renderer, final, generation=None, placement=None, view=None):
        """(ViewportImage, stats, CPU seconds) of the renderer's image now."""
        if generation is None:
            generation, placement, view = self._generation, self._view[1], self._display_view
        cpu = time.thread_time()
        pixels = display_pixels(renderer.image(), view)
        stats = renderer.stats()
        image = ViewportImage(pixels, renderer.scene.width, renderer.scene.height,
                              placement, generation, float(stats["spp"]), final)
        return image, stats, time.thread_time() - cpu

    def _collect(self):
        """Publish the merges that have finished, in order; those of an earlier restart
        are dropped."""
        while self._merges and self._merges[0][0].done():
            future, began, scheduled = self._merges.pop(0)
            image, stats, cpu = future.result()
            if image.generation != self._generation:
                continue
            if scheduled and self._schedule is not None:
                self._schedule.done(began, cpu)
            self._publish(image, stats)

    def _publish(self, image, stats):
        with self._lock:
            self._image = image
        kinds, changed_at = self._latency
        if changed_at is not None:
            self.latencies.append((kinds, time.perf_counter() - changed_at))
            self._timing["image"] = time.perf_counter() - changed_at
            self._latency = (kinds, None)
        self.samples, self.finished = image.samples, image.final
        self.status = (f"Tempera | {stats['algorithm'].upper()} | "
                       f"{image.samples:.0f} samples" + (" | done" if image.final else ""))


def first_passes(camera, settings, divider):
    """One path-traced sample per pixel at 1/divider of the resolution, then at twice as
    many pixels along each side, up to half the full resolution (divider 8: 1/8, 1/4, 1/2)."""
    quick = replace(settings, spp=1, time=None, algorithm="pt")
    passes = []
    while divider > 1:
        passes.append(Pass(divided(camera, divider), quick))
        divider //= 2
    return passes


def export_key(scene):
    """The scene settings that SceneData holds beyond its objects (bounces, pixel filter):
    a change of them re-exports."""
    cycles = getattr(scene, "cycles", None)
    props = scene.tempera
    return (getattr(cycles, "max_bounces", None), getattr(cycles, "filter_width", None),
            getattr(cycles, "pixel_filter_type", None), props.use_cycles_bounces,
            props.max_bounces)
