"""The Cycles settings every comparison with Tempera uses: fixed samples on the CPU, and
nothing that trades bias for noise (no denoising, adaptive sampling or clamping)."""


def make_cycles_unbiased(scene, samples: int) -> None:
    scene.render.engine = 'CYCLES'
    cycles = scene.cycles
    cycles.device = 'CPU'
    cycles.samples = samples
    cycles.use_denoising = False
    cycles.use_adaptive_sampling = False
    cycles.sample_clamp_direct = 0.0
    cycles.sample_clamp_indirect = 0.0
    cycles.blur_glossy = 0.0  # Filter Glossy blurs glossy paths: biased (Tempera warns)


def float_exr_output(scene, width: int, height: int) -> None:
    """Renders of width x height pixels (at 100%), saved as 32-bit float EXR: the form every
    comparison reads back."""
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = 'OPEN_EXR'
    scene.render.image_settings.color_depth = '32'
