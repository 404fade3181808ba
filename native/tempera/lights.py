"""Blender lamps as emitter records for the native core, in Cycles' units.

`light_records` turns `tempera.Light` (Blender's own units: watts, W/m^2, radians) into a
float32 array of shape (N, LIGHT_RECORD_SIZE), one row per input light in input order.
Every conversion factor here was measured against Cycles 5.0 renders; see
docs/cycles_lights.md for the formulas, the measured ratios and what the core must do with
each field. `irradiance` is the reference meaning of a record: the exact direct irradiance
it puts on a surface point, by quadrature, so that tests (and the core's own tests) can check
any implementation against it.

Record layout (float32):
  0       type: TYPE_SPHERE (point, spot), TYPE_SUN, TYPE_RECT, TYPE_ELLIPSE
  1-3     position (world); unused for the sun
  4-6     emission axis, unit: the lamp's local -Z in world (sun: direction light travels)
  7-9     area: half-extent vector along local X (world, includes object scale)
          spot: unit vector u of the spot's local frame (local X when there is no shear)
  10-12   area: half-extent vector along local Y; spot: unit vector v (local Y)
  13-15   emitted RGB: sphere r>0: radiance L; sphere r=0: intensity I (W/sr);
          sun: irradiance E (W/m^2) on a surface facing it; area: radiance L (one-sided)
  16      sphere radius r / sun half-angle (radians)
  17      spot: cos(spot_size / 2); -2 for a plain point light
  18      spot: smoothstep scale k = 1 / ((1 - cos_half) * spot_blend), capped finite
  19      flags: FLAG_VISIBLE_CAMERA | FLAG_VISIBLE_BOUNCES | FLAG_SOFT_FALLOFF
  20-21   spot: non-uniform scale factors (su, sv), see below
          area: tan(spread / 2) (-1 when spread = 180 degrees: no attenuation), and the
          spread normalisation 1 / (tan(h) - h), h = spread / 2
  22-23   reserved, zero

Spot attenuation of a direction w (unit, from the light towards the lit point):
  x = su * dot(w, u), y = sv * dot(w, v), z = dot(w, axis); c = z / |(x, y, z)|
  attenuation = smoothstep(clamp((c - cos_half) * k, 0, 1)),  smoothstep(t) = t^2 (3 - 2t)
"""
from __future__ import annotations

import math

import numpy as np

LIGHT_RECORD_SIZE = 24

# Field offsets.
LR_TYPE = 0
LR_POSITION = 1            # 3 floats
LR_AXIS = 4                # 3 floats
LR_U = 7                   # 3 floats
LR_V = 10                  # 3 floats
LR_EMISSION = 13           # 3 floats
LR_RADIUS = 16             # sphere radius or sun half-angle
LR_SUN_HALF_ANGLE = 16
LR_SPOT_COS_HALF = 17
LR_SPOT_SMOOTH = 18
LR_FLAGS = 19
LR_SPOT_SCALE_U = 20
LR_SPOT_SCALE_V = 21
LR_AREA_TAN_HALF_SPREAD = 20
LR_AREA_SPREAD_NORM = 21

# Types.
TYPE_SPHERE = 0
TYPE_SUN = 1
TYPE_RECT = 2
TYPE_ELLIPSE = 3

# Flags.
FLAG_VISIBLE_CAMERA = 1
FLAG_VISIBLE_BOUNCES = 2
FLAG_SOFT_FALLOFF = 4
FLAG_NO_SHADOW = 8      # native/src/scene.h kLampNoShadow: Cast Shadow off

NOT_A_SPOT = -2.0
# Stands for an infinite smoothstep scale (spot_blend = 0: a hard cone edge) and an infinite
# spread normalisation; finite in float32, so (c - cos_half) * k never makes a NaN.
SPOT_SMOOTH_MAX = 1.0e30

# Rec.709 / sRGB-linear luminance, Blender's default scene-linear space.
LUMINANCE_WEIGHTS = np.array([0.2126, 0.7152, 0.0722])


def _unit(v, what):
    n = float(np.linalg.norm(v))
    if not (n > 0.0 and math.isfinite(n)):
        raise ValueError(f"{what} is degenerate (zero or non-finite length)")
    return np.asarray(v, np.float64) / n


