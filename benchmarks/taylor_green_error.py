"""Taylor–Green vortex at Re = 100 (the ``taylor-green`` case): decay error of max|v| at t_end.

    python benchmarks/taylor_green_error.py [--n 50 100] [--set scheme.transport_velocity=true]

Prints, per lattice, the relative error of max|v| against U e^{bt}, b = -2 ν k², at t_end (and
the largest error on the way), with the wall time and particle-updates per second.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time

from molstress import config
from molstress.io.timeseries import read_timeseries
from molstress.simulation import Simulation


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, nargs="+", default=[50, 100])
    p.add_argument("--set", action="append", default=[])
    args = p.parse_args()
    print(f"taylor-green, Re = 100, overrides: {args.set or 'none'}")
    print(f"{'lattice':>9} {'steps':>6} {'err(t_end)':>10} {'max|err|':>9} {'wall s':>7} "
          f"{'updates/s':>10}")
    for n in args.n:
        out = tempfile.mkdtemp(prefix="tgv-")
        cfg = config.load("taylor-green", [f"lattice.spacing={1.0 / n!r}", f'output.dir="{out}"',
                                           "output.progress=false", "output.snapshot_interval=0",
                                           *args.set])
        sim = Simulation(cfg, out)
        t0 = time.perf_counter()
        res = sim.run(progress=False)
        wall = time.perf_counter() - t0
        ts = read_timeseries(f"{out}/timeseries.csv")
        b = -2 * cfg.fluid.nu * (2 * math.pi / cfg.domain.lengths[0]) ** 2
        err = ts["max_v"] / (cfg.initial.amplitude * 2.718281828459045 ** (b * ts["t"])) - 1
        print(f"{n:>4} x {n:<3} {res.steps:>6} {err[-1]:>10.4f} {abs(err).max():>9.4f} "
              f"{wall:>7.1f} {n * n * res.steps / wall:>10.3g}")


if __name__ == "__main__":
    main()
