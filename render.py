"""Render a .blend with Tempera, headless.

    blender -b scene.blend -P render.py -- [OPTIONS]      (Blender has opened the file)
    python render.py scene.blend [OPTIONS]                (with the pip bpy module)

Both forms run the same code below. The scene's Tempera settings (Render Properties) are
the defaults, and the options given here override them, so that with no options this
renders what F12 renders. Exit status: 0 on success; 2 for bad options, a missing or bad
.blend, or an output path that cannot be written (all found before the render); 1 for a
scene that cannot render or a write that fails; 130 after Ctrl-C (with the partial image
written if the render had begun). Every failure is one line on stderr, without traceback.
"""
from __future__ import annotations

import signal


class Interrupts:
    """Ctrl-C, taken when it is safe. Python's default turns SIGINT into a KeyboardInterrupt
    wherever the main thread is, and inside `import bpy` or a load of the .blend that leaves
    Blender half-initialised (a segfault at exit) or is swallowed by a bpy handler. Here
    the first Ctrl-C is only recorded: render.py stops before the render if it is still
    loading, or stops the render and writes the partial image. A second one ends the
    process at once (writes are atomic: no file is left half-written)."""

    def __init__(self):
        self.pending = False
        signal.signal(signal.SIGINT, self._handle)

    def _handle(self, signum, frame):
        self.pending = True
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    def check(self, when: str):
        if self.pending:
            fail(f"interrupted {when}; nothing was rendered", EXIT_INTERRUPTED)


# First of all: a Ctrl-C during the imports below is taken too. The --workers cluster's
# processes run this line as well (multiprocessing's spawn imports this file as
# __mp_main__), so a terminal's Ctrl-C to the process group leaves them alive until the
# client has stopped them and gathered their films.
INTERRUPTS = Interrupts()

import argparse  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)


# Exit statuses (README.md lists them too).
EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class Usage(Exception):
    """A bad option or input file: exit status 2, with this one-line message."""


class OneLineParser(argparse.ArgumentParser):
    def error(self, message):  # argparse prints the whole usage first: one line is enough
        raise Usage(f"{message} (see --help)")


def integer(low, high):
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: '{text}'") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value} is outside {low} .. {high}")
        return value
    return parse


def number(low, high, low_open=False):
    """A finite float in [low, high] (or (low, high] with low_open)."""
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: '{text}'") from None
        if not math.isfinite(value) or value > high or value < low or (low_open and value == low):
            bound = f"({low:g}, {high:g}]" if low_open else f"[{low:g}, {high:g}]"
            raise argparse.ArgumentTypeError(f"{text} is outside {bound}")
        return value
    return parse


