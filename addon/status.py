"""The one-line status Blender shows above the render (RenderEngine.update_stats).

It reads whatever keys Renderer.stats() has: the Metropolis ones (mutations, acceptance and
swap rates per level, and for a ladder its barrier, round trips and tempered restarts)
appear as the core starts reporting them.
"""

NAMES = {"pt": "Path Tracing", "bdpt": "Bidirectional", "pssmlt": "PSSMLT", "remlt": "REMLT"}


def status_line(stats: dict, progress: float, spp_budget=None) -> str:
    parts = [NAMES.get(stats.get("algorithm"), str(stats.get("algorithm", "")))]
    elapsed = float(stats.get("elapsed", 0.0))
    parts.append(f"Elapsed {clock(elapsed)}")
    if 0.0 < progress < 1.0:
        parts.append(f"Remaining {clock(elapsed * (1.0 - progress) / progress)}")
    parts.append(f"{stats.get('spp', 0.0):.1f}" + (f"/{spp_budget}" if spp_budget else "")
                 + " samples")
    if "mutations_per_second" in stats:
        parts.append(f"{rate(stats['mutations_per_second'])} mutations/s")
    else:
        parts.append(f"{rate(stats.get('samples_per_second', 0.0))} samples/s")
    if stats.get("acceptance"):
        parts.append(f"Acceptance {percentages(stats['acceptance'])}")
    if stats.get("swap_acceptance"):
        parts.append(f"Swaps {percentages(stats['swap_acceptance'])}")
        parts.append(f"Barrier {float(stats.get('barrier', 0.0)):.2f}")
        parts.append(f"{float(stats.get('round_trips_per_second', 0.0)):.1f} round trips/s")
    if stats.get("independent_level"):  # exchanges from it are tempered restarts
        parts.append(f"{int(stats['tempered_restarts'])} restarts")
    if stats.get("independent_share") is not None:  # the automatic split's choice
        parts.append(f"Independent share {100 * float(stats['independent_share']):.0f}%")
    if stats.get("message"):
        parts.append(str(stats["message"]))
    return " | ".join(parts)


def clock(seconds: float) -> str:
    minutes, s = divmod(max(0.0, seconds), 60.0)
    hours, minutes = divmod(int(minutes), 60)
    return f"{hours}:{minutes:02d}:{s:04.1f}" if hours else f"{minutes:02d}:{s:04.1f}"


def rate(per_second: float) -> str:
    if per_second >= 1e6:
        return f"{per_second / 1e6:.2f} M"
    if per_second >= 1e3:
        return f"{per_second / 1e3:.1f} k"
    return f"{per_second:.0f}"


def percentages(values) -> str:
    """One value per level or level pair: '45%' or '61/48/30%'."""
    values = values if isinstance(values, (list, tuple)) else [values]
    return "/".join(f"{100.0 * float(v):.0f}" for v in values) + "%"
