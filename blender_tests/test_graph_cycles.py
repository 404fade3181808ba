"""The compiled shader graph against Cycles, one small scene per node family.

Each scene is a floor and a smooth sphere under a uniform sky, built here; a material whose
node graph drives a Diffuse or GGX Glossy BSDF (lobes Tempera matches Cycles with exactly,
so a difference is the graph's) covers both. Both renderers render it, and the per-channel
image means must agree within K standard errors of their difference: Tempera's from its own
per-pixel variance, Cycles' from the spread between two renders with different seeds.
"""
import math
import os
import sys

import bpy
import numpy as np
import pytest

sys.path.insert(0, os.path.join(bpy.utils.resource_path('LOCAL'),
                                'python/lib/python3.11/site-packages'))
sys.path.append(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scenes"))
oiio = pytest.importorskip("OpenImageIO")

from addon.export.render_depsgraph import export_for_render  # noqa: E402
from tempera.renderer import Renderer, RenderSettings  # noqa: E402
from unbiased_cycles import make_cycles_unbiased  # noqa: E402

RES = 40
CYCLES_SPP = 64       # per render; two renders
TEMPERA_SPP = 128
K = 4.5               # standard errors of the difference of the means
SKY = (0.9, 0.95, 1.0)


def build_scene(make):
    """Floor (4 x 4 m, UVs 0..1) and a smooth UV sphere, both with the material make()."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    material = make()
    sc = bpy.context.scene
    sc.render.resolution_x = sc.render.resolution_y = RES
    sc.render.resolution_percentage = 100
    sc.cycles.max_bounces = 3
    world = bpy.data.worlds.new("Sky")
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (*SKY, 1)
    sc.world = world
    bpy.ops.mesh.primitive_plane_add(size=4.0)
    floor = bpy.context.object
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.6, location=(0.2, 0.1, 0.6), segments=32,
                                         ring_count=16)
    sphere = bpy.context.object
    bpy.ops.object.shade_smooth()
    for ob in (floor, sphere):
        ob.data.materials.append(material)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.location = (0.0, -3.4, 2.4)
    direction = np.array((0.0, 0.0, 0.35)) - np.array(cam.location)
    from mathutils import Vector
    cam.rotation_euler = Vector(direction).to_track_quat('-Z', 'Y').to_euler()
    sc.collection.objects.link(cam)
    sc.camera = cam
    return sc


def render_cycles(sc, tmp_path):
    make_cycles_unbiased(sc, CYCLES_SPP)
    sc.cycles.use_animated_seed = False
    image = sc.render.image_settings
    image.file_format = 'OPEN_EXR'
    image.color_depth = '32'
    renders = []
    for seed in (1, 2):
        sc.cycles.seed = seed
        sc.render.filepath = str(tmp_path / f"cycles{seed}.exr")
        bpy.ops.render.render(write_still=True)
        inp = oiio.ImageInput.open(sc.render.filepath)
        names = list(inp.spec().channelnames)
        px = inp.read_image(format='float')
        inp.close()
        renders.append(px[..., [names.index(c) for c in "RGB"]].astype(np.float64))
    a, b = renders
    mean = 0.5 * (a + b)
    # Var of the average of two independent renders, per pixel: E[(a - b)^2] / 4.
    se = np.sqrt(((a - b) ** 2 / 4).sum(axis=(0, 1))) / (RES * RES)
    return mean.mean(axis=(0, 1)), se


def render_tempera(sc, data=None):
    data = data or export_for_render(sc)
    snap = Renderer(data, RenderSettings(spp=TEMPERA_SPP, seed=11)).run()
    img = snap.image[..., :3].astype(np.float64)
    se = np.sqrt(snap.variance.astype(np.float64).sum(axis=(0, 1))) / (RES * RES)
    return img.mean(axis=(0, 1)), se, data


def compare(make, tmp_path):
    sc = build_scene(make)
    material = sc.objects["Plane"].data.materials[0]
    c_mean, c_se = render_cycles(sc, tmp_path)
    t_mean, t_se, data = render_tempera(sc)
    z = (t_mean - c_mean) / np.sqrt(c_se ** 2 + t_se ** 2)
    report = (f"{material.name}: Tempera {np.round(t_mean, 4)}, Cycles {np.round(c_mean, 4)}, "
              f"ratio {np.round(t_mean / c_mean, 4)}, z {np.round(z, 2)}")
    print(report)
    return z, report, data, (t_mean, c_mean, c_se, t_se)


# Materials, one per node family

def new_material(name):
    mat = bpy.data.materials.new(name)
    tree = mat.node_tree
    tree.nodes.remove(tree.nodes["Principled BSDF"])
    return mat, tree


def link(tree, a, b):
    tree.links.new(a, b)


def by_id(sockets, identifier):
    return next(s for s in sockets if s.identifier == identifier)


def output(tree):
    return tree.nodes["Material Output"].inputs["Surface"]


def uv_lanes(tree):
    """The X, Y outputs of a Separate XYZ of the UV."""
    sep = tree.nodes.new('ShaderNodeSeparateXYZ')
    link(tree, tree.nodes.new('ShaderNodeTexCoord').outputs['UV'], sep.inputs[0])
    return sep.outputs['X'], sep.outputs['Y']


def math_node(tree, operation, a, b=None):
    """A Math node of `operation` on socket a and a typed-in b."""
    node = tree.nodes.new('ShaderNodeMath')
    node.operation = operation
    link(tree, a, node.inputs[0])
    if b is not None:
        node.inputs[1].default_value = b
    return node.outputs[0]


def diffuse_driven_by(tree, color_socket):
    d = tree.nodes.new('ShaderNodeBsdfDiffuse')
    link(tree, color_socket, d.inputs['Color'])
    link(tree, d.outputs[0], output(tree))
    return d


def math_material():
    """Math (several operations), Clamp and Map Range on the UV and the position."""
    mat, t = new_material("Math family")
    uv = t.nodes.new('ShaderNodeTexCoord').outputs['UV']
    sep = t.nodes.new('ShaderNodeSeparateXYZ')
    link(t, uv, sep.inputs[0])
    sine = t.nodes.new('ShaderNodeMath')
    sine.operation = 'SINE'
    mul = t.nodes.new('ShaderNodeMath')
    mul.operation = 'MULTIPLY'
    mul.inputs[1].default_value = 9.0
    link(t, sep.outputs['X'], mul.inputs[0])
    link(t, mul.outputs[0], sine.inputs[0])
    rng = t.nodes.new('ShaderNodeMapRange')
    rng.inputs['From Min'].default_value = -1.0
    rng.inputs['To Min'].default_value = 0.1
    rng.inputs['To Max'].default_value = 0.9
    link(t, sine.outputs[0], rng.inputs['Value'])
    snap = t.nodes.new('ShaderNodeMath')
    snap.operation = 'SNAP'
    snap.inputs[1].default_value = 0.25
    link(t, sep.outputs['Y'], snap.inputs[0])
    clamp = t.nodes.new('ShaderNodeClamp')
    clamp.inputs['Min'].default_value = 0.2
    clamp.inputs['Max'].default_value = 0.7
    link(t, snap.outputs[0], clamp.inputs['Value'])
    comb = t.nodes.new('ShaderNodeCombineXYZ')
    link(t, rng.outputs['Result'], comb.inputs[0])
    link(t, clamp.outputs[0], comb.inputs[1])
    comb.inputs[2].default_value = 0.5
    diffuse_driven_by(t, comb.outputs[0])
    return mat


def color_material():
    """Color Ramp, RGB Curves, Hue/Saturation, Gamma, Bright/Contrast, Invert, Mix modes."""
    mat, t = new_material("Color family")
    uv = t.nodes.new('ShaderNodeTexCoord').outputs['UV']
    sep = t.nodes.new('ShaderNodeSeparateXYZ')
    link(t, uv, sep.inputs[0])
    ramp = t.nodes.new('ShaderNodeValToRGB')
    ramp.color_ramp.elements[0].color = (0.8, 0.2, 0.1, 1)
    ramp.color_ramp.elements[1].color = (0.1, 0.3, 0.9, 1)
    ramp.color_ramp.elements.new(0.5).color = (0.2, 0.9, 0.3, 1)
    link(t, sep.outputs['X'], ramp.inputs['Fac'])
    curves = t.nodes.new('ShaderNodeRGBCurve')
    curves.mapping.curves[3].points[0].location = (0.0, 0.15)
    curves.mapping.curves[0].points.new(0.5, 0.7)
    link(t, ramp.outputs['Color'], curves.inputs['Color'])
    hue = t.nodes.new('ShaderNodeHueSaturation')
    hue.inputs['Hue'].default_value = 0.6
    hue.inputs['Saturation'].default_value = 0.8
    link(t, curves.outputs[0], hue.inputs['Color'])
    gamma = t.nodes.new('ShaderNodeGamma')
    gamma.inputs['Gamma'].default_value = 1.6
    link(t, hue.outputs[0], gamma.inputs['Color'])
    bc = t.nodes.new('ShaderNodeBrightContrast')
    bc.inputs['Bright'].default_value = 0.05
    bc.inputs['Contrast'].default_value = 0.2
    link(t, gamma.outputs[0], bc.inputs['Color'])
    inv = t.nodes.new('ShaderNodeInvert')
    inv.inputs['Fac'].default_value = 0.3
    link(t, bc.outputs[0], inv.inputs['Color'])
    mix = t.nodes.new('ShaderNodeMix')
    mix.data_type = 'RGBA'
    mix.blend_type = 'OVERLAY'
    link(t, sep.outputs['Y'], by_id(mix.inputs, 'Factor_Float'))
    link(t, inv.outputs[0], by_id(mix.inputs, 'A_Color'))
    by_id(mix.inputs, 'B_Color').default_value = (0.9, 0.6, 0.2, 1)
    diffuse_driven_by(t, by_id(mix.outputs, 'Result_Color'))
    return mat


def vector_material():
    """Texture Coordinate, Mapping, Vector Math and Geometry, into a colour."""
    mat, t = new_material("Vector family")
    geo = t.nodes.new('ShaderNodeNewGeometry')
    mapping = t.nodes.new('ShaderNodeMapping')
    mapping.inputs['Rotation'].default_value = (0.0, 0.0, 0.6)
    mapping.inputs['Scale'].default_value = (2.0, 1.5, 1.0)
    link(t, geo.outputs['Position'], mapping.inputs['Vector'])
    frac = t.nodes.new('ShaderNodeVectorMath')
    frac.operation = 'FRACTION'
    link(t, mapping.outputs[0], frac.inputs[0])
    dot = t.nodes.new('ShaderNodeVectorMath')
    dot.operation = 'DOT_PRODUCT'
    link(t, geo.outputs['Normal'], dot.inputs[0])
    dot.inputs[1].default_value = (0.0, 0.0, 1.0)
    scale = t.nodes.new('ShaderNodeVectorMath')
    scale.operation = 'SCALE'
    link(t, frac.outputs[0], scale.inputs[0])
    link(t, dot.outputs['Value'], scale.inputs['Scale'])
    absolute = t.nodes.new('ShaderNodeVectorMath')
    absolute.operation = 'ABSOLUTE'
    link(t, scale.outputs[0], absolute.inputs[0])
    diffuse_driven_by(t, absolute.outputs[0])
    return mat


def layering_material():
    """Layer Weight, Fresnel and Light Path driving Mix shaders of Diffuse and GGX Glossy."""
    mat, t = new_material("Layer family")
    diffuse = t.nodes.new('ShaderNodeBsdfDiffuse')
    diffuse.inputs['Color'].default_value = (0.7, 0.4, 0.2, 1)
    glossy = t.nodes.new('ShaderNodeBsdfGlossy')
    glossy.distribution = 'GGX'
    glossy.inputs['Roughness'].default_value = 0.3
    weight = t.nodes.new('ShaderNodeLayerWeight')
    weight.inputs['Blend'].default_value = 0.4
    mix = t.nodes.new('ShaderNodeMixShader')
    link(t, weight.outputs['Facing'], mix.inputs['Fac'])
    link(t, diffuse.outputs[0], mix.inputs[1])
    link(t, glossy.outputs[0], mix.inputs[2])
    fresnel = t.nodes.new('ShaderNodeFresnel')
    rough = t.nodes.new('ShaderNodeMath')
    rough.operation = 'MULTIPLY_ADD'
    link(t, fresnel.outputs[0], rough.inputs[0])
    rough.inputs[1].default_value = 2.0
    rough.inputs[2].default_value = 0.1
    link(t, rough.outputs[0], glossy.inputs['Roughness'])
    path = t.nodes.new('ShaderNodeLightPath')
    top = t.nodes.new('ShaderNodeMixShader')
    link(t, path.outputs['Is Camera Ray'], top.inputs['Fac'])
    grey = t.nodes.new('ShaderNodeBsdfDiffuse')
    grey.inputs['Color'].default_value = (0.5, 0.5, 0.5, 1)
    link(t, grey.outputs[0], top.inputs[1])
    link(t, mix.outputs[0], top.inputs[2])
    link(t, top.outputs[0], output(t))
    return mat


def group_material():
    """Nested node groups with group inputs, defaults and several outputs."""
    inner = bpy.data.node_groups.new("Inner", 'ShaderNodeTree')
    inner.interface.new_socket("X", in_out='INPUT', socket_type='NodeSocketFloat').default_value = 0.3
    inner.interface.new_socket("Gain", in_out='INPUT', socket_type='NodeSocketFloat').default_value = 0.5
    inner.interface.new_socket("Out", in_out='OUTPUT', socket_type='NodeSocketFloat')
    gi, go = inner.nodes.new('NodeGroupInput'), inner.nodes.new('NodeGroupOutput')
    m = inner.nodes.new('ShaderNodeMath')
    m.operation = 'MULTIPLY'
    inner.links.new(gi.outputs['X'], m.inputs[0])
    inner.links.new(gi.outputs['Gain'], m.inputs[1])
    inner.links.new(m.outputs[0], go.inputs['Out'])

    outer = bpy.data.node_groups.new("Outer", 'ShaderNodeTree')
    outer.interface.new_socket("UV", in_out='INPUT', socket_type='NodeSocketVector')
    outer.interface.new_socket("Color", in_out='OUTPUT', socket_type='NodeSocketColor')
    ogi, ogo = outer.nodes.new('NodeGroupInput'), outer.nodes.new('NodeGroupOutput')
    sep = outer.nodes.new('ShaderNodeSeparateXYZ')
    outer.links.new(ogi.outputs['UV'], sep.inputs[0])
    g1 = outer.nodes.new('ShaderNodeGroup')
    g1.node_tree = inner
    outer.links.new(sep.outputs['X'], g1.inputs['X'])     # Gain stays at its default 0.5
    g2 = outer.nodes.new('ShaderNodeGroup')
    g2.node_tree = inner
    g2.inputs['Gain'].default_value = 1.5
    outer.links.new(sep.outputs['Y'], g2.inputs['X'])
    comb = outer.nodes.new('ShaderNodeCombineColor')
    outer.links.new(g1.outputs['Out'], comb.inputs[0])
    outer.links.new(g2.outputs['Out'], comb.inputs[1])
    comb.inputs[2].default_value = 0.4
    outer.links.new(comb.outputs[0], ogo.inputs['Color'])

    mat, t = new_material("Group family")
    group = t.nodes.new('ShaderNodeGroup')
    group.node_tree = outer
    link(t, t.nodes.new('ShaderNodeTexCoord').outputs['UV'], group.inputs['UV'])
    diffuse_driven_by(t, group.outputs['Color'])
    return mat


def bump_material():
    """Bump of a sine-wave height of the UVs on a diffuse BSDF."""
    mat, t = new_material("Bump family")
    u, _ = uv_lanes(t)
    sine = math_node(t, 'SINE', math_node(t, 'MULTIPLY', u, 25.0))
    bump = t.nodes.new('ShaderNodeBump')
    bump.inputs['Distance'].default_value = 0.02
    link(t, sine, bump.inputs['Height'])
    rgb = t.nodes.new('ShaderNodeRGB')
    rgb.outputs[0].default_value = (0.8, 0.8, 0.8, 1)
    d = diffuse_driven_by(t, rgb.outputs[0])
    link(t, bump.outputs[0], d.inputs['Normal'])
    return mat


def normal_map_material():
    """A tangent-space Normal Map whose colour tilts with the UVs."""
    mat, t = new_material("Normal map family")
    u, _ = uv_lanes(t)
    wave = math_node(t, 'PINGPONG', u, 0.5)
    comb = t.nodes.new('ShaderNodeCombineColor')
    link(t, wave, comb.inputs[0])
    comb.inputs[1].default_value = 0.5
    comb.inputs[2].default_value = 0.9
    normal_mapped_glossy(t, comb.outputs[0], 0.4)
    return mat


def normal_mapped_glossy(t, color, roughness):
    """A GGX Glossy BSDF as the output, its normal a tangent-space Normal Map of `color`."""
    nmap = t.nodes.new('ShaderNodeNormalMap')
    link(t, color, nmap.inputs['Color'])
    glossy = t.nodes.new('ShaderNodeBsdfGlossy')
    glossy.distribution = 'GGX'
    glossy.inputs['Roughness'].default_value = roughness
    link(t, nmap.outputs[0], glossy.inputs['Normal'])
    link(t, glossy.outputs[0], output(t))


def grid_image():
    """Blender's colour grid saved as an 8-bit sRGB PNG and loaded back, as a user's file."""
    import tempfile
    generated = bpy.data.images.new("Grid source", 64, 64)
    generated.generated_type = 'COLOR_GRID'
    path = os.path.join(tempfile.mkdtemp(prefix="tempera_grid_"), "grid.png")
    generated.filepath_raw = path
    generated.file_format = 'PNG'
    generated.save()
    return bpy.data.images.load(path)


def image_material():
    """An Image Texture (an sRGB PNG, Linear) through Mapping, with its luminance as a bump
    height, on a diffuse BSDF."""
    mat, t = new_material("Image family")
    image = grid_image()
    mapping = t.nodes.new('ShaderNodeMapping')
    mapping.inputs['Scale'].default_value = (2.0, 2.0, 1.0)
    link(t, t.nodes.new('ShaderNodeTexCoord').outputs['UV'], mapping.inputs['Vector'])
    tex = t.nodes.new('ShaderNodeTexImage')
    tex.image = image
    link(t, mapping.outputs[0], tex.inputs['Vector'])
    d = diffuse_driven_by(t, tex.outputs['Color'])
    bump = t.nodes.new('ShaderNodeBump')
    bump.inputs['Distance'].default_value = 0.01
    bump.inputs['Strength'].default_value = 0.5
    link(t, tex.outputs['Color'], bump.inputs['Height'])
    link(t, bump.outputs['Normal'], d.inputs['Normal'])
    return mat


# The normal map once measured 1.0085x Cycles: the Cycles side had Filter Glossy at its
# default of 1, which blurs glossy paths; with unbiased settings it matches.
FAMILIES = [math_material, color_material, vector_material, layering_material, group_material,
            bump_material, image_material, normal_map_material]


@pytest.mark.parametrize("make", FAMILIES, ids=lambda f: getattr(f, '__name__', None))
def test_graph_matches_cycles(make, tmp_path):
    z, report, data, _ = compare(make, tmp_path)
    assert data.warnings == [], data.warnings
    assert np.all(np.abs(z) < K), report


def test_the_comparison_fails_when_the_graph_is_ignored(tmp_path):
    """Negative control: the old exporter's answer (the Diffuse's typed-in colour instead of
    the graph's) is far outside the tolerance on the same scene."""
    sc = build_scene(color_material)
    c_mean, c_se = render_cycles(sc, tmp_path)
    data = export_for_render(sc)
    from tempera import Lobe
    data.materials[0].lobes = [Lobe('diffuse', color=(0.8, 0.8, 0.8))]
    t_mean, t_se, _ = render_tempera(sc, data)
    z = (t_mean - c_mean) / np.sqrt(c_se ** 2 + t_se ** 2)
    assert np.all(np.abs(z) > 4 * K), z


def target_scene():
    """Issue 8's target: Principled default, metal and glass spheres over a floor whose
    Principled base colour is an image texture (through a node group that scales its UVs)
    and whose normal is bumped by the same image."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.resolution_x = sc.render.resolution_y = RES
    sc.render.resolution_percentage = 100
    sc.cycles.max_bounces = 4
    world = bpy.data.worlds.new("Sky")
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (*SKY, 1)
    sc.world = world

    image = grid_image()
    scale = bpy.data.node_groups.new("Tile", 'ShaderNodeTree')
    scale.interface.new_socket("UV", in_out='INPUT', socket_type='NodeSocketVector')
    scale.interface.new_socket("Tiled", in_out='OUTPUT', socket_type='NodeSocketVector')
    gi, go = scale.nodes.new('NodeGroupInput'), scale.nodes.new('NodeGroupOutput')
    mapping = scale.nodes.new('ShaderNodeMapping')
    mapping.inputs['Scale'].default_value = (2.0, 2.0, 1.0)
    scale.links.new(gi.outputs['UV'], mapping.inputs['Vector'])
    scale.links.new(mapping.outputs[0], go.inputs['Tiled'])

    floor_mat = bpy.data.materials.new("Floor")
    t = floor_mat.node_tree
    bsdf = t.nodes["Principled BSDF"]
    group = t.nodes.new('ShaderNodeGroup')
    group.node_tree = scale
    link(t, t.nodes.new('ShaderNodeTexCoord').outputs['UV'], group.inputs['UV'])
    tex = t.nodes.new('ShaderNodeTexImage')
    tex.image = image
    link(t, group.outputs['Tiled'], tex.inputs['Vector'])
    link(t, tex.outputs['Color'], bsdf.inputs['Base Color'])
    bump = t.nodes.new('ShaderNodeBump')
    bump.inputs['Distance'].default_value = 0.01
    bump.inputs['Strength'].default_value = 0.5
    link(t, tex.outputs['Color'], bump.inputs['Height'])
    link(t, bump.outputs['Normal'], bsdf.inputs['Normal'])

    bpy.ops.mesh.primitive_plane_add(size=4.0)
    bpy.context.object.data.materials.append(floor_mat)
    spheres = [("Default", {}), ("Metal", {"Metallic": 1.0, "Roughness": 0.3,
                                           "Base Color": (0.9, 0.6, 0.3, 1)}),
               ("Glass", {"Transmission Weight": 1.0, "Roughness": 0.0})]
    for i, (name, inputs) in enumerate(spheres):
        mat = bpy.data.materials.new(name)
        for key, value in inputs.items():
            mat.node_tree.nodes["Principled BSDF"].inputs[key].default_value = value
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.45, location=(-1.0 + i, 0.2, 0.45),
                                             segments=32, ring_count=16)
        bpy.ops.object.shade_smooth()
        bpy.context.object.data.materials.append(mat)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.location = (0.0, -3.6, 2.2)
    from mathutils import Vector
    cam.rotation_euler = (Vector((0.0, 0.0, 0.3)) - cam.location).to_track_quat('-Z', 'Y').to_euler()
    sc.collection.objects.link(cam)
    sc.camera = cam
    return sc


# Measured: 0.9984, 0.9989, 0.9985 of Cycles (R, G, B), no warnings. Before the Cycles side
# had Filter Glossy off (its default of 1 blurs glossy paths) and Principled glass took
# Cycles' sqrt(base) tint per crossing: 0.9957, 0.9937, 0.9899.
def test_issue_target_scene(tmp_path):
    """Within 1% of Cycles per channel (the mean's noise is checked to be well below 1%)."""
    sc = target_scene()
    c_mean, c_se = render_cycles(sc, tmp_path)
    t_mean, t_se, data = render_tempera(sc)
    report = f"target: Tempera {np.round(t_mean, 4)}, Cycles {np.round(c_mean, 4)}, ratio {np.round(t_mean / c_mean, 4)}"
    print(report)
    assert data.warnings == [], data.warnings
    assert np.all(np.sqrt(c_se ** 2 + t_se ** 2) < 0.004 * c_mean), report
    assert np.all(np.abs(t_mean / c_mean - 1) < 0.01), report


def tilted_normal_map_material():
    """A constant, strongly tilted tangent-space normal: its shading follows the tangents."""
    mat, t = new_material("Tilted normal map")
    rgb = t.nodes.new('ShaderNodeRGB')
    rgb.outputs[0].default_value = (0.95, 0.25, 0.6, 1)
    normal_mapped_glossy(t, rgb.outputs[0], 0.3)
    return mat


def test_normal_map_uses_blenders_tangents():
    """Tangent space from Blender's own MikkTSpace tangents (interpolated per corner, as in
    Cycles) on a coarse smooth sphere, and on a mirrored instance of it, compared with
    Cycles pixel by pixel (the excess error over the noise); the per-triangle UV tangent,
    as the negative control, is far off on the same scene."""
    from cycles_reference import Z_LIMIT, compare as compare_pixels, cycles_reference, prepare
    from tempera.renderer import Renderer, RenderSettings
    sc = build_scene(tilted_normal_map_material)
    sphere = sc.objects["Sphere"]
    sphere.scale = (1.4, 1.4, 1.4)
    sphere.location = (0.5, 0.3, 0.8)
    bpy.context.view_layer.objects.active = sphere
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    bpy.ops.mesh.decimate(ratio=0.15)
    bpy.ops.object.mode_set(mode='OBJECT')
    mirror = sphere.copy()
    mirror.scale = (-0.7, 0.7, 0.7)
    mirror.location = (-1.0, -0.8, 0.45)
    sc.collection.objects.link(mirror)
    prepare(sc, 2 * RES, 2 * RES, max_bounces=3)
    ref, ref_var = cycles_reference(sc, CYCLES_SPP)
    data = export_for_render(sc)
    assert data.warnings == [], data.warnings
    assert data.corner_tangents is not None
    results = []
    for tangents in (data.corner_tangents, None):
        data.corner_tangents = tangents
        snap = Renderer(data, RenderSettings(spp=TEMPERA_SPP, seed=11)).run()
        results.append(compare_pixels(snap.image[..., :3], snap.variance, ref[..., :3], ref_var))
    print("MikkTSpace: excess-error z", round(results[0].excess_error_z, 2),
          "per-triangle:", round(results[1].excess_error_z, 2))
    assert abs(results[0].excess_error_z) < Z_LIMIT
    assert results[1].excess_error_z > 2 * Z_LIMIT
