"""Procedural textures against Cycles, pixel for pixel, at 1-spp camera rays.

Each case checks two things against the same Cycles image: the texture function (the
test-only vectorised evaluator) and the node as the exporter compiles it (values.py's
translation into a shading program, run by the core at the same points with those points as
the Object coordinates), so every node setting and output is tested through the exporter.

Cycles renders a tilted plane (so z varies too) whose Emission is fed by one texture
output, through cycles_probe.py: one ray per pixel, within 0.005 px of its centre (the
pixel filter is 0.01 px wide). W, where the texture has it, is the object's y. Tempera's
evaluator runs on the same analytic points. A pixel matches when Cycles' value lies in the
range Tempera's texture takes over the sample's possible positions (the pixel centre and
the corners of its +-0.005 px square), widened by float rounding: that is "within noise"
for a smooth texture, and still exact where an edge crosses the square (a line through a
square always leaves corners on both of its sides).
"""
import numpy as np
import pytest

from cycles_probe import EmissionProbe
from tempera import _core

P = _core.procedural
N = 24                                       # pixels a side
JITTER = 0.005                               # px: half the pixel filter's width
ROUNDING = 1e-4    # relative: float32 order of operations (measured up to 5e-5 after 4 ridged octaves)


def socket(node, name, kind="inputs"):
    return next(s for s in getattr(node, kind) if s.name == name)


def cycles_vs_tempera(build, output, evaluate):
    """(pixels outside Tempera's envelope, max |Cycles - Tempera at the centre|)."""
    probe = EmissionProbe(resolution=N, center=(0.3, -0.2), size=1.6, slope=(0.3, -0.2), offset=0.4)
    node = build(probe.nodes)
    vector = [s for s in node.inputs if s.name == "Vector"]
    if vector:
        probe.links.new(probe.coordinates.outputs["Object"], vector[0])
    w = [s for s in node.inputs if s.name == "W" and s.enabled]
    if w:
        split = probe.nodes.new("ShaderNodeSeparateXYZ")
        probe.links.new(probe.coordinates.outputs["Object"], split.inputs[0])
        probe.links.new(split.outputs["Y"], w[0])
    probe.show(socket(node, output, "outputs"))
    cycles = probe.render()

    centre = probe.points()
    delta = JITTER * probe.size / N
    graph = compiled_graph(probe)
    values, compiled = [], []
    for dx, dy in [(0.0, 0.0), (-delta, -delta), (delta, -delta), (-delta, delta), (delta, delta)]:
        p = centre.copy()
        p[..., 0] += dx
        p[..., 1] += dy
        p[..., 2] = probe.plane_z(p[..., 0], p[..., 1])
        xyzw = np.concatenate([p, p[..., 1:2]], axis=-1).reshape(-1, 4).astype(np.float32)
        values.append(evaluate(xyzw).reshape(N, N, -1))
        compiled.append(graph(xyzw[:, :3]).reshape(N, N, 3))
    values = np.array(values)
    ours = values[0]
    theirs = cycles[..., :ours.shape[-1]]
    slack = ROUNDING * (1.0 + np.abs(ours))
    outside = (theirs < values.min(axis=0) - slack) | (theirs > values.max(axis=0) + slack)
    compiled = np.array(compiled)
    slack3 = ROUNDING * (1.0 + np.abs(compiled[0]))
    outside_graph = (cycles < compiled.min(axis=0) - slack3) | (cycles > compiled.max(axis=0) + slack3)
    # The worse of the two: the evaluator's, and the exported node's.
    outside_count = max(int(outside.any(axis=-1).sum()), int(outside_graph.any(axis=-1).sum()))
    return outside_count, float(np.abs(theirs - ours).max())


def compiled_graph(probe):
    """f(points) -> the probe's Emission colour as the exporter compiles the node graph and the
    core runs it, with the points as the Object coordinates (the probe's plane is unmoved)."""
    from addon.export.shading.values import ValueCompiler
    from addon.export.warning_log import WarningLog
    from tempera.shading import Program, Reg

    program, log = Program(), WarningLog()
    color = ValueCompiler(program, "material 'probe'", log).value(probe.emission.inputs["Color"])
    assert log.messages == [], log.messages
    assert isinstance(color, Reg)
    core = program.to_core()

    def run(points):
        out = np.empty((len(points), 3))
        for i, p in enumerate(points.astype(np.float64)):
            regs, _ = _core.run_program(core, texture_coords=(*p, 0.0, 0.0, 0.0))
            out[i] = regs[color.index:color.index + 3]
        return out
    return run


def set_inputs(node, values):
    for name, value in values.items():
        socket(node, name).default_value = value


# ---- Noise --------------------------------------------------------------------------------

