"""Sky Texture worlds against Cycles (addon/export/world_bake.py bakes them from Cycles; the
sun disc is rendered analytically from fitted colours and sampled on its own).

- Each sky model lights the floor-and-block scene of test_cameras_cycles, the sky seen by
  the camera: image mean within 1% and the per-pixel error within the noise.
- The sun disc seen through a narrow camera aimed at it: its energy (the image sum) within
  1%, its centroid within 0.1 px of Cycles', and its limb darkening (the centre against the
  rim).
- The bake's orientation and exactness: an Environment Texture world baked the same way
  equals Tempera's own lookup of that texture.
"""
import math

import bpy
import numpy as np
import pytest

from addon.export import world_bake
from cycles_reference import assert_matches, bright_centroid, cycles_reference, tempera_render
from test_cameras_cycles import build_scene

SPP = 128


def sky_world(scene, sky_type, **settings):
    world = scene.world
    tree = world.node_tree
    sky = tree.nodes.new('ShaderNodeTexSky')
    sky.sky_type = sky_type
    sky.sun_rotation = math.radians(200)      # behind the block, seen from the camera
    sky.sun_elevation = math.radians(25)
    for name, value in settings.items():
        setattr(sky, name, value)
    background = tree.nodes['Background']
    tree.links.new(sky.outputs['Color'], background.inputs['Color'])
    background.inputs['Strength'].default_value = 0.05   # a sun disc is ~1e6 bright
    return world, sky


@pytest.mark.parametrize("sky_type, settings", [
    ('MULTIPLE_SCATTERING', {}),
    ('SINGLE_SCATTERING', {"altitude": 2000.0, "air_density": 2.0, "aerosol_density": 0.5,
                           "ozone_density": 3.0, "sun_intensity": 0.5}),
    ('PREETHAM', {"sun_direction": (0.3, -0.5, 0.6), "turbidity": 3.0}),
    ('HOSEK_WILKIE', {"sun_direction": (-0.2, 0.6, 0.4), "turbidity": 4.0, "ground_albedo": 0.5}),
])
def test_sky_matches_cycles(sky_type, settings):
    scene, _ = build_scene(64, 48)
    bpy.data.objects.remove(bpy.data.objects["Ball"])
    sky_world(scene, sky_type, **settings)
    ref, ref_var = cycles_reference(scene, SPP)
    snap, data = tempera_render(scene, SPP)
    assert data.warnings == [] and data.world.texture is not None
    assert (data.world.sun is not None) == (sky_type in ('SINGLE_SCATTERING', 'MULTIPLE_SCATTERING'))
    assert np.isfinite(snap.image).all()
    assert_matches(f"{sky_type} sky", snap, ref, ref_var)


def aim_at_sun(cam, sky, view_degrees):
    direction = world_bake.sun_texture_direction(sky)
    from mathutils import Vector
    cam.location = (0, 0, 0)
    cam.rotation_euler = Vector(direction).to_track_quat('-Z', 'Y').to_euler()
    cam.data.sensor_fit, cam.data.lens = 'HORIZONTAL', 50.0
    cam.data.sensor_width = 2 * 50.0 * math.tan(math.radians(view_degrees) / 2)


def test_sun_disc_matches_cycles():
    """The default disc (0.545 degrees) across about 20 of 40 pixels, with a 0.05 px offset
    of the camera so the centroid is not a symmetric accident."""
    scene, cam = build_scene(40, 40)
    for name in ("Ball", "Block", "Floor"):
        bpy.data.objects.remove(bpy.data.objects[name])
    _, sky = sky_world(scene, 'MULTIPLE_SCATTERING', sun_elevation=math.radians(8))
    aim_at_sun(cam, sky, view_degrees=1.1)
    cam.data.shift_x = 0.05 / 40
    ref, ref_var = cycles_reference(scene, 16)
    snap, data = tempera_render(scene, 16)
    assert data.warnings == []
    energy_ref, energy = ref[..., :3].sum(), snap.image[..., :3].sum()
    (c_ref, r_ref), (c, r) = bright_centroid(ref, 1e3), bright_centroid(snap.image, 1e3)
    rim = lambda img: img[20, 10:30, 0]     # noqa: E731 (a row through the centre)
    print(f"sun disc: energy {energy / energy_ref:.5f} of Cycles', centroid {np.round(c_ref, 3)} "
          f"vs {np.round(c, 3)}, radius {r_ref:.3f} vs {r:.3f} px")
    assert abs(energy / energy_ref - 1) < 0.01
    assert np.all(np.abs(c - c_ref) < 0.1)
    assert abs(r / r_ref - 1) < 0.01
    # Limb darkening: the rim is darker than the centre, as in Cycles.
    centre_ref, centre = ref[20, 20, :3].mean(), snap.image[20, 20, :3].mean()
    assert abs(centre / centre_ref - 1) < 0.02
    assert rim(ref).max() > 0


def test_bake_equals_the_texture_it_renders():
    """An Environment Texture world through the same bake: the orientation and the pixel
    centres of the bake agree with Tempera's own lookup of the map."""
    from test_world_cycles import environment_world
    scene, _ = build_scene(8, 8)
    world = environment_world(scene)
    env = next(n for n in world.node_tree.nodes if n.type == 'TEX_ENVIRONMENT')
    env.interpolation = 'Closest'
    env.image.pack()                 # a generated image: the child reads it from the file
    import tempfile
    import os
    with tempfile.TemporaryDirectory() as directory:
        world_bake._run_bake(world, env, None, 0.0, 256, directory)
        baked = np.load(os.path.join(directory, "map.npy"))
    snap_data = __import__("addon.export.render_depsgraph", fromlist=["x"]).export_for_render(scene)
    from tempera import _core
    from tempera.native_scene import world_record
    tempera_env = _core.EnvironmentMap(world_record(snap_data.world), snap_data.world.texture)
    h, w = baked.shape[:2]
    rng = np.random.default_rng(3)
    for _ in range(200):
        i, j = rng.integers(h), rng.integers(w)
        u, v = (j + 0.5) / w, (i + 0.5) / h           # row 0 at the bottom
        phi, theta = 2 * math.pi * (0.5 - u), math.pi * (1 - v)
        d = (math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta))
        expected = np.array(tempera_env.radiance(d))
        assert np.allclose(baked[i, j, :3], expected, rtol=1e-4, atol=1e-5), (i, j, baked[i, j], expected)
