"""Measures Cycles' microfiber sheen (the Sheen BSDF's and the Principled sheen layer's model,
Zeltner et al. 2022) and writes native/src/lobes/sheen_table.inc, the table Tempera's sheen
lobe reads.

Cycles' sheen is a linearly transformed cosine whose two coefficients (a, b) and directional
albedo are tabulated over (cos of the view angle, roughness) on a 32 x 32 grid. All three are
measured here by rendering: per cos node, one plane of 32 tiles (one per roughness node) under
an orthographic camera, lit only by a world whose three channels are 1, 1 + 0.9 z and
1 + 0.9 x. The world is not light-sampled and no tile sees another, so every sample is drawn
from the sheen lobe itself and its weight is the albedo: the red channel is the albedo without
noise, the others give the lobe's mean direction (two components in the frame of the normal
and the view), which fixes (a, b).

    .venv/bin/python tools/measure_cycles_sheen.py [--spp 64]
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.append(os.path.join(ROOT, "scenes"))

N = 32                 # table nodes per axis, as Cycles' table
PX_PER_UNIT = 60
GRADIENT = 0.9


def base_scene(spp, width, height, ortho_scale):
    """Cycles, an orthographic camera looking down -z and the gradient world."""
    import bpy
    from unbiased_cycles import make_cycles_unbiased

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    make_cycles_unbiased(scene, spp)
    scene.cycles.max_bounces = 1
    scene.cycles.filter_width = 0.01     # one point per pixel, at its centre
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = 'OPEN_EXR'
    scene.render.image_settings.color_depth = '32'

    cam_data = bpy.data.cameras.new("cam")
    cam_data.type = 'ORTHO'
    cam_data.ortho_scale = ortho_scale
    cam_data.clip_end = 1000.0
    cam = bpy.data.objects.new("cam", cam_data)
    cam.location = (0, 0, 100)
    scene.collection.objects.link(cam)
    scene.camera = cam

    world = bpy.data.worlds.new("w")
    world.use_nodes = True
    world.cycles.sampling_method = 'NONE'
    nt = world.node_tree
    bg = nt.nodes["Background"]
    coord = nt.nodes.new('ShaderNodeTexCoord')
    sep = nt.nodes.new('ShaderNodeSeparateXYZ')
    nt.links.new(coord.outputs['Generated'], sep.inputs[0])
    comb = nt.nodes.new('ShaderNodeCombineXYZ')
    comb.inputs[0].default_value = 1.0
    for axis, out in (('Z', 1), ('X', 2)):
        m = nt.nodes.new('ShaderNodeMath')
        m.operation = 'MULTIPLY_ADD'
        nt.links.new(sep.outputs[axis], m.inputs[0])
        m.inputs[1].default_value = GRADIENT
        m.inputs[2].default_value = 1.0
        nt.links.new(m.outputs[0], comb.inputs[out])
    nt.links.new(comb.outputs[0], bg.inputs['Color'])
    bg.inputs['Strength'].default_value = 1.0
    scene.world = world
    return scene


def sheen_material(j):
    """A Sheen BSDF (microfiber, white) of roughness node j."""
    import bpy
    mat = bpy.data.materials.new(f"sheen{j}")
    mat.use_nodes = True
    mt = mat.node_tree
    for node in list(mt.nodes):
        mt.nodes.remove(node)
    out = mt.nodes.new('ShaderNodeOutputMaterial')
    sheen = mt.nodes.new('ShaderNodeBsdfSheen')
    sheen.distribution = 'MICROFIBER'
    sheen.inputs['Color'].default_value = (1, 1, 1, 1)
    sheen.inputs['Roughness'].default_value = j / (N - 1)
    mt.links.new(sheen.outputs[0], out.inputs['Surface'])
    return mat


TILE = 0.4        # a plane tile's projected size, units
TILE_STEP = 0.5


def build_planes(spp, cos):
    """One tile per roughness node, all in one plane (so that none sees another) whose normal
    makes the angle acos(cos) with the view."""
    import bpy
    scene = base_scene(spp, int(TILE * PX_PER_UNIT), int(N * TILE_STEP * PX_PER_UNIT),
                       N * TILE_STEP)
    sin = math.sqrt(1 - cos * cos)
    for j in range(N):
        y = ((N - 1) / 2 - j) * TILE_STEP
        half_u, half_y = TILE / cos / 2, TILE / 2
        # u = (cos, 0, -sin) lies in the plane of normal (sin, 0, cos).
        verts = [(-half_u * cos, y - half_y, half_u * sin), (half_u * cos, y - half_y, -half_u * sin),
                 (half_u * cos, y + half_y, -half_u * sin), (-half_u * cos, y + half_y, half_u * sin)]
        mesh = bpy.data.meshes.new(f"tile{j}")
        mesh.from_pydata(verts, [], [(0, 1, 2, 3)])
        mesh.materials.append(sheen_material(j))
        obj = bpy.data.objects.new(f"tile{j}", mesh)
        scene.collection.objects.link(obj)
    return scene


def fit_planes(combined, cos):
    """(a, b, albedo) per roughness node at the planes' cos."""
    sin = math.sqrt(1 - cos * cos)
    height = combined.shape[0]
    rows_per_tile = height / N
    out = np.zeros((N, 3))
    for j in range(N):
        centre = (j + 0.5) * rows_per_tile
        half = TILE / TILE_STEP * rows_per_tile / 2 - 1
        tile = combined[int(centre - half) + 1:int(centre + half), 1:-1].reshape(-1, 3)
        tile = tile.astype(np.float64)
        albedo = tile[:, 0].mean()
        if albedo <= 1e-3:
            out[j] = (1.0, 0.0, max(albedo, 0.0))
            continue
        mz_world = (tile[:, 1].mean() / albedo - 1) / GRADIENT
        mx_world = (tile[:, 2].mean() / albedo - 1) / GRADIENT
        # n = (sin, 0, cos), T = (-cos, 0, sin): m.z = mx sin + mz cos, m.x = -mx cos + mz sin
        mx = mz_world * sin - mx_world * cos
        mz = mz_world * cos + mx_world * sin
        out[j] = (*invert_mean(mx, mz), albedo)
    return out


