"""Build Tempera's test scenes as .blend files, reproducibly, with bpy.

Usage: .venv/bin/python scenes/build_scenes.py [name ...]

Every scene starts from Blender's empty factory settings and is created here
in code, so a rebuild gives the same file. Each scene exercises one feature
group and no more than it needs. Built files land next to this script as
<name>.blend.
"""

import math
import os
import sys

import bpy  # first: with the pip module, bmesh and mathutils appear only after bpy
import bmesh
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

from unbiased_cycles import make_cycles_unbiased  # beside this script

SCENES_DIR = os.path.dirname(os.path.abspath(__file__))

RESOLUTION = 128
PREVIEW_SAMPLES = 64   # what the .blend renders with when opened by hand
BOUNCES = 8

# Classic Cornell box reflectances (linear RGB).
WHITE = (0.73, 0.73, 0.73)
RED = (0.63, 0.065, 0.05)
GREEN = (0.14, 0.45, 0.091)


# ----------------------------------------------------------------------------
# Scene-wide settings


def new_empty_scene():
    """Blender's empty factory state: one scene, no objects, no world."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene


def configure_cycles(scene, reference_spp):
    """Fixed, unbiased Cycles settings, so references and Tempera compare fairly."""
    make_cycles_unbiased(scene, PREVIEW_SAMPLES)
    scene.render.resolution_x = RESOLUTION
    scene.render.resolution_y = RESOLUTION
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = 'Standard'

    cycles = scene.cycles
    cycles.light_sampling_threshold = 0.0
    cycles.caustics_reflective = True
    cycles.caustics_refractive = True
    # The per-type limits equal the total, so only max_bounces ever ends a path.
    cycles.max_bounces = BOUNCES
    cycles.diffuse_bounces = BOUNCES
    cycles.glossy_bounces = BOUNCES
    cycles.transmission_bounces = BOUNCES
    cycles.transparent_max_bounces = BOUNCES
    # Spelled out although they are the defaults: parity depends on them.
    cycles.pixel_filter_type = 'BLACKMAN_HARRIS'
    cycles.filter_width = 1.5

    # render_references.py reads this to decide how many samples to take.
    scene["tempera_reference_spp"] = reference_spp


def set_world(scene, color, strength):
    """A constant background: the only light that reaches open parts of a scene."""
    world = bpy.data.worlds.new("World")
    nodes = world.node_tree.nodes
    nodes.clear()
    background = nodes.new('ShaderNodeBackground')
    background.inputs["Color"].default_value = (*color, 1.0)
    background.inputs["Strength"].default_value = strength
    output = nodes.new('ShaderNodeOutputWorld')
    world.node_tree.links.new(background.outputs["Background"], output.inputs["Surface"])
    scene.world = world


def add_camera(scene, location, look_at, fov_degrees):
    camera_data = bpy.data.cameras.new("Camera")
    camera_data.angle = math.radians(fov_degrees)
    camera = bpy.data.objects.new("Camera", camera_data)
    camera.location = location
    aim(camera, look_at)
    scene.collection.objects.link(camera)
    scene.camera = camera
    return camera


def aim(obj, target):
    """Point the object's -Z axis (the way cameras and lamps face) at target."""
    direction = Vector(target) - Vector(obj.location)
    obj.rotation_euler = direction.to_track_quat('-Z', 'Y').to_euler()


# ----------------------------------------------------------------------------
# Materials: one small node tree each, BSDF straight into the output.


def shader_material(name, shader_type, inputs, **properties):
    material = bpy.data.materials.new(name)
    nodes = material.node_tree.nodes
    nodes.clear()
    shader = nodes.new(shader_type)
    for key, value in properties.items():
        setattr(shader, key, value)
    for key, value in inputs.items():
        shader.inputs[key].default_value = value
    output = nodes.new('ShaderNodeOutputMaterial')
    material.node_tree.links.new(shader.outputs[0], output.inputs["Surface"])
    return material


