"""The shading program: its operations against independent formulas, constant folding, and
per-hit materials in the renderer (the same image as constant lobes when the program's
result is constant; an exact UV-driven albedo where it is not)."""
import math

import numpy as np
import pytest

import analytic_scenes as A
from tempera import Lobe, Material, _core
from tempera.renderer import Renderer, RenderSettings
from tempera.shading import Op, Program


def run(program, **point):
    regs, left = _core.run_program(program.to_core(), **point)
    return np.array(regs), left


def scalar(op, a, b=0.0, c=0.0):
    p = Program()
    r = p.emit(Op.Math, 1, a, b, c, mode=getattr(_core.MathOp, op))
    regs, left = run(p)
    assert left == 0            # constants fold away completely
    return regs[r.index]


# Cycles' definitions, written out independently.
MATH_CASES = [
    ('ADD', (1.5, 2.0), 3.5), ('SUBTRACT', (1.5, 2.0), -0.5), ('MULTIPLY', (1.5, 2.0), 3.0),
    ('DIVIDE', (3.0, 2.0), 1.5), ('DIVIDE', (3.0, 0.0), 0.0), ('MULTIPLY_ADD', (2.0, 3.0, 1.0), 7.0),
    ('POWER', (2.0, 3.0), 8.0), ('POWER', (-2.0, 0.5), 0.0), ('POWER', (-2.0, 3.0), -8.0),
    ('LOGARITHM', (8.0, 2.0), 3.0), ('LOGARITHM', (-1.0, 2.0), 0.0), ('SQRT', (9.0,), 3.0),
    ('SQRT', (-1.0,), 0.0), ('INVERSE_SQRT', (4.0,), 0.5), ('ABSOLUTE', (-2.0,), 2.0),
    ('EXPONENT', (1.0,), math.e), ('MINIMUM', (1.0, 2.0), 1.0), ('MAXIMUM', (1.0, 2.0), 2.0),
    ('LESS_THAN', (1.0, 2.0), 1.0), ('GREATER_THAN', (1.0, 2.0), 0.0), ('SIGN', (-3.0,), -1.0),
    ('SIGN', (0.0,), 0.0), ('COMPARE', (1.0, 1.05, 0.1), 1.0), ('COMPARE', (1.0, 1.5, 0.1), 0.0),
    ('SMOOTH_MIN', (1.0, 1.2, 0.5), 1.0 - (0.3 / 0.5) ** 3 * 0.5 / 6),
    ('SMOOTH_MAX', (1.0, 1.2, 0.5), 1.2 + (0.3 / 0.5) ** 3 * 0.5 / 6),
    ('ROUND', (2.5,), 3.0), ('ROUND', (-2.5,), -2.0), ('FLOOR', (-1.5,), -2.0), ('CEIL', (-1.5,), -1.0),
    ('TRUNC', (-1.5,), -1.0), ('FRACT', (-1.25,), 0.75), ('MODULO', (-5.0, 3.0), -2.0),
    ('FLOORED_MODULO', (-5.0, 3.0), 1.0), ('MODULO', (5.0, 0.0), 0.0),
    ('WRAP', (5.5, 2.0, 0.0), 1.5), ('WRAP', (1.0, 1.0, 1.0), 1.0), ('SNAP', (5.5, 2.0), 4.0),
    ('PINGPONG', (3.5, 2.0), 0.5), ('SINE', (0.5,), math.sin(0.5)), ('COSINE', (0.5,), math.cos(0.5)),
    ('TANGENT', (0.5,), math.tan(0.5)), ('ARCSINE', (2.0,), math.pi / 2), ('ARCCOSINE', (0.5,), math.acos(0.5)),
    ('ARCTANGENT', (1.0,), math.pi / 4), ('ARCTAN2', (1.0, -1.0), 3 * math.pi / 4),
    ('SINH', (0.5,), math.sinh(0.5)), ('COSH', (0.5,), math.cosh(0.5)), ('TANH', (0.5,), math.tanh(0.5)),
    ('RADIANS', (180.0,), math.pi), ('DEGREES', (math.pi,), 180.0),
]


@pytest.mark.parametrize("op, args, expected", MATH_CASES)
def test_math_operations(op, args, expected):
    assert scalar(op, *args) == pytest.approx(expected, rel=1e-5, abs=1e-6)


def test_every_math_operation_is_covered():
    assert {op for op, _, _ in MATH_CASES} == {m.name for m in _core.MathOp}


def blend(mode, fac, a, b):
    p = Program()
    r = p.emit(Op.Blend, 3, fac, a, b, mode=getattr(_core.BlendMode, mode), widths=(1, 3, 3))
    regs, _ = run(p)
    return regs[r.index:r.index + 3]


A_, B_ = (0.2, 0.5, 0.9), (0.6, 0.3, 0.0)