def sphere_power_factor(radius: float, normalize: bool) -> float:
    """Cycles' factor from watts to the record's emission for point and spot lamps.

    Normalised: a sphere of radius r emitting P watts has radiance P / (pi * 4 pi r^2), and
    with r = 0 the intensity is P / (4 pi). Unnormalised, both are P / pi.
    """
    if not normalize:
        return 1.0 / math.pi
    area = 4.0 * math.pi * radius * radius
    return 1.0 / (math.pi * (area if area > 0.0 else 4.0))


def spot_smooth(spot_size: float, spot_blend: float) -> float:
    cos_half = math.cos(0.5 * spot_size)
    denom = (1.0 - cos_half) * spot_blend
    return SPOT_SMOOTH_MAX if not denom > 0.0 else min(1.0 / denom, SPOT_SMOOTH_MAX)


def light_record(light) -> np.ndarray:
    """One tempera.Light as a float64 record (see the module docstring)."""
    rec = np.zeros(LIGHT_RECORD_SIZE, np.float64)
    m = np.asarray(light.to_world, np.float64).reshape(4, 4)
    col_x, col_y, col_z, pos = m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3]
    color = np.asarray(light.color, np.float64).reshape(3)
    strength = color * float(light.energy)
    flags = ((FLAG_VISIBLE_CAMERA if light.visible_camera else 0)
             | (FLAG_VISIBLE_BOUNCES if light.visible_bounces else 0)
             | (0 if light.cast_shadow else FLAG_NO_SHADOW))
    normalize = bool(getattr(light, "normalize", True))
    kind = light.kind
    if kind in ("point", "spot"):
        radius = max(float(light.radius), 0.0)
        rec[LR_TYPE] = TYPE_SPHERE
        rec[LR_POSITION:LR_POSITION + 3] = pos
        rec[LR_EMISSION:LR_EMISSION + 3] = strength * sphere_power_factor(radius, normalize)
        rec[LR_RADIUS] = radius
        rec[LR_SPOT_COS_HALF] = NOT_A_SPOT
        if light.soft_falloff and radius > 0.0:
            flags |= FLAG_SOFT_FALLOFF
        # The emission axis is informative for a point light; a spot needs it.
        axis_ok = np.linalg.norm(col_z) > 0
        rec[LR_AXIS:LR_AXIS + 3] = -col_z / np.linalg.norm(col_z) if axis_ok else (0, 0, -1)
        if kind == "spot":
            # Cycles maps a world direction into the spot's frame with the inverse object
            # matrix and normalises it, so non-uniform scale squashes the cone. Rows of the
            # inverse give that frame exactly (they are the unit axes / scale when the
            # matrix has no shear); store their directions and relative lengths.
            inv = np.linalg.inv(m[:3, :3])
            r_u, r_v, r_w = inv[0], inv[1], -inv[2]
            n_w = float(np.linalg.norm(r_w))
            rec[LR_AXIS:LR_AXIS + 3] = _unit(r_w, f"spot '{light.name}' axis")
            rec[LR_U:LR_U + 3] = _unit(r_u, f"spot '{light.name}' X axis")
            rec[LR_V:LR_V + 3] = _unit(r_v, f"spot '{light.name}' Y axis")
            rec[LR_SPOT_SCALE_U] = np.linalg.norm(r_u) / n_w
            rec[LR_SPOT_SCALE_V] = np.linalg.norm(r_v) / n_w
            rec[LR_SPOT_COS_HALF] = math.cos(0.5 * float(light.spot_size))
            rec[LR_SPOT_SMOOTH] = spot_smooth(float(light.spot_size), float(light.spot_blend))
    elif kind == "sun":
        half = 0.5 * max(float(light.angle), 0.0)
        rec[LR_TYPE] = TYPE_SUN
        rec[LR_AXIS:LR_AXIS + 3] = _unit(-col_z, f"sun '{light.name}' direction")
        # Normalised, strength is the irradiance; unnormalised it is the radiance of the disk,
        # whose solid-angle-times-cosine is pi sin^2(half).
        factor = 1.0 if (normalize or half <= 0.0) else math.pi * math.sin(half) ** 2
        rec[LR_EMISSION:LR_EMISSION + 3] = strength * factor
        rec[LR_SUN_HALF_ANGLE] = half
    elif kind == "area":
        shape = str(light.shape).upper()
        ellipse = shape in ("DISK", "ELLIPSE")
        size_u = float(light.size)
        size_v = float(light.size_y) if shape in ("RECTANGLE", "ELLIPSE") else size_u
        half_u = col_x * (0.5 * size_u)
        half_v = col_y * (0.5 * size_v)
        area = 4.0 * np.linalg.norm(half_u) * np.linalg.norm(half_v)
        if ellipse:
            area *= math.pi / 4.0
        rec[LR_TYPE] = TYPE_ELLIPSE if ellipse else TYPE_RECT
        rec[LR_POSITION:LR_POSITION + 3] = pos
        axis_ok = np.linalg.norm(col_z) > 0
        rec[LR_AXIS:LR_AXIS + 3] = -col_z / np.linalg.norm(col_z) if axis_ok else (0, 0, -1)
        rec[LR_U:LR_U + 3] = half_u
        rec[LR_V:LR_V + 3] = half_v
        if area > 0.0 and axis_ok:
            # Radiance of a one-sided Lambertian face: P / (pi A); unnormalised, P / pi.
            rec[LR_EMISSION:LR_EMISSION + 3] = strength / (math.pi * (area if normalize else 1.0))
        spread = float(light.spread)
        if spread >= math.pi - 1e-6:
            rec[LR_AREA_TAN_HALF_SPREAD] = -1.0
        else:
            h = 0.5 * max(spread, 0.0)
            rec[LR_AREA_TAN_HALF_SPREAD] = math.tan(h)
            rec[LR_AREA_SPREAD_NORM] = (SPOT_SMOOTH_MAX if h <= 0.0 else
                                        (1.0 / (math.tan(h) - h) if h > 0.05 else 3.0 / h ** 3))
    else:
        raise ValueError(f"light '{light.name}': unknown kind '{kind}'")
    rec[LR_FLAGS] = flags
    return rec


