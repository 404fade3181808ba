"""tempera.lights against Cycles: lamp settings -> emitter records -> irradiance on a plane.

Each case renders a large white Lambertian plane (albedo 0.8) lit by one Blender lamp, with
Cycles, direct light only, an orthographic camera looking straight down and a point-like pixel
filter, so a pixel is exactly albedo / pi * E(pixel centre). The prediction is
tempera.lights.irradiance of the record that light_records makes from the same lamp.

Tolerance: every case is rendered with two seeds. Per pixel, (a - b)^2 / 4 estimates the
variance of the mean (a + b) / 2, so a sum over pixels has a measured standard deviation.
The lit pixels are split into brightness bins (so that a wrong falloff shape cannot hide in a
right total), and each bin must agree within 5 of those standard deviations, plus the
quadrature error of the prediction (n vs 2n nodes) and Cycles' float32 accumulation bound.
Each case with an `alternative` also checks that a plausible wrong convention would fail the
same test, so the tolerance is known to be tight enough to matter.
"""
from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for _p in (_ROOT, os.path.join(_ROOT, "native"), os.path.join(_ROOT, "scenes")):
    if _p not in sys.path:
        sys.path.append(_p)

bpy = pytest.importorskip("bpy")
sys.path.insert(0, os.path.join(bpy.utils.resource_path('LOCAL'),
                                'python/lib/python3.11/site-packages'))
oiio = pytest.importorskip("OpenImageIO")

import tempera  # noqa: E402
from tempera import lights as tl  # noqa: E402
from unbiased_cycles import float_exr_output, make_cycles_unbiased  # noqa: E402

RES = 16            # pixels per side
ORTHO = 8.0         # metres covered by the image
SPP = 128
ALBEDO = 0.8
N_QUAD = 48
N_BINS = 3
SIGMAS = 5.0


def _build_scene(seed):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    make_cycles_unbiased(sc, SPP)
    c = sc.cycles
    c.max_bounces = 0
    c.seed = seed
    c.filter_width = 0.01           # the minimum: a pixel samples its centre
    sc.render.threads_mode = 'FIXED'
    sc.render.threads = 2
    float_exr_output(sc, RES, RES)
    sc.world = None                 # black background

    half = 500.0
    me = bpy.data.meshes.new('plane')
    me.from_pydata([(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)],
                   [], [(0, 1, 2, 3)])
    plane = bpy.data.objects.new('plane', me)
    sc.collection.objects.link(plane)
    mat = bpy.data.materials.new('white')
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new('ShaderNodeOutputMaterial')
    diffuse = nt.nodes.new('ShaderNodeBsdfDiffuse')
    diffuse.inputs['Color'].default_value = (ALBEDO, ALBEDO, ALBEDO, 1.0)
    diffuse.inputs['Roughness'].default_value = 0.0
    nt.links.new(diffuse.outputs[0], out.inputs['Surface'])
    me.materials.append(mat)

    cam = bpy.data.cameras.new('cam')
    cam.type = 'ORTHO'
    cam.ortho_scale = ORTHO
    cam.clip_end = 1000.0
    cam_ob = bpy.data.objects.new('cam', cam)
    cam_ob.location = (0.0, 0.0, 30.0)
    sc.collection.objects.link(cam_ob)
    sc.camera = cam_ob
    return sc


def _add_lamp(kind, location, rotation, scale, props):
    data = bpy.data.lights.new('lamp', kind)
    for key, value in props.items():
        setattr(data, key, value)
    ob = bpy.data.objects.new('lamp', data)
    ob.location = location
    ob.rotation_euler = rotation
    ob.scale = scale
    ob.visible_camera = False       # the camera looks through the lamp at the plane
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.update()
    return ob


