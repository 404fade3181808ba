"""Cycles' per-type bounce limits, Tempera against Cycles on the Cornell box: a Diffuse
limit well below Max Bounces darkens the box the same in both (a render that followed Max
Bounces alone is far brighter: the negative control)."""
from pathlib import Path

import bpy
from tempera.renderer import Renderer, RenderSettings

from cycles_reference import assert_matches, cycles_reference, prepare, tempera_render

CORNELL = Path(__file__).resolve().parents[1] / "scenes" / "cornell_area.blend"


def test_diffuse_bounce_limit_matches_cycles():
    bpy.ops.wm.open_mainfile(filepath=str(CORNELL), load_ui=False)
    scene = bpy.context.scene
    prepare(scene, 40, 40, max_bounces=12)
    scene.cycles.diffuse_bounces = 1
    ref, ref_var = cycles_reference(scene, spp=128)
    snap, data = tempera_render(scene, spp=512)
    assert data.light_paths["diffuse_bounces"] == 1
    assert_matches("diffuse bounces 1", snap, ref, ref_var)
    # Negative control: Max Bounces alone.
    data.light_paths.pop("diffuse_bounces")
    unlimited = Renderer(data, RenderSettings(spp=64, seed=3)).run().image[..., :3].mean()
    assert unlimited > 1.05 * ref[..., :3].mean()
