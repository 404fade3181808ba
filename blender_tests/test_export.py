"""The exporter: scenes built in code, exported through a render depsgraph, checked exactly."""
import math

import bpy
import numpy as np
import pytest

import addon.export.geometry as geometry
from addon.export import ExportCancelled, export_scene
from tempera import SceneError
from tempera.shading import Reg

# A cube of side 2 centred on the origin, faces wound outwards.
CUBE_VERTS = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1),
              (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
CUBE_FACES = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4),
              (2, 3, 7, 6), (0, 4, 7, 3), (1, 2, 6, 5)]


def add_mesh(name, verts=CUBE_VERTS, faces=CUBE_FACES, collection=None, materials=()):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    for mat in materials:
        mesh.materials.append(mat)
    ob = bpy.data.objects.new(name, mesh)
    (collection or bpy.context.scene.collection).objects.link(ob)
    return ob


def add_camera(name="Camera"):
    ob = bpy.data.objects.new(name, bpy.data.cameras.new(name))
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.scene.camera = ob
    return ob


def add_light(name, kind, **settings):
    lamp = bpy.data.lights.new(name, kind)
    for key, v in settings.items():
        setattr(lamp, key, v)
    ob = bpy.data.objects.new(name, lamp)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def corners(sd):
    return sd.positions[sd.triangles].astype(np.float64)


def face_normals(sd):
    c = corners(sd)
    n = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def object_names(sd):
    return sorted(name for name, _, _ in sd.objects)


# Geometry

def test_moved_rotated_scaled_cube(scene, export):
    add_camera()
    ob = add_mesh("Cube")
    ob.location = (1, 2, 3)
    ob.rotation_euler = (0, 0, math.pi / 2)
    ob.scale = (2, 1, 1)
    sd = export()
    v = np.array(CUBE_VERTS, np.float64)
    # Scale x by 2, then turn 90 degrees about +Z: (x, y, z) -> (-y, 2x, z), then move.
    expected = np.stack([1 - v[:, 1], 2 + 2 * v[:, 0], 3 + v[:, 2]], axis=1)
    np.testing.assert_allclose(sd.positions, expected, atol=1e-6)
    assert sd.positions.dtype == np.float32 and sd.triangles.dtype == np.int32
    assert sd.num_triangles == 12
    assert sd.objects == [("Cube", 0, 12)]
    # Flat shading: every corner carries its face's normal, and the +X face now faces +Y.
    n = face_normals(sd)
    np.testing.assert_allclose(sd.normals, np.repeat(n[:, None], 3, axis=1), atol=1e-6)
    plus_y = np.isclose(corners(sd)[:, :, 1], 4).all(axis=1)
    assert plus_y.sum() == 2
    np.testing.assert_allclose(sd.normals[plus_y], np.broadcast_to([0, 1, 0], (2, 3, 3)), atol=1e-6)


def test_smooth_normals(scene, export):
    add_camera()
    ob = add_mesh("Smooth")
    ob.data.shade_smooth()
    sd = export()
    # A cube's smooth normal at a corner points along the corner's diagonal.
    np.testing.assert_allclose(sd.normals, corners(sd) / math.sqrt(3), atol=1e-6)


def test_normals_use_the_inverse_transpose(scene, export):
    add_camera()
    # A triangle in the plane x + y = 0, facing (-1, -1, 0)/sqrt(2).
    ob = add_mesh("Tilted", [(0, 0, 0), (1, -1, 0), (0, 0, 1)], [(0, 1, 2)])
    ob.scale = (2, 1, 1)
    sd = export()
    np.testing.assert_allclose(sd.positions, [(0, 0, 0), (2, -1, 0), (0, 0, 1)], atol=1e-7)
    expected = np.array([-1, -2, 0]) / math.sqrt(5)
    np.testing.assert_allclose(sd.normals[0], np.broadcast_to(expected, (3, 3)), atol=1e-6)


def test_negative_scale_keeps_normals_consistent(scene, export):
    add_camera()
    ob = add_mesh("Mirrored")
    ob.scale = (-1, 2, 1)
    sd = export()
    n = face_normals(sd)
    # The winding is flipped, so geometric and shading normals agree and point outwards.
    np.testing.assert_allclose(sd.normals[:, 0], n, atol=1e-6)
    assert (np.einsum('ti,ti->t', n, corners(sd).mean(axis=1)) > 0).all()


def test_large_offset_keeps_float64_until_rounding(scene, export):
    add_camera()
    ob = add_mesh("Far", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)])
    ob.location = (1e6, 0, 0)
    sd = export()
    np.testing.assert_array_equal(sd.positions, np.float32([(1e6, 0, 0), (1e6 + 1, 0, 0), (1e6, 1, 0)]))


def test_uvs_follow_the_triangles(scene, export):
    add_camera()
    ob = add_mesh("Quad", [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], [(0, 1, 2, 3)])
    layer = ob.data.uv_layers.new(name="UVMap")
    for loop in ob.data.loops:
        layer.uv[loop.index].vector = ob.data.vertices[loop.vertex_index].co.xy
    sd = export()
    np.testing.assert_allclose(sd.uvs, corners(sd)[:, :, :2], atol=1e-7)