@pytest.mark.parametrize("mode, expected", [
    ('MIX', [0.4, 0.4, 0.45]),
    ('MULTIPLY', [0.2 * (0.5 + 0.3), 0.5 * (0.5 + 0.15), 0.9 * 0.5]),
    ('ADD', [0.5, 0.65, 0.9]),
    ('SUBTRACT', [-0.1, 0.35, 0.9]),
    ('SCREEN', [1 - (0.5 + 0.5 * 0.4) * 0.8, 1 - (0.5 + 0.5 * 0.7) * 0.5, 1 - (0.5 + 0.5) * 0.1]),
    ('DIFFERENCE', [0.3, 0.35, 0.9]),
    ('DARKEN', [0.2, 0.4, 0.45]),
    ('LIGHTEN', [0.4, 0.5, 0.9]),
    ('LINEAR_LIGHT', [0.2 + 0.5 * 0.2, 0.5 - 0.5 * 0.4, 0.9 - 0.5]),
    ('DIVIDE', [0.5 * 0.2 + 0.5 * 0.2 / 0.6, 0.5 * 0.5 + 0.5 * 0.5 / 0.3, 0.9]),
    ('VALUE', None),
])
def test_blend_modes(mode, expected):
    got = blend(mode, 0.5, A_, B_)
    if mode == 'VALUE':
        # Value: the HSV value mixes, hue and saturation stay A's.
        import colorsys
        h, s, v = colorsys.rgb_to_hsv(*A_)
        expected = colorsys.hsv_to_rgb(h, s, 0.5 * v + 0.5 * max(B_))
    assert got == pytest.approx(expected, abs=1e-6)


def test_hsv_round_trip_and_hue_shift():
    import colorsys
    p = Program()
    hsv = p.emit(Op.ColorConvert, 3, (0.7, 0.2, 0.4), mode=_core.ColorConvert.RGB_TO_HSV, widths=(3,))
    back = p.emit(Op.ColorConvert, 3, hsv, mode=_core.ColorConvert.HSV_TO_RGB, widths=(3,))
    # Hue/Saturation/Value with hue 0.5 is the identity; hue 0.75 turns by a quarter.
    same = p.emit(Op.HueSatVal, 3, (0.5, 1.0, 1.0), 1.0, (0.7, 0.2, 0.4), widths=(3, 1, 3))
    turned = p.emit(Op.HueSatVal, 3, (0.75, 1.0, 1.0), 1.0, (0.7, 0.2, 0.4), widths=(3, 1, 3))
    regs, _ = run(p)
    h, s, v = colorsys.rgb_to_hsv(0.7, 0.2, 0.4)
    assert regs[hsv.index:hsv.index + 3] == pytest.approx((h, s, v), abs=1e-6)
    assert regs[back.index:back.index + 3] == pytest.approx((0.7, 0.2, 0.4), abs=1e-6)
    assert regs[same.index:same.index + 3] == pytest.approx((0.7, 0.2, 0.4), abs=1e-6)
    assert regs[turned.index:turned.index + 3] == pytest.approx(
        colorsys.hsv_to_rgb((h + 0.25) % 1.0, s, v), abs=1e-6)


def test_ramp_table_interpolates_like_cycles():
    p = Program()
    rows = [0, 0, 0, 1, 1, 0.5, 0.25, 0]        # two RGBA rows
    table = p.table([2, 1.0] + rows)
    r = p.emit(Op.Ramp, 4, 0.25, widths=(1, 0, 0), table=table)
    c = p.emit(Op.Ramp, 4, 2.0, widths=(1, 0, 0), table=table)   # clamped to the last row
    regs, _ = run(p)
    assert regs[r.index:r.index + 4] == pytest.approx([0.25, 0.125, 0.0625, 0.75])
    assert regs[c.index:c.index + 4] == pytest.approx(rows[4:])


def test_inputs_are_not_folded_and_read_the_shading_point():
    p = Program()
    uv = p.emit(Op.Input, 3, mode=_core.InputKind.UV, widths=(0, 0, 0), reads_point=True)
    u2 = p.emit(Op.Math, 1, uv.lane(0), 2.0, mode=_core.MathOp.MULTIPLY)
    k = p.emit(Op.Math, 1, 3.0, 4.0, mode=_core.MathOp.ADD)          # folds
    regs, left = run(p, uv=(0.25, 0.5))
    assert left == 2 and regs[u2.index] == pytest.approx(0.5) and regs[k.index] == 7.0
    assert u2.varying and not k.varying


