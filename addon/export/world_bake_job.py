"""Runs in a child Blender (or Python with the bpy module), never imported by the add-on:
renders a world alone with Cycles, so that Tempera gets the radiance Cycles' own Sky
Texture gives, exactly at each sample direction (world_bake.py explains why and how).

    job.py BLEND WORLD NODE OUT_DIR WIDTH [SUN_X SUN_Y SUN_Z HALF_ANGLE]

Writes OUT_DIR/map.npy: (WIDTH/2, WIDTH, 4) float32, the world without its sun disc through
an equirectangular camera looking along +X with +Z up (Blender's pixel order, row 0 at the
bottom), which is the layout of an equirectangular Environment Texture. With a sun, also
disc_dirs.npy (N, 3) world directions and disc_on.npy / disc_off.npy (N, 4): the radiance
in those directions with the disc and without it, from a narrow camera aimed at the sun.
"""
import math
import sys

import bpy
import numpy as np
from mathutils import Matrix, Vector

DISC_PIXELS = 48          # across the narrow view of the sun
DISC_VIEW = 1.3           # its half field of view, in disc radii


def setup_scene(world):
    scene = bpy.context.scene
    scene.world = world
    scene.render.engine = 'CYCLES'
    cycles = scene.cycles
    cycles.device = 'CPU'
    cycles.samples = 1                     # a world seen by camera rays is not noisy
    cycles.use_adaptive_sampling = False
    cycles.use_denoising = False
    cycles.pixel_filter_type = 'BLACKMAN_HARRIS'
    cycles.filter_width = 0.01             # Cycles' smallest: rays through pixel centres
    cycles.seed = 0
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.render.use_motion_blur = False
    settings = scene.render.image_settings
    settings.file_format, settings.color_mode, settings.color_depth = 'OPEN_EXR', 'RGBA', '32'
    scene.view_settings.view_transform = 'Standard'
    scene.view_settings.exposure, scene.view_settings.gamma = 0.0, 1.0
    camera = bpy.data.objects.new("BakeCamera", bpy.data.cameras.new("BakeCamera"))
    scene.collection.objects.link(camera)
    scene.camera = camera
    return scene, camera


def render(scene, path):
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(path)
    w, h = image.size
    pixels = np.empty(w * h * 4, np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return pixels.reshape(h, w, 4)


def bake_map(scene, camera, width, out_dir):
    camera.data.type = 'PANO'
    camera.data.panorama_type = 'EQUIRECTANGULAR'
    camera.location = (0, 0, 0)
    camera.rotation_euler = (math.pi / 2, 0, -math.pi / 2)   # along +X, +Z up
    scene.render.resolution_x, scene.render.resolution_y = width, width // 2
    np.save(f"{out_dir}/map.npy", render(scene, f"{out_dir}/map.exr"))


def disc_view(scene, camera, sun, half_angle):
    """A square perspective camera aimed at the sun; the world direction of each pixel."""
    half_view = min(DISC_VIEW * half_angle, math.radians(80))
    data = camera.data
    data.type, data.sensor_fit, data.lens = 'PERSP', 'HORIZONTAL', 1000.0
    data.sensor_width = 2 * data.lens * math.tan(half_view)
    data.clip_start, data.clip_end = 1e-3, 1e3
    rotation = Vector(sun).to_track_quat('-Z', 'Y').to_matrix()
    camera.matrix_world = Matrix.Translation((0, 0, 0)) @ rotation.to_4x4()
    scene.render.resolution_x = scene.render.resolution_y = DISC_PIXELS
    offsets = ((np.arange(DISC_PIXELS) + 0.5) / DISC_PIXELS - 0.5) * 2 * math.tan(half_view)
    x, y = np.meshgrid(offsets, offsets)            # row 0 at the bottom, as the pixels
    local = np.stack([x, y, -np.ones_like(x)], axis=-1).reshape(-1, 3)
    dirs = local @ np.array(rotation, np.float64).T
    return dirs / np.linalg.norm(dirs, axis=1, keepdims=True)


def main(argv):
    blend, world_name, node_name, out_dir, width = argv[:5]
    bpy.ops.wm.read_factory_settings(use_empty=True)   # nothing but the world in view
    with bpy.data.libraries.load(blend) as (source, target):
        target.worlds = [world_name]
    world = target.worlds[0]
    sky = world.node_tree.nodes[node_name]
    scene, camera = setup_scene(world)
    had_disc = getattr(sky, "sun_disc", False)
    if hasattr(sky, "sun_disc"):
        sky.sun_disc = False
    bake_map(scene, camera, int(width), out_dir)
    if len(argv) > 5 and had_disc:
        sun, half_angle = [float(v) for v in argv[5:8]], float(argv[8])
        dirs = disc_view(scene, camera, sun, half_angle)
        np.save(f"{out_dir}/disc_dirs.npy", dirs)
        np.save(f"{out_dir}/disc_off.npy", render(scene, f"{out_dir}/disc_off.exr").reshape(-1, 4))
        sky.sun_disc = True
        np.save(f"{out_dir}/disc_on.npy", render(scene, f"{out_dir}/disc_on.exr").reshape(-1, 4))


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:])
