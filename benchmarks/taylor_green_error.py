"""Taylor–Green vortex at Re = 100 (the ``taylor-green`` case): decay error of max|v| at t_end.

    python benchmarks/taylor_green_error.py [--n 50 100] [--set scheme.transport_velocity=true]
    python benchmarks/taylor_green_error.py --set scheme.transport_velocity=true \
        --set scheme.pressure=edac --set fluid.p_ref=100        # PySPH's EDAC set-up

Prints, per lattice, the relative error of max|v| against U e^{bt}, b = -2 ν k², at t_end (the
metric of PySPH's example), the largest such error on the way, the error of the amplitude of
the final velocities projected onto the Taylor–Green field at the particles (mass-weighted
least squares; steadier than a maximum over noisy particles), the wall time and
particle-updates per second.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time

import numpy as np

from molstress import config
from molstress.cases.initial import taylor_green_velocity
from molstress.io.timeseries import read_timeseries
from molstress.simulation import Simulation


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, nargs="+", default=[50, 100])
    p.add_argument("--set", action="append", default=[])
    args = p.parse_args()
    print(f"taylor-green, Re = 100, overrides: {args.set or 'none'}")
    print(f"{'lattice':>9} {'steps':>6} {'err(t_end)':>10} {'max|err|':>9} {'err(proj)':>9} "
          f"{'wall s':>7} {'updates/s':>10}")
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
        err = ts["max_v"] / (cfg.initial.amplitude * np.exp(b * ts["t"])) - 1
        s = res.state
        e = taylor_green_velocity(s.x3[:, :2], sim.box, 1.0)     # unit amplitude
        amp = np.sum(s.m[:, None] * s.v3[:, :2] * e) / np.sum(s.m[:, None] * e * e)
        proj = amp / (cfg.initial.amplitude * math.exp(b * s.t)) - 1
        print(f"{n:>4} x {n:<3} {res.steps:>6} {err[-1]:>10.4f} {abs(err).max():>9.4f} "
              f"{proj:>9.4f} {wall:>7.1f} {n * n * res.steps / wall:>10.3g}")


if __name__ == "__main__":
    main()
