"""Procedural texture nodes in a material, against Cycles: one small scene per texture.

The scenes are those of test_graph_cycles.py (a floor and a smooth sphere under a sky, a
Diffuse BSDF driven by the graph), rendered by both, with the per-channel image means
compared within K standard errors of their difference. Most textures read their default
coordinates (Generated), the others the Object coordinates, so both are tested through the
exporter too; one drives a Bump node, which evaluates the texture at offset points.
test_procedural_cycles.py checks the texture functions themselves pixel for pixel.
"""
import numpy as np
import pytest

from test_graph_cycles import K, compare, diffuse_driven_by, link, new_material, output


def texture_material(name, kind, settings=None, inputs=None, out='Color', coords=None):
    mat, t = new_material(name)
    tex = t.nodes.new(kind)
    for key, value in (settings or {}).items():
        setattr(tex, key, value)
    for key, value in (inputs or {}).items():
        tex.inputs[key].default_value = value
    if coords is not None:
        link(t, t.nodes.new('ShaderNodeTexCoord').outputs[coords], tex.inputs['Vector'])
    diffuse_driven_by(t, tex.outputs[out])
    return mat, t, tex


def checker_material():
    mat, t, tex = texture_material("Checker", 'ShaderNodeTexChecker', inputs={
        'Scale': 3.0, 'Color1': (0.9, 0.2, 0.1, 1), 'Color2': (0.1, 0.3, 0.8, 1)})
    return mat


def noise_material():
    mat, t, tex = texture_material("Noise", 'ShaderNodeTexNoise', settings={'noise_dimensions': '4D'},
                                   inputs={'Scale': 4.0, 'Detail': 3.0, 'Distortion': 0.5, 'W': 0.3})
    return mat


def ridged_noise_material():
    mat, t, tex = texture_material("Ridged", 'ShaderNodeTexNoise', out='Fac', coords='Object',
                                   settings={'noise_type': 'RIDGED_MULTIFRACTAL', 'noise_dimensions': '2D'},
                                   inputs={'Scale': 2.0, 'Detail': 2.0, 'Offset': 1.0, 'Gain': 2.0})
    return mat


def voronoi_material():
    mat, t, tex = texture_material("Voronoi", 'ShaderNodeTexVoronoi', inputs={'Scale': 6.0})
    return mat


def voronoi_edge_material():
    mat, t, tex = texture_material("VoronoiEdge", 'ShaderNodeTexVoronoi', out='Distance', coords='Object',
                                   settings={'feature': 'DISTANCE_TO_EDGE', 'voronoi_dimensions': '2D'},
                                   inputs={'Scale': 3.0})
    return mat


def gradient_material():
    mat, t, tex = texture_material("Gradient", 'ShaderNodeTexGradient', out='Color', coords='Object',
                                   settings={'gradient_type': 'SPHERICAL'})
    return mat


def wave_material():
    mat, t, tex = texture_material("Wave", 'ShaderNodeTexWave', out='Fac',
                                   settings={'wave_type': 'RINGS', 'rings_direction': 'SPHERICAL',
                                             'wave_profile': 'SAW'},
                                   inputs={'Scale': 3.0, 'Distortion': 2.0})
    return mat


def noise_bump_material(scale=2.0, distance=0.1, name="NoiseBump"):
    mat, t = new_material(name)
    tex = t.nodes.new('ShaderNodeTexNoise')
    tex.inputs['Scale'].default_value = scale
    tex.inputs['Detail'].default_value = 0.0
    bump = t.nodes.new('ShaderNodeBump')
    bump.inputs['Distance'].default_value = distance
    link(t, tex.outputs['Fac'], bump.inputs['Height'])
    d = t.nodes.new('ShaderNodeBsdfDiffuse')
    link(t, d.outputs[0], output(t))
    link(t, bump.outputs['Normal'], d.inputs['Normal'])
    return mat


def strong_noise_bump_material():
    # Steep bumps: Cycles' bump shadowing term (bump_correction.h) darkens the diffuse lobe
    # where the bumped normal leans far from the smooth one; without it Tempera was 4% bright.
    return noise_bump_material(6.0, 0.2, "StrongNoiseBump")


FAMILIES = [checker_material, noise_material, ridged_noise_material, voronoi_material,
            voronoi_edge_material, gradient_material, wave_material, noise_bump_material,
            strong_noise_bump_material]


@pytest.mark.parametrize("make", FAMILIES, ids=lambda f: f.__name__)
def test_procedural_texture_matches_cycles(make, tmp_path):
    z, report, data, _ = compare(make, tmp_path)
    assert data.warnings == [], data.warnings
    assert np.all(np.abs(z) < K), report


def linear_gradient_material():
    mat, t, tex = texture_material("LinearGradient", 'ShaderNodeTexGradient', out='Fac')
    return mat