def parse_args(argv, scene_from_blender: bool):
    from tempera import renderer as limits  # pure Python: no scene, no bpy

    p = OneLineParser(
        prog="render.py", description="Render a .blend file with Tempera.",
        epilog="Options left out take the scene's Tempera settings (64 samples in a scene "
               "that never set them). At most one of --time and --spp may be given. Exit "
               "status: 0 done, 1 the scene cannot render or an output cannot be written, "
               "2 bad options or input file, 130 interrupted (the partial image is written).")
    if not scene_from_blender:
        p.add_argument("scene", help="the .blend file to render")
    p.add_argument("--algorithm", choices=["pt", "bdpt", "pssmlt", "remlt"])
    budget = p.add_mutually_exclusive_group()
    budget.add_argument("--time", type=number(0, limits.MAX_TIME, low_open=True),
                        metavar="SECONDS", help="time budget")
    budget.add_argument("--spp", type=integer(1, limits.MAX_SPP), metavar="N",
                        help="samples per pixel")
    p.add_argument("--seed", type=integer(0, limits.MAX_SEED))
    p.add_argument("--threads", type=integer(0, limits.MAX_THREADS),
                   help="worker threads (0: one per core)")
    p.add_argument("--max-depth", type=integer(0, limits.MAX_BOUNCES), metavar="BOUNCES",
                   help="maximum bounces, with the meaning of Cycles' max_bounces")
    p.add_argument("--pixel-filter", choices=["splat", "importance"],
                   help="splat: each sample adds into every pixel of its filter footprint "
                        "(the default: about half the noise); importance: Cycles' own "
                        "importance-sampled filter, one pixel per sample (noise that matches "
                        "Cycles' sample for sample)")
    p.add_argument("--output", action="append", metavar="PATH",
                   help=".exr (float32 RGBA) or .png (8-bit, the scene's colour management); may be repeated")
    bidir = p.add_argument_group("Bidirectional path tracing (bdpt)")
    bidir.add_argument("--mis", choices=["power", "balance"],
                       help="the heuristic that weights the connection strategies (default power)")
    bidir.add_argument("--write-strategies", metavar="PATH",
                       help="also write each strategy's own image (paths of up to 5 segments), "
                            "PATH with _s<s>_t<t> before the extension (.exr, or .png through "
                            "the display transform); they sum to the image's paths of that length")
    mlt = p.add_argument_group("Metropolis (pssmlt, remlt)")
    mlt.add_argument("--levels", type=integer(1, limits.MAX_LEVELS), metavar="K",
                     help="remlt: levels on the ladder")
    ladder = mlt.add_mutually_exclusive_group()
    ladder.add_argument("--eps-ratio", type=number(0, 1e6, low_open=True), metavar="R",
                        help="remlt: geometric ladder eps_k = b * R^(k-1), k >= 1")
    ladder.add_argument("--eps", type=number(0, 1e30, low_open=True), nargs="+", metavar="E",
                        help="remlt: explicit eps_1 .. eps_(K-1), as multiples of b")
    mlt.add_argument("--exchange-interval", type=integer(0, 2**31 - 1), metavar="N",
                     help="remlt: generations between exchange sweeps (0: never)")
    mlt.add_argument("--large-step", type=number(0, 1), metavar="P",
                     help="large-step probability (0 allowed)")
    mlt.add_argument("--s1", type=number(0, 0.5, low_open=True),
                     help="smallest Kelemen perturbation size")
    mlt.add_argument("--s2", type=number(0, 0.5, low_open=True),
                     help="largest Kelemen perturbation size")
    mlt.add_argument("--combine", choices=["mis", "level0"],
                     help="remlt: combine all levels by MIS, or render from level 0 alone")
    mlt.add_argument("--chains", type=integer(1, limits.MAX_CHAINS), metavar="N",
                     help="chains per worker")
    mlt.add_argument("--independent-level", action="store_true", default=None, help="remlt: the hottest level samples independently (eps = inf), as the path tracer; --eps inf does so explicitly")
    mlt.add_argument("--independent-share", type=number(0, 1), metavar="S", help="remlt, with --independent-level: the share of all paths the independent level draws")
    mlt.add_argument("--metropolis-weight", type=number(0, 1000, low_open=True), metavar="W", help="remlt, with --independent-level: a Metropolis sample counts as W independent paths when the levels are combined (unbiased at any W > 0; lower trusts the path tracer's paths more)")
    mlt.add_argument("--auto-split", action=argparse.BooleanOptionalAction, default=None, help="remlt, with --independent-level: after 32 generations choose the independent level's share of the paths (up to 90%%) and each level's combination weight from the render's own statistics (on by default; --independent-share or --metropolis-weight fix the split instead)")
    mlt.add_argument("--adapt-rounds", type=integer(0, 20), metavar="R", help="remlt: pilot rounds (~5%% of the samples, discarded) that place the levels at equal swap rejection")
    mlt.add_argument("--target-acceptance", type=number(0, 1), metavar="A", help="remlt, with --adapt-rounds: each level's step size moves toward this acceptance (0: off)")
    mlt.add_argument("--write-levels", metavar="PATH",
                     help="remlt: also write each level's own estimate, PATH with _level<k> "
                          "before the extension (.exr, or .png through the display transform)")
    add_cluster_options(p, limits)
    # Passes and denoising (addon/passes.py, tempera/denoise.py).
    p.add_argument("--denoise", action="store_true",
                   help="denoise the image with Intel Open Image Denoise (pip pyoidn), guided "
                        "by the albedo and normal passes")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    check_option_values(args)
    return args


def add_cluster_options(p, limits):
    """Rendering on a Dask cluster (tempera.cluster, docs/CLUSTER.md), and animations."""
    cluster = p.add_argument_group("Cluster and animation (docs/CLUSTER.md)")
    where = cluster.add_mutually_exclusive_group()
    where.add_argument("--workers", type=integer(1, limits.MAX_THREADS), metavar="N",
                       help="render on a new local Dask cluster of N worker processes (with "
                            "--threads T, T threads each; otherwise the cores shared out)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="render on the Dask cluster whose scheduler is at ADDRESS "
                            "(tcp://host:8786), on every worker it has")
    cluster.add_argument("--frames", type=frame_range, metavar="A..B",
                         help="render frames A to B, each output path named as Blender names "
                              "frames (a run of # becomes the frame number, else 4 digits are "
                              "appended); with --workers or --scheduler the frames are spread "
                              "over the cluster")


