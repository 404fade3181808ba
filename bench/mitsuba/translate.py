"""Tempera's SceneData (as bench/mitsuba/export.py writes it) as a Mitsuba 3 scene dict.

Runs in Mitsuba's own venv (bench/mitsuba/setup.sh). Cycles' conventions, which Tempera
follows (FACTS: Mitsuba so translated matches Cycles' means within 0.1%):
- max_bounces B is Mitsuba's max_depth B + 2 (B + 1 scatterings, and emission after the
  last);
- mesh emission is two-sided in Cycles and one-sided in Mitsuba: each emissive mesh gets a
  back-face copy, lifted a hair off the original so that each side hits its own face;
- opaque BSDFs are two-sided, as in Cycles;
- Glossy is GGX with F = 1 (a 'none' conductor), Glass a dielectric, alpha = roughness^2;
- lamps are transparent to rays in Cycles (and Tempera): their shapes get a null BSDF;
- the pixel filter: Mitsuba has no Blackman-Harris, so a Gaussian with the same standard
  deviation as Cycles' window over 2 x filter_width (0.42 px at 1.5 px), splatted.
What has no counterpart is listed in `warnings` (the caller prints them).
"""
from __future__ import annotations

import json
import math

import numpy as np

TYPE_SPHERE, TYPE_SUN, TYPE_RECT, TYPE_ELLIPSE = 0, 1, 2, 3
FLAG_VISIBLE_CAMERA = 1


def window_stddev(filter_width: float) -> float:
    """The standard deviation, in pixels, of Cycles' Blackman-Harris over 2 x filter_width."""
    t = np.linspace(-filter_width, filter_width, 20001)
    x = (t + filter_width) / (2 * filter_width)
    w = (0.35875 - 0.48829 * np.cos(2 * np.pi * x) + 0.14128 * np.cos(4 * np.pi * x)
         - 0.01168 * np.cos(6 * np.pi * x))
    return float(np.sqrt(np.sum(t * t * w) / np.sum(w)))


def load(path: str) -> tuple[dict, dict]:
    z = np.load(path)
    header = json.loads(bytes(z["header"]).decode())
    arrays = {k: z[k] for k in z.files if k != "header"}
    return header, arrays


def _rgb(c):
    return {"type": "rgb", "value": [float(v) for v in c]}


def bsdf(material: dict, warnings: list) -> dict:
    lobes = []
    for lobe in material["lobes"]:
        kind, color = lobe["kind"], lobe["color"]
        alpha = min(max(lobe["roughness"], 0.0), 1.0) ** 2
        if kind == "diffuse":
            b = {"type": "diffuse", "reflectance": _rgb(color)}
        elif kind in ("glossy", "metal"):
            if kind == "metal":
                warnings.append(f"material '{material['name']}': metal as an F = 1 conductor")
            b = ({"type": "roughconductor", "distribution": "ggx", "alpha": alpha}
                 if alpha > 0 else {"type": "conductor"})
            b.update(material="none", specular_reflectance=_rgb(color))
        elif kind == "glass":
            b = ({"type": "roughdielectric", "distribution": "ggx", "alpha": alpha}
                 if alpha > 0 else {"type": "dielectric"})
            b.update(int_ior=float(lobe["ior"]), ext_ior=1.0,
                     specular_reflectance=_rgb(color), specular_transmittance=_rgb(color))
        else:
            warnings.append(f"material '{material['name']}': {kind} lobe as diffuse")
            b = {"type": "diffuse", "reflectance": _rgb(color)}
        lobes.append((lobe["weight"], b))
    if not lobes:
        return {"type": "diffuse", "reflectance": _rgb((0, 0, 0))}
    if any(lobe["kind"] == "glass" for lobe in material["lobes"]):
        if len(lobes) > 1:
            warnings.append(f"material '{material['name']}': only its glass lobe is translated")
        return next(b for (_, b), lobe in zip(lobes, material["lobes"]) if lobe["kind"] == "glass")
    # A sum of weighted lobes as nested blends: blend(a, b, t) = (1 - t) a + t b.
    total = sum(w for w, _ in lobes)
    weight, result = lobes[0]
    acc = weight
    for w, b in lobes[1:]:
        acc += w
        result = {"type": "blendbsdf", "weight": w / acc, "a": result, "b": b}
    if abs(total - 1.0) > 1e-4:
        warnings.append(f"material '{material['name']}': lobe weights sum to {total:.3f}; "
                        "normalised")
    if len(lobes) == 1:
        result = lobes[0][1]
    # Cycles' opaque BSDFs reflect on whichever side a ray arrives; Mitsuba's, on the side
    # the normal points to (a thin door panel would be black from behind).
    return {"type": "twosided", "bsdf": result}