def test_collection_instances_are_baked_and_read_once(scene, export, monkeypatch):
    add_camera()
    reads = []
    read_mesh = geometry.read_mesh
    monkeypatch.setattr(geometry, "read_mesh", lambda mesh, *args: reads.append(mesh.name) or read_mesh(mesh, *args))
    stuff = bpy.data.collections.new("Stuff")     # instanced only, not in the scene itself
    add_mesh("Cube", collection=stuff)
    for name, location, angle in [("InstA", (10, 0, 0), 0.0), ("InstB", (0, 10, 0), math.pi)]:
        empty = bpy.data.objects.new(name, None)
        empty.instance_type = 'COLLECTION'
        empty.instance_collection = stuff
        empty.location = location
        empty.rotation_euler = (0, 0, angle)
        scene.collection.objects.link(empty)
    sd = export()
    assert sd.num_triangles == 24
    assert reads == ["Cube"]
    assert object_names(sd) == ["InstA/Cube", "InstB/Cube"]
    v = np.array(CUBE_VERTS, np.float64)
    first = {name: first for name, first, _ in sd.objects}
    for name, expected in [("InstA/Cube", v + (10, 0, 0)),
                           ("InstB/Cube", v * (-1, -1, 1) + (0, 10, 0))]:
        tris = sd.triangles[first[name]:first[name] + 12]
        got = sd.positions[np.unique(tris)]
        np.testing.assert_allclose(got, expected, atol=1e-5)
    # Rotated copies keep unit normals that agree with their faces.
    np.testing.assert_allclose(sd.normals[:, 0], face_normals(sd), atol=1e-6)


def test_array_modifier(scene, export):
    add_camera()
    ob = add_mesh("Arrayed")
    ob.modifiers.new("Array", 'ARRAY').count = 3
    sd = export()
    assert sd.num_triangles == 36
    np.testing.assert_allclose(sd.positions.min(axis=0), (-1, -1, -1))
    np.testing.assert_allclose(sd.positions.max(axis=0), (5, 1, 1))


def test_geometry_nodes_instances(scene, export):
    add_camera()
    other = add_mesh("Other", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)])
    host = add_mesh("GNHost", [(0, 0, 0)], [])
    tree = bpy.data.node_groups.new("Scatter", 'GeometryNodeTree')
    tree.interface.new_socket("Geometry", in_out='OUTPUT', socket_type='NodeSocketGeometry')
    grid = tree.nodes.new('GeometryNodeMeshGrid')
    grid.inputs['Vertices X'].default_value = 3
    grid.inputs['Vertices Y'].default_value = 2
    info = tree.nodes.new('GeometryNodeObjectInfo')
    info.inputs['Object'].default_value = other
    on_points = tree.nodes.new('GeometryNodeInstanceOnPoints')
    output = tree.nodes.new('NodeGroupOutput')
    tree.links.new(grid.outputs['Mesh'], on_points.inputs['Points'])
    tree.links.new(info.outputs['Geometry'], on_points.inputs['Instance'])
    tree.links.new(on_points.outputs['Instances'], output.inputs[0])
    host.modifiers.new("GN", 'NODES').node_group = tree
    sd = export()
    assert object_names(sd) == ["GNHost"] * 6 + ["Other"]
    assert sd.num_triangles == 7


def make_curve():
    curve = bpy.data.curves.new("Tube", 'CURVE')
    curve.bevel_depth = 0.1
    spline = curve.splines.new('BEZIER')
    spline.bezier_points.add(1)
    spline.bezier_points[1].co = (1, 0, 0)
    return curve


def make_text():
    text = bpy.data.curves.new("Text", 'FONT')
    text.body = "Te"
    return text


def make_metaball():
    meta = bpy.data.metaballs.new("Blob")
    meta.elements.new()
    meta.render_resolution = meta.resolution    # so that the viewport mesh is the render one
    return meta


@pytest.mark.parametrize("make", [make_curve, make_text, make_metaball])
def test_curves_text_and_metaballs_are_exported_once(scene, export, make):
    # The depsgraph yields these objects' evaluated meshes as MESH instances of their own.
    add_camera()
    ob = bpy.data.objects.new("Shape", make())
    ob.location = (0, 0, 10)
    scene.collection.objects.link(ob)
    sd = export()
    ob_eval = ob.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = ob_eval.to_mesh()
    expected = len(mesh.loop_triangles)
    lowest = min(v.co.z for v in mesh.vertices)
    ob_eval.to_mesh_clear()
    assert expected > 0
    assert sd.objects == [("Shape", 0, expected)]
    assert sd.positions[:, 2].min() == pytest.approx(10 + lowest, abs=1e-5)


def test_nan_vertices_name_the_object(scene, export):
    add_camera()
    add_mesh("Fine", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)])
    bad = add_mesh("Broken", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)])
    bad.data.vertices[1].co = (float('nan'), 0, 0)
    sd = export()
    with pytest.raises(SceneError, match="'Broken'"):
        sd.validate()


def test_zero_scale_object_is_skipped(scene, export):
    add_camera()
    add_mesh("Gone").scale = (0, 0, 0)
    sd = export()
    assert sd.num_triangles == 0 and sd.objects == []


def test_test_break_cancels(scene):
    add_camera()
    add_mesh("Cube")
    with pytest.raises(ExportCancelled):
        export_scene(bpy.context.evaluated_depsgraph_get(), test_break=lambda: True)


# Visibility

def test_only_what_renders_is_exported(scene, export):
    add_camera()
    add_mesh("Shown")
    add_mesh("RenderOff").hide_render = True
    add_mesh("EyeHidden").hide_set(True)
    add_mesh("ViewportOff").hide_viewport = True
    for name, child in [("Excluded", "InExcluded"), ("NoRender", "InNoRender"),
                        ("LayerHidden", "InLayerHidden")]:
        coll = bpy.data.collections.new(name)
        scene.collection.children.link(coll)
        add_mesh(child, collection=coll)
    bpy.data.collections["NoRender"].hide_render = True
    layers = bpy.context.view_layer.layer_collection.children
    layers["Excluded"].exclude = True
    layers["LayerHidden"].hide_viewport = True        # viewport only: still renders
    # Instancing on vertices hides the original child in renders; only its copies appear.
    host = add_mesh("Host", [(0, 0, 0), (5, 0, 0)], [])
    host.instance_type = 'VERTS'
    add_mesh("Child").parent = host
    # An instanced collection honours its objects' render visibility too.
    lib = bpy.data.collections.new("Lib")
    add_mesh("LibShown", collection=lib)
    add_mesh("LibHidden", collection=lib).hide_render = True
    inst = bpy.data.objects.new("Inst", None)
    inst.instance_type, inst.instance_collection = 'COLLECTION', lib
    scene.collection.objects.link(inst)
    sd = export()
    assert object_names(sd) == ["EyeHidden", "Host/Child", "Host/Child", "InLayerHidden",
                                "Inst/LibShown", "Shown", "ViewportOff"]
    # visible_get() answers for the viewport: it says False for objects that do render.
    assert not bpy.data.objects["EyeHidden"].visible_get()