def light_records(lights, warnings: list | None = None) -> np.ndarray:
    """All lights as a C-contiguous float32 array of shape (N, LIGHT_RECORD_SIZE).

    Row i is lights[i]. A light that cannot emit (a degenerate transform, zero size) keeps its
    row with zero emission, so indices stay aligned; if `warnings` is a list, a message naming
    the light is appended to it.
    """
    out = np.zeros((len(lights), LIGHT_RECORD_SIZE), np.float32)
    for i, light in enumerate(lights):
        if light.kind not in ("point", "spot", "sun", "area"):
            raise ValueError(f"light '{light.name}': unknown kind '{light.kind}'")
        try:
            rec = light_record(light)
        except (ValueError, np.linalg.LinAlgError) as err:
            if warnings is not None:
                warnings.append(f"light '{light.name}' emits nothing: {err}")
            rec = np.zeros(LIGHT_RECORD_SIZE)
            rec[LR_TYPE] = {"sun": TYPE_SUN, "area": TYPE_RECT}.get(light.kind, TYPE_SPHERE)
            rec[LR_AXIS + 2] = -1.0
            rec[LR_SPOT_COS_HALF] = NOT_A_SPOT
        else:
            if (warnings is not None and light.kind == "area"
                    and not np.any(rec[LR_EMISSION:LR_EMISSION + 3]) and light.energy != 0):
                warnings.append(f"area light '{light.name}' has zero area and emits nothing")
            if (warnings is not None and light.kind == "area"
                    and 0.0 <= rec[LR_AREA_TAN_HALF_SPREAD] < math.tan(math.radians(0.5))):
                warnings.append(f"area light '{light.name}': a spread under 1 degree is a "
                                "collimated beam that Tempera does not render")
        out[i] = rec
    return out


def _spot_power_fraction(cos_half: float, k: float) -> float:
    """Integral of the spot attenuation over the sphere, divided by 4 pi (no scale)."""
    # With u = (z - cos_half) / (1 - cos_half) in [0, 1], the attenuation is S(u / b),
    # b = 1 / (k (1 - cos_half)) = spot_blend.
    one_minus = 1.0 - cos_half
    b = 1.0 / (k * one_minus) if (k > 0 and one_minus > 0) else 0.0
    mean = 1.0 - 0.5 * b if b <= 1.0 else b ** -2 - 0.5 * b ** -3
    return 0.5 * one_minus * mean


