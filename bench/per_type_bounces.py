"""Cycles' default per-type bounce limits (Diffuse 4, Glossy 4, Transmission 12,
Transparent 8 under Max Bounces 12) on a scene, Tempera against Cycles: image means.

    .venv/bin/python bench/per_type_bounces.py [scene.blend] [--spp N]
"""
import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenes"))
sys.path.append(str(ROOT / "native"))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("scene", nargs="?", default=str(ROOT / "scenes" / "cornell_area.blend"))
    p.add_argument("--spp", type=int, default=256)
    args = p.parse_args()

    import bpy
    import numpy as np
    from addon.export.render_depsgraph import export_for_render
    from tempera.image_io import read_exr
    from tempera.renderer import Renderer, RenderSettings
    from unbiased_cycles import float_exr_output, make_cycles_unbiased

    bpy.ops.wm.open_mainfile(filepath=args.scene, load_ui=False)
    scene = bpy.context.scene
    c = scene.cycles
    c.max_bounces, c.diffuse_bounces, c.glossy_bounces = 12, 4, 4
    c.transmission_bounces, c.transparent_max_bounces = 12, 8
    means = {}
    for label, limits in (("per-type", True), ("max only", False)):
        data = export_for_render(scene)
        if not limits:
            data.light_paths = {"film_transparent": False}
        snap = Renderer(data, RenderSettings(spp=args.spp, seed=1)).run()
        means[label] = snap.image[..., :3].mean()
    make_cycles_unbiased(scene, args.spp)
    width, height = scene.render.resolution_x, scene.render.resolution_y
    float_exr_output(scene, width, height)
    with tempfile.TemporaryDirectory() as tmp:
        scene.render.filepath = str(Path(tmp) / "cycles.exr")
        scene.render.use_file_extension = False
        bpy.ops.render.render(write_still=True)
        cycles = read_exr(scene.render.filepath)[0][..., :3].mean()
    for label, mean in means.items():
        print(f"Tempera ({label}): mean {mean:.5f}, {100 * (mean / cycles - 1):+.2f}% vs Cycles "
              f"{cycles:.5f}")


if __name__ == "__main__":
    main()
