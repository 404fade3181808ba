"""Tempera's own SceneData of a .blend, written as plain arrays for the Mitsuba translation.

Runs in the project's venv (it needs bpy and tempera); bench/mitsuba/translate.py reads
the file in Mitsuba's venv. Lamps are written as Tempera's light records (tempera.lights),
so the Mitsuba side reuses the Cycles conversions measured there instead of repeating them.

    .venv/bin/python bench/mitsuba/export.py scenes/cornell_area.blend out/cornell_area.npz
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def scene_arrays(data) -> dict:
    """The arrays and the JSON header that translate.py needs, from one SceneData."""
    from tempera.lights import light_records

    from tempera.scene_data import World

    data.validate()
    cam = data.camera
    world = data.world if isinstance(data.world, World) else World(color=tuple(data.world))
    unsupported = []
    if world.texture is not None:
        unsupported.append("the world's environment texture (its colour is used)")
    if cam.projection != "PERSPECTIVE" or cam.aperture_radius > 0:
        unsupported.append(f"the {cam.projection.lower()} camera"
                           + (" with depth of field" if cam.aperture_radius > 0 else "")
                           + " (a pinhole perspective camera is used)")
    header = {
        "unsupported": unsupported,
        "width": int(cam.width), "height": int(cam.height),
        "half_width": float(cam.half_width), "half_height": float(cam.half_height),
        "shift_x": float(cam.shift_x), "shift_y": float(cam.shift_y),
        "clip_start": float(cam.clip_start), "clip_end": float(min(cam.clip_end, 1e7)),
        "max_bounces": int(data.max_bounces), "filter_width": float(data.filter_width),
        "world": [float(c) for c in world.color],
        "materials": [{"name": m.name, "emission": [float(c) for c in m.emission],
                       "lobes": [{"kind": l.kind, "color": [float(c) for c in l.color],
                                  "roughness": float(l.roughness), "ior": float(l.ior),
                                  "weight": float(l.weight)} for l in m.lobes]}
                      for m in data.materials],
        "lights": [{"name": l.name, "kind": l.kind, "spot_size": float(l.spot_size),
                    "spot_blend": float(l.spot_blend), "radius": float(l.radius)}
                   for l in data.lights],
    }
    return {
        "header": np.frombuffer(json.dumps(header).encode(), np.uint8),
        "positions": data.positions, "triangles": data.triangles, "normals": data.normals,
        "material_ids": data.material_ids, "camera_to_world": np.asarray(cam.to_world, np.float64),
        "light_records": light_records(data.lights).reshape(-1, 24).astype(np.float64),
    }


def export(blend: str, out: str) -> None:
    import bpy
    from addon.export.render_depsgraph import export_for_render

    bpy.ops.wm.open_mainfile(filepath=str(blend), load_ui=False)
    np.savez(out, **scene_arrays(export_for_render(bpy.context.scene)))


if __name__ == "__main__":
    export(sys.argv[1], sys.argv[2])