def test_ray_visibility_and_holdout_become_triangle_flags(scene, export):
    """Per-object ray visibility and Holdout are exported per triangle (_core.TRI_*), with no
    warning; a scene where every object is plain exports no flags at all."""
    from tempera import _core

    add_camera()
    add_mesh("Plain")
    assert export().triangle_flags is None
    ghost = add_mesh("Ghost")
    ghost.visible_camera = False
    ghost.visible_shadow = False
    held = add_mesh("Held")
    held.is_holdout = True
    sd = export()
    assert sd.warnings == []
    by_name = {name: sd.triangle_flags[first:first + count] for name, first, count in sd.objects}
    assert (by_name["Plain"] == _core.TRI_DEFAULT).all()
    assert (by_name["Ghost"] == _core.TRI_DEFAULT & ~_core.TRI_VISIBLE_CAMERA
            & ~_core.TRI_VISIBLE_SHADOW).all()
    assert (by_name["Held"] == _core.TRI_DEFAULT | _core.TRI_HOLDOUT).all()


def test_non_geometry_objects_are_skipped(scene, export):
    add_camera()
    scene.collection.objects.link(bpy.data.objects.new("Empty", None))
    sd = export()
    assert sd.num_triangles == 0 and sd.materials == [] and sd.lights == []


# Materials

def principled(name, **inputs):
    mat = bpy.data.materials.new(name)
    node = mat.node_tree.nodes["Principled BSDF"]
    for key, v in inputs.items():
        node.inputs[key.replace("_", " ")].default_value = v
    return mat


def shader_material(name, node_type, **inputs):
    """A material whose output is fed by a single new node of `node_type`."""
    mat = bpy.data.materials.new(name)
    tree = mat.node_tree
    tree.nodes.remove(tree.nodes["Principled BSDF"])
    node = tree.nodes.new(node_type)
    for key, v in inputs.items():
        node.inputs[key.replace("_", " ")].default_value = v
    tree.links.new(node.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    return mat, node


def export_material(export, mat):
    add_camera()
    add_mesh("Carrier", materials=[mat])
    sd = export()
    assert len(sd.materials) == 1
    return sd.materials[0], sd.warnings


def test_two_material_mesh(scene, export):
    add_camera()
    red, blue, green = (bpy.data.materials.new(n) for n in ("Red", "Blue", "Green"))
    bpy.data.materials.new("Orphan")
    ob = add_mesh("Two", [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0)],
                  [(0, 1, 4, 3), (1, 2, 5, 4)], materials=[red, blue, green])
    ob.data.polygons[1].material_index = 1
    sd = export()
    assert [m.name for m in sd.materials] == ["Red", "Blue"]       # Green and Orphan unused
    assert [sd.materials[i].name for i in sd.material_ids] == ["Red", "Red", "Blue", "Blue"]


def test_material_ids_are_remapped_to_used_materials(scene, export):
    add_camera()
    a, b = bpy.data.materials.new("A"), bpy.data.materials.new("B")
    ob = add_mesh("OnlyB", materials=[a, b])
    for poly in ob.data.polygons:
        poly.material_index = 1
    sd = export()
    assert [m.name for m in sd.materials] == ["B"]
    assert (sd.material_ids == 0).all()


def test_object_linked_slots_on_a_shared_mesh(scene, export):
    add_camera()
    a, b = bpy.data.materials.new("A"), bpy.data.materials.new("B")
    first = add_mesh("First", materials=[a])
    second = bpy.data.objects.new("Second", first.data)
    scene.collection.objects.link(second)
    second.material_slots[0].link = 'OBJECT'
    second.material_slots[0].material = b
    sd = export()
    got = {name: sd.materials[sd.material_ids[start]].name for name, start, _ in sd.objects}
    assert got == {"First": "A", "Second": "B"}


def test_no_material_is_grey_diffuse(scene, export):
    add_camera()
    add_mesh("Bare")
    sd = export()
    assert len(sd.materials) == 1
    (lobe,) = sd.materials[0].lobes
    assert lobe.kind == 'diffuse' and lobe.color == pytest.approx((0.8, 0.8, 0.8))
    assert (sd.material_ids == 0).all()


def test_material_without_output_uses_its_viewport_colour(scene, export):
    mat = bpy.data.materials.new("NoOutput")
    mat.diffuse_color = (0.1, 0.2, 0.3, 1)
    mat.node_tree.nodes.remove(mat.node_tree.nodes["Material Output"])
    m, _ = export_material(export, mat)
    (lobe,) = m.lobes
    assert lobe.kind == 'diffuse' and lobe.color == pytest.approx((0.1, 0.2, 0.3))


def test_principled_decomposition(scene, export):
    mat = principled("P", Base_Color=(0.5, 0.25, 0.125, 1), Metallic=0.25, Roughness=0.0,
                     IOR=1.45, Transmission_Weight=0.5, Specular_IOR_Level=0.6,
                     Specular_Tint=(0.9, 0.8, 0.7, 1), Emission_Color=(1, 0.5, 0, 1),
                     Emission_Strength=4.0)
    m, warnings = export_material(export, mat)
    assert warnings == []
    by_kind = {lobe.kind: lobe for lobe in m.lobes}
    assert sorted(by_kind) == ['glass', 'metal', 'plastic']
    base = pytest.approx((0.5, 0.25, 0.125))
    metal, glass, plastic = by_kind['metal'], by_kind['glass'], by_kind['plastic']
    assert metal.weight == pytest.approx(0.25) and metal.color == base
    assert metal.tint == pytest.approx((0.9, 0.8, 0.7))
    assert glass.weight == pytest.approx(0.375) and glass.ior == pytest.approx(1.45)
    assert plastic.weight == pytest.approx(0.375) and plastic.specular == pytest.approx(1.2)
    assert plastic.ior == pytest.approx(1.45) and plastic.color == base
    assert m.emission == pytest.approx((4, 2, 0))


