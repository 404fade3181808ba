"""Tempera's panels, and Blender's stock panels opened to the TEMPERA engine.

Stock panels list the engines they draw for in COMPAT_ENGINES. Like Cycles, Tempera joins
every panel that the generic 'BLENDER_RENDER' engine gets (output, format, frame range,
color management, camera, mesh data, world and light context, ...), except those that
show settings Tempera ignores, and it adds its own panels where the stock ones would.
"""
import bpy
from bpy.types import Panel

ENGINE = 'TEMPERA'

# Stock 'BLENDER_RENDER' panels that would show what Tempera does not do.
EXCLUDED = {
    'DATA_PT_light',            # replaced by TEMPERA_LIGHT_PT_light
    'DATA_PT_spot',
    'DATA_PT_camera_dof',       # depth of field is ignored (with a warning)
    'DATA_PT_camera_dof_aperture',
    'DATA_PT_camera_stereoscopy',
    'DATA_PT_lightprobe', 'DATA_PT_lightprobe_display', 'DATA_PT_lightprobe_parallax',
    'DATA_PT_lightprobe_visibility',
    'OBJECT_PT_visibility',     # replaced by TEMPERA_OBJECT_PT_visibility (no holdout)
    'RENDER_PT_stereoscopy', 'RENDER_PT_output_views',
    'RENDER_PT_freestyle',
    'VIEWLAYER_PT_layer_passes', 'VIEWLAYER_PT_filter',
}
# Engine-neutral panels registered for EEVEE only (the material preview is Tempera's render).
EXTRA = {'EEVEE_MATERIAL_PT_context_material', 'MATERIAL_PT_preview'}


def stock_panels():
    panels = [p for p in bpy.types.Panel.__subclasses__()
              if isinstance(getattr(p, 'COMPAT_ENGINES', None), set) and p not in CLASSES]
    # Node-editor copies of a panel (node_panel()) share its set: excluding one excludes both.
    excluded = {id(p.COMPAT_ENGINES) for p in panels
                if p.__name__ in EXCLUDED or p.__name__.startswith('VIEWLAYER_PT_freestyle')}
    for panel in panels:
        engines = panel.COMPAT_ENGINES
        if id(engines) not in excluded and ('BLENDER_RENDER' in engines or panel.__name__ in EXTRA):
            yield panel


class TemperaPanel:
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    COMPAT_ENGINES = {ENGINE}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES


def draw_budget(layout, props):
    """Algorithm and halt condition: the final render's and the viewport's share them."""
    layout.prop(props, "algorithm")
    if not algorithm_available(props.algorithm):
        layout.label(text="Not available in this build yet", icon='ERROR')
    layout.prop(props, "halt")
    col = layout.column(align=True)
    if props.halt in {'SAMPLES', 'BOTH'}:
        col.prop(props, "samples")
    if props.halt in {'TIME', 'BOTH'}:
        col.prop(props, "time_limit")


class TEMPERA_RENDER_PT_sampling(TemperaPanel, Panel):
    bl_context = "render"
    bl_label = "Sampling"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        props = context.scene.tempera
        draw_budget(layout, props)
        col = layout.column(align=True)
        col.prop(props, "seed")
        col.prop(props, "use_animated_seed")
        layout.prop(props, "pixel_filter")
        layout.prop(props, "use_denoising")


class TEMPERA_RENDER_PT_viewport(TemperaPanel, Panel):
    bl_context = "render"
    bl_label = "Viewport"
    bl_parent_id = "TEMPERA_RENDER_PT_sampling"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        props = context.scene.tempera_viewport
        draw_budget(layout, props)
        layout.prop(props, "start_divider")
        layout.prop(props, "preview_samples")