def diffuse_material(name, color):
    return shader_material(name, 'ShaderNodeBsdfDiffuse',
                           {"Color": (*color, 1.0), "Roughness": 0.0})


def emission_material(name, color, strength):
    # Emission strength on a mesh is radiance: L = strength * color.
    return shader_material(name, 'ShaderNodeEmission',
                           {"Color": (*color, 1.0), "Strength": strength})


def glossy_material(name, color, roughness):
    return shader_material(name, 'ShaderNodeBsdfGlossy',
                           {"Color": (*color, 1.0), "Roughness": roughness},
                           distribution='GGX')


def metal_material(name, color, roughness):
    return shader_material(name, 'ShaderNodeBsdfPrincipled',
                           {"Base Color": (*color, 1.0), "Metallic": 1.0,
                            "Roughness": roughness},
                           distribution='GGX')


def glass_material(name, ior):
    return shader_material(name, 'ShaderNodeBsdfGlass',
                           {"Color": (1.0, 1.0, 1.0, 1.0), "Roughness": 0.0, "IOR": ior},
                           distribution='GGX')


# ----------------------------------------------------------------------------
# Geometry


def mesh_object(scene, name, bm, material, location=(0, 0, 0), rotation_z=0.0,
                smooth=False, collection=None):
    """Turn a bmesh into a linked object carrying one material."""
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    if smooth:
        mesh.shade_smooth()
    mesh.materials.append(material)
    obj = bpy.data.objects.new(name, mesh)
    obj.location = location
    obj.rotation_euler = (0.0, 0.0, math.radians(rotation_z))
    (collection or scene.collection).objects.link(obj)
    return obj


def quad_bmesh(corners):
    """One quad; corners counter-clockwise as seen from the side its normal faces."""
    bm = bmesh.new()
    bm.faces.new([bm.verts.new(c) for c in corners])
    return bm


def box_bmesh(size_x, size_y, size_z):
    """A closed box standing on z = 0, centred on the origin in x and y."""
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    bmesh.ops.scale(bm, vec=(size_x, size_y, size_z), verts=bm.verts)
    bmesh.ops.translate(bm, vec=(0.0, 0.0, size_z / 2), verts=bm.verts)
    return bm


def sphere_bmesh(radius, segments=48, rings=24):
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=segments, v_segments=rings, radius=radius)
    return bm


def add_plane(scene, name, size, material, location=(0, 0, 0)):
    """A square floor facing +Z."""
    h = size / 2
    corners = [(-h, -h, 0), (h, -h, 0), (h, h, 0), (-h, h, 0)]
    return mesh_object(scene, name, quad_bmesh(corners), material, location)


# ----------------------------------------------------------------------------
# The Cornell room: x in [-1, 1], y in [-1, 1] (open at y = -1), z in [0, 2].

ROOM_CEILING = 2.0
CORNELL_CAMERA = dict(location=(0.0, -3.9, 1.0), look_at=(0.0, 0.0, 1.0), fov_degrees=37.5)


def add_cornell_room(scene, left=RED, right=GREEN, floor=None):
    """Five walls, normals facing in; the front (y = -1) is open to the camera.
    The floor is white diffuse unless another material is given."""
    white = diffuse_material("White", WHITE)
    walls = {
        "Floor": ([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], floor or white),
        "Ceiling": ([(-1, -1, 2), (-1, 1, 2), (1, 1, 2), (1, -1, 2)], white),
        "BackWall": ([(-1, 1, 0), (1, 1, 0), (1, 1, 2), (-1, 1, 2)], white),
        "LeftWall": ([(-1, -1, 0), (-1, 1, 0), (-1, 1, 2), (-1, -1, 2)],
                     diffuse_material("Left", left)),
        "RightWall": ([(1, -1, 0), (1, -1, 2), (1, 1, 2), (1, 1, 0)],
                      diffuse_material("Right", right)),
    }
    for name, (corners, material) in walls.items():
        mesh_object(scene, name, quad_bmesh(corners), material)
    return white


