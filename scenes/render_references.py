"""Render Cycles reference images, with a per-pixel noise estimate, for the scenes.

Usage: .venv/bin/python scenes/render_references.py [--total-spp N] [--out DIR] [name ...]

Each scene is rendered RENDERS times with different seeds. The reference is the
mean of those renders, and the spread between them gives the variance of that
mean, pixel by pixel. Both go into one float32 EXR, references/<name>.exr:
channels R, G, B, A (the mean) and var.R, var.G, var.B (the variance of the mean).
"""

import argparse
import os
import sys
import tempfile
import time

import bpy
import numpy as np

sys.path.append(os.path.join(bpy.utils.resource_path('LOCAL'),
                             'python/lib/python3.11/site-packages'))
import OpenImageIO as oiio  # noqa: E402  (ships inside bpy, found only via the path above)

from unbiased_cycles import make_cycles_unbiased  # noqa: E402  (beside this script)

SCENES_DIR = os.path.dirname(os.path.abspath(__file__))
REFERENCES_DIR = os.path.join(SCENES_DIR, "references")
SCENE_NAMES = ["cornell_area", "cornell_emissive", "glossy", "glass", "lamps", "instances",
               "caustic", "indirect_door", "glossy_interreflection"]

RENDERS = 8                 # independent renders per scene, for the variance estimate
DEFAULT_TOTAL_SPP = 2048    # when the scene does not store tempera_reference_spp
CHANNELS = ("R", "G", "B", "A", "var.R", "var.G", "var.B")


def open_scene(name):
    bpy.ops.wm.open_mainfile(filepath=os.path.join(SCENES_DIR, f"{name}.blend"))
    return bpy.context.scene


def prepare_for_reference(scene, spp):
    """Unbiased, deterministic-per-seed Cycles on every core, writing float EXRs.
    The .blend already holds these settings; they are repeated so an edited file
    cannot silently weaken a reference."""
    scene.render.threads_mode = 'AUTO'
    make_cycles_unbiased(scene, spp)
    scene.cycles.use_animated_seed = False

    image = scene.render.image_settings
    image.file_format = 'OPEN_EXR'
    image.color_mode = 'RGBA'
    image.color_depth = '32'
    image.exr_codec = 'NONE'


def render_with_seed(scene, seed, directory):
    """One Cycles render, read back as float32 (height, width, RGBA), top row first."""
    scene.cycles.seed = seed
    scene.render.filepath = os.path.join(directory, f"seed{seed}.exr")
    bpy.ops.render.render(write_still=True)
    return read_rgba(scene.render.filepath)


def read_rgba(path):
    image = oiio.ImageInput.open(path)
    if image is None:
        raise RuntimeError(f"cannot read {path}: {oiio.geterror()}")
    names = list(image.spec().channelnames)
    pixels = image.read_image(format='float')
    image.close()
    # Cycles names its channels R, G, B, A; select them by name, not position.
    return pixels[..., [names.index(c) for c in "RGBA"]]


def mean_and_variance_of_mean(renders):
    """Sample mean over the renders, and its variance: sample variance / count."""
    stack = np.stack(renders).astype(np.float64)
    mean = stack.mean(axis=0)
    variance_of_mean = stack[..., :3].var(axis=0, ddof=1) / len(renders)
    return mean, variance_of_mean


def write_reference(path, mean, variance_of_mean, metadata):
    height, width, _ = mean.shape
    spec = oiio.ImageSpec(width, height, len(CHANNELS), "float")
    spec.channelnames = CHANNELS
    spec.attribute("compression", "zip")
    for key, value in metadata.items():
        spec.attribute(f"tempera:{key}", value)
    # OpenImageIO refuses arrays whose channels are not contiguous in memory.
    pixels = np.ascontiguousarray(np.concatenate([mean, variance_of_mean], axis=-1),
                                  dtype=np.float32)
    output = oiio.ImageOutput.create(path)
    if output is None or not output.open(path, spec):
        raise RuntimeError(f"cannot open {path}: {oiio.geterror()}")
    written = output.write_image(pixels)
    error = output.geterror()
    output.close()
    if not written:
        raise RuntimeError(f"cannot write {path}: {error}")


def render_reference(name, total_spp=None, out_dir=REFERENCES_DIR):
    scene = open_scene(name)
    total_spp = total_spp or int(scene.get("tempera_reference_spp", DEFAULT_TOTAL_SPP))
    spp = max(1, total_spp // RENDERS)
    prepare_for_reference(scene, spp)

    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as directory:
        renders = [render_with_seed(scene, seed, directory) for seed in range(RENDERS)]
    seconds = time.perf_counter() - start

    mean, variance_of_mean = mean_and_variance_of_mean(renders)
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, f"{name}.exr")
    write_reference(path, mean, variance_of_mean, {
        "scene": name,
        "spp_per_render": spp,
        "renders": RENDERS,
        "total_spp": spp * RENDERS,
        "seeds": f"0..{RENDERS - 1}",
        "blender_version": bpy.app.version_string,
        "render_time_s": float(seconds),
    })
    report(name, mean, variance_of_mean, seconds)


def report(name, mean, variance_of_mean, seconds):
    """Image mean, and the relative standard error of that mean per pixel, averaged."""
    rgb = mean[..., :3]
    image_mean = rgb.mean(axis=(0, 1))
    relative_error = np.sqrt(variance_of_mean).mean(axis=(0, 1)) / np.maximum(image_mean, 1e-12)
    print(f"{name}: mean RGB {np.round(image_mean, 4)}, "
          f"mean relative std. error {np.round(relative_error, 4)}, {seconds:.1f} s",
          flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=SCENE_NAMES)
    parser.add_argument("--total-spp", type=int,
                        help="override the scene's tempera_reference_spp (for quick looks)")
    parser.add_argument("--out", default=REFERENCES_DIR,
                        help="output folder (default: references/ next to this script)")
    args = parser.parse_args()
    for name in args.names:
        render_reference(name, args.total_spp, args.out)


if __name__ == "__main__":
    main()
