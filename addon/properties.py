"""Tempera's render settings, stored on the scene as scene.tempera.

Names match tempera.renderer.RenderSettings fields where they have one (settings.py maps
the rest), and defaults are RenderSettings' own, with render.py's 64 samples; the bounce
limit follows Cycles' Light Paths unless the user turns that off (then 12, Cycles' default).
"""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty

ALGORITHMS = [
    ('PT', "Path Tracing",
     "Unidirectional path tracing with light sampling and MIS. The most samples per second, "
     "and noise that is even and uncorrelated; slow to clean up light that arrives through "
     "narrow paths (caustics, light through a gap)"),
    ('BDPT', "Bidirectional",
     "Bidirectional path tracing: a camera subpath and a light subpath per sample, joined "
     "in every possible way and weighted by multiple importance sampling. Finds light "
     "through gaps and caustics seen on diffuse surfaces that path tracing misses; fewer "
     "samples per second"),
    ('PSSMLT', "PSSMLT",
     "Kelemen's Metropolis light transport in primary sample space. Each chain keeps a path "
     "and mutates it, so hard-to-find light is explored once found; the price is blotchy, "
     "correlated noise early on and a global brightness set by the bootstrap"),
    ('REMLT', "REMLT",
     "Replica-exchange Metropolis: chains on a ladder of relaxed (flattened) targets swap "
     "paths, so the sharp level escapes the regions it would stick in. Steadier than PSSMLT "
     "on difficult light, for more work per sample"),
]

HALTS = [
    ('SAMPLES', "Samples", "Stop after a number of samples per pixel; the same seed then "
                           "gives the same image"),
    ('TIME', "Time", "Stop after a rendering time; the image depends on the machine's speed"),
    ('BOTH', "Samples or Time", "Stop at the sample count or the time limit, whichever comes "
                                "first"),
]

COMBINES = [
    ('MIS', "All Levels (MIS)",
     "Combine every level's samples with the balance heuristic: uses all the work, and the "
     "relaxed levels fill in what the sharp level misses"),
    ('LEVEL0', "Sharp Level Only",
     "Use only the level that samples the true target: simpler to reason about, discards the "
     "other levels' samples"),
]