def add_cornell_boxes(scene, material):
    mesh_object(scene, "ShortBox", box_bmesh(0.6, 0.6, 0.6), material,
                location=(0.35, -0.3, 0.0), rotation_z=-17.0)
    mesh_object(scene, "TallBox", box_bmesh(0.6, 0.6, 1.2), material,
                location=(-0.35, 0.3, 0.0), rotation_z=17.0)


def add_lamp(scene, name, light_type, energy, location, look_at=None,
             color=(1.0, 1.0, 1.0), **properties):
    light = bpy.data.lights.new(name, light_type)
    light.energy = energy
    light.color = color
    for key, value in properties.items():
        setattr(light, key, value)
    lamp = bpy.data.objects.new(name, light)
    lamp.location = location
    if look_at is not None:
        aim(lamp, look_at)
    scene.collection.objects.link(lamp)
    return lamp


def add_ceiling_area_lamp(scene, energy, size=0.5):
    # A new lamp already faces -Z, i.e. straight down.
    return add_lamp(scene, "AreaLamp", 'AREA', energy,
                    location=(0.0, 0.0, ROOM_CEILING - 0.02), shape='SQUARE', size=size)


def add_ceiling_emitter(scene, strength, size=0.5):
    """An emissive quad just below the ceiling, facing down (it emits from both faces)."""
    h = size / 2
    z = ROOM_CEILING - 0.02
    corners = [(-h, -h, z), (-h, h, z), (h, h, z), (h, -h, z)]
    material = emission_material("Emitter", (1.0, 1.0, 1.0), strength)
    return mesh_object(scene, "Emitter", quad_bmesh(corners), material)


def assert_out_of_view(scene, obj):
    """A lamp the camera sees directly would dominate the image: keep it out of frame."""
    x, y, depth = world_to_camera_view(scene, scene.camera, obj.matrix_world.translation)
    inside = depth > 0 and 0.0 <= x <= 1.0 and 0.0 <= y <= 1.0
    if inside:
        raise RuntimeError(f"{obj.name} is inside the camera's view ({x:.2f}, {y:.2f})")


# ----------------------------------------------------------------------------
# The scenes


def build_cornell_area(scene):
    """The default scene: Cornell box, diffuse only, lit by a ceiling area lamp."""
    configure_cycles(scene, reference_spp=2048)
    set_world(scene, (0.0, 0.0, 0.0), 0.0)
    add_camera(scene, **CORNELL_CAMERA)
    add_cornell_boxes(scene, add_cornell_room(scene))
    add_ceiling_area_lamp(scene, energy=25.0)


def build_cornell_emissive(scene):
    """The same box, lit by an emissive mesh instead of a lamp object."""
    configure_cycles(scene, reference_spp=2048)
    set_world(scene, (0.0, 0.0, 0.0), 0.0)
    add_camera(scene, **CORNELL_CAMERA)
    add_cornell_boxes(scene, add_cornell_room(scene))
    add_ceiling_emitter(scene, strength=15.0)


def build_glossy(scene):
    """GGX microfacet metals: a Glossy BSDF and a metallic Principled BSDF."""
    configure_cycles(scene, reference_spp=2048)
    set_world(scene, (0.05, 0.05, 0.05), 1.0)
    add_camera(scene, **CORNELL_CAMERA)
    add_cornell_room(scene)
    gold = glossy_material("GlossyGold", (0.9, 0.7, 0.3), roughness=0.3)
    copper = metal_material("PrincipledCopper", (0.95, 0.6, 0.5), roughness=0.25)
    mesh_object(scene, "GlossySphere", sphere_bmesh(0.4), gold,
                location=(-0.45, 0.1, 0.4), smooth=True)
    mesh_object(scene, "MetalSphere", sphere_bmesh(0.4), copper,
                location=(0.45, -0.2, 0.4), smooth=True)
    add_ceiling_area_lamp(scene, energy=25.0)


