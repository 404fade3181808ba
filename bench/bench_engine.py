"""The engine path's overhead against render.py's, on the Cornell box.

    .venv/bin/python bench/bench_engine.py [--seconds 10] [--repeats 2] [--json out.json]

Measures, at the file's 128x128 and at 1920x1080:
- export time (depsgraph → SceneData) and setup (native scene, BVH) on each path;
- the cost of one display refresh at 1920x1080: Renderer.image() into the flipped buffer,
  with and without workers running, against Renderer.snapshot(), which render.py uses;
- for a time-budgeted render, the fraction of the wall time not spent rendering, for
  render.py's path (in process) and for bpy.ops.render.render with the engine at its
  default refresh schedule. That is the time outside the workers' run (export, setup, the
  final image, Blender's own job) plus the CPU time refreshes take from the workers, as a
  share of all cores; "refresh wall" counts each refresh's wall time as wholly lost
  instead, an upper bound. Samples per second are printed too, but on a shared 2-core
  machine they drift between runs by more than these overheads, so the two paths take
  turns in ABBA order.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import addon  # noqa: E402
from addon.engine import TemperaRenderEngine  # noqa: E402
from addon.export.render_depsgraph import export_for_render  # noqa: E402
from addon.settings import render_settings  # noqa: E402
from tempera.renderer import Renderer  # noqa: E402

SCENE = os.path.join(ROOT, "scenes", "cornell_area.blend")


def open_scene(width=None, height=None, seconds=10.0):
    bpy.ops.wm.open_mainfile(filepath=SCENE, load_ui=False)
    scene = bpy.context.scene
    if width:
        scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.engine = "TEMPERA"
    scene.tempera.halt, scene.tempera.time_limit = 'TIME', seconds
    return scene


def render_py_path(scene):
    """What render.py does between opening the file and writing it."""
    t0 = time.perf_counter()
    data = export_for_render(scene)
    t1 = time.perf_counter()
    renderer = Renderer(data, render_settings(scene.tempera, frame=scene.frame_current))
    t2 = time.perf_counter()
    renderer.start()                    # Renderer.run() with render.py's progress bar
    while not renderer.wait(0.5):
        renderer.progress(), renderer.stats()
    t3 = time.perf_counter()
    renderer.snapshot()
    t4 = time.perf_counter()
    stats = renderer.stats()
    return {"wall": t4 - t0, "export": t1 - t0, "setup": t2 - t1, "render": stats["elapsed"],
            "final": t4 - t3, "threads": stats["threads"],
            "samples_per_second": stats["samples"] / stats["elapsed"]}


def engine_path(scene):
    t0 = time.perf_counter()
    bpy.ops.render.render()
    wall = time.perf_counter() - t0
    t = TemperaRenderEngine.last_timings
    return {"wall": wall, "export": t.export, "setup": t.setup, "render": t.render,
            "final": t.final, "refreshes": t.refreshes, "refresh": t.refresh,
            "refresh_cpu": t.refresh_cpu, "polls": t.polls, "threads": os.cpu_count(),
            "samples_per_second": t.samples / t.render}


def refresh_costs(seconds, algorithm='PT'):
    """Seconds per call at 1920x1080: image() busy and idle, snapshot() busy and idle."""
    scene = open_scene(1920, 1080, seconds)
    scene.tempera.algorithm = algorithm
    renderer = Renderer(export_for_render(scene), render_settings(scene.tempera))
    flipped = np.empty((1080, 1920, 4), np.float32)[::-1]

    def timed(call, n):
        out = []
        for _ in range(n):
            t = time.perf_counter()
            call()
            out.append(time.perf_counter() - t)
        return statistics.median(out)

    renderer.start()
    time.sleep(1.0)
    busy_image = timed(lambda: renderer.image(out=flipped), 5)
    busy_snapshot = timed(renderer.snapshot, 3)
    renderer.cancel()
    renderer.wait()
    idle_image = timed(lambda: renderer.image(out=flipped), 5)
    idle_snapshot = timed(renderer.snapshot, 3)
    same = np.array_equal(renderer.image(), renderer.snapshot().image)
    return {"image_busy": busy_image, "image_idle": idle_image, "snapshot_busy": busy_snapshot,
            "snapshot_idle": idle_snapshot, "image_equals_snapshot": bool(same)}


def esc_latency(algorithm='PT', after=3.0):
    """Seconds from test_break() turning True to bpy.ops.render.render returning, 1920x1080."""
    open_scene(1920, 1080, 60.0).tempera.algorithm = algorithm
    pressed = []
    original = TemperaRenderEngine._test_break
    start = time.perf_counter()

    def test_break(self):
        if time.perf_counter() - start > after:
            pressed.append(pressed[0] if pressed else time.perf_counter())
            return True
        return False

    TemperaRenderEngine._test_break = test_break
    try:
        bpy.ops.render.render()
    finally:
        TemperaRenderEngine._test_break = original
    return time.perf_counter() - pressed[0]


def not_rendering(run):
    """Time outside the workers' run, plus the CPU refreshes take from them (all cores)."""
    outside = run["wall"] - run["render"]
    return outside / run["wall"] + run.get("refresh_cpu", 0.0) / (run["wall"] * run["threads"])


