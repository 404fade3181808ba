"""The speed-versus-accuracy suite of issue 5: equal-time error curves and parameter studies.

- `config`: the scenes, algorithms, budgets and parameter studies of each preset.
- `renderers`: one render at a wall-time budget, with Tempera (pt, pssmlt, remlt) or Cycles.
- `runner`: the job list, the metrics of every render, and the JSON results file.
- `report`: plots (docs/img/) and the "Speed vs accuracy" section of docs/BENCHMARKS.md,
  from the JSON alone.

The command is bench/error_vs_time.py (`make bench-quality`).
"""
