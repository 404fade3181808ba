"""Render a .blend with Tempera, headless.

    blender -b scene.blend -P render.py -- [OPTIONS]      (Blender has opened the file)
    python render.py scene.blend [OPTIONS]                (with the pip bpy module)

Both forms run the same code below. The scene's Tempera settings (Render Properties) are
the defaults, and the options given here override them, so that with no options this
renders what F12 renders. Exit status: 0 on success, 2 for bad options or a missing file,
1 for a scene that cannot render; the reason is printed on one line.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)


def parse_args(argv, scene_from_blender: bool):
    p = argparse.ArgumentParser(
        prog="render.py", description="Render a .blend file with Tempera.",
        epilog="Options left out take the scene's Tempera settings (64 samples in a scene "
               "that never set them). At most one of --time and --spp may be given.")
    if not scene_from_blender:
        p.add_argument("scene", help="the .blend file to render")
    p.add_argument("--algorithm", choices=["pt", "pssmlt", "remlt"])
    budget = p.add_mutually_exclusive_group()
    budget.add_argument("--time", type=float, metavar="SECONDS", help="time budget")
    budget.add_argument("--spp", type=int, metavar="N", help="samples per pixel")
    p.add_argument("--seed", type=int)
    p.add_argument("--threads", type=int, help="worker threads (0: one per core)")
    p.add_argument("--max-depth", type=int, metavar="BOUNCES",
                   help="maximum bounces, with the meaning of Cycles' max_bounces")
    p.add_argument("--output", action="append", metavar="PATH",
                   help=".exr (float32 RGBA) or .png (sRGB); may be repeated")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    for path in args.output or []:
        if os.path.splitext(path)[1].lower() not in (".exr", ".png"):
            p.error(f"--output {path}: the extension must be .exr or .png")
    return args


class ProgressBar:
    """A one-line progress bar on stderr."""

    def __init__(self, enabled: bool):
        self.enabled = enabled and sys.stderr is not None

    def __call__(self, fraction, renderer):
        if not self.enabled:
            return
        s = renderer.stats()
        width = 30
        filled = int(round(fraction * width))
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f}% "
                         f"{s['elapsed']:6.1f}s {s['spp']:7.1f} spp "
                         f"{s['rays_per_second'] / 1e6:5.2f} Mrays/s")
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write("\n")


def overrides(args) -> dict:
    """The RenderSettings fields the command line sets; the scene's settings fill the rest."""
    given = {"algorithm": args.algorithm, "seed": args.seed, "threads": args.threads,
             "max_bounces": args.max_depth}
    values = {k: v for k, v in given.items() if v is not None}
    if args.spp is not None or args.time is not None:  # replaces the scene's Stop After
        values.update(spp=args.spp, time=args.time)
    return values


def ensure_tempera():
    """Register the add-on where Tempera is not installed (the pip bpy module, say), so that
    a file saved with the Tempera engine opens without complaint and its settings are read."""
    import bpy
    if not hasattr(bpy.types.Scene, "tempera"):
        import addon
        addon.register()


def fail(message: str, status: int = 1):
    sys.stderr.write(f"render.py: error: {message}\n")
    sys.exit(status)


def main():
    scene_from_blender = "--" in sys.argv
    argv = sys.argv[sys.argv.index("--") + 1:] if scene_from_blender else sys.argv[1:]
    args = parse_args(argv, scene_from_blender)

    if not scene_from_blender and not os.path.isfile(args.scene):
        fail(f"no such file: {args.scene}", 2)
    import bpy
    from addon.export.render_depsgraph import export_for_render
    from addon.settings import render_settings
    from tempera.image_io import write_exr, write_png
    from tempera.renderer import Renderer
    from tempera.scene_data import SceneError

    ensure_tempera()
    if not scene_from_blender:
        try:
            bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.scene), load_ui=False)
        except RuntimeError as e:
            fail(f"cannot open {args.scene}: {str(e).strip().splitlines()[-1]}", 2)
    blend_name = os.path.basename(bpy.data.filepath) or "untitled"

    scene = bpy.context.scene
    settings = render_settings(scene.tempera, frame=scene.frame_current, **overrides(args))
    t0 = time.perf_counter()
    try:
        data = export_for_render(scene)
        export_seconds = time.perf_counter() - t0
        for w in data.warnings:
            sys.stderr.write(f"render.py: warning: {w}\n")
        renderer = Renderer(data, settings)
    except SceneError as e:
        fail(f"{blend_name}: {e}")
    if not renderer.scene.has_light:
        sys.stderr.write(f"render.py: warning: {blend_name} has no lights: the image is black\n")

    bar = ProgressBar(not args.quiet)
    try:
        snap = renderer.run(progress=bar)
    except KeyboardInterrupt:
        renderer.cancel()
        renderer.wait()
        snap = renderer.snapshot()
        sys.stderr.write("\nrender.py: interrupted; writing the partial image\n")
    finally:
        bar.close()
    stats = renderer.stats()
    metadata = {"tempera:" + k: v for k, v in renderer.settings_dict().items() if v is not None}
    metadata.update({"tempera:" + k: v for k, v in stats.items()})
    metadata["tempera:scene"] = blend_name
    metadata["tempera:export_seconds"] = export_seconds
    metadata["Software"] = "Tempera"
    for path in args.output or []:
        if path.lower().endswith(".exr"):
            write_exr(path, snap.image, metadata, extra={"variance": snap.variance})
        else:
            write_png(path, snap.image)
    print(f"{blend_name}: {stats['algorithm']} {stats['spp']:.1f} spp in {stats['elapsed']:.2f} s "
          f"(export {export_seconds:.2f} s), {stats['samples_per_second'] / 1e6:.2f} M samples/s, "
          f"{stats['rays_per_second'] / 1e6:.2f} M rays/s, mean RGB "
          f"{' '.join(f'{v:.4f}' for v in snap.image[..., :3].mean(axis=(0, 1)))}"
          + (f", {stats['rejected_paths']} non-finite paths rejected" if stats["rejected_paths"] else ""))
    for path in args.output or []:
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
