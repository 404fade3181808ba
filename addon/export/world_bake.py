"""A world with a Sky Texture, baked from Cycles: Tempera renders exactly what Cycles' own
sky evaluation gives, for every model bpy offers (single and multiple scattering, Preetham,
Hosek/Wilkie) and everything the world's node tree does to it.

Why baked and not computed: Cycles precomputes the scattering models into a lookup table
on the host (spectral integration through the atmosphere) that no Python API exposes, and
a re-implementation would only approximate it. A world seen by camera rays is a function
of direction alone, and deterministic, so a Cycles render of the world through an
equirectangular camera with the smallest pixel filter (Cycles' 0.01 px) and one sample
gives its radiance exactly at each pixel centre. The bake runs in a child process
(world_bake_job.py), so that it works inside a running render too, and is cached by the
world's settings.

The sun disc (single and multiple scattering) is far too small for the map: a default
disc is 0.55 degrees across, 3 texels. It is baked out of the map (the child renders with
the disc off) and rendered analytically as Cycles draws it (native/src/sun_disc.h), with
its bottom and top colours fitted to a narrow Cycles render of the disc alone (the disc on
minus the disc off). The fit's residual is checked: a tree that changes the disc's colour
non-linearly is warned about.
"""
from __future__ import annotations

import atexit
import hashlib
import math
import os
import subprocess
import sys
import tempfile

import bpy
import numpy as np

from tempera import World, _core

BAKE_WIDTH = 2048        # the map's width (height half of it): 0.18 degrees a texel
_JOB = os.path.join(os.path.dirname(os.path.abspath(__file__)), "world_bake_job.py")
_SCATTERING = ('SINGLE_SCATTERING', 'MULTIPLE_SCATTERING')
_cache: dict = {}        # settings signature -> (texture, SunDisc or None, warnings)
_CACHE_SIZE = 4
atexit.register(_cache.clear)   # before the core's module goes: no textures outlive it


def find_sky(tree, socket):
    """The first Sky Texture upstream of socket, or None."""
    from . import nodes
    seen, stack = set(), [socket]
    while stack:
        source = nodes.source_of(stack.pop())
        if source is None or source[0].name in seen:
            continue
        node = source[0]
        seen.add(node.name)
        if node.type == 'TEX_SKY':
            return node
        stack.extend(s for s in node.inputs if s.enabled)
    return None


def sun_texture_direction(sky) -> np.ndarray:
    """The disc's centre in the Sky Texture's vector space: rotation 0 is +Y, and it turns
    towards +X (measured on Cycles renders of the disc: the kernel's formula read alone
    suggests -X)."""
    e, r = sky.sun_elevation, sky.sun_rotation
    return np.array([math.cos(e) * math.sin(r), math.cos(e) * math.cos(r), math.sin(e)])


def _signature(world, width) -> str:
    """What the bake depends on: every node's settings and input values, and the links."""
    parts = [world.name, str(width)]
    for node in world.node_tree.nodes:
        parts.append(f"{node.name}:{node.bl_idname}:{node.mute}")
        for prop in node.bl_rna.properties:
            if prop.type in ('BOOLEAN', 'INT', 'FLOAT', 'ENUM', 'STRING') and not prop.identifier.startswith('bl_'):
                value = getattr(node, prop.identifier)
                parts.append(f"{prop.identifier}={tuple(value) if hasattr(value, '__len__') and not isinstance(value, str) else value}")
            elif prop.type == 'POINTER' and prop.identifier in ('object', 'image'):
                target = getattr(node, prop.identifier)
                parts.append(f"{prop.identifier}={target.name if target else None}")
                if prop.identifier == 'object' and target is not None:
                    parts.append(str(tuple(tuple(row) for row in target.matrix_world)))
        for socket in node.inputs:
            if hasattr(socket, "default_value"):
                value = socket.default_value
                parts.append(f"{socket.identifier}={tuple(value) if hasattr(value, '__len__') else value}")
    for link in world.node_tree.links:
        parts.append(f"{link.from_node.name}.{link.from_socket.identifier}>{link.to_node.name}.{link.to_socket.identifier}:{link.is_muted}")
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def _child_command(args) -> list:
    binary = bpy.app.binary_path
    if binary and "python" not in os.path.basename(binary).lower():
        return [binary, "-b", "--factory-startup", "--python-exit-code", "1", "--python", _JOB, "--", *args]
    return [sys.executable, _JOB, "--", *args]     # the bpy module: Python runs the job


def _run_bake(world, sky, sun_world, half_angle, width, directory):
    blend = os.path.join(directory, "world.blend")
    # Absolute paths, so that images the tree reads are found from the temporary file.
    bpy.data.libraries.write(blend, {world.original}, path_remap='ABSOLUTE', fake_user=True)
    args = [blend, world.original.name, sky.name, directory, str(width)]
    if sun_world is not None:
        args += [repr(float(c)) for c in sun_world] + [repr(float(half_angle))]
    result = subprocess.run(_child_command(args), capture_output=True, text=True)
    if result.returncode != 0 or not os.path.exists(os.path.join(directory, "map.npy")):
        tail = (result.stderr or result.stdout).strip().splitlines()[-3:]
        raise RuntimeError("the Cycles bake of the world failed: " + " / ".join(tail))


