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

import numpy as np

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
    p.add_argument("--pixel-filter", choices=["splat", "importance"],
                   help="splat: each sample adds into every pixel of its filter footprint "
                        "(the default: about half the noise); importance: Cycles' own "
                        "importance-sampled filter, one pixel per sample (noise that matches "
                        "Cycles' sample for sample)")
    p.add_argument("--output", action="append", metavar="PATH",
                   help=".exr (float32 RGBA) or .png (sRGB); may be repeated")
    mlt = p.add_argument_group("Metropolis (pssmlt, remlt)")
    mlt.add_argument("--levels", type=int, metavar="K", help="remlt: levels on the ladder")
    ladder = mlt.add_mutually_exclusive_group()
    ladder.add_argument("--eps-ratio", type=float, metavar="R",
                        help="remlt: geometric ladder eps_k = b * R^(k-1), k >= 1")
    ladder.add_argument("--eps", type=float, nargs="+", metavar="E",
                        help="remlt: explicit eps_1 .. eps_(K-1), as multiples of b")
    mlt.add_argument("--exchange-interval", type=int, metavar="N",
                     help="remlt: generations between exchange sweeps (0: never)")
    mlt.add_argument("--large-step", type=float, metavar="P",
                     help="large-step probability (0 allowed)")
    mlt.add_argument("--s1", type=float, help="smallest Kelemen perturbation size")
    mlt.add_argument("--s2", type=float, help="largest Kelemen perturbation size")
    mlt.add_argument("--combine", choices=["mis", "level0"],
                     help="remlt: combine all levels by MIS, or render from level 0 alone")
    mlt.add_argument("--chains", type=int, metavar="N", help="chains per worker")
    mlt.add_argument("--write-levels", metavar="PATH",
                     help="remlt: also write each level's own estimate, PATH with _level<k> "
                          "before the extension (EXR)")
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
             "max_bounces": args.max_depth, "levels": args.levels, "eps_ratio": args.eps_ratio,
             "eps": tuple(args.eps) if args.eps else None,
             "exchange_interval": args.exchange_interval, "large_step_prob": args.large_step,
             "s1": args.s1, "s2": args.s2, "combine": args.combine, "chains": args.chains,
             "pixel_filter": args.pixel_filter}
    if args.write_levels:
        given["level_images"] = True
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
    if args.write_levels:
        write_level_images(args.write_levels, renderer, metadata)
    if stats.get("acceptance"):
        print(metropolis_summary(stats))
    for path in args.output or []:
        print(f"wrote {path}")


def metropolis_summary(stats) -> str:
    levels = " ".join(f"{a:.3f}" for a in stats["acceptance"])
    swaps = " ".join(f"{a:.3f}" for a in stats.get("swap_acceptance", []))
    ess = stats.get("effective_samples") or []
    ess_text = " ".join("-" if e is None else f"{e:.0f}" for e in ess)
    return (f"  b = {stats['b']:.6g} +- {stats['b_stderr']:.2g}; "
            f"{stats['mutations_per_second'] / 1e6:.2f} M mutations/s; acceptance per level "
            f"[{levels}]; swap acceptance per pair [{swaps}]; effective samples per level "
            f"[{ess_text}]" + (f"; {stats['message']}" if stats.get("message") else ""))


def write_level_images(pattern, renderer, metadata):
    from tempera.image_io import write_exr

    levels = renderer.level_images()
    if levels is None:
        sys.stderr.write("render.py: warning: --write-levels needs --algorithm pssmlt or remlt\n")
        return
    stem, ext = os.path.splitext(pattern)
    for k, image in enumerate(levels):
        rgba = np.concatenate([image, np.ones(image.shape[:2] + (1,), np.float32)], axis=2)
        path = f"{stem}_level{k}{ext or '.exr'}"
        write_exr(path, rgba, {**metadata, "tempera:level": k})
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