def build_glass(scene):
    """A smooth glass sphere: specular refraction and a caustic on the floor."""
    # Caustics reached only by unidirectional paths are noisy: twice the samples.
    configure_cycles(scene, reference_spp=4096)
    set_world(scene, (0.05, 0.05, 0.05), 1.0)
    add_camera(scene, **CORNELL_CAMERA)
    add_cornell_room(scene)
    mesh_object(scene, "GlassSphere", sphere_bmesh(0.45), glass_material("Glass", 1.5),
                location=(0.0, 0.0, 0.45), smooth=True)
    add_ceiling_area_lamp(scene, energy=25.0)


def build_lamps(scene):
    """Point (with radius), spot and sun lamps, each in its own colour, out of frame."""
    configure_cycles(scene, reference_spp=2048)
    set_world(scene, (0.05, 0.05, 0.05), 1.0)
    add_camera(scene, location=(0.0, -6.0, 3.0), look_at=(0.0, 0.0, 0.5), fov_degrees=40.0)
    grey = diffuse_material("Grey", (0.7, 0.7, 0.7))
    add_plane(scene, "Floor", 10.0, grey)
    mesh_object(scene, "Cube", box_bmesh(0.8, 0.8, 0.8), grey,
                location=(-1.2, 0.3, 0.0), rotation_z=25.0)
    mesh_object(scene, "Sphere", sphere_bmesh(0.5, 32, 16), grey,
                location=(1.2, 0.0, 0.5), smooth=True)
    mesh_object(scene, "Pillar", box_bmesh(0.4, 0.4, 1.6), grey, location=(0.0, 1.2, 0.0))
    lamps = [
        add_lamp(scene, "PointLamp", 'POINT', 60.0, location=(-2.8, -0.2, 1.0),
                 color=(1.0, 0.55, 0.25), shadow_soft_size=0.1),
        add_lamp(scene, "SpotLamp", 'SPOT', 800.0, location=(2.0, -0.5, 3.5),
                 look_at=(1.0, 0.5, 0.0), color=(0.3, 0.5, 1.0), shadow_soft_size=0.05,
                 spot_size=math.radians(40.0), spot_blend=0.3),
        # A sun's location does not matter, only its direction: from behind the
        # camera, high on the left, so shadows fall back and to the right.
        add_lamp(scene, "SunLamp", 'SUN', 0.5, location=(-2.0, -3.0, 4.0),
                 look_at=(0.0, 0.0, 0.0), angle=math.radians(1.0)),
    ]
    for lamp in lamps:
        assert_out_of_view(scene, lamp)


def build_instances(scene):
    """Everything the exporter must evaluate: instances, modifiers, smooth normals."""
    configure_cycles(scene, reference_spp=2048)
    set_world(scene, (0.05, 0.05, 0.05), 1.0)
    add_camera(scene, **CORNELL_CAMERA)
    white = add_cornell_room(scene)
    add_collection_instances(scene)
    add_subdivided_cube(scene, white)
    mesh_object(scene, "SmoothSphere", sphere_bmesh(0.3, 32, 16),
                diffuse_material("Blue", (0.2, 0.3, 0.7)),
                location=(0.45, 0.4, 0.3), smooth=True)
    add_points_instancer(scene)
    add_ceiling_area_lamp(scene, energy=25.0)


def add_collection_instances(scene):
    """One box in a collection that is not in the scene, shown only through Empties."""
    source = bpy.data.collections.new("InstancedBox")
    mesh_object(scene, "InstancedBoxMesh", box_bmesh(0.25, 0.25, 0.5),
                diffuse_material("Orange", (0.8, 0.4, 0.1)), collection=source)
    placements = [((-0.6, 0.5, 0.0), 10.0, 1.0), ((-0.6, -0.1, 0.0), 45.0, 0.7)]
    for i, (location, rotation_z, scale) in enumerate(placements):
        empty = bpy.data.objects.new(f"BoxInstance{i}", None)
        empty.instance_type = 'COLLECTION'
        empty.instance_collection = source
        empty.location = location
        empty.rotation_euler = (0.0, 0.0, math.radians(rotation_z))
        empty.scale = (scale, scale, scale)
        scene.collection.objects.link(empty)


