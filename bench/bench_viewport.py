"""The viewport's latencies: from an edit to the first new pixels, per kind of edit.

    .venv/bin/python bench/bench_viewport.py [--scenes cornell_area glossy ...] [--heavy N]
        [--region 960 540] [--threads 2] [--repeats 5] [--json out.json]

Drives the viewport session as view_update and view_draw do (bpy in background mode has no
window): each edit is made by script, the depsgraph_update_post handler hands the depsgraph
to session.sync() while the previous accumulation still runs, and the clock runs from that call to the first published image (the
divided first pass). Also measured, per kind: the seconds sync() or set_view() held
Blender's thread, and the longest gap a 1 ms ticker thread saw (a stand-in for Blender's
thread, which needs the GIL to draw Python panels and to call view_draw) while the session
restarted. --heavy adds a UV sphere of about N triangles, and its moves are measured apart.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import threading
import time
from dataclasses import replace

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import bpy  # noqa: E402

import addon  # noqa: E402
from addon.export.camera import export_camera  # noqa: E402
from addon.export.warning_log import WarningLog  # noqa: E402
from addon.viewport_properties import viewport_settings  # noqa: E402
from addon.viewport_session import ViewportSession  # noqa: E402
from addon.viewport_view import Placement, extend_to_region  # noqa: E402


class Ticker(threading.Thread):
    """Wakes every millisecond and takes the GIL, recording the longest wait."""

    def __init__(self):
        super().__init__(daemon=True)
        self.worst = 0.0
        self.running = True

    def run(self):
        last = time.perf_counter()
        while self.running:
            time.sleep(0.001)
            now = time.perf_counter()
            self.worst = max(self.worst, now - last - 0.001)
            last = now

    def reset(self):
        self.worst = 0.0


def open_scene(name, heavy, threads):
    bpy.ops.wm.open_mainfile(filepath=os.path.join(ROOT, "scenes", f"{name}.blend"),
                             load_ui=False)
    scene = bpy.context.scene
    scene.tempera.threads = threads
    scene.tempera_viewport.samples = 16
    if heavy:
        rings = max(8, int((heavy / 4) ** 0.5))
        bpy.ops.mesh.primitive_uv_sphere_add(segments=2 * rings, ring_count=rings, radius=0.3,
                                             location=(0.3, 0.2, 0.4))
        bpy.context.active_object.name = "Heavy"
    return scene


def pick_mesh(scene, catalog):
    names = [ob.name for ob in scene.objects if ob.type == 'MESH' and ob.name in catalog.objects
             and ob.name != "Heavy" and ob.data.users == 1]
    return sorted(names, key=lambda n: len(bpy.data.objects[n].data.polygons))[0]


def wait_image(session, answered=0, timeout=120.0):
    """The first image that answers a change beyond the first `answered` ones."""
    end = time.time() + timeout
    while time.time() < end:
        image = session.take_image()
        if image is not None and len(session.latencies) > answered:
            return image
        if session.error:
            raise RuntimeError(session.error)
        time.sleep(0.0005)
    raise RuntimeError("no image")


def measure(name, heavy, region, threads, repeats, batch, divider, pause):
    scene = open_scene(name, heavy, threads)
    if divider:
        scene.tempera_viewport.start_divider = divider
    settings, divider = viewport_settings(scene)
    if batch:
        settings = replace(settings, batch=batch)
    session = ViewportSession(settings, divider)
    bpy.app.handlers.depsgraph_update_post.append(lambda s, d: session.sync(d))
    depsgraph = bpy.context.evaluated_depsgraph_get()
    session.sync(depsgraph)
    camera = export_camera(scene, depsgraph, WarningLog())
    w, h = region
    fw = min(w, h * camera.width / camera.height)   # the frame, centred, as Blender fits it
    frame = ((w - fw) / 2, 0, (w + fw) / 2, h)
    camera = extend_to_region(camera, frame, w, h)
    session.set_view(camera, Placement(0, 0, w, h))
    wait_image(session)
    ticker = Ticker()
    ticker.start()
    mesh = pick_mesh(scene, session.catalog)
    material = next(m for m in bpy.data.materials if m.name in session.catalog.materials)
    lamp = next((ob for ob in scene.objects if ob.type == 'LIGHT'), None)
    results = {}
    # The control: the ticker's longest gap over a restart-free stretch of the same length
    # (the machine's own scheduling delays, and the running workers' Python between calls).
    time.sleep(pause)
    ticker.reset()
    time.sleep(pause * repeats)
    results["(none)"] = {"latency_ms": 0.0, "latency_max_ms": 0.0, "ui_ms": 0.0,
                         "gil_gap_ms": 1e3 * ticker.worst, "kinds": [], "steps_ms": {}}

    def node_color(m, value):
        tree = m.node_tree
        for node in tree.nodes:
            socket = node.inputs.get("Base Color") or node.inputs.get("Color")
            if socket is not None and not socket.is_linked and node.type != 'OUTPUT_MATERIAL':
                socket.default_value = value
                return

    edits = {
        "move": lambda i: setattr(bpy.data.objects[mesh], "location",
                                  bpy.data.objects[mesh].location + type(
                                      bpy.data.objects[mesh].location)((0.01, 0, 0))),
        "material": lambda i: node_color(material, (0.2 + 0.1 * (i % 5), 0.5, 0.5, 1.0)),
        "view": None,
        "geometry": lambda i: setattr(bpy.data.objects[mesh].data.vertices[0], "co",
                                      bpy.data.objects[mesh].data.vertices[0].co * 1.01),
    }
    if lamp is not None:
        edits["lamp"] = lambda i: setattr(lamp.data, "energy", lamp.data.energy * 1.05)
    if heavy:
        edits["move heavy"] = lambda i: setattr(bpy.data.objects["Heavy"], "location",
                                                bpy.data.objects["Heavy"].location + type(
                                                    bpy.data.objects["Heavy"].location)((0, 0.01, 0)))
    for kind, change in edits.items():
        latencies, ui, worst, steps = [], [], [], []
        for i in range(repeats):
            # Edits arrive while the accumulation runs: --pause 0.3 is a drag's pace (only
            # quick passes between edits), 2 an edit during a steady render (a full-size
            # merge may be under way).
            time.sleep(pause)
            session.take_image()
            ticker.reset()
            before = len(session.ui_seconds)
            if change is None:    # the view orbits a little
                moved = session.camera.to_world.copy()
                moved[:3, 3] += moved[:3, 0] * 0.01
                start = time.perf_counter()
                session.set_view(replace(session.camera, to_world=moved), session.placement)
            else:
                start = time.perf_counter()
                change(i)
                if kind == "geometry":
                    bpy.data.objects[mesh].data.update()
                bpy.context.view_layer.update()
            wait_image(session, len(session.latencies))
            latencies.append(session.latencies[-1][1])
            ui.append(max(s for _, s in session.ui_seconds[before:]))
            worst.append(ticker.worst)
            steps.append(session.restarts[-1])
            assert session.latencies[-1][1] <= time.perf_counter() - start + 1e-3
        results[kind] = {
            "latency_ms": 1e3 * statistics.median(latencies),
            "latency_max_ms": 1e3 * max(latencies),
            "ui_ms": 1e3 * max(ui),
            "gil_gap_ms": 1e3 * max(worst),
            "kinds": session.latencies[-1][0],
            "steps_ms": {k: 1e3 * statistics.median(s.get(k, 0.0) for s in steps)
                         for k in ("stop", "edits", "native", "image")},
        }
    ticker.running = False
    data = session._scene.data
    session.close()
    session.join(10)
    bpy.app.handlers.depsgraph_update_post.clear()
    return {"scene": name, "triangles": int(data.num_triangles), "region": list(region),
            "threads": threads, "results": results}


def split_cost(name, threads, rounds=3, spp=8):
    """Samples per second through the split BVH (one moved object) over one BVH, ABBA."""
    from addon.viewport_edits import full_export
    from addon.viewport_scene import ViewportScene
    from tempera.renderer import Renderer

    scene = open_scene(name, 0, threads)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    data, catalog, matrices = full_export(depsgraph)
    camera = export_camera(scene, depsgraph, WarningLog())
    settings = replace(viewport_settings(scene)[0], spp=spp, time=None)
    whole = ViewportScene(data, dict(matrices))
    whole_native = whole.native(camera, True)
    split = ViewportScene(data, dict(matrices))
    mesh = pick_mesh(scene, catalog)
    split.move(mesh, split.matrices[mesh])     # a move by nothing: the split, same pixels
    split_native = split.native(camera, True)
    rates = {"whole": [], "split": []}
    for label in ["whole", "split", "split", "whole"] * rounds:
        native = whole_native if label == "whole" else split_native
        renderer = Renderer(data, settings, scene=native)
        renderer.run()
        rates[label].append(renderer.stats()["samples_per_second"])
    ratio = statistics.median(rates["split"]) / statistics.median(rates["whole"])
    print(f"{name}: split/whole samples per second {ratio:.3f} "
          f"(whole {statistics.median(rates['whole']):.0f}/s, moved '{mesh}')")
    return ratio


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["cornell_area", "glossy", "lamps",
                                                         "instances"])
    parser.add_argument("--heavy", type=int, default=0)
    parser.add_argument("--region", type=int, nargs=2, default=[960, 540])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--pause", type=float, default=0.3,
                        help="seconds between edits (the render runs meanwhile)")
    parser.add_argument("--divider", type=int, default=0,
                        help="the first pass's resolution divider (0: the setting's default)")
    parser.add_argument("--batch", type=int, default=0, help="paths in flight per worker "
                        "(0: the viewport's default)")
    parser.add_argument("--split-cost", action="store_true",
                        help="instead: the render speed through the split BVH against one BVH")
    parser.add_argument("--json")
    args = parser.parse_args()
    addon.register()
    if args.split_cost:
        for name in args.scenes:
            split_cost(name, args.threads)
        return
    cpu, wall = time.process_time(), time.perf_counter()
    out = [measure(s, args.heavy, args.region, args.threads, args.repeats, args.batch,
                   args.divider, args.pause) for s in args.scenes]
    for row in out:
        print(f"{row['scene']} ({row['triangles']} triangles, {row['region'][0]}x"
              f"{row['region'][1]}, {row['threads']} threads)")
        for kind, r in row["results"].items():
            steps = " ".join(f"{k} {v:.1f}" for k, v in r["steps_ms"].items())
            print(f"  {kind:11s} latency {r['latency_ms']:6.1f} ms (max {r['latency_max_ms']:6.1f})"
                  f"  Blender's thread {r['ui_ms']:5.1f} ms  GIL gap {r['gil_gap_ms']:5.1f} ms"
                  f"  [{steps}] {r['kinds']}")
    print(f"process CPU {time.process_time() - cpu:.1f} s, wall {time.perf_counter() - wall:.1f} s")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