def write_ply(path, positions, triangles, normals, flip=False, lift=0.0) -> None:
    """A binary PLY with one vertex per triangle corner (Tempera's normals are per corner).
    flip: the back-face copy, reversed and moved `lift` behind the original face."""
    corners = positions[triangles].reshape(-1, 3).astype(np.float64)
    n = normals.reshape(-1, 3).astype(np.float64)
    faces = np.arange(len(corners), dtype=np.int32).reshape(-1, 3)
    if flip:
        p0, p1, p2 = (positions[triangles[:, i]].astype(np.float64) for i in range(3))
        face = np.cross(p1 - p0, p2 - p0)
        face /= np.maximum(np.linalg.norm(face, axis=1, keepdims=True), 1e-30)
        corners -= np.repeat(face, 3, axis=0) * lift
        n, faces = -n, faces[:, ::-1].copy()
    vertex = np.empty(len(corners), [("p", "<f4", 3), ("n", "<f4", 3)])
    vertex["p"], vertex["n"] = corners, n
    face_rec = np.empty(len(faces), [("k", "u1"), ("i", "<i4", 3)])
    face_rec["k"], face_rec["i"] = 3, faces
    head = ("ply\nformat binary_little_endian 1.0\n"
            f"element vertex {len(corners)}\nproperty float x\nproperty float y\nproperty float z\n"
            "property float nx\nproperty float ny\nproperty float nz\n"
            f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    with open(path, "wb") as f:
        f.write(head.encode())
        f.write(vertex.tobytes())
        f.write(face_rec.tobytes())


def scene_dict(mi, header: dict, arrays: dict, directory: str, spp: int = 16) -> tuple[dict, list]:
    """directory: where the meshes are written as PLY files."""
    warnings: list = [f"not translated: {u}" for u in header.get("unsupported", [])]
    w, h = header["width"], header["height"]
    m = arrays["camera_to_world"]
    right, up, back, pos = m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3]
    if header["shift_x"] or header["shift_y"]:
        warnings.append("camera shift is not translated")
    T = mi.ScalarTransform4f
    fov_x = math.degrees(2 * math.atan(header["half_width"]))
    if abs(header["half_height"] - header["half_width"] * h / w) > 1e-6 * header["half_width"]:
        warnings.append("non-square pixels are not translated")
    scene = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": header["max_bounces"] + 2},
        "sensor": {
            "type": "perspective", "fov": fov_x, "fov_axis": "x",
            "near_clip": header["clip_start"], "far_clip": header["clip_end"],
            "to_world": T().look_at(origin=pos.tolist(), target=(pos - back).tolist(),
                                    up=up.tolist()),
            "film": {"type": "hdrfilm", "width": w, "height": h, "pixel_format": "rgb",
                     "rfilter": {"type": "gaussian",
                                 "stddev": window_stddev(header["filter_width"])}},
            "sampler": {"type": "independent", "sample_count": spp},
        },
    }
    if any(header["world"]):
        scene["world"] = {"type": "constant", "radiance": _rgb(header["world"])}
    positions, triangles = arrays["positions"], arrays["triangles"]
    normals, ids = arrays["normals"], arrays["material_ids"]
    extent = float(np.linalg.norm(positions.max(axis=0) - positions.min(axis=0))) if len(positions) else 1.0
    any_mesh_emitter = False
    for k, mat in enumerate(header["materials"]):
        sel = np.nonzero(ids == k)[0]
        if len(sel) == 0:
            continue
        emission = mat["emission"]
        entry = {"bsdf": bsdf(mat, warnings)}
        if any(emission):
            any_mesh_emitter = True
            entry["emitter"] = {"type": "area", "radiance": _rgb(emission)}
        for side, flip in (("front", False), ("back", True)):
            if flip and not any(emission):
                continue
            path = f"{directory}/mesh_{k}_{side}.ply"
            write_ply(path, positions, triangles[sel], normals[sel], flip, 1e-5 * extent)
            scene[f"mesh_{k}_{side}"] = {"type": "ply", "filename": path, "face_normals": False,
                                         **entry}
    camera_visible = False
    for i, (rec, light) in enumerate(zip(arrays["light_records"], header["lights"])):
        kind = int(rec[0])
        emission = rec[13:16]
        camera_visible |= bool(int(rec[19]) & FLAG_VISIBLE_CAMERA)
        if kind == TYPE_RECT:
            u, v, axis = rec[7:10], rec[10:13], rec[4:7]
            if np.dot(np.cross(u, v), axis) < 0:
                u, v = v, u
            mat = np.eye(4)
            mat[:3, 0], mat[:3, 1], mat[:3, 2], mat[:3, 3] = u, v, axis, rec[1:4]
            if rec[20] != -1.0:
                warnings.append(f"light '{light['name']}': spread is not translated")
            scene[f"lamp_{i}"] = {"type": "rectangle", "to_world": T(mat.tolist()),
                                  # Cycles' lamps are transparent to every ray
                                  "bsdf": {"type": "null"},
                                  "emitter": {"type": "area", "radiance": _rgb(emission)}}
        elif kind == TYPE_SPHERE and rec[17] != -2.0:
            r = float(rec[16])
            intensity = emission
            cos_half = float(rec[17])
            if r > 0:  # a sphere, as in Cycles (bench/mitsuba/spot_sphere.py)
                if abs(rec[20] - 1) > 1e-6 or abs(rec[21] - 1) > 1e-6:
                    warnings.append(f"spot '{light['name']}': non-uniform scale not translated")
                ax = rec[4:7]
                scene[f"lamp_{i}"] = {
                    "type": "sphere", "center": rec[1:4].tolist(), "radius": r,
                    "bsdf": {"type": "null"},
                    "emitter": {"type": "cycles_spot_sphere", "r": float(emission[0]),
                                "g": float(emission[1]), "b": float(emission[2]),
                                "ax": float(ax[0]), "ay": float(ax[1]), "az": float(ax[2]),
                                "cos_half": cos_half, "smooth": float(rec[18]),
                                "cx": float(rec[1]), "cy": float(rec[2]), "cz": float(rec[3]),
                                "radius": r}}
                continue
            cutoff = math.degrees(math.acos(cos_half))
            k = float(rec[18])
            beam = math.degrees(math.acos(min(1.0, cos_half + 1.0 / k))) if k > 0 else cutoff
            axis, origin = rec[4:7], rec[1:4]
            helper = (0, 0, 1) if abs(axis[2]) < 0.9 else (1, 0, 0)
            scene[f"lamp_{i}"] = {"type": "spot", "intensity": _rgb(intensity),
                                  "cutoff_angle": cutoff, "beam_width": min(beam, cutoff),
                                  "to_world": T().look_at(origin=origin.tolist(),
                                                          target=(origin + axis).tolist(),
                                                          up=list(helper))}
        elif kind == TYPE_SPHERE:
            r = float(rec[16])
            if r > 0:
                scene[f"lamp_{i}"] = {"type": "sphere", "center": rec[1:4].tolist(), "radius": r,
                                      "bsdf": {"type": "null"},
                                      "emitter": {"type": "area", "radiance": _rgb(emission)}}
            else:
                scene[f"lamp_{i}"] = {"type": "point", "position": rec[1:4].tolist(),
                                      "intensity": _rgb(emission)}
        elif kind == TYPE_SUN:
            if rec[16] > 0:
                warnings.append(f"sun '{light['name']}': angular size as a direction")
            scene[f"lamp_{i}"] = {"type": "directional", "direction": rec[4:7].tolist(),
                                  "irradiance": _rgb(emission)}
        else:
            warnings.append(f"light '{light['name']}': disk and ellipse lamps are not translated")
    if not camera_visible and not any_mesh_emitter and header["lights"]:
        scene["integrator"]["hide_emitters"] = True  # Cycles' lamps unseen by the camera
    return scene, warnings