def add_subdivided_cube(scene, material):
    """A cube rounded only by its Subdivision Surface modifier, so the export must
    use the evaluated mesh."""
    cube = mesh_object(scene, "SubdividedCube", box_bmesh(0.5, 0.5, 0.5), material,
                       location=(0.35, -0.4, 0.0), rotation_z=-20.0)
    modifier = cube.modifiers.new("Subdivision", 'SUBSURF')
    modifier.levels = 2
    modifier.render_levels = 2
    modifier.show_render = True


def add_points_instancer(scene):
    """Geometry nodes: small spheres instanced on the vertices of a 3 x 3 grid,
    upright so the camera sees all nine."""
    grid = bmesh.new()
    for i in range(3):
        for j in range(3):
            grid.verts.new((0.25 * (i - 1), 0.0, 0.25 * (j - 1)))
    obj = mesh_object(scene, "PointsInstancer", grid, diffuse_material("Pink", (0.8, 0.3, 0.5)),
                      location=(0.1, 0.2, 1.4))
    modifier = obj.modifiers.new("InstanceOnPoints", 'NODES')
    modifier.node_group = instance_on_points_tree(obj.data.materials[0])


def instance_on_points_tree(material):
    tree = bpy.data.node_groups.new("InstanceOnPoints", 'GeometryNodeTree')
    tree.interface.new_socket("Geometry", in_out='INPUT', socket_type='NodeSocketGeometry')
    tree.interface.new_socket("Geometry", in_out='OUTPUT', socket_type='NodeSocketGeometry')
    nodes, links = tree.nodes, tree.links
    group_in = nodes.new('NodeGroupInput')
    group_out = nodes.new('NodeGroupOutput')
    sphere = nodes.new('GeometryNodeMeshIcoSphere')
    sphere.inputs["Radius"].default_value = 0.08
    sphere.inputs["Subdivisions"].default_value = 2
    set_material = nodes.new('GeometryNodeSetMaterial')
    set_material.inputs["Material"].default_value = material
    instancer = nodes.new('GeometryNodeInstanceOnPoints')
    links.new(sphere.outputs["Mesh"], set_material.inputs["Geometry"])
    links.new(group_in.outputs["Geometry"], instancer.inputs["Points"])
    links.new(set_material.outputs["Geometry"], instancer.inputs["Instance"])
    links.new(instancer.outputs["Instances"], group_out.inputs["Geometry"])
    return tree


# ----------------------------------------------------------------------------
# The measurement scenes (issue 5). Each stresses one kind of light transport that
# unidirectional path tracing finds hard. Their references take many more samples
# than the others: see scenes/README.md for the noise they reach.


def build_caustic(scene):
    """The bright-spot case: a glass ball focuses a small lamp onto a diffuse floor.

    A spot lamp of radius 0.1 m hangs 1.8 m above the floor, pointing down. A smooth
    glass sphere (radius 0.3 m, IOR 1.5) floats below it, centred 0.7 m above the
    floor, 1.1 m from the lamp. Its paraxial image of the lamp lies 0.76 m behind
    its centre, just below the floor; a ball lens focuses its marginal rays much
    shorter, so the floor lies near the circle of least confusion. The lamp's image
    is a spot about 15 cm wide, about 30 times brighter than the directly lit floor,
    inside the sphere's shadow and surrounded by a dimmer halo. The 45-degree cone
    lights the sphere and a ring of floor around its shadow; about half of the
    floor's brightness in the image comes through the glass. Path tracing reaches
    the spot and the halo only through diffuse bounces that refract twice and then
    hit the small lamp. The world is black: nothing else lights the scene."""
    # Caustic paths found by unidirectional sampling are noisy: many more samples.
    configure_cycles(scene, reference_spp=32768)
    set_world(scene, (0.0, 0.0, 0.0), 0.0)
    add_camera(scene, location=(0.0, -2.4, 2.0), look_at=(0.0, 0.0, 0.3), fov_degrees=34.0)
    add_plane(scene, "Floor", 12.0, diffuse_material("White", WHITE))
    mesh_object(scene, "GlassBall", sphere_bmesh(0.3, 64, 32), glass_material("Glass", 1.5),
                location=(0.0, 0.0, 0.7), smooth=True)
    lamp = add_lamp(scene, "SmallSpot", 'SPOT', 60.0, location=(0.0, 0.0, 1.8),
                    shadow_soft_size=0.1, spot_size=math.radians(45.0), spot_blend=0.2)
    assert_out_of_view(scene, lamp)


