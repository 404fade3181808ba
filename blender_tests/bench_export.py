"""Export timings on generated scenes: `python blender_tests/bench_export.py` (not a test).

1. One grid of about 1M triangles (UVs, two materials, moved, rotated, stretched).
2. 10k collection instances of a 12-triangle cube.
Prints wall and CPU time (CPU time is steadier on a shared machine), and the peak of
memory that Python and numpy allocated during the export.
"""
import math
import sys
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.append(str(ROOT / "native"))

import bpy  # noqa: E402

from addon.export import export_scene  # noqa: E402


def measure(label):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    for run in ("cold", "warm"):
        t, cpu = time.perf_counter(), time.process_time()
        sd = export_scene(depsgraph)
        seconds, cpu = time.perf_counter() - t, time.process_time() - cpu
        print(f"{label} ({run}): {sd.num_triangles} triangles, {len(sd.objects)} objects, "
              f"{seconds * 1000:.0f} ms wall, {cpu * 1000:.0f} ms CPU")
    # Measured apart: tracing allocations slows the export down.
    tracemalloc.start()
    export_scene(depsgraph)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    print(f"{label}: peak {peak / 2**20:.0f} MiB allocated by the export")
    t = time.perf_counter()
    sd.validate()
    print(f"{label}: SceneData.validate {1000 * (time.perf_counter() - t):.0f} ms")


def new_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(scene.camera)
    return scene


def big_grid():
    new_scene()
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=708, y_subdivisions=708, size=2)
    ob = bpy.context.object
    ob.location = (1, 2, 3)
    ob.rotation_euler = (0.3, 0.2, 0.1)
    ob.scale = (1, 2, 1)        # non-uniform: the slower path that renormalises normals
    for name in ("A", "B"):
        ob.data.materials.append(bpy.data.materials.new(name))
    half = len(ob.data.polygons) // 2
    mi = [0] * half + [1] * (len(ob.data.polygons) - half)
    ob.data.polygons.foreach_set("material_index", mi)
    ob.data.update()
    measure("1M-triangle grid")


def many_instances():
    scene = new_scene()
    lib = bpy.data.collections.new("Lib")
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.object
    scene.collection.objects.unlink(cube)
    lib.objects.link(cube)
    for i in range(10000):
        empty = bpy.data.objects.new(f"I{i}", None)
        empty.instance_type, empty.instance_collection = 'COLLECTION', lib
        empty.location = (i % 100, i // 100, 0)
        empty.rotation_euler = (0, 0, math.radians(i))
        scene.collection.objects.link(empty)
    measure("10k cube instances")


if __name__ == "__main__":
    big_grid()
    many_instances()