class TemperaRenderSettings(bpy.types.PropertyGroup):
    algorithm: EnumProperty(
        name="Algorithm", items=ALGORITHMS, default='PT',
        description="How light paths are found")
    halt: EnumProperty(
        name="Stop After", items=HALTS, default='SAMPLES',
        description="When a frame is finished. Every mode ends, so animations always advance")
    samples: IntProperty(
        name="Samples", default=64, min=1, soft_max=4096,
        description="Samples per pixel (for Metropolis: paths per pixel, the bootstrap's and "
                    "every level's proposals). Noise falls as one over the square root: 4x "
                    "the samples halve it")
    time_limit: FloatProperty(
        name="Time Limit", default=60.0, min=0.1, soft_max=3600.0, unit='TIME_ABSOLUTE',
        description="Rendering time per frame and view layer, export not included")
    seed: IntProperty(
        name="Seed", default=0, min=0,
        description="Seed of every random decision: the same seed, samples and threads give "
                    "the same image")
    use_animated_seed: BoolProperty(
        name="Animated Seed", default=False,
        description="Add the frame number to the seed, so that noise changes from frame to "
                    "frame instead of sticking to the screen")
    threads: IntProperty(
        name="Threads", default=0, min=0, soft_max=256,
        description="Worker threads; 0 uses one per core. Each thread has its own chains "
                    "and film, so the image depends on the thread count")
    use_cycles_bounces: BoolProperty(
        name="Use Cycles' Max Bounces", default=True,
        description="Take the bounce limit from Cycles' Light Paths settings, so that a "
                    "scene set up for Cycles renders with the same limit")
    max_bounces: IntProperty(
        name="Max Bounces", default=12, min=0, soft_max=64, max=1024,
        description="Bounces allowed on a path, with Cycles' meaning (B bounces: up to B+1 "
                    "scatterings). Fewer are faster and darker; indirect light needs several")
    pixel_filter: EnumProperty(
        name="Pixel Filter",
        items=[('SPLAT', "Splat", "Add each sample into every pixel its filter footprint covers, "
                "weighted by the filter: the same expected image as Cycles with about half "
                "the noise per pixel"),
               ('IMPORTANCE', "Importance Sampled", "Cycles' own method: each sample lands in "
                "the one pixel it was drawn for, its offset drawn from the filter, so the "
                "noise matches Cycles' sample for sample")],
        default='SPLAT',
        description="How samples reach pixels. The filter's shape and width are Cycles' "
                    "(Film > Pixel Filter: Blackman-Harris, Filter Size)")

    use_denoising: BoolProperty(
        name="Denoise", default=False,
        description="Denoise the final image with Intel Open Image Denoise (pip pyoidn), "
                    "guided by albedo and normal passes. Biased; on a Metropolis image it "
                    "removes less noise, whose correlated blotches it reads as detail")

    use_level_passes: BoolProperty(
        name="Level Passes", default=False,
        description="Metropolis: each level's own image as a render pass (Level 0 is the "
                    "sharp target), for the compositor and multilayer EXRs; one film per level")

    # Metropolis (PSSMLT, REMLT)
    levels: IntProperty(
        name="Levels", default=4, min=1, soft_max=8, max=32,
        description="REMLT: levels on the ladder, the sharp target plus relaxed ones. More "
                    "levels cross between hard-to-reach regions better, and split the work "
                    "among more chains")
    eps_ratio: FloatProperty(
        name="Relaxation Ratio", default=4.0, min=1.0, soft_max=16.0,
        description="REMLT: each level adds this many times more uniform mass than the one "
                    "below it. Larger ratios reach a flat top level with fewer levels, but "
                    "adjacent levels overlap less and swap less often")
    independent_level: BoolProperty(
        name="Independent Top Level", default=True,
        description="REMLT: the hottest level draws every path afresh, exactly as the path "
                    "tracer does, and hands fresh paths down the ladder as restarts. Costs "
                    "one level's share of the paths; on scenes the path tracer handles well "
                    "it keeps REMLT near the path tracer")
    independent_share: FloatProperty(
        name="Independent Share", default=0.0, min=0.0, max=0.95, subtype='FACTOR',
        description="REMLT with an independent top level: the share of all paths it "
                    "draws (0: one per ladder step, as every level). More favours the path "
                    "tracer's strengths (even noise, no bright spots); less leaves more "
                    "paths to the Metropolis levels for hard light")
    auto_split: BoolProperty(
        name="Automatic Split", default=True,
        description="REMLT with an independent top level: after a few generations, the render "
                    "chooses how many of its paths the independent level draws (up to 90%) and "
                    "how much each Metropolis level's samples count, from how unevenly the path "
                    "tracer's paths carry the light in each part of the image and how correlated "
                    "the chains are. Setting Independent Share or Metropolis Weight fixes the split instead")
    metropolis_weight: FloatProperty(
        name="Metropolis Weight", default=1.0, min=0.001, max=1000.0, soft_min=0.01, soft_max=1.0,
        description="REMLT with an independent top level: how many independent paths one "
                    "Metropolis sample counts as when the levels are combined (1: as one). "
                    "Lower trusts the path tracer's paths more (smoother on easy lighting, "
                    "and unbiased at any value); higher trusts the chains more where "
                    "light is hard to find")
    adapt_rounds: IntProperty(
        name="Ladder Pilot Rounds", default=0, min=0, max=20, soft_max=6,
        description="REMLT: rounds of a short pilot (about 5% of the samples, discarded) "
                    "that moves the levels so that every pair swaps equally often, then lets "
                    "the chains settle for 64 generations. 0 keeps the Relaxation Ratio's "
                    "ladder")
    target_acceptance: FloatProperty(
        name="Target Acceptance", default=0.0, min=0.0, max=0.95, subtype='FACTOR',
        description="REMLT, with pilot rounds: each level's mutation size moves toward this "
                    "acceptance rate during the pilot (0 keeps the sizes below). Larger "
                    "mutations explore further but are rejected more often")
    exchange_interval: IntProperty(
        name="Exchange Interval", default=1, min=0, soft_max=64,
        description="REMLT: generations between swap attempts of adjacent levels; 0 never "
                    "swaps. Swaps trace no rays, so frequent swaps are cheap mixing")
    large_step_prob: FloatProperty(
        name="Large Step Probability", default=0.3, min=0.0, max=1.0, subtype='FACTOR',
        description="Chance that a mutation draws a fresh path instead of perturbing the "
                    "current one. Higher explores the whole image more evenly; lower stays "
                    "on the paths already found and explores them locally")
    s1: FloatProperty(
        name="Smallest Mutation", default=1.0 / 1024.0, min=1e-6, max=0.5, precision=5,
        description="Smallest small-step size in primary sample space. Smaller steps are "
                    "accepted more often but move less")
    s2: FloatProperty(
        name="Largest Mutation", default=1.0 / 64.0, min=1e-6, max=0.5, precision=5,
        description="Largest small-step size in primary sample space. Larger steps move "
                    "further per accepted mutation but are rejected more often")
    combine: EnumProperty(
        name="Combine", items=COMBINES, default='MIS',
        description="REMLT: how the levels' samples make the image")


def register():
    bpy.utils.register_class(TemperaRenderSettings)
    bpy.types.Scene.tempera = PointerProperty(type=TemperaRenderSettings, name="Tempera")


def unregister():
    del bpy.types.Scene.tempera
    bpy.utils.unregister_class(TemperaRenderSettings)