NOISE = [  # dimensions, type, normalize, scale, detail, roughness, lacunarity, offset, gain, distortion
    ("3D", "FBM", True, 5.0, 2.0, 0.5, 2.0, 0.0, 1.0, 0.0),
    ("2D", "FBM", False, 5.0, 2.0, 0.5, 2.0, 0.0, 1.0, 0.0),
    ("1D", "FBM", True, 5.0, 3.5, 0.6, 2.0, 0.0, 1.0, 0.0),
    ("4D", "FBM", True, 4.0, 1.5, 0.5, 2.5, 0.0, 1.0, 1.3),
    ("3D", "MULTIFRACTAL", True, 5.0, 2.0, 0.5, 2.0, 0.0, 1.0, 0.0),
    ("2D", "RIDGED_MULTIFRACTAL", True, 5.0, 2.5, 0.5, 2.0, 1.0, 2.0, 0.0),
    ("3D", "HYBRID_MULTIFRACTAL", True, 5.0, 3.3, 0.6, 2.2, 0.5, 1.5, 0.0),
    ("4D", "HETERO_TERRAIN", True, 3.0, 2.7, 0.4, 2.0, 0.3, 1.0, 0.0),
    ("1D", "RIDGED_MULTIFRACTAL", True, 6.0, 4.0, 0.7, 1.8, 0.9, 2.5, 0.5),
]


def noise_case(dims, kind, normalize, scale, detail, roughness, lacunarity, offset, gain, distortion):
    def build(nodes):
        node = nodes.new("ShaderNodeTexNoise")
        node.noise_dimensions, node.noise_type, node.normalize = dims, kind, normalize
        set_inputs(node, {"Scale": scale, "Detail": detail, "Roughness": roughness,
                          "Lacunarity": lacunarity, "Offset": offset, "Gain": gain,
                          "Distortion": distortion})
        return node

    def evaluate(xyzw):
        return P.noise(xyzw, int(dims[0]), getattr(P.NoiseType, kind), normalize, scale, detail,
                       roughness, lacunarity, offset, gain, distortion)[:, 1:]
    return build, evaluate


@pytest.mark.parametrize("case", NOISE, ids=lambda c: f"{c[0]}-{c[1]}")
def test_noise_matches_cycles(case):
    build, evaluate = noise_case(*case)
    outside, worst = cycles_vs_tempera(build, "Color", evaluate)
    assert outside == 0, (case, outside, worst)


# ---- Voronoi ------------------------------------------------------------------------------

VORONOI_COLUMNS = {"Distance": slice(0, 1), "Color": slice(1, 4), "Position": slice(4, 7),
                   "W": slice(7, 8), "Radius": slice(8, 9)}
VORONOI = [  # dimensions, feature, metric, output, settings
    ("3D", "F1", "EUCLIDEAN", "Distance", {}),
    ("3D", "F1", "EUCLIDEAN", "Color", {}),
    ("2D", "F2", "MANHATTAN", "Distance", {}),
    ("3D", "SMOOTH_F1", "EUCLIDEAN", "Color", {"Smoothness": 0.7, "Detail": 1.2}),
    ("3D", "DISTANCE_TO_EDGE", "EUCLIDEAN", "Distance", {}),
    ("3D", "N_SPHERE_RADIUS", "EUCLIDEAN", "Radius", {}),
    ("4D", "F1", "CHEBYCHEV", "Position", {}),
    ("1D", "F2", "EUCLIDEAN", "W", {}),
    ("2D", "F1", "MINKOWSKI", "Distance", {"Exponent": 1.5, "Detail": 2.5, "normalize": True}),
    ("3D", "DISTANCE_TO_EDGE", "EUCLIDEAN", "Distance", {"Detail": 1.7, "normalize": True}),
    ("1D", "DISTANCE_TO_EDGE", "EUCLIDEAN", "Distance", {}),
    ("4D", "SMOOTH_F1", "EUCLIDEAN", "Distance", {"Randomness": 0.6}),
    ("2D", "N_SPHERE_RADIUS", "EUCLIDEAN", "Radius", {}),
    ("3D", "F2", "MINKOWSKI", "Color", {"Exponent": 3.0, "Detail": 1.0, "Roughness": 0.7,
                                        "Lacunarity": 2.5, "normalize": True}),
]