def build_indirect_door(scene):
    """Veach's door: light reaches the camera's room only through a door left ajar.

    A closed box, x in [-1, 1], y in [-1, 2.4], z in [0, 2], is divided at y = 1 by
    a wall with a doorway (x in [-0.35, 0.35], z below 1.7). The camera's room is in
    front of the wall (red and green side walls), the lamp's room behind it (all
    white). The door is hinged at the doorway's right edge and opened 20 degrees
    into the lamp's room: its free edge stands 22 cm from the door frame, and the
    gap is only 3.5 cm wide seen straight from the camera's room. The 0.5 m area
    lamp (250 W) faces away from the door, towards the far wall, so no light passes
    the gap before it bounces: every surface the camera sees is lit indirectly, two
    or more bounces from the lamp (a render with max_bounces=0 is black). The camera
    stands in the front left corner, above the door's height, so that it cannot see
    over the door into the lamp's room. Next-event estimation from the camera's room
    is always blocked: a path must find the gap by BSDF sampling."""
    # Light through a gap is found only by BSDF sampling: many more samples.
    configure_cycles(scene, reference_spp=10240)
    set_world(scene, (0.0, 0.0, 0.0), 0.0)
    add_camera(scene, location=(-0.85, -0.85, 1.75), look_at=(0.1, 1.0, 0.7), fov_degrees=60.0)
    add_divided_room(scene)
    add_door_ajar(scene, diffuse_material("Door", (0.6, 0.45, 0.3)), opening_degrees=20.0)
    add_lamp(scene, "HiddenLamp", 'AREA', 250.0, location=(-0.4, 1.3, 1.0),
             look_at=(-0.4, 2.4, 1.0), shape='SQUARE', size=0.5)


def add_divided_room(scene):
    """The closed box of build_indirect_door, normals facing in. The dividing wall is a
    single sheet of three quads around the doorway, facing the camera's room; diffuse
    shading is the same on both of its sides."""
    white = diffuse_material("White", WHITE)
    y0, y1, y2 = -1.0, 1.0, 2.4      # front wall, dividing wall, far wall
    left, right, top = -0.35, 0.35, 1.7  # the doorway
    walls = {
        "Floor": ([(-1, y0, 0), (1, y0, 0), (1, y2, 0), (-1, y2, 0)], white),
        "Ceiling": ([(-1, y0, 2), (-1, y2, 2), (1, y2, 2), (1, y0, 2)], white),
        "FrontWall": ([(-1, y0, 0), (-1, y0, 2), (1, y0, 2), (1, y0, 0)], white),
        "FarWall": ([(-1, y2, 0), (1, y2, 0), (1, y2, 2), (-1, y2, 2)], white),
        "LeftWall": ([(-1, y0, 0), (-1, y1, 0), (-1, y1, 2), (-1, y0, 2)],
                     diffuse_material("Left", RED)),
        "RightWall": ([(1, y0, 0), (1, y0, 2), (1, y1, 2), (1, y1, 0)],
                      diffuse_material("Right", GREEN)),
        "LampRoomLeftWall": ([(-1, y1, 0), (-1, y2, 0), (-1, y2, 2), (-1, y1, 2)], white),
        "LampRoomRightWall": ([(1, y1, 0), (1, y1, 2), (1, y2, 2), (1, y2, 0)], white),
        "WallLeftOfDoor": ([(-1, y1, 0), (left, y1, 0), (left, y1, 2), (-1, y1, 2)], white),
        "WallRightOfDoor": ([(right, y1, 0), (1, y1, 0), (1, y1, 2), (right, y1, 2)], white),
        "WallAboveDoor": ([(left, y1, top), (right, y1, top), (right, y1, 2), (left, y1, 2)],
                          white),
    }
    for name, (corners, material) in walls.items():
        mesh_object(scene, name, quad_bmesh(corners), material)


