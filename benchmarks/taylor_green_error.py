"""Taylor–Green vortex at Re = 100 (the ``taylor-green`` case): decay error of max|v| at t_end.

    python benchmarks/taylor_green_error.py [--n 50 100] [--set scheme.transport_velocity=true]
    python benchmarks/taylor_green_error.py --set scheme.transport_velocity=true \
        --set scheme.pressure=edac --set fluid.p_ref=100        # PySPH's EDAC set-up
    python benchmarks/taylor_green_error.py --n 50 --set scheme.name=mfm --series 0.05

Prints, per lattice, the relative error of max|v| against U e^{bt}, b = -2 ν k², at t_end (the
metric of PySPH's example), the largest such error on the way, the error of the amplitude of
the final velocities projected onto the Taylor–Green field at the particles (mass-weighted
least squares; steadier than a maximum over noisy particles), the wall time and
particle-updates per second.

``--series DT`` also prints, every DT of simulated time (from snapshots), the max|v| error, the
projected amplitude's error, the velocity off the mode, rms |v - a e| / rms |a e| (a the
projected amplitude, e the unit Taylor–Green field at the particles: the particle noise), and
the error of the particles' volumes m/ρ summed over the box. Started on the lattice, the flow
stretches it at the hyperbolic points (by e^{kUt} along the outflow axis); kernel sums over a
lattice stretched ~2x overestimate the number density by several per cent (Wendland C4,
N_NGB = 32: +7 % at 1.87x), so the volumes' sum falls short, the spurious pressure there pushes
the particles apart, and the lattice breaks up into noise at t ≈ 0.1-0.15 whatever the
resolution: the series shows it as a jump of the noise and a dip of the volumes.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from molstress import config
from molstress.cases.initial import taylor_green_mode
from molstress.io.gizmo import read_snapshot
from molstress.io.timeseries import read_timeseries
from molstress.simulation import Simulation


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, nargs="+", default=[50, 100])
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--series", type=float, default=0.0, metavar="DT",
                   help="also print the errors and the noise every DT of simulated time [s]")
    args = p.parse_args()
    print(f"taylor-green, Re = 100, overrides: {args.set or 'none'}")
    print(f"{'lattice':>9} {'steps':>6} {'err(t_end)':>10} {'max|err|':>9} {'err(proj)':>9} "
          f"{'wall s':>7} {'updates/s':>10}")
    for n in args.n:
        out = tempfile.mkdtemp(prefix="tgv-")
        cfg = config.load("taylor-green", [f"lattice.spacing={1.0 / n!r}", f'output.dir="{out}"',
                                           "output.progress=false",
                                           f"output.snapshot_interval={args.series!r}", *args.set])
        sim = Simulation(cfg, out)
        t0 = time.perf_counter()
        res = sim.run(progress=False)
        wall = time.perf_counter() - t0
        U = cfg.initial.amplitude
        b = -2 * cfg.fluid.nu * (2 * math.pi / cfg.domain.lengths[0]) ** 2
        ts = read_timeseries(f"{out}/timeseries.csv")
        err = ts["max_v"] / (U * np.exp(b * ts["t"])) - 1
        s = res.state
        a, _ = taylor_green_mode(s.x3, s.v3, s.m, sim.box)
        if args.series:
            print(f"{'':9} series of the {n} x {n} run: {'t':>6} {'err(max|v|)':>11} "
                  f"{'err(proj)':>9} {'noise':>7} {'err(ΣV)':>8}")
            for path in sorted(Path(out).glob("snapshot_*.hdf5")):
                snap = read_snapshot(path)
                a_t, noise = taylor_green_mode(snap.x, snap.v, snap.m, sim.box)
                exact = U * math.exp(b * snap.time)
                vmax = np.sqrt((snap.v[:, :2] ** 2).sum(axis=1)).max()
                vol = np.sum(snap.m / snap.rho) / np.prod(sim.box.lengths) - 1
                print(f"{'':35}{snap.time:>6.3f} {vmax / exact - 1:>11.4f} "
                      f"{a_t / exact - 1:>9.4f} {noise:>7.4f} {vol:>8.4f}")
        proj = a / (U * math.exp(b * s.t)) - 1
        print(f"{n:>4} x {n:<3} {res.steps:>6} {err[-1]:>10.4f} {abs(err).max():>9.4f} "
              f"{proj:>9.4f} {wall:>7.1f} {n * n * res.steps / wall:>10.3g}")


if __name__ == "__main__":
    main()
