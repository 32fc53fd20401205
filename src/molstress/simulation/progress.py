"""Progress report: a tqdm bar in simulated time on a terminal, plain periodic lines otherwise.

A display that can no longer be written (the terminal closed, a pipe's reader gone: OSError)
switches itself off instead of stopping the run: the run's own outputs do not depend on it.
"""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, t0: float, t_end: float, enabled: bool = True, stream=None,
                 every_s: float = 30.0):
        self.stream = stream or sys.stderr
        self.t_end = t_end
        self.every_s = every_s
        self.start = self.last = time.perf_counter()
        self.steps = 0
        self.bar = None
        self.quiet = not enabled
        if enabled and getattr(self.stream, "isatty", lambda: False)():
            from tqdm import tqdm

            def start():
                self.bar = tqdm(total=t_end, initial=t0, unit="s sim", file=self.stream,
                                bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} s "
                                           "[{elapsed}<{remaining}{postfix}]")

            self._shown(start)

    def _shown(self, write, *args, **kwargs) -> None:
        """Call write(*args, **kwargs); if the stream fails, show nothing more."""
        try:
            write(*args, **kwargs)
        except OSError:
            if self.bar is not None:
                self.bar.disable = True      # so that tqdm writes nothing when it is closed
            self.bar, self.quiet = None, True

    def update(self, t: float, step: int, dt: float) -> None:
        self._shown(self._update, t, step, dt)

    def _update(self, t: float, step: int, dt: float) -> None:
        self.steps += 1
        now = time.perf_counter()
        rate = self.steps / max(now - self.start, 1e-9)
        if self.bar is not None:
            self.bar.n = min(t, self.t_end)
            if now - self.last > 0.2:
                self.bar.set_postfix_str(f"step {step}, {rate:.3g} steps/s, dt={dt:.3g}",
                                         refresh=False)
                self.bar.refresh()
                self.last = now
        elif not self.quiet and now - self.last >= self.every_s:
            left = (self.t_end - t) / max(dt, 1e-300) / rate
            print(f"t = {t:.5g}/{self.t_end:.5g} s, step {step}, {rate:.3g} steps/s, "
                  f"dt = {dt:.3g} s, about {_hms(left)} left", file=self.stream, flush=True)
            self.last = now

    def message(self, text: str) -> None:
        if self.quiet:
            return
        if self.bar is not None:
            self._shown(self.bar.write, text, file=self.stream)
        else:
            self._shown(print, text, file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self._shown(self.bar.close)


def _hms(seconds: float) -> str:
    seconds = int(max(seconds, 0))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    if h >= 48:
        return f"{h / 24:.1f} days"
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s"
