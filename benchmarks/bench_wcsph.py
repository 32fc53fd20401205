"""WCSPH steps on the ``kolmogorov`` case (336 x 336, Table I), 1 and 2 threads.

    python benchmarks/bench_wcsph.py [--steps 200] [--repeat 3] [--case kolmogorov] [--set ...]

Prints particle-updates per second (particles x steps / wall s) for whole KDK steps (neighbour
lists with their skin, density, forces, forcing, checks, no output), after compilation, median of
``--repeat`` runs, and the estimated wall time of the full case at that rate.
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
    p.add_argument("--case", default="kolmogorov")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--set", action="append", default=[])
    args = p.parse_args()
    out = tempfile.mkdtemp(prefix="bench-wcsph-")
    cfg = config.load(args.case, [f'output.dir="{out}"', "output.progress=false",
                                  "output.snapshot_interval=0", "output.checkpoint_interval=1e9",
                                  "output.timeseries_interval=1e9", *args.set])
    max_threads = numba.config.NUMBA_NUM_THREADS
    sim = Simulation(cfg, out)
    n = len(sim.state.m)
    sim.run(max_steps=5, progress=False)                # compile
    print(f"{cfg.case}: {n} particles, scheme {cfg.scheme.name} (transport velocity "
          f"{cfg.scheme.transport_velocity}), dt = {sim.dt0:.3g} s, {args.steps} steps per run, "
          f"median of {args.repeat}, {max_threads} cores available")
    print(f"{'threads':>7} {'median s':>9} {'updates/s':>11} {'full case':>10}")
    for t in sorted({1, min(2, max_threads)}):
        numba.set_num_threads(t)
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            sim.run(max_steps=args.steps, progress=False)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        rate = n * args.steps / med
        full_steps = cfg.time.t_end / sim.dt0
        print(f"{t:>7} {med:>9.3f} {rate:>11.3g} {full_steps * n / rate / 3600:>9.1f}h")
    print(f"neighbour-list builds so far: {sim.lists.builds} in {sim.state.step} steps")


if __name__ == "__main__":
    main()
