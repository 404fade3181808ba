"""What Open Image Denoise does to a path-traced and to a Metropolis image: relMSE against a
converged reference, before and after denoising, at the same samples per pixel.

    .venv/bin/python bench/denoise_metropolis.py [scene.blend] [--spp N] [--ref-spp N]

Results: docs/ALGORITHM.md ("Denoising a Metropolis image").
"""
import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.append(str(ROOT / "native"))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("scene", nargs="?", default=str(ROOT / "scenes" / "cornell_area.blend"))
    p.add_argument("--spp", type=int, default=16)
    p.add_argument("--ref-spp", type=int, default=1024)
    p.add_argument("--percentage", type=int, default=25)
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()

    import bpy
    from addon.export.render_depsgraph import export_for_render
    from tempera.denoise import denoise
    from tempera.metrics import relative_mse
    from tempera.native_scene import NativeScene
    from tempera.passes import trace_passes
    from tempera.renderer import Renderer, RenderSettings

    bpy.ops.wm.open_mainfile(filepath=args.scene, load_ui=False)
    bpy.context.scene.render.resolution_percentage = args.percentage

    def render(algorithm, spp, seed):
        data = export_for_render(bpy.context.scene)
        r = Renderer(data, RenderSettings(algorithm=algorithm, spp=spp, seed=seed))
        return r.run().image[..., :3], r

    ref, r = render("pt", args.ref_spp, 1000 + args.seed)
    guides = trace_passes(NativeScene(export_for_render(bpy.context.scene)), seed=args.seed)
    albedo, normal = guides["Denoising Albedo"], guides["Denoising Normal"]
    print(f"reference: {args.ref_spp} spp, {ref.shape[1]}x{ref.shape[0]}")
    for algorithm in ("pt", "remlt"):
        noisy, _ = render(algorithm, args.spp, args.seed)
        clean = denoise(noisy, albedo, normal)
        before, after = relative_mse(noisy, ref), relative_mse(clean, ref)
        print(f"{algorithm:6s} {args.spp} spp: relMSE {before:.5f} -> denoised {after:.5f} "
              f"({before / max(after, 1e-12):.1f}x lower)")


if __name__ == "__main__":
    main()