def frame_range(text):
    first, sep, last = text.partition("..")
    try:
        a, b = int(first), int(last if sep else first)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a frame range A..B: '{text}'") from None
    if b < a:
        raise argparse.ArgumentTypeError(f"the range {text} is empty (B before A)")
    if max(abs(a), abs(b)) > 1048574:  # Blender's MAXFRAME
        raise argparse.ArgumentTypeError(f"{text} is beyond Blender's frames")
    return range(a, b + 1)


def check_option_values(args):
    """The options together, before any scene is loaded: what RenderSettings refuses
    whatever the scene holds (s1 > s2, an eps list that does not fit --levels, ...). A
    setting not given takes a value that cannot conflict, since the scene supplies it."""
    from tempera.renderer import RenderSettings
    from tempera.scene_data import SceneError

    given = overrides(args)
    given.setdefault("spp", None if given.get("time") else 1)
    if args.s1 is not None and args.s2 is None:
        given["s2"] = 0.5
    if args.s2 is not None and args.s1 is None:
        given["s1"] = args.s2
    if args.eps is not None:
        given.setdefault("levels", len(args.eps) + 1)
        given.setdefault("algorithm", "remlt")
    try:
        RenderSettings(**given).validate()
    except SceneError as e:
        raise Usage(str(e)) from None
    for path in args.output or []:
        if os.path.splitext(path)[1].lower() not in (".exr", ".png"):
            raise Usage(f"--output {path}: the extension must be .exr or .png")
    for option, path in (("--write-levels", args.write_levels), ("--write-strategies", args.write_strategies)):
        if path and os.path.splitext(path)[1].lower() not in ("", ".exr", ".png"):
            raise Usage(f"{option} {path}: the extension must be .exr or .png")
        if path and (args.workers or args.scheduler or args.frames):
            raise Usage(f"{option} renders one frame in one process: leave out "
                        "--workers, --scheduler and --frames")


def check_outputs(args):
    """Every output path must be writable before the render starts, so that no render is
    lost to a typo: a missing directory is created; a directory, a path under a regular
    file or a directory that refuses a file is an error naming the path."""
    from tempera.image_io import check_writable

    paths = [("--output", path) for path in args.output or []]
    if args.write_levels:
        paths.append(("--write-levels", args.write_levels))
    if args.write_strategies:
        paths.append(("--write-strategies", args.write_strategies))
    for option, path in paths:
        try:
            check_writable(path)
        except OSError as e:
            raise Usage(f"{option} {path}: {e}") from None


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
             "pixel_filter": args.pixel_filter, "mis": args.mis,
             "independent_level": args.independent_level, "independent_share": args.independent_share,
             "adapt_rounds": args.adapt_rounds, "target_acceptance": args.target_acceptance,
             "metropolis_weight": args.metropolis_weight, "auto_split": args.auto_split}
    if args.write_levels:
        given["level_images"] = True
    if args.write_strategies:
        given["strategy_images"] = True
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


def fail(message: str, status: int = EXIT_FAILED):
    sys.stderr.write(f"render.py: error: {message}\n")
    sys.stderr.flush()
    sys.exit(status)


def warn(message: str):
    sys.stderr.write(f"render.py: warning: {message}\n")


def main():
    interrupts = INTERRUPTS
    scene_from_blender = "--" in sys.argv
    argv = sys.argv[sys.argv.index("--") + 1:] if scene_from_blender else sys.argv[1:]
    try:
        args = parse_args(argv, scene_from_blender)
        if not scene_from_blender and not os.path.isfile(args.scene):
            raise Usage(f"no such file: {args.scene}")
        check_outputs(args)
    except Usage as e:
        fail(str(e), EXIT_USAGE)
    interrupts.check("before loading the scene")
    try:
        status = render(args, scene_from_blender, interrupts)
    except MemoryError as e:  # std::bad_alloc from the core, or numpy's
        fail(f"out of memory{': ' + str(e) if str(e) else ''}; lower the resolution, spp, "
             "chains, threads or max bounces")
    except Exception as e:  # noqa: BLE001 - a bug: one line, the traceback on request
        if os.environ.get("TEMPERA_TRACEBACK"):
            raise
        fail(f"internal error: {type(e).__name__}: {e} (TEMPERA_TRACEBACK=1 shows where)")
    sys.exit(status)


