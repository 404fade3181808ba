"""BSDF lobe families against Cycles: one small scene per family (blender_tests/lobe_scenes.py,
a sphere with the family's material over a default-Principled floor, a constant world and a
sun), rendered by Cycles and by Tempera; the image means must agree.

Tolerance: Cycles renders twice with different seeds, so per pixel (a - b)^2 / 4 estimates
the variance of the mean (a + b) / 2; Tempera reports its own. The mean of the difference
must lie within 4 of its standard errors, plus a documented allowance for what is known to
differ (none for families Tempera computes as Cycles does). The test has power: the standard
error must be below a quarter of the claim being tested (0.5% of the mean).
A negative control in each case shows that a render 1% too bright would fail.
"""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lobe_scenes as ls  # noqa: E402
from lobe_scenes import principled, shader_node  # noqa: E402

SPP = 64
# Glass is noisier: enough samples for the power criterion below.
SPP_FOR = {"glass_multiscatter": 512, "principled_glass": 512}
SIGMAS = 4.0
CLAIM = 0.005  # the target for the default Principled material

CASES = {
    # The default Principled BSDF (Multiscatter GGX) on both sphere and floor.
    "principled_default": dict(sphere_shader=principled()),
    # The dielectric base without energy compensation, with Specular IOR Level and Tint.
    "principled_ggx_specular": dict(sphere_shader=principled(
        distribution='GGX', Roughness=0.3, **{'Specular IOR Level': 0.8,
                                              'Specular Tint': (1, 0.8, 0.6, 1),
                                              'Base Color': (0.3, 0.5, 0.7, 1)})),
    # Oren-Nayar: the Diffuse BSDF's roughness and the Principled BSDF's Diffuse Roughness.
    "oren_nayar": dict(sphere_shader=shader_node('ShaderNodeBsdfDiffuse', Color=(0.8, 0.5, 0.3, 1),
                                                 Roughness=0.8),
                       floor_shader=principled(**{'Diffuse Roughness': 0.6})),
    "glossy_multiscatter": dict(sphere_shader=shader_node(
        'ShaderNodeBsdfGlossy', distribution='MULTI_GGX', Color=(0.9, 0.6, 0.3, 1), Roughness=0.6)),
    "metal_multiscatter": dict(sphere_shader=principled(
        Metallic=1.0, Roughness=0.6, **{'Base Color': (0.9, 0.6, 0.3, 1),
                                        'Specular Tint': (0.8, 0.9, 1.0, 1)})),
    "glass_multiscatter": dict(sphere_shader=shader_node(
        'ShaderNodeBsdfGlass', distribution='MULTI_GGX', Roughness=0.5, IOR=1.45)),
    # Principled transmission: each crossing tinted by sqrt(base), the reflection untinted.
    "principled_glass": dict(sphere_shader=principled(
        **{'Transmission Weight': 1.0, 'Roughness': 0.2, 'Base Color': (0.8, 0.5, 0.3, 1)})),
    "coat": dict(sphere_shader=principled(
        Roughness=0.5, **{'Base Color': (0.2, 0.4, 0.8, 1), 'Coat Weight': 1.0,
                          'Coat Roughness': 0.1, 'Coat Tint': (0.8, 0.6, 0.4, 1)})),
    "translucent": dict(sphere_shader=shader_node('ShaderNodeBsdfTranslucent',
                                                  Color=(0.7, 0.8, 0.9, 1))),
    # Principled Alpha: a card in front of the world.
    "transparent": dict(sphere_shader=principled(Alpha=0.4, **{'Base Color': (0.8, 0.3, 0.2, 1)}),
                        card=True),
    # Transparent shadows: a sphere of Principled Alpha, and one of a tinted Transparent BSDF
    # mixed with a diffuse, each shadowing the floor under the sun.
    "transparent_shadow": dict(sphere_shader=principled(Alpha=0.4, **{'Base Color': (0.8, 0.3, 0.2, 1)})),
    "transparent_bsdf_shadow": dict(sphere_shader=lambda nt: transparent_mix_shader(nt)),
    # The Metallic BSDF (F82: the Principled metal's Fresnel).
    "metallic_bsdf": dict(sphere_shader=shader_node('ShaderNodeBsdfMetallic', Roughness=0.35,
                                                    **{'Base Color': (0.9, 0.6, 0.3, 1),
                                                       'Edge Tint': (0.9, 0.95, 1.0, 1)})),
    # Sheen (Cycles' microfiber LTC) as the Principled BSDF's top layer, and the Sheen BSDF.
    "sheen_principled": dict(sphere_shader=principled(
        Roughness=0.6, **{'Base Color': (0.5, 0.1, 0.1, 1), 'Sheen Weight': 1.0,
                          'Sheen Roughness': 0.4, 'Sheen Tint': (0.9, 0.9, 0.6, 1)})),
    "sheen_bsdf": dict(sphere_shader=shader_node('ShaderNodeBsdfSheen', Color=(0.9, 0.7, 0.5, 1),
                                                 Roughness=0.3)),
    # Coat Normal: a bumped coat (and the sheen leaning to it) over a smooth base.
    "coat_normal": dict(sphere_shader=lambda nt: coat_normal_shader(nt)),
}


