"""The procedural texture opcodes: each runs the same function as the tested evaluator of
native/src/procedural (test_procedural.py checks those against Cycles), with the node's
inputs in the order the opcode documents and its settings packed by the core's *_mode().
The points are the shading position; a texture of a constant vector folds away."""
import numpy as np
import pytest

from tempera import _core
from tempera.shading import Op, Program

P = _core.procedural
POINTS = [(0.31, -0.72, 0.45), (1.7, 2.3, -0.6), (-3.2, 0.05, 1.9)]


def run_at(p, program, reg):
    regs, left = _core.run_program(program.to_core(), p=p)
    assert left > 0              # it reads the position: nothing folds
    return np.array(regs)[reg.index:reg.index + reg.width]


def block(program, values):
    return program.const(tuple(values), len(values))


def position(program):
    return program.emit(Op.Input, 3, mode=_core.InputKind.POSITION, widths=(0, 0, 0),
                        reads_point=True, literal_a=0)


def xyzw(p, w):
    return np.array([[*p, w]], np.float32)


@pytest.mark.parametrize("dims,kind,normalize", [(3, "FBM", True), (2, "RIDGED_MULTIFRACTAL", True),
                                                 (4, "HETERO_TERRAIN", False), (1, "HYBRID_MULTIFRACTAL", True)])
def test_noise_opcode_matches_the_evaluator(dims, kind, normalize):
    args = dict(w=0.7, scale=3.0, detail=2.5, roughness=0.6, lacunarity=2.2, offset=0.4, gain=1.3,
                distortion=0.8)
    t = getattr(P.NoiseType, kind)
    for p in POINTS:
        prog = Program()
        r = prog.emit(Op.Noise, 4, position(prog), block(prog, args.values()), widths=(3, 8, 0),
                      mode=_core.noise_mode(dims, t, normalize, True))
        ref = P.noise(xyzw(p, args['w']), dims, t, normalize, *list(args.values())[1:])[0]
        np.testing.assert_allclose(run_at(p, prog, r), ref, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("dims,feature,metric", [(3, "F1", "EUCLIDEAN"), (2, "SMOOTH_F1", "MANHATTAN"),
                                                 (4, "F2", "MINKOWSKI"), (3, "DISTANCE_TO_EDGE", "EUCLIDEAN"),
                                                 (1, "N_SPHERE_RADIUS", "CHEBYCHEV")])
def test_voronoi_opcode_matches_the_evaluator(dims, feature, metric):
    args = dict(w=0.3, scale=4.0, detail=1.5, roughness=0.5, lacunarity=2.0, smoothness=0.7,
                exponent=1.5, randomness=0.9)
    f, m = getattr(P.VoronoiFeature, feature), getattr(P.VoronoiMetric, metric)
    for p in POINTS:
        prog = Program()
        r = prog.emit(Op.Voronoi, 9, position(prog), block(prog, args.values()), widths=(3, 8, 0),
                      mode=_core.voronoi_mode(dims, f, m, False))
        ref = P.voronoi(xyzw(p, args['w']), dims, f, m, False, *list(args.values())[1:])[0]
        np.testing.assert_allclose(run_at(p, prog, r), ref, rtol=1e-6, atol=1e-7)


def test_wave_gradient_checker_opcodes_match_the_evaluators():
    args = (4.0, 1.5, 2.5, 1.2, 0.6, 0.3)   # scale, distortion, detail, detail scale, roughness, phase
    for p in POINTS:
        for kind, bands, rings, profile in [("BANDS", "DIAGONAL", "X", "SAW"), ("RINGS", "X", "SPHERICAL", "TRI")]:
            e = (getattr(P.WaveType, kind), getattr(P.WaveBandsDirection, bands),
                 getattr(P.WaveRingsDirection, rings), getattr(P.WaveProfile, profile))
            prog = Program()
            r = prog.emit(Op.Wave, 1, position(prog), block(prog, args), widths=(3, 6, 0),
                          mode=_core.wave_mode(*e))
            np.testing.assert_allclose(run_at(p, prog, r), P.wave(xyzw(p, 0), *e, *args)[0], rtol=1e-6)
        for name in ("LINEAR", "QUADRATIC_SPHERE", "RADIAL"):
            t = getattr(P.GradientType, name)
            prog = Program()
            r = prog.emit(Op.Gradient, 1, position(prog), mode=t.value, widths=(3, 0, 0))
            np.testing.assert_allclose(run_at(p, prog, r), P.gradient(xyzw(p, 0), t)[0], rtol=1e-6)
        prog = Program()
        r = prog.emit(Op.Checker, 1, position(prog), 3.0, widths=(3, 1))
        assert run_at(p, prog, r)[0] == P.checker(xyzw(p, 0), 3.0)[0, 0]


def test_a_texture_of_constants_folds_away():
    prog = Program()
    r = prog.emit(Op.Noise, 4, (0.3, 0.2, 0.1), block(prog, (0, 5, 2, 0.5, 2, 0, 1, 0)),
                  widths=(3, 8, 0), mode=_core.noise_mode(3, P.NoiseType.FBM, True, True))
    regs, left = _core.run_program(prog.to_core())
    assert left == 0
    ref = P.noise(xyzw((0.3, 0.2, 0.1), 0), 3, P.NoiseType.FBM, True, 5, 2, 0.5, 2, 0, 1, 0)[0]
    np.testing.assert_allclose(regs[r.index:r.index + 4], ref, rtol=1e-6)


def test_bad_texture_settings_are_refused():
    prog = Program()
    prog.emit(Op.Voronoi, 9, position(prog), block(prog, (0,) * 8), widths=(3, 8, 0),
              mode=7 << 2)          # feature 7 does not exist
    with pytest.raises(ValueError, match="texture setting"):
        _core.run_program(prog.to_core())