def fit_disc(dirs, disc_only, to_texture, sun_tex, half_angle, above_horizon_only):
    """Bottom and top colours of Cycles' disc model, least squares over the pixels well inside
    the disc, and the relative RMS residual of the fit."""
    co = dirs @ to_texture[:, :3].T + to_texture[:, 3]
    co /= np.linalg.norm(co, axis=1, keepdims=True)
    angle = 2 * np.arctan2(np.linalg.norm(co - sun_tex, axis=1), np.linalg.norm(co + sun_tex, axis=1))
    inside = angle < 0.95 * half_angle
    if above_horizon_only:
        inside &= co[:, 2] >= 0
    if inside.sum() < 8:
        return None, None, 0.0
    elevation = np.arcsin(np.clip(co[inside, 2], -1, 1))
    y = (elevation - math.asin(sun_tex[2])) / (2 * half_angle) + 0.5
    r = angle[inside] / half_angle
    limb = 1 - 0.6 * (1 - np.sqrt(np.maximum(0.0, 1 - r * r)))
    design = np.stack([(1 - y) * limb, y * limb], axis=1)
    values = disc_only[inside, :3].astype(np.float64)
    coef, *_ = np.linalg.lstsq(design, values, rcond=None)
    residual = values - design @ coef
    scale = max(float(np.sqrt((values ** 2).mean())), 1e-30)
    return coef[0], coef[1], float(np.sqrt((residual ** 2).mean())) / scale


def _bake(world, sky, owner, log, width):
    from .world import texture_vector
    to_texture = texture_vector(sky, owner, log)
    disc = None
    sun_world = None
    half_angle = 0.5 * float(sky.sun_size)
    has_disc = (sky.sky_type in _SCATTERING and sky.sun_disc and half_angle > 0
                and sky.sun_intensity > 0)
    sun_tex = sun_texture_direction(sky)
    if has_disc:
        linear = to_texture[:, :3]
        try:
            sun_world = np.linalg.solve(linear, sun_tex)
        except np.linalg.LinAlgError:
            log.add(f"{owner}: the Sky Texture's vector mapping is singular; the sun disc is "
                    f"not rendered")
            has_disc = False
        else:
            sun_world /= np.linalg.norm(sun_world)
    with tempfile.TemporaryDirectory(prefix="tempera-sky-") as directory:
        _run_bake(world, sky, sun_world if has_disc else None, half_angle, width, directory)
        pixels = np.load(os.path.join(directory, "map.npy"))
        if has_disc:
            dirs = np.load(os.path.join(directory, "disc_dirs.npy"))
            disc_only = np.load(os.path.join(directory, "disc_on.npy")) - np.load(
                os.path.join(directory, "disc_off.npy"))
            single = sky.sky_type == 'SINGLE_SCATTERING'
            bottom, top, residual = fit_disc(dirs, disc_only, to_texture, sun_tex, half_angle, single)
            if bottom is None or not (np.max(bottom) > 0 or np.max(top) > 0):
                log.add(f"{owner}: Cycles' render shows no sun disc where Sky Texture "
                        f"'{sky.name}' puts it; the disc is not rendered")
            else:
                if residual > 1e-2:
                    log.add(f"{owner}: the sun disc's colour does not follow Cycles' disc model "
                            f"through the world's nodes (fit residual {residual:.1%}); rendered "
                            f"with the fitted colours")
                disc = _core.SunDisc()
                disc.half_angle, disc.elevation = half_angle, float(sky.sun_elevation)
                disc.direction, disc.world_direction = sun_tex, sun_world
                disc.bottom, disc.top = bottom, top
                disc.above_horizon_only = single
                disc.to_texture = to_texture.reshape(12)
    pixels = np.nan_to_num(pixels, nan=0.0, posinf=0.0, neginf=0.0)
    pixels[..., 3] = 1.0
    return _core.ImageTexture(np.ascontiguousarray(pixels, np.float32)), disc


def sky_world(world, sky, owner, log, width=None) -> World:
    """The world, baked from Cycles (its whole node tree, the disc apart), width x width/2
    (default BAKE_WIDTH)."""
    width = BAKE_WIDTH if width is None else width
    from .world import is_identity_mapping
    for node in world.node_tree.nodes:
        if node.type == 'LIGHT_PATH':
            log.add(f"{owner}: node '{node.name}' (Light Path) in a baked Sky world: the world "
                    f"is rendered as camera rays see it, for every ray")
    if not is_identity_mapping(sky.texture_mapping):
        log.add(f"{owner}: Sky Texture '{sky.name}': the node's own texture mapping moves the "
                f"sky but not its sun disc here; use a Mapping node")
    key = _signature(world, width)
    if key not in _cache:
        local = _Log()
        try:
            texture, disc = _bake(world, sky, owner, local, width)
        except RuntimeError as error:
            log.add(f"{owner}: {error}; the sky is rendered black")
            return World(color=(0.0, 0.0, 0.0), name=world.name)
        _cache[key] = (texture, disc, local.messages)
        while len(_cache) > _CACHE_SIZE:
            _cache.pop(next(iter(_cache)))
    texture, disc, messages = _cache[key]
    for message in messages:
        log.add(message)
    return World(texture=texture, strength=(1.0, 1.0, 1.0), projection='EQUIRECTANGULAR',
                 interpolation='Linear', to_texture=np.eye(3, 4), sun=disc, name=world.name)


class _Log:
    """Collects the bake's own warnings, so that a cached bake repeats them."""
    def __init__(self):
        self.messages = []

    def add(self, message):
        self.messages.append(message)
