"""The scene world → tempera.World: a constant background (Background colour × strength), or
an Environment Texture (equirectangular or mirror ball) into the Background's Color, its
vector from Generated or Object coordinates through an optional Mapping node, and the
world's ray visibility. Other colour sources are reported and their socket's value used."""
import math

import numpy as np

from tempera import World

from . import nodes
from .images import image_texture
from .shaders import BLACK, ShaderEvaluator
from .world_bake import find_sky, sky_world


def euler_xyz(rx, ry, rz) -> np.ndarray:
    """Blender's XYZ Euler rotation matrix (X applied first)."""
    cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    rot_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    rot_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rot_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rot_z @ rot_y @ rot_x


def mapping_affine(node, owner, log) -> np.ndarray:
    """(3, 4) affine of a Mapping node (Cycles' svm_mapping), from its unlinked inputs."""
    for name in ('Location', 'Rotation', 'Scale'):
        source = nodes.source_of(node.inputs[name])
        if source is not None and node.inputs[name].enabled:
            log.add(f"{owner}: input '{name}' of node '{node.name}' is linked to "
                    f"'{source[0].name}' ({source[0].bl_label}), which is not supported; "
                    f"used the socket's default value")
    loc = np.array(nodes.value(node.inputs['Location']), np.float64)
    rot = euler_xyz(*nodes.value(node.inputs['Rotation']))
    scale = np.array(nodes.value(node.inputs['Scale']), np.float64)
    kind = node.vector_type
    m = np.zeros((3, 4))
    if kind == 'POINT':
        m[:, :3], m[:, 3] = rot * scale, loc
    elif kind == 'TEXTURE':
        # (R^T (v - loc)) / scale; a zero scale gives a zero component, as Cycles' safe_divide.
        inv_scale = np.divide(1.0, scale, out=np.zeros(3), where=scale != 0)
        m[:, :3] = inv_scale[:, None] * rot.T
        m[:, 3] = -m[:, :3] @ loc
    elif kind == 'VECTOR':
        m[:, :3] = rot * scale
    else:  # NORMAL: R (v / scale), normalised, which the lookup does anyway
        m[:, :3] = rot * np.divide(1.0, scale, out=np.zeros(3), where=scale != 0)
    return m


def texture_vector(env_node, owner, log) -> np.ndarray:
    """(3, 4) affine from the world direction to the Environment Texture's vector."""
    affine = np.eye(3, 4)
    # By identifier: bpy 5.0's Sky Texture does not find its own 'Vector' input by name.
    socket = next((s for s in env_node.inputs if s.identifier == 'Vector'), None)
    if socket is None or not socket.enabled:
        return affine
    source = nodes.source_of(socket)
    if source is not None and source[0].type == 'MAPPING':
        affine = mapping_affine(source[0], owner, log)
        source = nodes.source_of(source[0].inputs['Vector'])
    if source is None:
        return affine  # Generated: the direction itself
    node, out = source
    if node.type == 'TEX_COORD' and out.name in ('Generated', 'Object'):
        if out.name == 'Object' and node.object is not None:
            # Cycles transforms the direction as a point into the object's space.
            to_object = np.linalg.inv(np.array(node.object.matrix_world, np.float64))
            affine = affine @ np.vstack([to_object[:3], [0, 0, 0, 1]])
        return affine
    log.add(f"{owner}: the environment texture's vector comes from '{node.name}' "
            f"({node.bl_label}), which is not supported; used the view direction")
    return affine


def environment_world(world, env_node, strength, owner, log) -> World:
    if env_node.image is None:
        log.add(f"{owner}: environment texture '{env_node.name}' has no image; rendered black")
        return World(name=world.name)
    if not is_identity_mapping(env_node.texture_mapping):
        log.add(f"{owner}: environment texture '{env_node.name}': the node's own texture mapping "
                f"is not supported; use a Mapping node (ignored)")
    return World(texture=image_texture(env_node.image, owner, log), strength=(strength,) * 3,
                 projection='MIRRORBALL' if env_node.projection == 'MIRROR_BALL' else 'EQUIRECTANGULAR',
                 interpolation=env_node.interpolation,
                 to_texture=texture_vector(env_node, owner, log), name=world.name)


def is_identity_mapping(mapping) -> bool:
    return (tuple(mapping.translation) == (0, 0, 0) and tuple(mapping.rotation) == (0, 0, 0)
            and tuple(mapping.scale) == (1, 1, 1))


def export_world(world, log) -> World:
    if world is None:
        return World(color=BLACK)
    owner = f"world '{world.name}'"
    output = nodes.active_output(world.node_tree)
    if output is None:
        # Without nodes Blender shows the world's flat colour.
        result = World(color=tuple(float(c) for c in world.color[:3]), name=world.name)
    else:
        result = None
        source = nodes.source_of(output.inputs['Surface'])
        sky = find_sky(world.node_tree, output.inputs['Surface'])
        if sky is not None:
            result = sky_world(world, sky, owner, log)
        elif source is not None and source[0].type == 'BACKGROUND':
            background = source[0]
            colour = nodes.source_of(background.inputs['Color'])
            if colour is not None and colour[0].type == 'TEX_ENVIRONMENT':
                if nodes.source_of(background.inputs['Strength']) is not None:
                    nodes.warn_linked_inputs(background, owner, log)
                strength = nodes.value(background.inputs['Strength'])
                result = environment_world(world, colour[0], strength, owner, log)
        if result is None:
            lobes, emission = ShaderEvaluator(owner, log, emitter=True).evaluate(output.inputs['Surface'])
            if lobes:
                log.add(f"{owner}: BSDF nodes have no effect in a world; ignored")
            result = World(color=tuple(float(c) for c in emission), name=world.name)
        if nodes.source_of(output.inputs['Volume']) is not None:
            log.add(f"{owner}: volume shaders are not supported; ignored")
    # Each ray type as Cycles labels it (environment.h, Bsdf::ray_flags); Volume Scatter
    # needs no flag: Tempera traces no volume rays.
    visibility = world.cycles_visibility
    result.visible_camera = visibility.camera
    result.visible_diffuse = visibility.diffuse
    result.visible_glossy = visibility.glossy
    result.visible_transmission = visibility.transmission
    if not visibility.shadow:
        log.add(f"{owner}: ray visibility 'Shadow' off is not supported; ignored")
    return result