def _to_tempera(ob):
    """A minimal lamp export: the fields tempera.Light documents, straight from RNA."""
    ld = ob.data
    kw = dict(name=ob.name, kind=ld.type.lower(), to_world=np.array(ob.matrix_world),
              color=tuple(ld.color), energy=ld.energy * 2.0 ** ld.exposure,
              normalize=ld.normalize, visible_camera=ob.visible_camera,
              visible_bounces=ob.visible_diffuse)
    if ld.type in ('POINT', 'SPOT'):
        kw.update(radius=ld.shadow_soft_size, soft_falloff=ld.use_soft_falloff)
    if ld.type == 'SPOT':
        kw.update(spot_size=ld.spot_size, spot_blend=ld.spot_blend)
    if ld.type == 'SUN':
        kw.update(angle=ld.angle)
    if ld.type == 'AREA':
        kw.update(shape=ld.shape, size=ld.size, size_y=ld.size_y, spread=ld.spread)
    return tempera.Light(**kw)


def _render(path):
    bpy.context.scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    buf = oiio.ImageBuf(path)
    return np.asarray(buf.get_pixels(oiio.FLOAT))[..., :3].astype(np.float64)  # row 0 = top


def _pixel_centres():
    t = (np.arange(RES) + 0.5) / RES
    x = -ORTHO / 2 + t * ORTHO
    y = ORTHO / 2 - t * ORTHO       # image row 0 is the top of the frame (+y)
    X, Y = np.meshgrid(x, y)
    return np.stack([X, Y, np.zeros_like(X)], -1).reshape(-1, 3)


def _predict(record, n_quad=N_QUAD):
    P = _pixel_centres()
    N = np.tile([0.0, 0.0, 1.0], (len(P), 1))
    return ALBEDO / math.pi * tl.irradiance(record, P, N, n_quad=n_quad)


# Alternatives: a plausible wrong convention for each case, which the test must reject.
def _toggle_soft(rec):
    r = rec.copy()
    r[tl.LR_FLAGS] = int(r[tl.LR_FLAGS]) ^ tl.FLAG_SOFT_FALLOFF
    return r


def _ignore_spot_scale(rec):
    r = rec.copy()
    r[tl.LR_SPOT_SCALE_U] = r[tl.LR_SPOT_SCALE_V] = 1.0
    return r


def _area_without_object_scale(factor):
    def alt(rec):
        r = rec.copy()
        r[tl.LR_EMISSION:tl.LR_EMISSION + 3] *= factor
        return r
    return alt


def _sun_as_if_normalized(rec):
    r = rec.copy()
    r[tl.LR_EMISSION:tl.LR_EMISSION + 3] /= math.pi * math.sin(r[tl.LR_SUN_HALF_ANGLE]) ** 2
    return r


def _ignore_spread(rec):
    r = rec.copy()
    r[tl.LR_AREA_TAN_HALF_SPREAD] = -1.0
    return r


def _radius_with_object_scale(factor):
    def alt(rec):
        r = rec.copy()
        r[tl.LR_RADIUS] *= factor
        r[tl.LR_EMISSION:tl.LR_EMISSION + 3] /= factor ** 2
        return r
    return alt


def _spot_with_cosine(rec, n_quad):
    """The pre-4.0 Cycles spot: the cone also multiplied by cos(angle to the axis)."""
    w = _pixel_centres() - rec[tl.LR_POSITION:tl.LR_POSITION + 3]
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    return _predict(rec, n_quad) * np.maximum(w @ rec[tl.LR_AXIS:tl.LR_AXIS + 3], 0.0)[:, None]


def _spot_linear_blend(rec, n_quad):
    """A linear ramp across the blend region instead of Cycles' smoothstep (radius 0)."""
    r = rec.copy()
    r[tl.LR_SPOT_SMOOTH] = tl.SPOT_SMOOTH_MAX
    hard = _predict(r, n_quad)
    w = _pixel_centres() - rec[tl.LR_POSITION:tl.LR_POSITION + 3]
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    x = rec[tl.LR_SPOT_SCALE_U] * (w @ rec[tl.LR_U:tl.LR_U + 3])
    y = rec[tl.LR_SPOT_SCALE_V] * (w @ rec[tl.LR_V:tl.LR_V + 3])
    z = w @ rec[tl.LR_AXIS:tl.LR_AXIS + 3]
    c = z / np.sqrt(x * x + y * y + z * z)
    ramp = np.clip((c - rec[tl.LR_SPOT_COS_HALF]) * rec[tl.LR_SPOT_SMOOTH], 0.0, 1.0)
    return hard * ramp[:, None]


