"""Every camera type against Cycles on the same small scene: a diffuse floor and a block
under a grey world, and a small bright emissive ball that marks a point of the image.

Per camera: the image mean within 1% (with at least two standard errors of room, see
cycles_reference.assert_matches), the per-pixel excess error within what the noise
predicts, and the ball's image centroid within CENTROID_PX of Cycles' (a wrong projection
convention moves it by pixels; the noise moves it by hundredths). Depth of field also
compares the width of the ball's blur (its bokeh), and a negative control shows that the
width test fails when the aperture radius is off by 10%.
"""
import math

import bpy
import numpy as np
import pytest

from cycles_reference import (assert_matches, bright_centroid, cycles_reference, prepare,
                              tempera_render)

SPP = 128
CENTROID_PX = 0.1
BALL_THRESHOLD = 3.0        # the ball's radiance is 25; the lit floor stays below 1


def material(name, color=None, emission=None):
    mat = bpy.data.materials.new(name)
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new('ShaderNodeOutputMaterial')
    if emission is not None:
        node = nt.nodes.new('ShaderNodeEmission')
        node.inputs['Color'].default_value = (1, 1, 1, 1)
        node.inputs['Strength'].default_value = emission
    else:
        node = nt.nodes.new('ShaderNodeBsdfDiffuse')
        node.inputs['Color'].default_value = (*color, 1)
    nt.links.new(node.outputs[0], out.inputs['Surface'])
    return mat


def mesh_object(name, mesh, mat):
    mesh.materials.append(mat)
    ob = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def build_scene(width, height):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    prepare(scene, width, height)
    world = bpy.data.worlds.new("Grey")
    world.node_tree.nodes['Background'].inputs['Color'].default_value = (0.3, 0.3, 0.3, 1)
    scene.world = world
    floor = bpy.data.meshes.new("Floor")
    floor.from_pydata([(-6, -6, 0), (6, -6, 0), (6, 6, 0), (-6, 6, 0)], [], [(0, 1, 2, 3)])
    mesh_object("Floor", floor, material("Grey", (0.5, 0.5, 0.5)))
    block = bpy.data.meshes.new("Block")
    v = [(x, y, z) for x in (-1.2, -0.4) for y in (0.5, 1.3) for z in (0, 1.0)]
    block.from_pydata(v, [], [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6),
                              (0, 2, 6, 4), (1, 5, 7, 3)])
    mesh_object("Block", block, material("Red", (0.7, 0.2, 0.1)))
    ball = bpy.data.meshes.new("Ball")
    import bmesh
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=0.06)
    bm.to_mesh(ball)
    bm.free()
    mesh_object("Ball", ball, material("Lamp", emission=25.0)).location = (0.7, 0.4, 0.6)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam.location = (0.3, -4.0, 1.6)
    cam.rotation_euler = (math.radians(75), 0, 0)
    return scene, cam


def configure(cam, kind):
    """(width, height) for each camera type, and its settings."""
    data = cam.data
    if kind in ('equirect', 'equidistant', 'equisolid', 'mirrorball'):
        # A panoramic pixel spans degrees: a larger ball covers a few of them.
        bpy.data.objects["Ball"].scale = (3, 3, 3)
    if kind == 'ortho':
        data.type, data.ortho_scale = 'ORTHO', 5.0
        return 64, 48
    if kind == 'equirect':
        data.type, data.panorama_type = 'PANO', 'EQUIRECTANGULAR'
        data.longitude_min, data.longitude_max = -math.radians(120), math.radians(100)
        data.latitude_min, data.latitude_max = -math.radians(60), math.radians(70)
        return 64, 40
    if kind == 'equidistant':
        data.type, data.panorama_type = 'PANO', 'FISHEYE_EQUIDISTANT'
        data.fisheye_fov = math.radians(150)
        return 48, 48
    if kind == 'equisolid':
        data.type, data.panorama_type = 'PANO', 'FISHEYE_EQUISOLID'
        data.fisheye_lens, data.fisheye_fov = 8.0, math.radians(170)
        return 56, 40
    if kind == 'mirrorball':
        data.type, data.panorama_type = 'PANO', 'MIRRORBALL'
        return 48, 48
    data.lens, data.shift_x = 35.0, 0.05     # 'persp', the others' baseline
    return 64, 48


@pytest.mark.parametrize("kind", ['persp', 'ortho', 'equirect', 'equidistant', 'equisolid',
                                  'mirrorball'])
def test_camera_matches_cycles(kind):
    scene, cam = build_scene(1, 1)
    width, height = configure(cam, kind)
    scene.render.resolution_x, scene.render.resolution_y = width, height
    spp = SPP if kind in ('persp', 'ortho') else 3 * SPP   # the larger ball is noisier
    ref, ref_var = cycles_reference(scene, spp)
    snap, _ = tempera_render(scene, spp)
    assert np.isfinite(snap.image).all()
    assert_matches(kind, snap, ref, ref_var)
    (c_ref, _), (c, _) = bright_centroid(ref, BALL_THRESHOLD), bright_centroid(snap.image, BALL_THRESHOLD)
    print(f"{kind}: ball centroid Cycles {np.round(c_ref, 3)}, Tempera {np.round(c, 3)}")
    assert np.all(np.abs(c - c_ref) < CENTROID_PX), (kind, c_ref, c)


def test_depth_of_field_matches_cycles():
    """Focused on the block (2.9 m), the ball (4.4 m) blurs into a pentagon about ten
    pixels wide; its width is proportional to the aperture radius."""
    scene, cam = build_scene(64, 48)
    bpy.data.objects["Ball"].scale = (3, 3, 3)
    dof = cam.data.dof
    dof.use_dof, dof.focus_distance, dof.aperture_fstop = True, 2.9, 0.05
    dof.aperture_blades, dof.aperture_rotation = 5, math.radians(20)
    ref, ref_var = cycles_reference(scene, 2 * SPP)
    snap, data = tempera_render(scene, 2 * SPP)
    assert data.camera.aperture_radius == pytest.approx(0.050 / 0.1)
    assert_matches("dof", snap, ref, ref_var)
    (c_ref, r_ref), (c, r) = bright_centroid(ref, 0.8), bright_centroid(snap.image, 0.8)
    print(f"dof: ball centroid {np.round(c_ref, 3)} vs {np.round(c, 3)}, "
          f"blur radius {r_ref:.3f} vs {r:.3f} px")
    assert r_ref > 2.0                     # really defocused
    assert np.all(np.abs(c - c_ref) < 2 * CENTROID_PX)
    assert abs(r / r_ref - 1) < 0.03
    # Negative control: a 10% larger aperture fails the 3% criterion above (the splatting
    # film's footprint widens both blurs alike, so the radius grows by less than 10%: 4.7%).
    dof.aperture_fstop = 0.05 / 1.1
    wider, _ = tempera_render(scene, 2 * SPP)
    assert bright_centroid(wider.image, 0.8)[1] / r_ref - 1 > 0.03