def add_door_ajar(scene, material, opening_degrees):
    """A 0.7 x 0.04 x 1.7 m door that fills the doorway when closed, hinged at its
    right edge (x = 0.35, y = 1) and swung opening_degrees towards +y."""
    width, thickness, height = 0.7, 0.04, 1.7
    bm = box_bmesh(width, thickness, height)
    bmesh.ops.translate(bm, vec=(-width / 2, 0.0, 0.0), verts=bm.verts)  # hinge at x = 0
    mesh_object(scene, "Door", bm, material, location=(0.35, 1.0, 0.0),
                rotation_z=-opening_degrees)


def build_glossy_interreflection(scene):
    """Glossy surfaces that reflect each other: three GGX spheres on a GGX floor.

    Three Glossy BSDF spheres (gold, roughness 0.1; silver, 0.2; copper, 0.3) stand
    close together, 3 to 14 cm apart, on a grey Glossy BSDF floor (roughness 0.2)
    inside the diffuse Cornell walls, so light goes sphere to sphere and sphere to
    floor before it reaches the camera. A small area lamp (0.15 m, 15 W) lights them:
    its highlights show in every glossy surface, and its reflection in the floor
    lights the ceiling. Every glossy shader sets distribution='GGX'."""
    # Long glossy chains and reflected highlights on diffuse walls: more samples.
    configure_cycles(scene, reference_spp=10240)
    set_world(scene, (0.0, 0.0, 0.0), 0.0)
    add_camera(scene, **CORNELL_CAMERA)
    add_cornell_room(scene, floor=glossy_material("GlossyFloor", (0.8, 0.8, 0.8), 0.2))
    spheres = [
        # name, colour, roughness, radius, (x, y)
        ("GoldSphere", (0.9, 0.7, 0.3), 0.1, 0.35, (-0.35, 0.2)),
        ("SilverSphere", (0.85, 0.85, 0.9), 0.2, 0.35, (0.38, 0.25)),
        ("CopperSphere", (0.95, 0.55, 0.45), 0.3, 0.25, (0.05, -0.4)),
    ]
    for name, color, roughness, radius, (x, y) in spheres:
        mesh_object(scene, name, sphere_bmesh(radius), glossy_material(name, color, roughness),
                    location=(x, y, radius), smooth=True)
    add_ceiling_area_lamp(scene, energy=15.0, size=0.15)


SCENES = {
    "cornell_area": build_cornell_area,
    "cornell_emissive": build_cornell_emissive,
    "glossy": build_glossy,
    "glass": build_glass,
    "lamps": build_lamps,
    "instances": build_instances,
    "caustic": build_caustic,
    "indirect_door": build_indirect_door,
    "glossy_interreflection": build_glossy_interreflection,
}


def triangle_count(scene):
    """Triangles after evaluation, instances included, to keep scenes modest."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    total = 0
    for instance in depsgraph.object_instances:
        if instance.object.type == 'MESH':
            mesh = instance.object.data
            mesh.calc_loop_triangles()
            total += len(mesh.loop_triangles)
    return total


def build(name):
    scene = new_empty_scene()
    SCENES[name](scene)
    path = os.path.join(SCENES_DIR, f"{name}.blend")
    bpy.context.preferences.filepaths.save_version = 0  # no .blend1 backups
    bpy.ops.wm.save_as_mainfile(filepath=path, compress=True)
    print(f"{name}: {triangle_count(scene)} triangles -> {os.path.relpath(path)}")


def main(names):
    unknown = [n for n in names if n not in SCENES]
    if unknown:
        sys.exit(f"unknown scene(s): {', '.join(unknown)}; known: {', '.join(SCENES)}")
    for name in names or SCENES:
        build(name)


if __name__ == "__main__":
    main(sys.argv[1:])