def test_the_comparison_fails_without_the_texture_space(tmp_path):
    """Negative control: Generated read as the unnormalised Object coordinates (the texture
    space ignored) is far outside the tolerance on the same scene, which matches."""
    from tempera import _core
    from test_graph_cycles import render_tempera
    z, report, data, (_, c_mean, c_se, _) = compare(linear_gradient_material, tmp_path)
    assert np.all(np.abs(z) < K), report
    code = data.materials[0].program.code
    for i, ins in enumerate(code):
        if ins[0] == _core.Op.Input and ins[1] == _core.InputKind.GENERATED.value:
            code[i] = (ins[0], _core.InputKind.OBJECT.value, *ins[2:])
    t_mean, t_se, _ = render_tempera(None, data)
    z = (t_mean - c_mean) / np.sqrt(c_se ** 2 + t_se ** 2)
    assert np.any(np.abs(z) > 4 * K), z


def compare_built(sc, tmp_path):
    """compare() for a scene the test has changed after build_scene: (z, report, data)."""
    from test_graph_cycles import render_cycles, render_tempera
    c_mean, c_se = render_cycles(sc, tmp_path)
    t_mean, t_se, data = render_tempera(sc)
    z = (t_mean - c_mean) / np.sqrt(c_se ** 2 + t_se ** 2)
    report = f"Tempera {np.round(t_mean, 4)}, Cycles {np.round(c_mean, 4)}, z {np.round(z, 2)}"
    print(report)
    assert data.warnings == [], data.warnings
    return z, report, data


def object_info_material():
    mat, t = new_material("ObjectInfo")
    info = t.nodes.new('ShaderNodeObjectInfo')
    mix = t.nodes.new('ShaderNodeMix')
    mix.data_type = 'RGBA'
    link(t, info.outputs['Random'], mix.inputs['Factor'])
    link(t, info.outputs['Color'], mix.inputs[6])                # A
    scaled = t.nodes.new('ShaderNodeVectorMath')
    scaled.operation = 'MULTIPLY_ADD'
    link(t, info.outputs['Location'], scaled.inputs[0])
    scaled.inputs[1].default_value = (0.8, 0.8, 0.8)
    scaled.inputs[2].default_value = (0.4, 0.4, 0.4)
    link(t, scaled.outputs[0], mix.inputs[7])                    # B
    alpha = t.nodes.new('ShaderNodeMath')
    alpha.operation = 'MULTIPLY'
    link(t, info.outputs['Alpha'], alpha.inputs[0])
    alpha.inputs[1].default_value = 0.5
    d = diffuse_driven_by(t, mix.outputs[2])
    link(t, alpha.outputs[0], d.inputs['Roughness'])
    return mat


def test_object_info_matches_cycles(tmp_path):
    """Location, Color, Alpha and Random of two objects (each with its own colour) and two
    instances of the sphere's mesh placed by a collection instance."""
    import bpy
    from test_graph_cycles import build_scene
    sc = build_scene(object_info_material)
    sc.objects["Plane"].color = (0.9, 0.3, 0.2, 0.6)
    sphere = sc.objects["Sphere"]
    sphere.color = (0.2, 0.5, 0.9, 1.0)
    balls = bpy.data.collections.new("Balls")
    ball = bpy.data.objects.new("Ball", sphere.data)
    ball.scale = (0.4, 0.4, 0.4)
    ball.color = (0.7, 0.9, 0.1, 0.3)
    balls.objects.link(ball)
    for name, location in (("BallsA", (-1.2, -0.6, 0.3)), ("BallsB", (1.3, -0.9, 0.3))):
        empty = bpy.data.objects.new(name, None)
        empty.instance_type, empty.instance_collection = 'COLLECTION', balls
        empty.location = location
        sc.collection.objects.link(empty)
    z, report, data = compare_built(sc, tmp_path)
    assert data.instance_info is not None and len(data.instance_info) == 4
    assert np.all(np.abs(z) < K), report


def color_attribute_material():
    """Color Attribute's Color times the Attribute node's Fac of the same attribute (by name)
    plus its UV map's Vector; Alpha on Roughness."""
    mat, t = new_material("ColorAttribute")
    attr = t.nodes.new('ShaderNodeVertexColor')
    named = t.nodes.new('ShaderNodeAttribute')
    named.attribute_name = "Paint"
    uv = t.nodes.new('ShaderNodeAttribute')
    uv.attribute_name = "UVMap"
    tint = t.nodes.new('ShaderNodeMix')
    tint.data_type, tint.blend_type = 'RGBA', 'MULTIPLY'
    tint.inputs['Factor'].default_value = 1.0
    link(t, attr.outputs['Color'], tint.inputs[6])
    link(t, named.outputs['Fac'], tint.inputs[7])
    add = t.nodes.new('ShaderNodeVectorMath')
    link(t, tint.outputs[2], add.inputs[0])
    scale = t.nodes.new('ShaderNodeVectorMath')
    scale.operation = 'SCALE'
    link(t, uv.outputs['Vector'], scale.inputs[0])
    scale.inputs['Scale'].default_value = 0.3
    link(t, scale.outputs[0], add.inputs[1])
    d = diffuse_driven_by(t, add.outputs[0])
    link(t, attr.outputs['Alpha'], d.inputs['Roughness'])
    return mat