def test_layer_weight_and_fresnel_at_normal_incidence():
    p = Program()
    n = p.emit(Op.Input, 3, mode=_core.InputKind.NORMAL, widths=(0, 0, 0), reads_point=True)
    fr = p.emit(Op.Fresnel, 1, 1.5, n, widths=(1, 3), reads_point=True)
    lw = p.emit(Op.LayerWeight, 2, 0.5, n, widths=(1, 3), reads_point=True)
    regs, _ = run(p)
    assert regs[fr.index] == pytest.approx(0.04, abs=1e-6)      # ((1.5 - 1) / 2.5)^2
    # Blend 0.5: eta = 1 / 0.5 = 2 -> F0 = 1/9; facing = 1 - |cos| = 0 head-on.
    assert regs[lw.index] == pytest.approx(1 / 9, abs=1e-6) and regs[lw.index + 1] == pytest.approx(0.0)


def test_bump_tilts_the_normal_against_the_height_gradient():
    """A height h = s x on the plane z = 0 tilts the normal to (-s, 0, 1) / |...| at distance 1."""
    p = Program()
    heights = []
    for variant in range(3):
        pos = p.emit(Op.Input, 3, mode=_core.InputKind.POSITION, widths=(0, 0, 0),
                     reads_point=True, literal_a=variant)
        heights.append(p.emit(Op.Math, 1, pos.lane(0), 0.5, mode=_core.MathOp.MULTIPLY))
    h = p.emit(Op.Combine, 3, *heights)
    sd = p.const((1.0, 1.0, 0.0), 3)
    n = p.emit(Op.Input, 3, mode=_core.InputKind.NORMAL, widths=(0, 0, 0), reads_point=True)
    from tempera.shading import Reg
    bumped = p.emit(Op.Bump, 3, h, Reg(sd.index, 2, False), n, widths=(3, 2, 3), reads_point=True)
    regs, _ = run(p, step=1e-3)
    expected = np.array([-0.5, 0.0, 1.0]) / math.sqrt(1.25)
    assert regs[bumped.index:bumped.index + 3] == pytest.approx(expected, abs=1e-3)


def test_bad_programs_are_refused_with_the_material_named():
    p = Program()
    p.registers = [0.0]
    p.code = [_core.Instruction(Op.Math, 0, 0, 500, 0, 0)]   # reads a register that is not there
    data = plane_scene(Material("Broken", [Lobe('diffuse')], program=p))
    with pytest.raises(ValueError, match="material 'Broken'.*out of range"):
        Renderer(data, RenderSettings(spp=1))


# Per-hit materials in the renderer

def plane_scene(material, size=16):
    """A unit plane z = 0 with UVs = (x, y) seen from above, under a uniform white sky."""
    pos, tris, nrm = A.quad((0, 0, 0), (1, 0, 0), (0, 1, 0))
    data = A.scene([("Plane", (pos, tris, nrm), 0)], [material],
                   A.camera((0.5, 0.5, 2.0), (0.5, 0.5, 0.0), size=size, fov_half_tan=0.2,
                            up=(0, 1, 0)), world=(1.0, 1.0, 1.0))
    data.uvs = pos[tris][:, :, :2].copy()
    return data


def render(data, spp=8):
    return Renderer(data, RenderSettings(spp=spp, seed=5, threads=1)).run().image[..., :3]


def test_a_program_with_a_constant_result_renders_the_same_image():
    constant = Material("Flat", [Lobe('diffuse', color=(0.3, 0.5, 0.7))])
    p = Program()
    n = p.emit(Op.Input, 3, mode=_core.InputKind.NORMAL, widths=(0, 0, 0), reads_point=True)
    # n * 0 + colour: per hit, but exactly the constant colour.
    color = p.emit(Op.MathVec, 3, n, (0.0,) * 3, (0.3, 0.5, 0.7), mode=_core.MathOp.MULTIPLY_ADD,
                   widths=(3, 3, 3))
    per_hit = Material("Flat", [Lobe('diffuse', color=color)], program=p)
    assert np.array_equal(render(plane_scene(constant)), render(plane_scene(per_hit)))


def test_uv_driven_albedo_is_exact():
    """Diffuse under a uniform sky reflects exactly albedo x sky: the albedo is 0.2 where
    u < 0.5 and 0.8 elsewhere, so the image's left and right halves are those values."""
    p = Program()
    uv = p.emit(Op.Input, 3, mode=_core.InputKind.UV, widths=(0, 0, 0), reads_point=True)
    right = p.emit(Op.Math, 1, uv.lane(0), 0.5, mode=_core.MathOp.GREATER_THAN)
    albedo = p.emit(Op.Mix, 1, right, 0.2, 0.8)
    color = p.emit(Op.Splat, 3, albedo, widths=(1,))
    data = plane_scene(Material("Halves", [Lobe('diffuse', color=color)], program=p))
    img = render(data, spp=4)
    assert np.allclose(img[:, :6], 0.2, atol=1e-5) and np.allclose(img[:, -6:], 0.8, atol=1e-5)