def light_power(record, scene_radius: float = 1.0) -> float:
    """Emitted power in luminance (W-equivalent), to choose lights in proportion to power.

    Sphere: 4 pi^2 r^2 L (r > 0) or 4 pi I (r = 0), times the fraction of the sphere a spot
    cone covers. Sun: E pi R^2 with R the scene's bounding radius. Area: pi A L (spread
    keeps the power, because Cycles renormalises its attenuation).
    """
    rec = np.asarray(record, np.float64)
    lum = abs(float(LUMINANCE_WEIGHTS @ rec[LR_EMISSION:LR_EMISSION + 3]))
    kind = int(round(rec[LR_TYPE]))
    if kind == TYPE_SPHERE:
        r = float(rec[LR_RADIUS])
        power = lum * (4.0 * math.pi ** 2 * r * r if r > 0.0 else 4.0 * math.pi)
        if rec[LR_SPOT_COS_HALF] > -1.5:
            power *= _spot_power_fraction(float(rec[LR_SPOT_COS_HALF]), float(rec[LR_SPOT_SMOOTH]))
        return power
    if kind == TYPE_SUN:
        return lum * math.pi * scene_radius ** 2
    half_u, half_v = rec[LR_U:LR_U + 3], rec[LR_V:LR_V + 3]
    area = 4.0 * float(np.linalg.norm(half_u) * np.linalg.norm(half_v))
    if kind == TYPE_ELLIPSE:
        area *= math.pi / 4.0
    return lum * math.pi * area


# ---------------------------------------------------------------------------------------------
# Reference evaluation: what a record means, by quadrature. Slow, exact, for tests.

