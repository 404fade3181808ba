"""Motion blur against Cycles: a white ball lit by a sun over a dark floor, moving during the
shutter (addon/export/motion.py, tempera/motion_slices.py, native/src/shutter_motion.h).

Per case the image mean within 2% (the issue's target, with two standard errors of room)
and the blur's extent: the luminance-weighted centroid and the RMS spread along the motion
of the ball's streak, against Cycles'. A negative control shows that the spread test
notices a shutter 10% shorter.
"""
import math

import bpy
import numpy as np
import pytest

from cycles_reference import assert_matches, cycles_reference, luminance, tempera_render
from test_cameras_cycles import build_scene as build_camera_scene
from test_cameras_cycles import material, mesh_object

SPP = 64
THRESHOLD = 0.1            # the lit ball is ~0.8, the floor ~0.02


def build_scene(width=64, height=32):
    """test_cameras_cycles' floor and camera, the floor and world darkened, the block and
    small ball replaced by a white ball in sunlight."""
    scene, cam = build_camera_scene(width, height)
    for name in ("Block", "Ball"):
        bpy.data.objects.remove(bpy.data.objects[name])
    scene.world.node_tree.nodes['Background'].inputs['Color'].default_value = (0.01, 0.01, 0.01, 1)
    bpy.data.objects["Floor"].active_material = material("Dark", (0.02, 0.02, 0.02))
    import bmesh
    mesh = bpy.data.meshes.new("Ball")
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=24, v_segments=12, radius=0.35)
    bm.to_mesh(mesh)
    bm.free()
    ball = mesh_object("Ball", mesh, material("White", (0.9, 0.9, 0.9)))
    ball.location = (0, 0, 0.5)
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", 'SUN'))
    sun.data.energy = 3.0
    sun.rotation_euler = (math.radians(30), 0, math.radians(20))
    scene.collection.objects.link(sun)
    cam.location = (0, -6, 2.0)
    cam.rotation_euler = (math.radians(75), 0, 0)
    cam.data.lens = 40
    scene.render.use_motion_blur = True
    scene.frame_set(1)
    return scene, ball, cam


def animate(ob, path, values):
    """Keyframes at frames 0 and 2, linear: the shutter around frame 1 sees the middle."""
    for frame, value in zip((0, 2), values):
        setattr(ob, path, value)
        ob.keyframe_insert(path, frame=frame)
    for fcurve in ob.animation_data.action.fcurves if hasattr(ob.animation_data.action, "fcurves") else _fcurves(ob):
        for point in fcurve.keyframe_points:
            point.interpolation = 'LINEAR'


def _fcurves(ob):
    """bpy 5.0's layered actions keep their curves in channel bags."""
    action = ob.animation_data.action
    for layer in action.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                yield from bag.fcurves


def streak(img, mask):
    """Centroid and RMS spread (pixels) along x and y of the lit ball's luminance, over the
    pixels of mask (one mask for both images)."""
    w = np.where(mask, luminance(img), 0.0)
    rows, cols = np.indices(w.shape)
    total = w.sum()
    cx, cy = (w * (cols + 0.5)).sum() / total, (w * (rows + 0.5)).sum() / total
    sx = np.sqrt((w * (cols + 0.5 - cx) ** 2).sum() / total)
    sy = np.sqrt((w * (rows + 0.5 - cy) ** 2).sum() / total)
    return np.array([cx, cy]), np.array([sx, sy])


def compare_streaks(label, ref, img, spread_tolerance=0.02):
    # From both images alike: a mask from one would favour the pixels where its noise is up.
    mask = luminance(0.5 * (ref + img)) > THRESHOLD
    (c_ref, s_ref), (c, s) = streak(ref, mask), streak(img, mask)
    print(f"{label}: centroid {np.round(c_ref, 3)} vs {np.round(c, 3)}, spread "
          f"{np.round(s_ref, 3)} vs {np.round(s, 3)}")
    assert np.all(np.abs(c - c_ref) < 0.15), (label, c_ref, c)
    assert np.all(np.abs(s / s_ref - 1) < spread_tolerance), (label, s_ref, s)
    return s_ref, s


def set_shutter_curve(scene, points):
    curve = scene.render.motion_blur_shutter_curve
    pts = curve.curves[0].points
    while len(pts) > 2:
        pts.remove(pts[-1])
    pts[0].location, pts[1].location = points[0], points[-1]
    for p in points[1:-1]:
        pts.new(*p)
    curve.update()


@pytest.mark.parametrize("case", ["translate-center", "rotate-start-curve", "camera-end"])
def test_motion_blur_matches_cycles(case):
    scene, ball, cam = build_scene()
    if case == "translate-center":
        animate(ball, "location", [(-1.5, 0, 0.5), (1.5, 0, 0.5)])
        scene.render.motion_blur_shutter = 1.0
        scene.render.motion_blur_position = 'CENTER'
    elif case == "rotate-start-curve":
        # The ball swings on an arm about the origin: a curved streak, sampled through a
        # ramped shutter (opening slowly, closing at once).
        ball.location = (0, 0, 0)
        ball.data.transform(__import__("mathutils").Matrix.Translation((1.2, 0, 0.5)))
        animate(ball, "rotation_euler", [(0, 0, -1.0), (0, 0, 1.0)])
        scene.render.motion_blur_shutter = 0.8
        scene.render.motion_blur_position = 'START'
        set_shutter_curve(scene, [(0, 0.1), (0.5, 0.5), (1, 1)])
    else:
        animate(cam, "location", [(-1.0, -6, 2.0), (1.0, -6, 2.0)])
        scene.render.motion_blur_shutter = 0.6
        scene.render.motion_blur_position = 'END'
    ref, ref_var = cycles_reference(scene, SPP)
    snap, data = tempera_render(scene, SPP)
    assert data.warnings == []
    assert data.camera.shutter and (bool(data.camera.motion) == (case == "camera-end"))
    assert np.isfinite(snap.image).all()
    assert_matches(case, snap, ref, ref_var, mean_tolerance=0.02)
    s_ref, s = compare_streaks(case, ref, snap.image)
    if case == "translate-center":
        # Negative control: a shutter 10% shorter shrinks the streak beyond the tolerance.
        scene.render.motion_blur_shutter = 0.9
        short, _ = tempera_render(scene, SPP)
        _, s_short = streak(short.image, luminance(0.5 * (ref + short.image)) > THRESHOLD)
        assert abs(s_short[0] / s_ref[0] - 1) > 0.04


def test_metropolis_mutates_the_shutter_time():
    """REMLT with the time as a primary-sample coordinate: the same streak as Cycles'. Its
    pixels are correlated, so the mean gets the 2% target without a noise estimate."""
    from addon.export.render_depsgraph import export_for_render
    from tempera.renderer import Renderer, RenderSettings
    scene, ball, _ = build_scene()
    animate(ball, "location", [(-1.5, 0, 0.5), (1.5, 0, 0.5)])
    ref, _ = cycles_reference(scene, SPP)
    data = export_for_render(scene)
    img = Renderer(data, RenderSettings(algorithm="remlt", spp=4 * SPP, seed=3)).run().image
    ratio = img[..., :3].mean() / ref[..., :3].mean()
    print(f"remlt motion blur: mean ratio {ratio:.4f}")
    assert abs(ratio - 1) < 0.02
    compare_streaks("remlt translate", ref, img, spread_tolerance=0.03)