D = math.radians
CASES = {
    # name: (lamp type, location, rotation, scale, properties, alternatives)
    "point_r0": ('POINT', (0.7, -0.4, 1.5), (0, 0, 0), (1, 1, 1),
                 dict(energy=60.0, shadow_soft_size=0.0, color=(1.0, 0.5, 0.25)), None),
    "point_soft_falloff": ('POINT', (0, 0, 1.0), (0, 0, 0), (1, 1, 1),
                           dict(energy=100.0, shadow_soft_size=0.8, use_soft_falloff=True),
                           _toggle_soft),
    # Outside a sphere light the irradiance does not depend on its radius, so check that
    # object scale leaves the radius alone with soft falloff, where the radius shows.
    "point_sphere": ('POINT', (0, 0, 1.0), (0, 0, 0), (1, 1, 1),
                     dict(energy=100.0, shadow_soft_size=0.8, use_soft_falloff=False),
                     _toggle_soft),
    "point_soft_scaled": ('POINT', (0, 0, 1.0), (0, 0, 0), (1.5, 1.5, 1.5),
                          dict(energy=100.0, shadow_soft_size=0.6, use_soft_falloff=True),
                          _radius_with_object_scale(1.5)),
    "spot_scaled_tilted": ('SPOT', (0, 0, 2.0), (D(25), 0, D(30)), (1.6, 1.0, 1.0),
                           dict(energy=100.0, shadow_soft_size=0.0, spot_size=D(60),
                                spot_blend=0.4),
                           (_ignore_spot_scale, _spot_with_cosine, _spot_linear_blend)),
    "spot_soft_radius": ('SPOT', (0, 0, 1.5), (0, 0, 0), (1, 1, 1),
                         dict(energy=100.0, shadow_soft_size=0.5, use_soft_falloff=True,
                              spot_size=D(70), spot_blend=0.2), _toggle_soft),
    "sun_unnormalized": ('SUN', (0, 0, 5), (D(50), 0, 0), (1, 1, 1),
                         dict(energy=3.0, angle=D(20), normalize=False), _sun_as_if_normalized),
    "sun_wide_at_horizon": ('SUN', (0, 0, 5), (D(80), 0, 0), (1, 1, 1),
                            dict(energy=3.0, angle=D(40)), None),
    "area_rect_scaled": ('AREA', (0.3, 0, 1.5), (D(30), 0, 0), (2.0, 0.8, 1.0),
                         dict(energy=100.0, shape='RECTANGLE', size=1.0, size_y=1.5),
                         _area_without_object_scale(1.6)),
    "area_ellipse": ('AREA', (0, 0, 1.5), (D(10), D(15), 0), (1.5, 1.0, 3.0),
                     dict(energy=100.0, shape='ELLIPSE', size=2.0, size_y=1.0),
                     _area_without_object_scale(1.5)),
    "area_disk_unnormalized": ('AREA', (0, 0, 2.0), (0, 0, 0), (1, 1, 1),
                               dict(energy=10.0, shape='DISK', size=2.0, normalize=False), None),
    "area_spread": ('AREA', (0, 0, 1.0), (0, 0, 0), (1, 1, 1),
                    dict(energy=100.0, shape='RECTANGLE', size=3.0, size_y=2.0, spread=D(60)),
                    _ignore_spread),
}


def _bins(pred_lum):
    """Lit pixels split into N_BINS groups of similar brightness."""
    lit = pred_lum > 0.05 * pred_lum.max()
    order = np.argsort(pred_lum[lit])
    idx = np.flatnonzero(lit)[order]
    return [b for b in np.array_split(idx, N_BINS) if len(b)]


