"""WCSPH and MFM steps on the ``kolmogorov`` case (336 x 336, Table I), 1 and 2 threads.

    python benchmarks/bench_schemes.py [--schemes wcsph mfm] [--steps 200] [--repeat 3]
                                       [--case kolmogorov] [--set ...]

Prints, per scheme, particle-updates per second (particles x steps / wall s) for whole KDK
steps (neighbour lists with their skin, the scheme's loops, forcing, checks, no output), after
compilation, median of ``--repeat`` runs, the time step and the estimated wall time of the full
case at that rate. Both schemes run in the same process, one after the other.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import numba

from molstress import config
from molstress.simulation import Simulation


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--schemes", nargs="+", default=["wcsph", "mfm"])
    p.add_argument("--case", default="kolmogorov")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--set", action="append", default=[])
    args = p.parse_args()
    max_threads = numba.config.NUMBA_NUM_THREADS
    print(f"{args.case}, {args.steps} steps per run, median of {args.repeat}, {max_threads} "
          f"cores available, overrides: {args.set or 'none'}")
    print(f"{'scheme':>6} {'threads':>7} {'dt s':>9} {'median s':>9} {'updates/s':>11} "
          f"{'full case':>10} {'list builds':>11}")
    for scheme in args.schemes:
        out = tempfile.mkdtemp(prefix=f"bench-{scheme}-")
        cfg = config.load(args.case, [f'output.dir="{out}"', "output.progress=false",
                                      "output.snapshot_interval=0",
                                      "output.checkpoint_interval=1e9",
                                      "output.timeseries_interval=1e9",
                                      f"scheme.name={scheme}", *args.set])
        sim = Simulation(cfg, out)
        n = len(sim.state.m)
        sim.run(max_steps=5, progress=False)                # compile
        for t in sorted({1, min(2, max_threads)}):
            numba.set_num_threads(t)
            times = []
            builds, steps = sim.lists.builds, sim.state.step
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                sim.run(max_steps=args.steps, progress=False)
                times.append(time.perf_counter() - t0)
            med = statistics.median(times)
            rate = n * args.steps / med
            dt = sim.time_step()
            full = cfg.time.t_end / dt * n / rate / 3600
            print(f"{scheme:>6} {t:>7} {dt:>9.3g} {med:>9.3f} {rate:>11.3g} {full:>9.1f}h "
                  f"{sim.lists.builds - builds:>5} in {sim.state.step - steps}")
        numba.set_num_threads(max_threads)


if __name__ == "__main__":
    main()
