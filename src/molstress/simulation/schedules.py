"""When things happen: output schedules in simulated time (Oceananigans-style)."""

from __future__ import annotations

import math
import time


class TimeInterval:
    """Fires at t = 0, interval, 2 interval, ...: at the first step with t >= k interval.

    ``count`` (the next k) is the whole state, saved in checkpoints so a resumed run fires at
    the same steps. interval = 0 never fires.
    """

    def __init__(self, interval: float, count: int = 0):
        self.interval = float(interval)
        self.count = int(count)

    @classmethod
    def starting_at(cls, interval: float, t0: float) -> TimeInterval:
        """The schedule of a run that starts at t0 [s] (from a snapshot): it fires at once, as
        the first step on or after the last multiple k interval <= t0 (what it writes is
        numbered k: a snapshot of ours at t0 keeps its number), then at (k + 1) interval, …"""
        schedule = cls(interval)
        if interval > 0.0 and t0 > 0.0:
            schedule.count = schedule._last_multiple(t0)
        return schedule

    def _last_multiple(self, t: float) -> int:
        """The k of the last multiple k interval <= t (to a few ulps of t)."""
        return int(math.floor(t / self.interval * (1 + 1e-12)))

    def due(self, t: float) -> bool:
        if self.interval <= 0.0:
            return False
        # tolerance: accumulated t may fall a few ulps short of k * interval
        return t >= self.count * self.interval * (1.0 - 1e-12)

    def advance(self, t: float) -> None:
        """Mark fired at t: the next firing is the first multiple of interval beyond t."""
        self.count = max(self.count + 1, self._last_multiple(t) + 1)


class WallTimeInterval:
    """Fires once ``interval`` seconds of wall-clock time have passed since it last fired (or was
    made): GIZMO's CpuTimeBetRestartFile, Oceananigans' WallTimeInterval. interval = 0 never
    fires. Not part of a run's state: at which steps it fires depends on the machine, and what
    it writes then (a checkpoint) does not change the run."""

    def __init__(self, interval: float, clock=time.perf_counter):
        self.interval = float(interval)
        self.clock = clock
        self.last = clock()

    def due(self) -> bool:
        return self.interval > 0.0 and self.clock() - self.last >= self.interval

    def reset(self) -> None:
        self.last = self.clock()