def test_plain_principled_is_one_plastic_lobe(scene, export):
    mat = principled("Plain", Roughness=0.0)
    m, _ = export_material(export, mat)
    assert [(lobe.kind, lobe.weight) for lobe in m.lobes] == [('plastic', 1.0)]
    assert m.emission == (0.0, 0.0, 0.0)


def test_principled_layers_are_lobes_top_to_bottom(scene, export):
    mat = principled("Layered", Roughness=0.25, Coat_Weight=0.5, Coat_Roughness=0.1,
                     Coat_IOR=1.6, Coat_Tint=(0.9, 0.8, 0.7, 1), Sheen_Weight=0.2,
                     Sheen_Roughness=0.3, Sheen_Tint=(0.9, 0.9, 0.5, 1))
    m, warnings = export_material(export, mat)
    assert warnings == []
    assert [lobe.kind for lobe in m.lobes] == ['sheen', 'coat', 'plastic']
    sheen, coat, plastic = m.lobes
    assert (sheen.weight, sheen.roughness) == pytest.approx((0.2, 0.3))
    assert sheen.color == pytest.approx((0.9, 0.9, 0.5))
    assert len({lobe.group for lobe in m.lobes}) == 1   # one node: the layers cover its lobes
    assert sheen.normal is None and coat.normal is None  # no Coat Normal: the BSDF's normal
    assert (coat.weight, coat.roughness, coat.ior) == pytest.approx((0.5, 0.1, 1.6))
    assert coat.color == pytest.approx((0.9, 0.8, 0.7))
    assert plastic.multiscatter          # the default distribution is Multiscatter GGX


def test_principled_alpha_adds_a_transparent_lobe(scene, export):
    mat = principled("Cutout", Roughness=0.0, Alpha=0.25, Emission_Color=(1, 1, 1, 1),
                     Emission_Strength=2.0)
    m, warnings = export_material(export, mat)
    assert warnings == []
    assert [(lobe.kind, lobe.weight) for lobe in m.lobes] == [('transparent', 0.75), ('plastic', 0.25)]
    assert m.emission == pytest.approx((0.5, 0.5, 0.5))


def test_principled_subsurface_warns_it_is_approximated(scene, export):
    mat = principled("Skin", Roughness=0.0, Subsurface_Weight=1.0)
    _, warnings = export_material(export, mat)
    assert warnings == ["material 'Skin': Principled BSDF 'Principled BSDF' input 'Subsurface "
                        "Weight' = 1 is not supported; approximated by the diffuse base (no light "
                        "travels under the surface)"]


def test_unsupported_value_node_warns_and_is_zero(scene, export):
    mat = principled("Odd input", Base_Color=(0.2, 0.4, 0.6, 1), Roughness=0.0)
    tree = mat.node_tree
    odd = tree.nodes.new('ShaderNodeWireframe')
    tree.links.new(odd.outputs['Fac'], tree.nodes["Principled BSDF"].inputs['Metallic'])
    m, warnings = export_material(export, mat)
    assert [lobe.kind for lobe in m.lobes] == ['plastic']      # metallic 0
    assert warnings == [f"material 'Odd input': node '{odd.name}' of type ShaderNodeWireframe "
                        "is not supported; its outputs are used as 0"]


def test_principled_layers_alpha_and_diffuse_roughness(scene, export):
    mat = principled("Layered", Roughness=0.3, Alpha=0.75, Coat_Weight=0.5, Coat_IOR=1.6,
                     Coat_Roughness=0.1, Coat_Tint=(0.9, 0.8, 0.7, 1), Diffuse_Roughness=0.4)
    m, warnings = export_material(export, mat)
    assert warnings == []
    assert [lobe.kind for lobe in m.lobes] == ['transparent', 'coat', 'plastic']
    transparent, coat, plastic = m.lobes
    assert transparent.weight == pytest.approx(0.25)
    assert coat.weight == pytest.approx(0.375) and coat.ior == pytest.approx(1.6)
    assert coat.roughness == pytest.approx(0.1) and coat.color == pytest.approx((0.9, 0.8, 0.7))
    assert plastic.weight == pytest.approx(0.75) and plastic.diffuse_roughness == pytest.approx(0.4)
    assert plastic.multiscatter  # the Principled BSDF's default distribution is Multiscatter GGX


def test_translucent_and_transparent(scene, export):
    mat, _ = shader_material("Thin", 'ShaderNodeBsdfTranslucent', Color=(0.1, 0.2, 0.3, 1))
    m, warnings = export_material(export, mat)
    assert warnings == [] and [lobe.kind for lobe in m.lobes] == ['translucent']
    assert m.lobes[0].color == pytest.approx((0.1, 0.2, 0.3))


def test_unknown_shader_node_is_grey_diffuse(scene, export):
    mat, node = shader_material("Odd", 'ShaderNodeBsdfToon')
    m, warnings = export_material(export, mat)
    assert [(lobe.kind, lobe.color) for lobe in m.lobes] == [('diffuse', (0.8, 0.8, 0.8))]
    assert warnings == [f"material 'Odd': node '{node.name}' of type ShaderNodeBsdfToon "
                        "is not supported; rendered as grey diffuse"]


def test_diffuse_roughness_is_oren_nayar(scene, export):
    mat, node = shader_material("Rough", 'ShaderNodeBsdfDiffuse', Color=(0.1, 0.2, 0.3, 1),
                                Roughness=0.5)
    m, warnings = export_material(export, mat)
    assert [(lobe.kind, lobe.color, lobe.roughness) for lobe in m.lobes] == [
        ('diffuse', pytest.approx((0.1, 0.2, 0.3)), 0.5)]
    assert warnings == []