def not_rendering_upper(run):
    """As not_rendering, with each refresh's wall time counted as wholly lost."""
    return (run["wall"] - run["render"] + run.get("refresh", 0.0)) / run["wall"]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=10.0, help="time budget of each render")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--json", help="also write the results here")
    args = p.parse_args()
    addon.register()

    results = {}
    for algorithm in ('PT', 'REMLT'):
        r = results[f"refresh_1080p_{algorithm}"] = refresh_costs(args.seconds, algorithm)
        print(f"{algorithm} refresh at 1920x1080: image() {1e3 * r['image_busy']:.0f} ms while "
              f"rendering, {1e3 * r['image_idle']:.0f} ms idle; snapshot() "
              f"{1e3 * r['snapshot_busy']:.0f} ms while rendering, "
              f"{1e3 * r['snapshot_idle']:.0f} ms idle; same image: {r['image_equals_snapshot']}")
        esc = results[f"esc_1080p_{algorithm}"] = [esc_latency(algorithm)
                                                   for _ in range(args.repeats)]
        print(f"{algorithm} Esc at 1920x1080: render() returned after "
              + ", ".join(f"{1e3 * s:.0f} ms" for s in esc))

    for label, size in (("128x128", (None, None)), ("1920x1080", (1920, 1080))):
        runs = {"render.py": [], "engine": []}
        for i in range(args.repeats):  # ABBA order: drift between runs cancels out
            paths = [("render.py", render_py_path), ("engine", engine_path)]
            for name, path in paths if i % 2 == 0 else paths[::-1]:
                runs[name].append(path(open_scene(*size, args.seconds)))
        results[label] = runs
        print(f"\n{label}, {args.seconds:.0f} s budget, median of {args.repeats}:")
        print(f"  {'path':<10} {'wall s':>7} {'export ms':>9} {'setup ms':>8} {'final ms':>8} "
              f"{'refreshes':>9} {'wall ms':>8} {'cpu ms':>7} {'polls ms':>8} "
              f"{'not rendering':>13} {'refresh wall':>12} {'M samples/s':>11}")
        for path, rows in runs.items():
            med = {k: statistics.median(row.get(k, 0.0) for row in rows)
                   for k in ("wall", "export", "setup", "final", "refreshes", "refresh",
                             "refresh_cpu", "polls", "samples_per_second")}
            frac = statistics.median(not_rendering(row) for row in rows)
            upper = statistics.median(not_rendering_upper(row) for row in rows)
            print(f"  {path:<10} {med['wall']:7.2f} {1e3 * med['export']:9.1f} "
                  f"{1e3 * med['setup']:8.1f} {1e3 * med['final']:8.1f} "
                  f"{med['refreshes']:9.0f} {1e3 * med['refresh']:8.1f} "
                  f"{1e3 * med['refresh_cpu']:7.1f} {1e3 * med['polls']:8.1f} "
                  f"{100 * frac:12.2f}% {100 * upper:11.2f}% "
                  f"{med['samples_per_second'] / 1e6:11.3f}")

    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)


if __name__ == "__main__":
    main()