def render(args, scene_from_blender: bool, interrupts: Interrupts) -> int:
    import bpy
    from addon.export.render_depsgraph import export_for_render
    from addon.passes import compute_passes
    from addon.settings import render_settings
    from tempera.metadata import render_metadata
    from tempera.renderer import Renderer
    from tempera.scene_data import SceneError

    ensure_tempera()
    if not scene_from_blender:
        try:
            bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.scene), load_ui=False)
        except RuntimeError as e:
            fail(f"cannot open {args.scene}: {str(e).strip().splitlines()[-1]}", EXIT_USAGE)
    blend_name = os.path.basename(bpy.data.filepath) or "untitled"
    interrupts.check("while loading the scene")

    scene = bpy.context.scene
    settings = render_settings(scene.tempera, frame=scene.frame_current, **overrides(args))
    try:
        settings.validate()  # the options with the scene's own settings
    except SceneError as e:
        fail(f"{blend_name}: {e}", EXIT_USAGE)
    client = cluster_client(args, blend_name, interrupts) if args.workers or args.scheduler else None
    if args.frames:
        return render_frames(args, scene, blend_name, client, interrupts)
    t0 = time.perf_counter()
    data = None
    try:
        data = export_for_render(scene)
        export_seconds = time.perf_counter() - t0
        renderer = Renderer(data, settings) if client is None else cluster_render(data, settings, client)
    except SceneError as e:
        print_warnings(data)
        fail(f"{blend_name}: {e}")
    print_warnings(data)  # the exporter's, the scene check's and the lamps'
    has_light = renderer.scene.has_light if client is None else renderer.has_light
    if not has_light:
        warn(f"{blend_name} has no lights and a black world: the image is black")
    interrupts.check("before rendering")

    bar = ProgressBar(not args.quiet)
    renderer.start()
    next_progress = time.perf_counter()
    failure = None  # a worker's error: the partial image is still written
    try:
        while not renderer.wait(0.05):
            if interrupts.pending:
                renderer.cancel()
                renderer.wait()
                break
            if time.perf_counter() >= next_progress:
                bar(renderer.progress(), renderer)
                next_progress += 0.5
        if not interrupts.pending:
            bar(1.0, renderer)
    except Exception as e:  # noqa: BLE001
        failure = e
        renderer.cancel()
        try:  # wait() joins every worker before it raises: the films are read after that
            renderer.wait()
        except Exception:  # noqa: BLE001 - the first error is the one reported
            pass
    finally:
        bar.close()
    if interrupts.pending:
        sys.stderr.write("render.py: interrupted; writing the partial image\n")
    elif failure is not None:
        sys.stderr.write("render.py: the render failed; writing the partial image\n")
    snap = renderer.snapshot()
    stats = renderer.stats()
    metadata = render_metadata(renderer, stats, blend_name, export_seconds)
    # Render passes and the film's alpha (addon/passes.py), then denoising (tempera/denoise.py).
    passes = compute_passes(getattr(renderer, "scene", None) or data, bpy.context.view_layer,
                            seed=settings.seed, guides=args.denoise)
    if "Alpha" in passes:
        snap.image[..., 3] = passes.pop("Alpha")[..., 0]
    if args.denoise:
        from tempera.denoise import DenoiserMissing, denoise
        try:
            snap.image[..., :3] = denoise(snap.image, passes["Denoising Albedo"],
                                          passes["Denoising Normal"])
        except DenoiserMissing as e:
            fail(str(e))
        metadata["tempera:denoised"] = "oidn"
    if stats.get("message"):
        warn(stats["message"])
    if stats.get("cluster_message"):
        warn(stats["cluster_message"])
    pngs = [p for p in (args.output or []) + [args.write_levels or "", args.write_strategies or ""]
            if p.lower().endswith(".png")]
    view = display_view_or_fail(scene, blend_name) if pngs else None
    written = write_outputs(args.output or [], snap, metadata, view, passes)
    if args.write_levels:
        try:
            written += write_level_images(args.write_levels, renderer, metadata, view)
        except OSError as e:
            fail(str(e))
    if args.write_strategies:
        try:
            written += write_strategy_images(args.write_strategies, renderer, metadata, view)
        except OSError as e:
            fail(str(e))
    close_client(client)
    print(summary(blend_name, stats, export_seconds, snap))
    if stats.get("acceptance"):
        print(metropolis_summary(stats))
    for path in written:
        print(f"wrote {path}")
    if failure is not None:
        raise failure
    return EXIT_INTERRUPTED if interrupts.pending else EXIT_OK