def test_glossy_multiscatter_is_a_lobe_flag(scene, export):
    mat, node = shader_material("Shiny", 'ShaderNodeBsdfGlossy', Roughness=0.25)
    node.distribution = 'MULTI_GGX'
    m, warnings = export_material(export, mat)
    (lobe,) = m.lobes
    assert lobe.kind == 'glossy' and lobe.roughness == pytest.approx(0.25) and lobe.multiscatter
    assert warnings == []


def test_glossy_ggx_and_glass(scene, export):
    add_camera()
    glossy, g = shader_material("Mirror", 'ShaderNodeBsdfGlossy', Color=(1, 0.5, 0.25, 1),
                                Roughness=0.1)
    g.distribution = 'GGX'
    glass, _ = shader_material("Glass", 'ShaderNodeBsdfGlass', Roughness=0.0, IOR=1.33)
    add_mesh("A", materials=[glossy])
    add_mesh("B", materials=[glass])
    sd = export()
    assert sd.warnings == []
    m = {mat.name: mat.lobes[0] for mat in sd.materials}
    assert (m["Mirror"].kind, m["Mirror"].color) == ('glossy', pytest.approx((1, 0.5, 0.25)))
    assert (m["Glass"].kind, m["Glass"].ior, m["Glass"].roughness) == ('glass', pytest.approx(1.33), 0.0)


def test_mix_and_add_shaders(scene, export):
    mat, mix = shader_material("Mixed", 'ShaderNodeMixShader', Fac=0.25)
    tree = mat.node_tree
    diffuse = tree.nodes.new('ShaderNodeBsdfDiffuse')
    add = tree.nodes.new('ShaderNodeAddShader')
    glossy = tree.nodes.new('ShaderNodeBsdfGlossy')
    glossy.distribution = 'GGX'
    emission = tree.nodes.new('ShaderNodeEmission')
    emission.inputs['Color'].default_value = (1, 0.5, 0.25, 1)
    emission.inputs['Strength'].default_value = 8.0
    tree.links.new(diffuse.outputs[0], mix.inputs[1])
    tree.links.new(add.outputs[0], mix.inputs[2])
    tree.links.new(glossy.outputs[0], add.inputs[0])
    tree.links.new(emission.outputs[0], add.inputs[1])
    m, warnings = export_material(export, mat)
    assert warnings == []
    assert [(lobe.kind, lobe.weight) for lobe in m.lobes] == [('diffuse', 0.75), ('glossy', 0.25)]
    assert m.emission == pytest.approx((2, 1, 0.5))


def test_mix_with_a_varying_fac_weights_lobes_per_hit(scene, export):
    mat, mix = shader_material("Facing", 'ShaderNodeMixShader', Fac=0.5)
    tree = mat.node_tree
    weight = tree.nodes.new('ShaderNodeLayerWeight')
    tree.links.new(weight.outputs['Facing'], mix.inputs['Fac'])
    tree.links.new(tree.nodes.new('ShaderNodeBsdfDiffuse').outputs[0], mix.inputs[1])
    tree.links.new(tree.nodes.new('ShaderNodeBsdfGlossy').outputs[0], mix.inputs[2])
    m, warnings = export_material(export, mat)
    assert warnings == []
    assert [lobe.kind for lobe in m.lobes] == ['diffuse', 'glossy']
    assert all(isinstance(lobe.weight, Reg) and lobe.weight.varying for lobe in m.lobes)


def test_emission_material(scene, export):
    mat, _ = shader_material("Lamp", 'ShaderNodeEmission', Color=(1, 0.5, 0.25, 1), Strength=10.0)
    m, warnings = export_material(export, mat)
    assert m.lobes == [] and m.emission == pytest.approx((10, 5, 2.5)) and warnings == []


def test_warnings_are_per_material_not_per_use(scene, export):
    add_camera()
    mat, _ = shader_material("Odd", 'ShaderNodeBsdfToon')
    for i in range(3):
        add_mesh(f"Use{i}", materials=[mat])
    sd = export()
    assert len(sd.warnings) == 1


# Camera

@pytest.mark.parametrize("fit, size, aspect, half", [
    ('AUTO', (1920, 1080), (1, 1), (0.36, 0.2025)),
    ('AUTO', (1080, 1920), (1, 1), (0.2025, 0.36)),
    ('HORIZONTAL', (1080, 1920), (1, 1), (0.36, 0.64)),
    ('VERTICAL', (1920, 1080), (1, 1), (0.24 * 1920 / 1080, 0.24)),
    ('AUTO', (1920, 1080), (2, 1), (0.36, 0.10125)),      # wide pixels: a flatter picture
])
def test_camera_image_plane(scene, export, fit, size, aspect, half):
    ob = add_camera()
    cam = ob.data                  # lens 50 mm, sensor 36 x 24 mm
    cam.sensor_fit = fit
    cam.shift_x, cam.shift_y = 0.1, -0.2
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.pixel_aspect_x, scene.render.pixel_aspect_y = aspect
    c = export().camera
    assert (c.width, c.height) == size
    assert (c.half_width, c.half_height) == pytest.approx(half)
    # The shift is a fraction of the fitted sensor dimension, which spans sensor / lens.
    fitted = (24 if fit == 'VERTICAL' else 36) / 50
    assert (c.shift_x, c.shift_y) == pytest.approx((0.1 * fitted, -0.2 * fitted))
    # Blender's own camera frame agrees, once projected to distance 1.
    frame = np.array([v[:] for v in cam.view_frame(scene=scene)])
    xy = frame[:, :2] / -frame[:, 2:]
    assert xy[:, 0].min() == pytest.approx(c.shift_x - c.half_width, abs=1e-6)
    assert xy[:, 0].max() == pytest.approx(c.shift_x + c.half_width, abs=1e-6)
    assert xy[:, 1].min() == pytest.approx(c.shift_y - c.half_height, abs=1e-6)
    assert xy[:, 1].max() == pytest.approx(c.shift_y + c.half_height, abs=1e-6)


