"""When the engine copies the image into Blender while a frame renders.

The first refresh comes soon, so the user sees the render start; later ones come at a
growing interval, because a converging image changes less and less between them, up to a
cap. Every refresh costs CPU time taken from the workers (at 1920x1080 about 60 ms to merge
the films and hand them to Blender), so the interval never drops below the one that keeps
refreshing within `budget` of one core.
"""

FIRST = 0.5     # seconds after the render starts
GROWTH = 1.5    # each interval is this much longer than the last...
CAP = 10.0      # ...up to this many seconds
BUDGET = 0.02   # at most this fraction of one core goes to refreshing


class RefreshSchedule:
    def __init__(self, first=FIRST, growth=GROWTH, cap=CAP, budget=BUDGET):
        self.growth, self.cap, self.budget = growth, cap, budget
        self.interval = first
        self.next = first
        self.count = 0
        self.cpu = 0.0  # CPU seconds spent refreshing, in total

    def due(self, elapsed: float) -> bool:
        return elapsed >= self.next

    def done(self, elapsed: float, cpu: float) -> None:
        """A refresh at `elapsed` seconds into the render took `cpu` seconds of CPU time."""
        self.count += 1
        self.cpu += cpu
        self.interval = max(min(self.interval * self.growth, self.cap), cpu / self.budget)
        self.next = elapsed + self.interval