def write_outputs(paths, snap, metadata, view, passes=None) -> list:
    """Writes the image to each path (an EXR with its variance and the passes as layers,
    a PNG through the display transform); returns the paths."""
    from tempera.color_management import write_display_png
    from tempera.image_io import write_exr

    written = []
    try:
        for path in paths:
            if path.lower().endswith(".exr"):
                write_exr(path, snap.image, metadata, extra={"variance": snap.variance, **(passes or {})})
            else:
                write_display_png(path, snap.image, view)
            written.append(path)
    except OSError as e:
        fail(str(e))
    return written


def cluster_client(args, blend_name, interrupts):
    """A Dask client: to --scheduler, or to a new LocalCluster of --workers processes. A
    Ctrl-C reaches the worker processes too (one process group) and can fail their start."""
    from tempera.cluster import ClusterError, connect

    try:
        client = connect(args.scheduler, args.workers, threads_per_worker=args.threads or None)
    except ClusterError as e:
        fail(f"{blend_name}: {e}")
    except Exception as e:  # noqa: BLE001 - a LocalCluster that cannot start
        interrupts.check("while the cluster started")
        fail(f"{blend_name}: cannot start a local Dask cluster: {type(e).__name__}: {e}")
    interrupts.check("while the cluster started")
    return client


def close_client(client):
    if client is None:
        return
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:  # the LocalCluster render.py started
        cluster.close()


def cluster_render(data, settings, client):
    from tempera.cluster import ClusterRender

    renderer = ClusterRender(data, settings, client)
    renderer.prepare()  # the scene travels, each share is built: its errors come here
    return renderer


def frame_path(scene, path: str, frame: int) -> str:
    """An output path for one frame as Blender names it: Blender's own frame_path on the
    path less its extension (a run of # becomes the zero-padded frame, else 4 digits are
    appended), the extension put back."""
    stem, ext = os.path.splitext(path)
    r = scene.render
    kept = r.filepath, r.use_file_extension
    try:
        r.filepath, r.use_file_extension = stem, False
        named = r.frame_path(frame=frame)
    finally:
        r.filepath, r.use_file_extension = kept
    return (named if os.path.isabs(stem) else os.path.relpath(named)) + ext


def render_frames(args, scene, blend_name, client, interrupts) -> int:
    """--frames: each frame exported in turn (its own seed, as the engine's animation
    seed), rendered here or, with a cluster, one frame per task over the cluster, and
    written as it finishes."""
    from addon.export.render_depsgraph import export_for_render
    from addon.settings import render_settings
    from tempera.renderer import Renderer
    from tempera.scene_data import SceneError

    view = (display_view_or_fail(scene, blend_name)
            if any(p.lower().endswith(".png") for p in args.output or []) else None)
    failed = []

    def exported():
        for frame in args.frames:
            if interrupts.pending:
                fail(f"interrupted before frame {frame}; the frames before it are written",
                     EXIT_INTERRUPTED)
            scene.frame_set(frame)
            settings = render_settings(scene.tempera, frame=frame, **overrides(args))
            try:
                settings.validate()
                data = export_for_render(scene)
            except SceneError as e:
                failed.append(frame)
                warn(f"{blend_name}: frame {frame}: {e}")
                continue
            print_warnings(data)
            yield frame, data, settings

    def write(frame, result):
        snap = result.snapshot()
        stats = result.stats()
        metadata = {"tempera:" + k: v for k, v in stats.items() if not isinstance(v, dict)}
        metadata.update({"tempera:scene": blend_name, "tempera:frame": frame, "Software": "Tempera"})
        paths = [frame_path(scene, p, frame) for p in args.output or []]
        written = write_outputs(paths, snap, metadata, view)
        print(f"{blend_name}: frame {frame}: {stats['algorithm']} {stats['spp']:.1f} spp in "
              f"{stats['elapsed']:.2f} s" + "".join(f", wrote {p}" for p in written))

    if client is not None:
        from tempera.cluster import render_frames as spread

        for frame, message in spread(client, exported(), write):
            failed.append(frame)
            warn(f"{blend_name}: frame {frame} failed: {message}")
        close_client(client)
    else:
        for frame, data, settings in exported():
            try:
                renderer = Renderer(data, settings)
            except SceneError as e:
                failed.append(frame)
                warn(f"{blend_name}: frame {frame}: {e}")
                continue
            renderer.start()
            while not renderer.wait(0.05):
                if interrupts.pending:
                    renderer.cancel()
            write(frame, renderer)
    if failed:
        fail(f"{blend_name}: {len(failed)} of {len(args.frames)} frames failed: "
             f"{', '.join(map(str, sorted(failed)))}")
    return EXIT_OK