def test_camera_transform_resolution_and_clipping(scene, export):
    ob = add_camera("Eye")
    ob.location = (1, 2, 3)
    ob.rotation_euler = (math.pi / 2, 0, 0)     # looking along +Y
    ob.scale = (2, 3, 4)
    ob.data.clip_start, ob.data.clip_end = 0.5, 250.0
    scene.render.resolution_x, scene.render.resolution_y = 1001, 500
    scene.render.resolution_percentage = 50
    c = export().camera
    assert c.name == "Eye" and (c.width, c.height) == (500, 250)
    expected = np.array([[1, 0, 0, 1], [0, 0, -1, 2], [0, 1, 0, 3], [0, 0, 0, 1]], np.float64)
    np.testing.assert_allclose(c.to_world, expected, atol=1e-6)
    assert (c.clip_start, c.clip_end) == pytest.approx((0.5, 250.0))


def test_unsupported_panorama_is_an_error(scene, export):
    cam = add_camera("Cube").data
    cam.type, cam.panorama_type = 'PANO', 'EQUIANGULAR_CUBEMAP_FACE'
    with pytest.raises(SceneError, match="camera 'Cube': the equiangular cubemap face panorama"):
        export()


def test_orthographic_camera_and_depth_of_field(scene, export):
    ob = add_camera("Flat")
    cam = ob.data
    cam.type, cam.ortho_scale = 'ORTHO', 4.0
    scene.render.resolution_x, scene.render.resolution_y = 200, 100
    c = export().camera
    assert c.projection == 'ORTHOGRAPHIC' and (c.half_width, c.half_height) == pytest.approx((2, 1))
    cam.dof.use_dof, cam.dof.aperture_fstop = True, 2.0
    target = add_mesh("Target")
    target.location = (0, 0, -7)         # the camera looks along -Z from the origin
    cam.dof.focus_object = target
    c = export().camera
    assert c.aperture_radius == pytest.approx(1 / 4) and c.focus_distance == pytest.approx(7)
    cam.type = 'PERSP'
    c = export().camera                  # Cycles: focal length in metres / (2 f-stop)
    assert c.aperture_radius == pytest.approx(0.050 / 4)


def test_no_camera_is_reported_by_validate(scene):
    add_mesh("Cube")
    sd = export_scene(bpy.context.evaluated_depsgraph_get())
    assert sd.camera is None
    with pytest.raises(SceneError, match="no active camera"):
        sd.validate()


# Lights

def test_light_records(scene, export):
    add_camera()
    point = add_light("Bulb", 'POINT', energy=100.0, color=(1, 0.5, 0.25), exposure=1.0,
                      shadow_soft_size=0.2, use_soft_falloff=False)
    point.location = (1, 2, 3)
    point.visible_camera = True
    point.visible_diffuse = point.visible_glossy = point.visible_transmission = False
    add_light("Spot", 'SPOT', energy=50.0, spot_size=0.5, spot_blend=0.25, shadow_soft_size=0.1)
    add_light("Sun", 'SUN', energy=3.0, angle=0.05)
    area = add_light("Panel", 'AREA', energy=20.0, shape='RECTANGLE', size=2.0, size_y=0.5,
                     spread=1.0)
    area.scale = (2, 2, 2)
    sd = export()
    lights = {light.name: light for light in sd.lights}
    assert sorted(lights) == ["Bulb", "Panel", "Spot", "Sun"]
    b = lights["Bulb"]
    assert (b.kind, b.energy, b.radius, b.soft_falloff) == ('point', 200.0, pytest.approx(0.2), False)
    assert b.color == pytest.approx((1, 0.5, 0.25))
    assert (b.visible_camera, b.visible_bounces) == (True, False)
    np.testing.assert_allclose(b.to_world[:3, 3], (1, 2, 3))
    s = lights["Spot"]
    assert (s.kind, s.spot_size, s.spot_blend, s.radius) == ('spot', pytest.approx(0.5),
                                                             pytest.approx(0.25), pytest.approx(0.1))
    assert (s.visible_camera, s.visible_bounces) == (False, True)   # Blender's defaults
    assert (lights["Sun"].kind, lights["Sun"].energy, lights["Sun"].angle) == ('sun', 3.0, pytest.approx(0.05))
    p = lights["Panel"]
    assert (p.kind, p.shape, p.size, p.size_y, p.spread, p.normalize) == (
        'area', 'RECTANGLE', 2.0, 0.5, 1.0, True)
    np.testing.assert_allclose(p.to_world[:3, :3], 2 * np.eye(3))    # scale kept for the area


def test_dark_and_empty_lights_are_skipped(scene, export):
    add_camera()
    add_light("Off", 'POINT', energy=0.0)
    add_light("Black", 'SPOT', color=(0, 0, 0))
    add_light("Flat", 'AREA', shape='RECTANGLE', size=1.0, size_y=0.0)
    add_light("Square", 'AREA', shape='SQUARE', size=1.0, size_y=0.0)   # size_y unused: fine
    sd = export()
    assert [light.name for light in sd.lights] == ["Square"]
    assert sorted(sd.warnings) == ["light 'Black' has zero power; skipped",
                                   "light 'Flat' is an area light of zero size; skipped",
                                   "light 'Off' has zero power; skipped"]


def test_light_temperature_uses_blenders_blackbody(scene, export):
    add_camera()
    ob = add_light("Warm", 'POINT', color=(1, 1, 0.5), use_temperature=True, temperature=3000.0)
    sd = export()
    blackbody = np.array(ob.data.temperature_color[:3])
    assert not np.allclose(blackbody, 1)
    assert sd.lights[0].color == pytest.approx(tuple(blackbody * (1, 1, 0.5)))