def voronoi_case(dims, feature, metric, output, settings):
    q = {"Scale": 5.0, "Detail": 0.0, "Roughness": 0.5, "Lacunarity": 2.0, "Smoothness": 1.0,
         "Exponent": 0.5, "Randomness": 1.0, "normalize": False, **settings}

    def build(nodes):
        node = nodes.new("ShaderNodeTexVoronoi")
        node.voronoi_dimensions, node.feature, node.distance = dims, feature, metric
        node.normalize = q["normalize"]
        set_inputs(node, {k: v for k, v in q.items() if k != "normalize"})
        return node

    def evaluate(xyzw):
        out = P.voronoi(xyzw, int(dims[0]), getattr(P.VoronoiFeature, feature),
                        getattr(P.VoronoiMetric, metric), q["normalize"], q["Scale"], q["Detail"],
                        q["Roughness"], q["Lacunarity"], q["Smoothness"], q["Exponent"],
                        q["Randomness"])
        return out[:, VORONOI_COLUMNS[output]]
    return build, output, evaluate


@pytest.mark.parametrize("case", VORONOI, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}-{c[3]}")
def test_voronoi_matches_cycles(case):
    build, output, evaluate = voronoi_case(*case)
    outside, worst = cycles_vs_tempera(build, output, evaluate)
    assert outside == 0, (case, outside, worst)


# ---- Gradient, Checker, Wave --------------------------------------------------------------

@pytest.mark.parametrize("kind", ["LINEAR", "QUADRATIC", "EASING", "DIAGONAL", "SPHERICAL",
                                  "QUADRATIC_SPHERE", "RADIAL"])
def test_gradient_matches_cycles(kind):
    def build(nodes):
        node = nodes.new("ShaderNodeTexGradient")
        node.gradient_type = kind
        return node
    outside, worst = cycles_vs_tempera(build, "Factor",
                                       lambda p: P.gradient(p, getattr(P.GradientType, kind)))
    assert outside == 0, (kind, outside, worst)


@pytest.mark.parametrize("scale", [3.7, 10.0])
def test_checker_matches_cycles(scale):
    def build(nodes):
        node = nodes.new("ShaderNodeTexChecker")
        node.inputs["Scale"].default_value = scale
        return node
    outside, worst = cycles_vs_tempera(build, "Factor", lambda p: P.checker(p, scale))
    assert outside == 0, (scale, outside, worst)


WAVE = [  # type, bands direction, rings direction, profile, scale, distortion, detail,
          # detail scale, detail roughness, phase
    ("BANDS", "X", "X", "SIN", 5.0, 0.0, 2.0, 1.0, 0.5, 0.0),
    ("BANDS", "DIAGONAL", "X", "SAW", 3.0, 2.0, 2.0, 1.0, 0.5, 0.3),
    ("RINGS", "X", "SPHERICAL", "TRI", 2.0, 0.0, 2.0, 1.0, 0.5, 0.0),
    ("RINGS", "X", "Z", "SIN", 4.0, 4.0, 3.5, 1.5, 0.6, 1.0),
    ("BANDS", "Z", "Y", "TRI", 2.0, 0.0, 0.0, 1.0, 0.5, 0.0),
    ("RINGS", "X", "Y", "SAW", 3.0, 1.0, 1.0, 2.0, 0.5, -0.7),
    ("BANDS", "Y", "X", "SIN", 6.0, 0.0, 2.0, 1.0, 0.5, 2.0),
]


@pytest.mark.parametrize("case", WAVE, ids=lambda c: "-".join(c[:4]))
def test_wave_matches_cycles(case):
    kind, bands, rings, profile, *values = case

    def build(nodes):
        node = nodes.new("ShaderNodeTexWave")
        node.wave_type, node.bands_direction, node.rings_direction, node.wave_profile = case[:4]
        set_inputs(node, dict(zip(["Scale", "Distortion", "Detail", "Detail Scale",
                                   "Detail Roughness", "Phase Offset"], values)))
        return node

    def evaluate(p):
        return P.wave(p, getattr(P.WaveType, kind), getattr(P.WaveBandsDirection, bands),
                      getattr(P.WaveRingsDirection, rings), getattr(P.WaveProfile, profile), *values)
    outside, worst = cycles_vs_tempera(build, "Factor", evaluate)
    assert outside == 0, (case, outside, worst)


# ---- The comparison has power ---------------------------------------------------------------

def test_negative_controls_are_caught():
    # Slightly wrong parameters, as a bug in the port would make them, fail the comparison.
    build, _ = noise_case(*NOISE[0])
    _, wrong = noise_case("3D", "FBM", True, 5.0, 2.0, 0.5, 2.05, 0.0, 1.0, 0.0)
    outside, _ = cycles_vs_tempera(build, "Color", wrong)
    assert outside > N * N // 4, outside
    build, output, _ = voronoi_case(*VORONOI[0])
    _, _, wrong = voronoi_case("3D", "F1", "EUCLIDEAN", "Distance", {"Randomness": 0.98})
    outside, _ = cycles_vs_tempera(build, output, wrong)
    assert outside > N * N // 4, outside