def spot_attenuation(record, w) -> np.ndarray:
    """Spot attenuation for unit directions w (..., 3) from the light towards the lit point."""
    rec = np.asarray(record, np.float64)
    w = np.asarray(w, np.float64)
    if rec[LR_SPOT_COS_HALF] < -1.5:
        return np.ones(w.shape[:-1])
    x = rec[LR_SPOT_SCALE_U] * (w @ rec[LR_U:LR_U + 3])
    y = rec[LR_SPOT_SCALE_V] * (w @ rec[LR_V:LR_V + 3])
    z = w @ rec[LR_AXIS:LR_AXIS + 3]
    c = z / np.sqrt(x * x + y * y + z * z)
    t = np.clip((c - rec[LR_SPOT_COS_HALF]) * rec[LR_SPOT_SMOOTH], 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _frame(n):
    n = np.asarray(n, np.float64)
    a = np.where(np.abs(n[..., :1]) > 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    t = np.cross(n, a)
    t /= np.linalg.norm(t, axis=-1, keepdims=True)
    return t, np.cross(n, t)


def _cone_irradiance(center_dirs, cos_alpha, normals, weight_fn, n_u=96, n_phi=192):
    """Integral of weight_fn(w) * max(dot(n, w), 0) over the cone of directions w around
    center_dirs (M, 3) with half-angle acos(cos_alpha) (M,), for M points."""
    xg, wg = np.polynomial.legendre.leggauss(n_u)
    phi = (np.arange(n_phi) + 0.5) * (2 * np.pi / n_phi)
    t, b = _frame(center_dirs)
    out = np.zeros(len(center_dirs))
    for i in range(len(center_dirs)):
        ca = cos_alpha[i]
        u = ca + (1.0 - ca) * 0.5 * (xg + 1.0)            # cos of the angle to the centre
        wu = wg * 0.5 * (1.0 - ca)
        s = np.sqrt(np.maximum(0.0, 1.0 - u * u))
        w = (u[:, None, None] * center_dirs[i]
             + (s[:, None] * np.cos(phi))[..., None] * t[i]
             + (s[:, None] * np.sin(phi))[..., None] * b[i])   # (n_u, n_phi, 3)
        f = np.maximum(w @ normals[i], 0.0) * weight_fn(i, w)
        out[i] = (f.sum(axis=1) * wu).sum() * (2 * np.pi / n_phi)
    return out


def irradiance(record, points, normals, n_quad=96) -> np.ndarray:
    """Direct irradiance (M, 3) that one record puts on points (M, 3) with unit normals (M, 3),
    with no occluders. This is the definition of the record's meaning."""
    rec = np.asarray(record, np.float64)
    P = np.asarray(points, np.float64).reshape(-1, 3)
    N = np.asarray(normals, np.float64).reshape(-1, 3)
    N = np.broadcast_to(N, P.shape)
    emit = rec[LR_EMISSION:LR_EMISSION + 3]
    kind = int(round(rec[LR_TYPE]))
    if kind == TYPE_SUN:
        axis = rec[LR_AXIS:LR_AXIS + 3]
        half = rec[LR_SUN_HALF_ANGLE]
        if half <= 0.0:
            return np.maximum(-(N @ axis), 0.0)[:, None] * emit
        L = 1.0 / (np.pi * np.sin(half) ** 2)
        dirs = np.broadcast_to(-axis, P.shape).copy()
        e = _cone_irradiance(dirs, np.full(len(P), np.cos(half)), N,
                             lambda i, w: L, n_quad, 2 * n_quad)
        return e[:, None] * emit
    if kind == TYPE_SPHERE:
        c = rec[LR_POSITION:LR_POSITION + 3]
        r = rec[LR_RADIUS]
        to_light = c - P
        d = np.linalg.norm(to_light, axis=1)
        dirs = to_light / d[:, None]
        if r <= 0.0:
            att = spot_attenuation(rec, -dirs)
            return (att * np.maximum(np.einsum('ij,ij->i', N, dirs), 0.0) / d ** 2)[:, None] * emit
        soft = int(rec[LR_FLAGS]) & FLAG_SOFT_FALLOFF
        if soft:
            # A disk of radius r facing the lit point: a cone with tan(alpha) = r / d.
            cos_alpha = d / np.sqrt(d * d + r * r)
            inside = np.zeros(len(P), bool)
        else:
            # The sphere itself: sin(alpha) = r / d outside; every direction inside.
            inside = d <= r
            cos_alpha = np.where(inside, -1.0, np.sqrt(np.maximum(0.0, 1.0 - (r / d) ** 2)))

        def weight(i, w):
            if inside[i]:
                return 1.0                      # Cycles skips the spot cone inside the sphere
            return spot_attenuation(rec, -w)
        e = _cone_irradiance(dirs, cos_alpha, N, weight, n_quad, 2 * n_quad)
        return e[:, None] * emit
    # Area light: integrate L cos_l cos_s / t^2 over the face.
    c = rec[LR_POSITION:LR_POSITION + 3]
    axis = rec[LR_AXIS:LR_AXIS + 3]
    U, V = rec[LR_U:LR_U + 3], rec[LR_V:LR_V + 3]
    jac = np.linalg.norm(np.cross(U, V))
    xg, wg = np.polynomial.legendre.leggauss(n_quad)
    if kind == TYPE_RECT:
        s, t = np.meshgrid(xg, xg, indexing='ij')
        wa = np.outer(wg, wg) * jac
    else:
        rho = 0.5 * (xg + 1.0)
        phi = (np.arange(2 * n_quad) + 0.5) * (np.pi / n_quad)
        R, F = np.meshgrid(rho, phi, indexing='ij')
        s, t = R * np.cos(F), R * np.sin(F)
        wa = (0.5 * wg * rho)[:, None] * np.full(F.shape[1], np.pi / n_quad) * jac
    X = c + s.reshape(-1, 1) * U + t.reshape(-1, 1) * V          # (Q, 3)
    wa = wa.reshape(-1)
    tan_h, norm_s = rec[LR_AREA_TAN_HALF_SPREAD], rec[LR_AREA_SPREAD_NORM]
    out = np.zeros(len(P))
    for i in range(len(P)):
        v = P[i] - X                                              # light point -> lit point
        dist2 = np.einsum('ij,ij->i', v, v)
        dist = np.sqrt(dist2)
        cos_l = (v @ axis) / dist
        cos_s = -(v @ N[i]) / dist
        f = np.maximum(cos_l, 0.0) * np.maximum(cos_s, 0.0) / dist2
        if tan_h >= 0.0:
            cl = np.maximum(cos_l, 1e-12)
            tan_a = np.sqrt(np.maximum(0.0, 1.0 - cl * cl)) / cl
            f = f * np.maximum((tan_h - tan_a) * norm_s, 0.0)
        out[i] = (f * wa).sum()
    return out[:, None] * emit