def test_color_attribute_matches_cycles(tmp_path):
    """The render colour attribute, through the Color Attribute and the Attribute nodes: bytes
    per corner on the floor, floats per point on the sphere (and an unused second attribute,
    which must not be the one read); and the UV map through the Attribute node."""
    from test_graph_cycles import build_scene
    sc = build_scene(color_attribute_material)
    rng = np.random.default_rng(5)
    for name, domain, kind in (("Plane", 'CORNER', 'BYTE_COLOR'), ("Sphere", 'POINT', 'FLOAT_COLOR')):
        mesh = sc.objects[name].data
        mesh.color_attributes.new("Decoy", kind, domain)
        layer = mesh.color_attributes.new("Paint", kind, domain)
        mesh.color_attributes.render_color_index = mesh.color_attributes.find("Paint")
        values = rng.uniform(0.05, 0.95, (len(layer.data), 4)).astype(np.float32)
        layer.data.foreach_set('color', values.reshape(-1))
    z, report, data = compare_built(sc, tmp_path)
    assert data.corner_colors is not None
    assert np.all(np.abs(z) < K), report


def test_generated_ignores_deforming_modifiers(tmp_path):
    """Generated reads the mesh before its deforming modifiers (Cycles' undeformed
    coordinates): a sphere squashed and moved by a Simple Deform and a Displace modifier
    keeps the gradient of its undeformed shape."""
    from test_graph_cycles import build_scene
    sc = build_scene(linear_gradient_material)
    sphere = sc.objects["Sphere"]
    displace = sphere.modifiers.new("Displace", 'DISPLACE')
    displace.strength = 0.25
    taper = sphere.modifiers.new("Taper", 'SIMPLE_DEFORM')
    taper.deform_method, taper.factor, taper.deform_axis = 'TAPER', 0.8, 'Z'
    z, report, data = compare_built(sc, tmp_path)
    assert np.all(np.abs(z) < K), report


def textured_emission_material(mix_with_diffuse=False):
    """Emission whose colour is a Checker and whose strength a Gradient: it varies over the
    surface, for the camera and as a light (next-event estimation and MIS)."""
    mat, t, tex = texture_material("Textured emission", 'ShaderNodeTexChecker', inputs={
        'Scale': 3.0, 'Color1': (1.0, 0.6, 0.2, 1), 'Color2': (0.1, 0.3, 1.0, 1)})
    emission = t.nodes.new('ShaderNodeEmission')
    gradient = t.nodes.new('ShaderNodeTexGradient')
    strength = t.nodes.new('ShaderNodeMath')
    strength.operation = 'MULTIPLY_ADD'
    strength.inputs[1].default_value = 6.0
    strength.inputs[2].default_value = 1.0
    link(t, gradient.outputs['Fac'], strength.inputs[0])
    link(t, tex.outputs['Color'], emission.inputs['Color'])
    link(t, strength.outputs[0], emission.inputs['Strength'])
    shader = emission.outputs[0]
    if mix_with_diffuse:
        mix = t.nodes.new('ShaderNodeMixShader')
        link(t, gradient.outputs['Fac'], mix.inputs['Fac'])
        link(t, t.nodes.new('ShaderNodeBsdfDiffuse').outputs[0], mix.inputs[1])
        link(t, shader, mix.inputs[2])
        shader = mix.outputs[0]
    link(t, shader, output(t))
    return mat


@pytest.mark.parametrize("mixed", [False, True])
def test_textured_emission_matches_cycles(tmp_path, mixed):
    """A textured emitter lighting a diffuse floor under a dim sky (and, mixed, an emission
    mixed into a diffuse by a varying factor): Cycles' image mean within K standard errors."""
    import bpy
    from test_graph_cycles import build_scene
    sc = build_scene(linear_gradient_material)
    sc.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.1
    sphere = sc.objects["Sphere"]
    sphere.data.materials[0] = textured_emission_material(mixed)
    z, report, data = compare_built(sc, tmp_path)
    from tempera.shading import Reg
    assert any(isinstance(m.emission, Reg) for m in data.materials)
    assert np.all(np.abs(z) < K), report