def test_light_node_tree_scales_the_colour(scene, export):
    add_camera()
    ob = add_light("Noded", 'POINT', energy=10.0, use_nodes=True)
    emission = ob.data.node_tree.nodes["Emission"]
    emission.inputs["Color"].default_value = (1, 0.5, 0.25, 1)
    emission.inputs["Strength"].default_value = 2.0
    blackbody = ob.data.node_tree.nodes.new('ShaderNodeBlackbody')
    ob.data.node_tree.links.new(blackbody.outputs[0], emission.inputs["Color"])
    sd = export()
    assert sd.lights[0].color == pytest.approx((2, 1, 0.5)) and sd.lights[0].energy == 10.0
    assert sd.warnings == [f"light 'Noded': input 'Color' of node 'Emission' is linked to "
                           f"'{blackbody.name}' (Blackbody), which is not supported; "
                           "used the socket's default value"]


def test_lights_in_collection_instances(scene, export):
    add_camera()
    lib = bpy.data.collections.new("Lamps")
    lamp = bpy.data.objects.new("Bulb", bpy.data.lights.new("Bulb", 'POINT'))
    lib.objects.link(lamp)
    inst = bpy.data.objects.new("Inst", None)
    inst.instance_type, inst.instance_collection = 'COLLECTION', lib
    inst.location = (0, 0, 7)
    scene.collection.objects.link(inst)
    sd = export()
    assert len(sd.lights) == 1
    np.testing.assert_allclose(sd.lights[0].to_world[:3, 3], (0, 0, 7))


# World and settings

def test_world_background(scene, export):
    add_camera()
    scene.world = world = bpy.data.worlds.new("Sky")
    background = world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (0.5, 0.25, 1, 1)
    background.inputs["Strength"].default_value = 2.0
    sd = export()
    assert sd.world.color == pytest.approx((1, 0.5, 2)) and sd.warnings == []
    assert sd.world.texture is None and sd.world.visible_camera


def test_world_environment_texture_and_mapping(scene, export):
    add_camera()
    scene.world = world = bpy.data.worlds.new("HDRI")
    tree = world.node_tree
    background = tree.nodes["Background"]
    background.inputs["Strength"].default_value = 3.0
    env = tree.nodes.new('ShaderNodeTexEnvironment')
    env.image = bpy.data.images.new("map", 8, 4, float_buffer=True)
    env.projection, env.interpolation = 'MIRROR_BALL', 'Closest'
    mapping = tree.nodes.new('ShaderNodeMapping')
    mapping.inputs['Rotation'].default_value = (0, 0, math.pi / 2)
    mapping.inputs['Scale'].default_value = (2, 2, 2)
    coords = tree.nodes.new('ShaderNodeTexCoord')
    tree.links.new(coords.outputs['Generated'], mapping.inputs['Vector'])
    tree.links.new(mapping.outputs['Vector'], env.inputs['Vector'])
    tree.links.new(env.outputs['Color'], background.inputs['Color'])
    world.cycles_visibility.camera = False
    sd = export()
    w = sd.world
    assert sd.warnings == []
    assert w.texture is not None and (w.texture.width, w.texture.height) == (8, 4)
    assert w.strength == (3.0, 3.0, 3.0) and (w.projection, w.interpolation) == ('MIRRORBALL', 'Closest')
    # POINT mapping: R_z(90 deg) (2 v): +x goes to +2y.
    np.testing.assert_allclose(w.to_texture @ [1, 0, 0, 1], (0, 2, 0), atol=1e-6)
    assert not w.visible_camera and w.visible_diffuse


def test_world_sky_texture_is_baked_and_visibility_is_per_ray_type(scene, export, monkeypatch):
    """The Sky Texture is baked from Cycles (blender_tests/test_sky_cycles.py compares the
    renders); each ray type's visibility is honoured without a warning. A Light Path node in
    a baked world warns: the bake sees it as camera rays do."""
    from addon.export import world_bake
    monkeypatch.setattr(world_bake, "BAKE_WIDTH", 128)     # a small bake: this is the export
    add_camera()
    scene.world = world = bpy.data.worlds.new("Sky")
    tree = world.node_tree
    sky = tree.nodes.new('ShaderNodeTexSky')
    tree.links.new(sky.outputs['Color'], tree.nodes["Background"].inputs['Color'])
    world.cycles_visibility.glossy = False
    sd = export()
    assert sd.warnings == []
    assert sd.world.texture is not None and sd.world.texture.width == 128
    assert sd.world.sun is not None and sd.world.sun.half_angle == pytest.approx(sky.sun_size / 2)
    assert not sd.world.visible_glossy and sd.world.visible_diffuse and sd.world.visible_transmission
    path = tree.nodes.new('ShaderNodeLightPath')
    mix = tree.nodes.new('ShaderNodeMixRGB')
    tree.links.new(path.outputs['Is Camera Ray'], mix.inputs['Fac'])
    tree.links.new(sky.outputs['Color'], mix.inputs['Color1'])
    tree.links.new(mix.outputs['Color'], tree.nodes["Background"].inputs['Color'])
    # The warning comes before the bake, which need not run again here.
    monkeypatch.setattr(world_bake, "_bake", lambda *args: (sd.world.texture, None))
    sd = export()
    assert any("'Light Path'" in w and "camera rays" in w for w in sd.warnings)


def test_no_world_is_black_and_max_bounces(scene, export):
    add_camera()
    scene.world = None
    scene.cycles.max_bounces = 5
    sd = export()
    assert sd.world.color == (0.0, 0.0, 0.0) and sd.world.texture is None and sd.max_bounces == 5


# Compiled node graphs

def test_value_node_on_roughness_is_a_constant(scene, export):
    """Issue 8: a Value node at 0.1 on Roughness rendered at 0.5; now it folds to 0.1."""
    mat = principled("Valued", Roughness=0.5)
    tree = mat.node_tree
    v = tree.nodes.new('ShaderNodeValue')
    v.outputs[0].default_value = 0.1
    tree.links.new(v.outputs[0], tree.nodes["Principled BSDF"].inputs['Roughness'])
    m, warnings = export_material(export, mat)
    assert warnings == [] and m.lobes[0].roughness == pytest.approx(0.1)