def transparent_mix_shader(nt):
    clear = shader_node('ShaderNodeBsdfTransparent', Color=(0.9, 0.6, 0.3, 1))(nt)
    diffuse = shader_node('ShaderNodeBsdfDiffuse', Color=(0.2, 0.5, 0.8, 1))(nt)
    mix = nt.nodes.new('ShaderNodeMixShader')
    mix.inputs['Fac'].default_value = 0.3
    nt.links.new(clear.outputs[0], mix.inputs[1])
    nt.links.new(diffuse.outputs[0], mix.inputs[2])
    return mix


def coat_normal_shader(nt):
    node = principled(Roughness=0.5, **{'Base Color': (0.2, 0.4, 0.8, 1), 'Coat Weight': 0.8,
                                        'Coat Roughness': 0.15, 'Sheen Weight': 0.5})(nt)
    noise = nt.nodes.new('ShaderNodeTexNoise')
    noise.inputs['Scale'].default_value = 4.0
    bump = nt.nodes.new('ShaderNodeBump')
    bump.inputs['Strength'].default_value = 0.6
    nt.links.new(noise.outputs['Fac'], bump.inputs['Height'])
    nt.links.new(bump.outputs['Normal'], node.inputs['Coat Normal'])
    return node


# Known differences, as fractions of the mean: none so far.
ALLOWANCE = {}


def means(case, tmp_path, seed=1):
    spp = SPP_FOR.get(case, SPP)
    ls.build(spp=spp, **CASES[case])
    a = ls.render_cycles(str(tmp_path / "a.exr"), seed)
    b = ls.render_cycles(str(tmp_path / "b.exr"), seed + 1)
    image, variance, data = ls.render_tempera(2 * spp, seed + 2)
    pixels = a.shape[0] * a.shape[1]
    cycles = 0.5 * (a + b)
    se = np.sqrt(((a - b) ** 2 / 4).sum(axis=(0, 1)) + variance.sum(axis=(0, 1))) / pixels
    return image.mean(axis=(0, 1)), cycles.mean(axis=(0, 1)), se, data


@pytest.mark.parametrize("case", sorted(CASES))
def test_lobe_family_matches_cycles(case, tmp_path):
    tempera, cycles, se, data = means(case, tmp_path)
    assert data.warnings == []
    assert np.all(se < CLAIM / 4 * cycles), (case, se / cycles)  # the test has power
    allowed = SIGMAS * se + ALLOWANCE.get(case, 0.0) * cycles
    assert np.all(np.abs(tempera - cycles) <= allowed), (case, tempera / cycles, se / cycles)
    # Negative control: the same test fails a render 1% too bright.
    assert np.all(np.abs(1.01 * tempera - cycles) > allowed), case