def render(scene):
    import bpy
    sys.path.insert(0, ROOT)
    from addon.export.images import openimageio
    oiio = openimageio()
    with tempfile.TemporaryDirectory() as directory:
        scene.render.filepath = os.path.join(directory, "sheen.exr")
        bpy.ops.render.render(write_still=True)
        image = oiio.ImageInput.open(scene.render.filepath)
        names = list(image.spec().channelnames)
        pixels = image.read_image(format='float')
        image.close()

    return pixels[..., [names.index(c) for c in "RGB"]]


def ltc_mean(a, b, n=64):
    """Mean direction (x, z) of the LTC Cycles samples: a cosine-distributed d mapped to
    normalize(d.x - d.z b, d.y, d.z a); x along the view's tangent."""
    u = (np.arange(n) + 0.5) / n
    r, phi = np.sqrt(u)[:, None], 2 * np.pi * u[None, :]
    x, y = r * np.cos(phi), r * np.sin(phi)
    z = np.sqrt(np.maximum(1 - x * x - y * y, 0))
    w = np.stack([x - z * b, y, z * a])
    w /= np.linalg.norm(w, axis=0)
    return w[0].mean(), w[2].mean()


def invert_mean(mx, mz, guess=(0.5, 0.0)):
    """(a, b) whose LTC has the mean direction (mx, mz): Newton steps, damped."""
    a, b = guess
    for _ in range(60):
        fx, fz = ltc_mean(a, b)
        rx, rz = fx - mx, fz - mz
        if abs(rx) + abs(rz) < 1e-7:
            break
        h = 1e-4
        ax_, az_ = ltc_mean(a + h, b)
        bx_, bz_ = ltc_mean(a, b + h)
        jac = np.array([[(ax_ - fx) / h, (bx_ - fx) / h], [(az_ - fz) / h, (bz_ - fz) / h]])
        try:
            step = np.linalg.solve(jac, [rx, rz])
        except np.linalg.LinAlgError:
            break
        scale = 1.0
        while scale > 1e-3 and a - scale * step[0] <= 1e-4:
            scale *= 0.5
        a, b = a - scale * step[0], b - scale * step[1]
    return a, b


def node_cos(i):
    """The cos each render measures for table node i: node 0 is a ray at grazing, so it comes
    from the value halfway to node 1 (Cycles interpolates linearly); node 31 (normal
    incidence, where the view gives no tangent) from just below it."""
    if i == 0:
        return 0.5 / (N - 1)
    return min(i / (N - 1), 0.9999)


def fit(planes):
    """The table, [a, b, albedo][roughness][cos], from one plane render per cos node."""
    table = np.zeros((3, N, N))
    for i in reversed(range(N)):
        table[:, :, i] = fit_planes(planes[i], node_cos(i)).T
    table[:, :, 0] = 2 * table[:, :, 0] - table[:, :, 1]
    table[2, :, 0] = np.maximum(table[2, :, 0], 0.0)
    for j in range(0, N, 4):
        print(f"roughness {j / (N - 1):.3f}: albedo {table[2, j, [0, 1, 8, 16, 31]].round(4)}, "
              f"a {table[0, j, [0, 1, 16, 31]].round(3)}, b {table[1, j, [0, 1, 16, 31]].round(3)}")
    return table


def write_table(table, path, spp):
    lines = [
        "// Cycles' microfiber sheen, measured by tools/measure_cycles_sheen.py "
        f"({spp} spp): the LTC",
        "// coefficients a, b and the directional albedo, [roughness j / 31][cos i / 31].",
        "// Generated; do not edit.",
    ]
    for name, values in zip(("kSheenA", "kSheenB", "kSheenAlbedo"), table):
        lines.append(f"inline constexpr float {name}[32][32] = {{")
        for row in values:
            lines.append("    {" + ", ".join(f"{float(v):.6e}f" for v in row) + "},")
        lines.append("};")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--spp", type=int, default=256)
    parser.add_argument("--out", default=os.path.join(ROOT, "native", "src", "lobes",
                                                       "sheen_table.inc"))
    parser.add_argument("--cache", help="an .npz to keep the render in (refits reuse it)")
    args = parser.parse_args()
    if args.cache and os.path.exists(args.cache):
        planes = list(np.load(args.cache)["planes"])
    else:
        planes = [render(build_planes(args.spp, node_cos(i))) for i in range(N)]
        if args.cache:
            np.savez(args.cache, planes=np.stack(planes))
    table = fit(planes)
    write_table(table, args.out, args.spp)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
