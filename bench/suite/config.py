"""What the suite renders: scenes, algorithms, time budgets, seeds and parameter studies."""
from __future__ import annotations

from dataclasses import dataclass, field

SCENES = ("caustic", "indirect_door", "glossy_interreflection", "cornell_area")
HARD_SCENES = ("caustic", "indirect_door")
ALGORITHMS = ("pt", "pssmlt", "remlt", "cycles", "mitsuba")
# The standard run's; Mitsuba 3 joins with --algorithms ...,mitsuba once bench/mitsuba/setup.sh
# has installed it (the "peers" preset).
DEFAULT_ALGORITHMS = ("pt", "pssmlt", "remlt", "cycles")
LABELS = {"pt": "Tempera PT", "pssmlt": "PSSMLT", "remlt": "REMLT", "cycles": "Cycles",
          "mitsuba": "Mitsuba 3"}

# The parameter studies: REMLT with one setting changed from the defaults, all else default.
# Each list holds the default value too; that point is the default REMLT render itself.
STUDIES = {
    "levels": [1, 2, 4, 8, 16],
    "eps_ratio": [2.0, 4.0, 8.0, 16.0],
    "exchange_interval": [0, 1, 4, 16],
    "large_step_prob": [0.0, 0.1, 0.3, 0.6],
    "s2": [1.0 / 256, 1.0 / 64, 1.0 / 16, 1.0 / 4],
    "combine": ["mis", "level0"],
}

# HDR-FLIP with a fixed exposure range (in stops; 0 is the image as Blender's Standard view
# shows it). FLIP's own range follows the reference's median, which on the mostly dark
# caustic scene brightens by 9 stops and lets the dark floor's noise dominate the mean.
FLIP_FIXED_EXPOSURES = (-2.0, 3.0)
FIXED_FLIP_SCENES = ("caustic",)


@dataclass
class Config:
    name: str
    scenes: tuple = SCENES
    algorithms: tuple = DEFAULT_ALGORITHMS
    budgets: tuple = (1.0, 2.0, 4.0, 8.0, 16.0)   # seconds of wall time per render
    seeds: int = 3
    study_scenes: tuple = HARD_SCENES
    study_budget: float = 8.0
    study_seeds: int = 2
    studies: dict = field(default_factory=lambda: dict(STUDIES))
    threads: int = 2
    crop_scene: str = "caustic"   # side-by-side crops at the study budget, seed 0
    crop_size: int = 48


PRESETS = {
    # The run docs/BENCHMARKS.md reports: about 35 minutes on 2 cores.
    "standard": Config("standard"),
    # Issue 5's full range, 1 to 60 s on a log scale: about 2.5 hours.
    "full": Config("full", budgets=(1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 60.0), seeds=3,
                   study_budget=16.0, study_seeds=3),
    # Mitsuba 3 (path, llvm_ad_rgb) beside Tempera and Cycles on the three scenes:
    # about 15 minutes. Needs bench/mitsuba/setup.sh.
    "peers": Config("peers", scenes=("cornell_area", "caustic", "indirect_door"),
                    algorithms=("pt", "remlt", "cycles", "mitsuba"), budgets=(2.0, 8.0, 30.0),
                    seeds=2, studies={}),
    # A few minutes: every scene and algorithm, short budgets, one seed.
    "quick": Config("quick", budgets=(0.5, 1.0, 2.0), seeds=1, study_budget=1.0, study_seeds=1),
}
