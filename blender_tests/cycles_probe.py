"""Cycles as a texture probe: one 1-spp camera ray through each pixel centre of a plane
whose material is Emission (strength 1) fed by a node, so a linear EXR holds the node's
value at analytically known object coordinates.

An orthographic camera looks down -Z at a plane z = slope_x * x + slope_y * y + offset in
object space (object at the origin, unrotated), so pixel (i, j), j counted from the bottom,
sees the point x = cx + ((i + 0.5) / n - 0.5) * size, y likewise, z from the plane. The
pixel filter is 0.01 px wide, so every sample lands within 0.005 px of its centre.
"""
import os
import tempfile

import bpy
import numpy as np

from scenes.unbiased_cycles import float_exr_output, make_cycles_unbiased
from tempera.image_io import read_exr


def pixel_points(n, center, size, slope=(0.0, 0.0), offset=0.0):
    """(n, n, 3) float64 points of the plane seen at the pixel centres, row 0 at the bottom."""
    t = (np.arange(n) + 0.5) / n - 0.5
    xx, yy = np.meshgrid(center[0] + t * size, center[1] + t * size)
    return np.stack([xx, yy, slope[0] * xx + slope[1] * yy + offset], axis=-1)


class EmissionProbe:
    def __init__(self, resolution=64, center=(0.5, 0.5), size=1.6, slope=(0.0, 0.0), offset=0.0):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.scene = scene = bpy.context.scene
        self.n, self.center, self.size, self.slope, self.offset = resolution, center, size, slope, offset
        make_cycles_unbiased(scene, samples=1)
        scene.cycles.max_bounces = 0
        scene.cycles.filter_width = 0.01
        scene.cycles.seed = 0
        float_exr_output(scene, resolution, resolution)
        scene.view_settings.view_transform = 'Standard'
        scene.render.film_transparent = False
        scene.world = None

        cam_data = bpy.data.cameras.new("probe")
        cam_data.type = 'ORTHO'
        cam_data.ortho_scale = size
        cam_data.clip_start, cam_data.clip_end = 0.01, 1000.0
        cam = bpy.data.objects.new("probe", cam_data)
        cam.location = (center[0], center[1], 50.0)
        scene.collection.objects.link(cam)
        scene.camera = cam

        # A plane far larger than the view, so every pixel sees it.
        lo, hi = -4.0 * size, 4.0 * size
        corners = [(center[0] + a, center[1] + b) for a, b in ((lo, lo), (hi, lo), (hi, hi), (lo, hi))]
        verts = [(x, y, self.plane_z(x, y)) for x, y in corners]
        mesh = bpy.data.meshes.new("plane")
        mesh.from_pydata(verts, [], [(0, 1, 2, 3)])
        self.plane = bpy.data.objects.new("plane", mesh)
        scene.collection.objects.link(self.plane)
        self.material = bpy.data.materials.new("probe")
        mesh.materials.append(self.material)
        tree = self.material.node_tree
        tree.nodes.clear()
        self.nodes, self.links = tree.nodes, tree.links
        out = self.nodes.new("ShaderNodeOutputMaterial")
        self.emission = self.nodes.new("ShaderNodeEmission")
        self.emission.inputs["Strength"].default_value = 1.0
        self.links.new(self.emission.outputs["Emission"], out.inputs["Surface"])
        self.coordinates = self.nodes.new("ShaderNodeTexCoord")

    def plane_z(self, x, y):
        return self.slope[0] * x + self.slope[1] * y + self.offset

    def points(self):
        """(n, n, 3) float64 object coordinates of the pixel centres, row 0 at the bottom."""
        return pixel_points(self.n, self.center, self.size, self.slope, self.offset)

    def show(self, socket):
        """Emit this output socket's value (colour or float)."""
        self.links.new(socket, self.emission.inputs["Color"])

    def render(self):
        """(n, n, 3) linear RGB from Cycles, row 0 at the bottom."""
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "probe.exr")
            self.scene.render.filepath = path
            bpy.ops.render.render(write_still=True)
            pixels, channels, _ = read_exr(path)
        index = {c: i for i, c in enumerate(channels)}
        rgb = pixels[..., [index[c] for c in "RGB"]]
        return np.ascontiguousarray(rgb[::-1])