def _check(meas, var, pred, pred_coarse, bins):
    """Largest |sum(meas) - sum(pred)| / tolerance over bins and channels (pass: <= 1)."""
    worst = 0.0
    for b in bins:
        for ch in range(3):
            s_pred = pred[b, ch].sum()
            if s_pred <= 0.0:
                continue
            tol = (SIGMAS * math.sqrt(var[b, ch].sum())
                   + abs(s_pred - pred_coarse[b, ch].sum())
                   + SPP * np.finfo(np.float32).eps * s_pred)
            worst = max(worst, abs(meas[b, ch].sum() - s_pred) / tol)
    return worst


@pytest.mark.parametrize("name", list(CASES))
def test_cycles_lamp_matches_record(name, tmp_path):
    kind, loc, rot, scale, props, alternative = CASES[name]
    images = []
    for seed in (0, 1):
        _build_scene(seed)
        ob = _add_lamp(kind, loc, rot, scale, props)
        images.append(_render(str(tmp_path / f"{name}_{seed}.exr")).reshape(-1, 3))
    meas = 0.5 * (images[0] + images[1])
    var = 0.25 * (images[0] - images[1]) ** 2

    record = tl.light_records([_to_tempera(ob)])[0].astype(np.float64)
    pred = _predict(record)
    pred_coarse = _predict(record, N_QUAD // 2)
    bins = _bins(pred @ tl.LUMINANCE_WEIGHTS)
    assert bins, "the lamp lights no pixel: the case is set up wrong"

    score = _check(meas, var, pred, pred_coarse, bins)
    ratios = [meas[b].sum() / pred[b].sum() for b in bins]
    assert score <= 1.0, (f"{name}: Cycles / predicted per brightness bin = "
                          f"{np.round(ratios, 5).tolist()} (score {score:.2f} > 1)")

    if alternative is None:
        alternative = ()
    elif callable(alternative):
        alternative = (alternative,)
    for alt in alternative:
        if alt in (_spot_with_cosine, _spot_linear_blend):
            alt_pred, alt_coarse = alt(record, N_QUAD), alt(record, N_QUAD // 2)
        else:
            alt_pred, alt_coarse = _predict(alt(record)), _predict(alt(record), N_QUAD // 2)
        alt_score = _check(meas, var, alt_pred, alt_coarse, bins)
        assert alt_score > 1.0, (f"{name}: the test cannot tell {alt.__name__} apart "
                                 f"(score {alt_score:.2f})")


def test_light_power_matches_radiometry():
    """light_power of a normalised lamp is its wattage (in luminance), whatever its size."""
    eye = np.eye(4)
    white = (1.0, 1.0, 1.0)
    lamps = [
        tempera.Light(name="p0", kind="point", to_world=eye, color=white, energy=40.0),
        tempera.Light(name="p1", kind="point", to_world=eye, color=white, energy=40.0, radius=0.3),
        tempera.Light(name="a", kind="area", to_world=eye, color=white, energy=40.0,
                      shape="RECTANGLE", size=2.0, size_y=0.5),
        tempera.Light(name="e", kind="area", to_world=eye, color=white, energy=40.0,
                      shape="ELLIPSE", size=2.0, size_y=0.5, spread=D(40)),
    ]
    recs = tl.light_records(lamps)
    assert recs.shape == (4, tl.LIGHT_RECORD_SIZE) and recs.dtype == np.float32
    for rec in recs:
        assert tl.light_power(rec) == pytest.approx(40.0, rel=1e-5)
    # A spot's cone keeps the point light's intensity: its power is the covered fraction.
    spot = tempera.Light(name="s", kind="spot", to_world=eye, color=white, energy=40.0,
                         spot_size=D(60), spot_blend=0.0)
    frac = 0.5 * (1.0 - math.cos(D(30)))
    assert tl.light_power(tl.light_records([spot])[0]) == pytest.approx(40.0 * frac, rel=1e-5)
    sun = tempera.Light(name="u", kind="sun", to_world=eye, color=white, energy=2.0, angle=0.1)
    assert tl.light_power(tl.light_records([sun])[0], scene_radius=3.0) == pytest.approx(
        2.0 * math.pi * 9.0, rel=1e-5)