class TEMPERA_RENDER_PT_metropolis(TemperaPanel, Panel):
    bl_context = "render"
    bl_label = "Metropolis"
    bl_parent_id = "TEMPERA_RENDER_PT_sampling"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.scene.tempera.algorithm in {'PSSMLT', 'REMLT'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        props = context.scene.tempera
        layout.prop(props, "use_level_passes")
        if props.algorithm == 'REMLT':
            col = layout.column(align=True)
            col.prop(props, "levels")
            col.prop(props, "eps_ratio")
            col.prop(props, "independent_level")
            col.prop(props, "auto_split")
            col.prop(props, "independent_share")
            col.prop(props, "metropolis_weight")
            col.prop(props, "exchange_interval")
            col = layout.column(align=True)
            col.prop(props, "adapt_rounds")
            col.prop(props, "target_acceptance")
            layout.prop(props, "combine")
        col = layout.column(align=True)
        col.prop(props, "large_step_prob")
        col.prop(props, "s1")
        col.prop(props, "s2")


class TEMPERA_RENDER_PT_light_paths(TemperaPanel, Panel):
    bl_context = "render"
    bl_label = "Light Paths"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        props = context.scene.tempera
        layout.prop(props, "use_cycles_bounces")
        row = layout.row()
        row.active = not props.use_cycles_bounces
        row.prop(props, "max_bounces")


class TEMPERA_RENDER_PT_performance(TemperaPanel, Panel):
    bl_context = "render"
    bl_label = "Performance"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(context.scene.tempera, "threads")


class TEMPERA_LIGHT_PT_light(TemperaPanel, Panel):
    """Only the lamp settings Tempera renders (see addon/export/lights.py)."""
    bl_context = "data"
    bl_label = "Light"

    @classmethod
    def poll(cls, context):
        return context.light is not None and super().poll(context)

    def draw(self, context):
        layout = self.layout
        light = context.light
        layout.row().prop(light, "type", expand=True)
        layout.use_property_split = True
        col = layout.column()
        temperature = getattr(light, "use_temperature", None)  # None: Blender 4.2
        if temperature is not None:
            row = col.row(align=True, heading="Temperature")
            row.prop(light, "use_temperature", text="")
            sub = row.row()
            sub.active = temperature
            sub.prop(light, "temperature", text="")
        col.prop(light, "color", text="Tint" if temperature else "Color")
        col = layout.column()
        col.prop(light, "energy")
        for name in ("exposure", "normalize"):  # not in Blender 4.2
            if hasattr(light, name):
                col.prop(light, name)
        col = layout.column()
        if light.type in {'POINT', 'SPOT'}:
            col.prop(light, "shadow_soft_size", text="Radius")
            col.prop(light, "use_soft_falloff")
        if light.type == 'SPOT':
            col.prop(light, "spot_size", text="Spot Size")
            col.prop(light, "spot_blend", text="Blend")
            col.prop(light, "show_cone")
        elif light.type == 'SUN':
            col.prop(light, "angle")
        elif light.type == 'AREA':
            col.prop(light, "shape")
            sub = col.column(align=True)
            if light.shape in {'RECTANGLE', 'ELLIPSE'}:
                sub.prop(light, "size", text="Size X")
                sub.prop(light, "size_y", text="Y")
            else:
                sub.prop(light, "size")
            col.prop(light, "spread")


class TEMPERA_OBJECT_PT_visibility(TemperaPanel, Panel):
    bl_context = "object"
    bl_label = "Visibility"
    bl_options = {'DEFAULT_CLOSED'}

    @classmethod
    def poll(cls, context):
        return context.object is not None and super().poll(context)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        ob = context.object
        col = layout.column(heading="Show In")
        col.prop(ob, "hide_viewport", text="Viewports", toggle=False, invert_checkbox=True)
        col.prop(ob, "hide_render", text="Renders", toggle=False, invert_checkbox=True)
        if ob.type == 'LIGHT':
            # Tempera has one flag for all bounce rays: any of the three turns it on.
            col = layout.column(heading="Ray Visibility")
            col.prop(ob, "visible_camera", text="Camera", toggle=False)
            col.prop(ob, "visible_diffuse", text="Diffuse", toggle=False)
            col.prop(ob, "visible_glossy", text="Glossy", toggle=False)
            col.prop(ob, "visible_transmission", text="Transmission", toggle=False)
            col.label(text="Diffuse, glossy and transmission act as one")


def draw_node_tree_input(layout, node_tree, input_name):
    """The node view of the Cycles output's input, which is what the exporter renders."""
    output = node_tree.get_output_node('CYCLES') if node_tree is not None else None
    if output is None:
        layout.label(text="No output node")
        return
    socket = output.inputs.get(input_name)
    if socket is None:
        layout.label(text="Incompatible output node")
        return
    layout.template_node_view(node_tree, output, socket)


class TEMPERA_MATERIAL_PT_surface(TemperaPanel, Panel):
    bl_context = "material"
    bl_label = "Surface"

    @classmethod
    def poll(cls, context):
        mat = context.material
        return mat is not None and not mat.grease_pencil and super().poll(context)

    def draw(self, context):
        self.layout.use_property_split = True
        draw_node_tree_input(self.layout, context.material.node_tree, "Surface")


class TEMPERA_WORLD_PT_surface(TemperaPanel, Panel):
    bl_context = "world"
    bl_label = "Surface"

    @classmethod
    def poll(cls, context):
        return context.world is not None and super().poll(context)

    def draw(self, context):
        self.layout.use_property_split = True
        draw_node_tree_input(self.layout, context.world.node_tree, "Surface")


class TEMPERA_WORLD_PT_preview(TemperaPanel, Panel):
    """The world preview, rendered by Tempera (no stock panel serves every engine)."""
    bl_context = "world"
    bl_label = "Preview"
    bl_options = {'DEFAULT_CLOSED'}

    @classmethod
    def poll(cls, context):
        return context.world is not None and super().poll(context)

    def draw(self, context):
        self.layout.template_preview(context.world)


def algorithm_available(identifier: str) -> bool:
    from tempera.renderer import AVAILABLE_ALGORITHMS
    return identifier.lower() in AVAILABLE_ALGORITHMS


CLASSES = (
    TEMPERA_RENDER_PT_sampling,
    TEMPERA_RENDER_PT_viewport,
    TEMPERA_RENDER_PT_metropolis,
    TEMPERA_RENDER_PT_light_paths,
    TEMPERA_RENDER_PT_performance,
    TEMPERA_LIGHT_PT_light,
    TEMPERA_OBJECT_PT_visibility,
    TEMPERA_MATERIAL_PT_surface,
    TEMPERA_WORLD_PT_preview,
    TEMPERA_WORLD_PT_surface,
)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    for panel in stock_panels():
        panel.COMPAT_ENGINES.add(ENGINE)


def unregister():
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, 'COMPAT_ENGINES', None)
        if isinstance(engines, set) and panel not in CLASSES:
            engines.discard(ENGINE)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
