"""Environment-texture worlds against Cycles: a floor and a block lit by an HDR map with a
small bright 'sun' (a generated float image, so Cycles and Tempera read the same pixels),
turned by a Mapping node, seen directly by the camera. Image mean within 1% (at least two
standard errors of room) and the per-pixel excess error within what the noise predicts,
for an equirectangular and a mirror-ball map, and with the world hidden from the camera."""
import math

import bpy
import numpy as np
import pytest

from cycles_reference import assert_matches, cycles_reference, tempera_render
from test_cameras_cycles import build_scene

SPP = 128


def sky_image(width=64, height=32):
    """Rows from the bottom: a dim ground, a blue gradient, a 1-texel sun at 2000x."""
    v = (np.arange(height) + 0.5) / height
    rgb = np.empty((height, width, 3), np.float32)
    rgb[...] = np.where(v[:, None, None] < 0.5, (0.15, 0.12, 0.1), 0.0)
    sky = v[:, None] >= 0.5
    rgb[..., 0] += np.where(sky, 0.3 + 0.4 * (1 - v[:, None]), 0)
    rgb[..., 1] += np.where(sky, 0.5 + 0.3 * (1 - v[:, None]), 0)
    rgb[..., 2] += np.where(sky, 1.0, 0)
    u = (np.arange(width) + 0.5) / width
    rgb *= (1 + 0.3 * np.sin(2 * np.pi * 3 * u))[None, :, None]
    rgb[int(0.8 * height), int(0.3 * width)] = (2000.0, 1800.0, 1500.0)
    image = bpy.data.images.new("Sky", width, height, float_buffer=True, alpha=True)
    rgba = np.concatenate([rgb, np.ones((height, width, 1), np.float32)], axis=2)
    image.pixels.foreach_set(rgba.ravel())   # Blender's pixel order: row 0 at the bottom
    return image


def environment_world(scene, projection='EQUIRECTANGULAR', strength=1.5):
    world = scene.world
    tree = world.node_tree
    env = tree.nodes.new('ShaderNodeTexEnvironment')
    env.image, env.projection = sky_image(), projection
    mapping = tree.nodes.new('ShaderNodeMapping')
    mapping.inputs['Rotation'].default_value = (math.radians(10), 0, math.radians(-35))
    coords = tree.nodes.new('ShaderNodeTexCoord')
    tree.links.new(coords.outputs['Generated'], mapping.inputs['Vector'])
    tree.links.new(mapping.outputs['Vector'], env.inputs['Vector'])
    background = tree.nodes['Background']
    tree.links.new(env.outputs['Color'], background.inputs['Color'])
    background.inputs['Strength'].default_value = strength
    return world


@pytest.mark.parametrize("projection, camera_sees_world", [
    ('EQUIRECTANGULAR', True), ('MIRROR_BALL', True), ('EQUIRECTANGULAR', False)])
def test_environment_world_matches_cycles(projection, camera_sees_world):
    scene, _ = build_scene(64, 48)
    bpy.data.objects.remove(bpy.data.objects["Ball"])
    world = environment_world(scene, projection)
    world.cycles_visibility.camera = camera_sees_world
    ref, ref_var = cycles_reference(scene, SPP)
    snap, data = tempera_render(scene, SPP)
    assert data.warnings == [] and data.world.texture is not None
    assert np.isfinite(snap.image).all()
    assert_matches(f"{projection.lower()} world, camera {camera_sees_world}", snap, ref, ref_var)


def glossy_and_glass(scene):
    """The block turns glossy metal and the ball a glass sphere, so that every ray type
    (diffuse from the floor, glossy, transmission) meets the world."""
    block = bpy.data.objects["Block"].active_material
    tree = block.node_tree
    tree.nodes.clear()
    out = tree.nodes.new('ShaderNodeOutputMaterial')
    glossy = tree.nodes.new('ShaderNodeBsdfGlossy')
    glossy.inputs['Roughness'].default_value = 0.4
    tree.links.new(glossy.outputs[0], out.inputs['Surface'])
    ball = bpy.data.objects["Ball"]
    ball.scale = (6, 6, 6)
    ball.location = (0.9, 0.2, 0.36)
    glass = bpy.data.materials.new("Glass")
    tree = glass.node_tree
    tree.nodes.clear()
    out = tree.nodes.new('ShaderNodeOutputMaterial')
    node = tree.nodes.new('ShaderNodeBsdfGlass')
    node.inputs['Roughness'].default_value = 0.3   # rough: lit by next-event estimation too
    tree.links.new(node.outputs[0], out.inputs['Surface'])
    ball.data.materials.clear()
    ball.data.materials.append(glass)


@pytest.mark.parametrize("hidden", ["diffuse", "glossy", "transmission"])
def test_world_ray_visibility_matches_cycles(hidden):
    """One ray type at a time does not see the world (neither its bounces nor next-event
    estimation from its lobes), as in Cycles."""
    scene, _ = build_scene(64, 48)
    glossy_and_glass(scene)
    if hidden == "diffuse":
        # Then only caustics light the floor: the glass ball's would need 50x the samples.
        bpy.data.objects.remove(bpy.data.objects["Ball"])
    world = environment_world(scene)
    setattr(world.cycles_visibility, hidden, False)
    spp = 4 * SPP if hidden == "diffuse" else SPP
    ref, ref_var = cycles_reference(scene, spp)
    snap, data = tempera_render(scene, spp)
    assert data.warnings == []
    assert_matches(f"world hidden from {hidden} rays", snap, ref, ref_var)