def print_warnings(data):
    for w in (data.warnings if data is not None else []):
        warn(w)


def summary(blend_name, stats, export_seconds, snap) -> str:
    mean = snap.image[..., :3].mean(axis=(0, 1), dtype=np.float64)
    return (f"{blend_name}: {stats['algorithm']} {stats['spp']:.1f} spp in {stats['elapsed']:.2f} s "
            f"(export {export_seconds:.2f} s), {stats['samples_per_second'] / 1e6:.2f} M samples/s, "
            f"{stats['rays_per_second'] / 1e6:.2f} M rays/s, mean RGB "
            f"{' '.join(f'{v:.4g}' for v in mean)}"
            + (f", {stats['rejected_paths']} non-finite paths rejected" if stats["rejected_paths"] else ""))


def metropolis_summary(stats) -> str:
    levels = " ".join(f"{a:.3f}" for a in stats["acceptance"])
    swaps = " ".join(f"{a:.3f}" for a in stats.get("swap_acceptance", []))
    ess = stats.get("effective_samples") or []
    ess_text = " ".join("-" if e is None else f"{e:.0f}" for e in ess)
    return (f"  b = {stats['b']:.6g} +- {stats['b_stderr']:.2g}; "
            f"{stats['mutations_per_second'] / 1e6:.2f} M mutations/s; acceptance per level "
            f"[{levels}]; swap acceptance per pair [{swaps}]; effective samples per level "
            f"[{ess_text}]; barrier {stats.get('barrier', 0):.2f}, {stats.get('tempered_restarts', 0)} restarts, {stats.get('round_trips_per_second', 0):.0f} round trips/s"
            + (f"; automatic split: independent share {share:.2f}, weights per level "
               f"[{' '.join(f'{w:.2f}' for w in stats.get('mis_weights', []))}]"
               if (share := stats.get("independent_share")) is not None else "")
            + (f"; {stats['message']}" if stats.get("message") else ""))


def display_view_or_fail(scene, blend_name):
    """The scene's colour management for PNGs (addon/view_settings.py)."""
    from addon.view_settings import display_view

    try:
        return display_view(scene, lambda w: sys.stderr.write(f"render.py: warning: {w}\n"))
    except (ValueError, ImportError) as e:
        fail(f"{blend_name}: colour management: {e}")


def write_level_images(pattern, renderer, metadata, view) -> list:
    levels = renderer.level_images()
    if levels is None:
        warn("--write-levels needs --algorithm pssmlt or remlt; no level images written")
        return []
    stem, ext = os.path.splitext(pattern)
    return write_images([(f"{stem}_level{k}{ext or '.exr'}", image, {"tempera:level": k})
                         for k, image in enumerate(levels)], metadata, view)


def write_strategy_images(pattern, renderer, metadata, view) -> list:
    strategies = renderer.strategy_images()
    if strategies is None:
        warn("--write-strategies needs --algorithm bdpt; no strategy images written")
        return []
    stem, ext = os.path.splitext(pattern)
    return write_images([(f"{stem}_s{s}_t{t}{ext or '.exr'}", image, {"tempera:strategy": f"s={s} t={t}"})
                         for (s, t), image in strategies.items()], metadata, view)


def write_images(images, metadata, view) -> list:
    """Writes (path, (H, W, 3) image, extra metadata) triples; returns the paths."""
    from tempera.color_management import write_display_png
    from tempera.image_io import write_exr

    written = []
    for path, image, extra in images:
        rgba = np.concatenate([image, np.ones(image.shape[:2] + (1,), np.float32)], axis=2)
        if path.lower().endswith(".png"):
            write_display_png(path, rgba, view)
        else:
            write_exr(path, rgba, {**metadata, **extra})
        written.append(path)
    return written


if __name__ == "__main__":
    main()