def test_node_groups_are_flattened_with_their_defaults(scene, export):
    group = bpy.data.node_groups.new("Tint", 'ShaderNodeTree')
    group.interface.new_socket("Factor", in_out='INPUT', socket_type='NodeSocketFloat').default_value = 0.25
    group.interface.new_socket("Out", in_out='OUTPUT', socket_type='NodeSocketColor')
    gi, go = group.nodes.new('NodeGroupInput'), group.nodes.new('NodeGroupOutput')
    comb = group.nodes.new('ShaderNodeCombineColor')
    group.links.new(gi.outputs['Factor'], comb.inputs[0])
    comb.inputs[1].default_value = 0.5
    group.links.new(comb.outputs[0], go.inputs['Out'])
    mat, diffuse = shader_material("Grouped", 'ShaderNodeBsdfDiffuse')
    node = mat.node_tree.nodes.new('ShaderNodeGroup')
    node.node_tree = group
    node.inputs['Factor'].default_value = 0.75          # the instance's value wins
    mat.node_tree.links.new(node.outputs['Out'], diffuse.inputs['Color'])
    sd_mat, warnings = export_material(export, mat)
    assert warnings == []
    # The group's output is computed by the program; the core folds it to a constant.
    from tempera import _core
    from tempera.native_scene import material_desc
    desc = material_desc(sd_mat)
    regs, left = _core.run_program(desc.program)
    assert left == 0
    color = desc.lobes[0].color
    assert regs[color:color + 3] == pytest.approx([0.75, 0.5, 0.0])


def test_image_texture_drives_base_color_per_hit(scene, export):
    mat = principled("Textured", Roughness=0.0)
    tree = mat.node_tree
    tex = tree.nodes.new('ShaderNodeTexImage')
    tex.image = bpy.data.images.new("Grid", 8, 8)
    tree.links.new(tex.outputs['Color'], tree.nodes["Principled BSDF"].inputs['Base Color'])
    m, warnings = export_material(export, mat)
    assert warnings == []
    (plastic,) = m.lobes
    assert isinstance(plastic.color, Reg) and plastic.color.varying
    assert len(m.program.textures) == 1


def test_unsupported_output_of_a_supported_node_warns(scene, export):
    mat, diffuse = shader_material("CameraCoords", 'ShaderNodeBsdfDiffuse')
    coords = mat.node_tree.nodes.new('ShaderNodeTexCoord')
    mat.node_tree.links.new(coords.outputs['Camera'], diffuse.inputs['Color'])
    _, warnings = export_material(export, mat)
    assert warnings == [f"material 'CameraCoords': output 'Camera' of node '{coords.name}' "
                        "(Texture Coordinate) is not supported; used 0"]


def test_object_and_generated_coordinates_of_instances(scene, export):
    """Two objects sharing one mesh, each moved, turned and scaled: every vertex carries the
    mesh's own position (Object) and its place in the mesh's texture space (Generated)."""
    add_camera()
    mat, _ = shader_material("Noisy", 'ShaderNodeBsdfDiffuse')
    noise = mat.node_tree.nodes.new('ShaderNodeTexNoise')      # its default vector: Generated
    mat.node_tree.links.new(noise.outputs['Fac'], mat.node_tree.nodes['Diffuse BSDF'].inputs['Roughness'])
    verts = [(x * 0.5 + 1.0, y * 2.0, z * 0.25 - 3.0) for x, y, z in CUBE_VERTS]   # off-centre box
    a = add_mesh("A", verts=verts, materials=[mat])
    b = bpy.data.objects.new("B", a.data)
    bpy.context.scene.collection.objects.link(b)
    a.location, a.rotation_euler = (1, 2, 3), (0.3, 0, 1.0)
    b.location, b.scale = (-4, 0, 1), (2, 3, -1)           # mirrored too
    sd = export()
    assert sd.warnings == []
    assert sd.texture_coords is not None and sd.texture_coords.shape == (len(sd.positions), 6)
    per_vertex = sd.texture_coords
    for name, first, count in sd.objects:
        ob = bpy.data.objects[name]
        used = np.unique(sd.triangles[first:first + count])
        world = np.c_[sd.positions[used], np.ones(len(used))]
        local = (np.linalg.inv(np.array(ob.matrix_world)) @ world.T).T[:, :3]
        np.testing.assert_allclose(per_vertex[used, :3], local, atol=1e-5)
        lo, hi = np.min(verts, axis=0), np.max(verts, axis=0)   # auto texture space: the bounds
        np.testing.assert_allclose(per_vertex[used, 3:], (local - lo) / (hi - lo), atol=1e-5)


def test_scenes_without_generated_or_object_coordinates_do_not_export_them(scene, export):
    add_camera()
    mat, _ = shader_material("Plain", 'ShaderNodeBsdfDiffuse')
    coords = mat.node_tree.nodes.new('ShaderNodeTexCoord')
    mat.node_tree.links.new(coords.outputs['UV'], mat.node_tree.nodes['Diffuse BSDF'].inputs['Color'])
    add_mesh("Cube", materials=[mat])
    sd = export()
    assert sd.texture_coords is None and sd.instance_info is None and sd.triangle_instance is None
    assert sd.corner_colors is None


def test_an_attribute_that_is_not_exported_warns(scene, export):
    mat, diffuse = shader_material("Attr", 'ShaderNodeBsdfDiffuse')
    attr = mat.node_tree.nodes.new('ShaderNodeAttribute')
    attr.attribute_type, attr.attribute_name = 'OBJECT', 'my_prop'
    mat.node_tree.links.new(attr.outputs['Color'], diffuse.inputs['Color'])
    _, warnings = export_material(export, mat)
    assert warnings == [f"material 'Attr': Attribute '{attr.name}': object attribute 'my_prop' is "
                        "not exported (only the render colour attribute and UV map are); used 0"]
