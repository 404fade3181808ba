"""Small scenes for BSDF lobe parity with Cycles, built by script: a sphere over a floor,
a constant world and a sun, rendered by Cycles and by Tempera at the same resolution.

The floor and the sphere each take a material made by a caller-supplied function, so a test
can put one lobe family on the sphere and keep the floor a default Principled BSDF.
"""
from __future__ import annotations

import math
import os
import sys

import numpy as np

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for _p in (_ROOT, os.path.join(_ROOT, "native"), os.path.join(_ROOT, "scenes")):
    if _p not in sys.path:
        sys.path.append(_p)

import bpy  # noqa: E402

from unbiased_cycles import float_exr_output, make_cycles_unbiased  # noqa: E402

RES = 48
BOUNCES = 8


def node_material(name, make_shader):
    """A material whose surface is the shader node make_shader(node_tree) returns."""
    mat = bpy.data.materials.new(name)
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new('ShaderNodeOutputMaterial')
    shader = make_shader(nt)
    nt.links.new(shader.outputs[0], out.inputs['Surface'])
    return mat


def principled(**inputs):
    """A make_shader for a Principled BSDF with the given inputs (Blender's defaults else)."""
    def make(nt):
        node = nt.nodes.new('ShaderNodeBsdfPrincipled')
        for key, value in inputs.items():
            if key == 'distribution':
                node.distribution = value
            else:
                node.inputs[key].default_value = value
        return node
    return make


def shader_node(kind, distribution=None, **inputs):
    """A make_shader for one BSDF node (e.g. 'ShaderNodeBsdfDiffuse') with the given inputs."""
    def make(nt):
        node = nt.nodes.new(kind)
        if distribution is not None:
            node.distribution = distribution
        for key, value in inputs.items():
            node.inputs[key].default_value = value
        return node
    return make


def _mesh_object(name, verts, faces, material, smooth=False):
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    if smooth:
        for poly in me.polygons:
            poly.use_smooth = True
    me.materials.append(material)
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _uv_sphere(radius, centre, rings=24, segments=48):
    verts, faces = [], []
    for i in range(1, rings):
        theta = math.pi * i / rings
        for j in range(segments):
            phi = 2 * math.pi * j / segments
            verts.append((centre[0] + radius * math.sin(theta) * math.cos(phi),
                          centre[1] + radius * math.sin(theta) * math.sin(phi),
                          centre[2] + radius * math.cos(theta)))
    top, bottom = len(verts), len(verts) + 1
    verts += [(centre[0], centre[1], centre[2] + radius), (centre[0], centre[1], centre[2] - radius)]
    for j in range(segments):
        k = (j + 1) % segments
        faces.append((top, j, k))
        faces.append((bottom, (rings - 2) * segments + k, (rings - 2) * segments + j))
        for i in range(rings - 2):
            a, b = i * segments + j, i * segments + k
            faces.append((a, a + segments, b + segments, b))
    return verts, faces


def build(sphere_shader, floor_shader=None, *, spp=64, world=0.6, sun=2.0, card=False):
    """A fresh scene: the sphere has sphere_shader, the floor floor_shader (default Principled).

    card=True instead shows one square card facing the camera in front of the world, with no
    floor and no sun: a pass-through lobe seen against the world alone.
    """
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    make_cycles_unbiased(sc, spp)
    c = sc.cycles
    for attr in ('max_bounces', 'diffuse_bounces', 'glossy_bounces', 'transmission_bounces',
                 'transparent_max_bounces'):
        setattr(c, attr, BOUNCES)
    c.caustics_reflective = c.caustics_refractive = True
    c.light_sampling_threshold = 0.0
    sc.render.threads_mode = 'FIXED'
    sc.render.threads = 2
    float_exr_output(sc, RES, RES)
    sc.view_settings.view_transform = 'Standard'

    w = bpy.data.worlds.new("World")
    bg = w.node_tree.nodes['Background']
    bg.inputs['Color'].default_value = (1.0, 1.0, 1.0, 1.0)
    bg.inputs['Strength'].default_value = world
    sc.world = w

    cam = bpy.data.cameras.new("Camera")
    cam.lens = 40.0
    cam_obj = bpy.data.objects.new("Camera", cam)
    cam_obj.location = (0.0, -5.0, 4.5)
    cam_obj.rotation_euler = (math.radians(52.0), 0.0, 0.0)
    sc.collection.objects.link(cam_obj)
    sc.camera = cam_obj
    if card:
        # Square to the view axis, 3 m ahead, covering the middle of the image.
        h = 0.6
        verts = [(-h, 0, -h), (h, 0, -h), (h, 0, h), (-h, 0, h)]
        obj = _mesh_object("Card", verts, [(0, 1, 2, 3)], node_material("Card", sphere_shader))
        obj.location = (0.0, -5.0 + 3.0 * math.sin(math.radians(52.0)), 4.5 - 3.0 * math.cos(math.radians(52.0)))
        obj.rotation_euler = (math.radians(52.0 - 90.0), 0.0, 0.0)
        return sc

    floor = node_material("Floor", floor_shader or principled())
    half = 30.0
    _mesh_object("Floor", [(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)],
                 [(0, 1, 2, 3)], floor)
    verts, faces = _uv_sphere(1.0, (0.0, 0.0, 1.0))
    _mesh_object("Sphere", verts, faces, node_material("Sphere", sphere_shader), smooth=True)

    lamp = bpy.data.lights.new("Sun", 'SUN')
    lamp.energy = sun
    lamp.angle = math.radians(10.0)
    sun_obj = bpy.data.objects.new("Sun", lamp)
    sun_obj.rotation_euler = (math.radians(40.0), 0.0, math.radians(30.0))
    sc.collection.objects.link(sun_obj)
    return sc


def render_cycles(path, seed):
    """Cycles' image (rows from the top) of the current scene."""
    sys.path.insert(0, os.path.join(bpy.utils.resource_path('LOCAL'),
                                    'python/lib/python3.11/site-packages'))
    import OpenImageIO as oiio
    sc = bpy.context.scene
    sc.cycles.seed = seed
    sc.render.engine = 'CYCLES'
    sc.render.filepath = path
    bpy.ops.render.render(write_still=True)
    buf = oiio.ImageBuf(path)
    return np.asarray(buf.get_pixels(oiio.FLOAT))[..., :3].astype(np.float64)


def render_tempera(spp, seed):
    """Tempera's mean image and per-pixel variance of that mean, for the current scene."""
    from addon.export.render_depsgraph import export_for_render
    from tempera.renderer import Renderer, RenderSettings
    data = export_for_render(bpy.context.scene)
    snap = Renderer(data, RenderSettings(spp=spp, seed=seed)).run()
    return (np.asarray(snap.image, np.float64)[..., :3], np.asarray(snap.variance, np.float64)[..., :3],
            data)
