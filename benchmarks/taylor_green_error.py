"""Taylor–Green vortex at Re = 100 (the ``taylor-green`` case): decay error of max|v| at t_end.

    python benchmarks/taylor_green_error.py [--n 50 100] [--set scheme.transport_velocity=true]
    python benchmarks/taylor_green_error.py --set scheme.transport_velocity=true \
        --set scheme.pressure=edac --set fluid.p_ref=100        # PySPH's EDAC set-up
    python benchmarks/taylor_green_error.py --n 50 --set scheme.name=mfm --series 0.05
    python benchmarks/taylor_green_error.py --n 100 --set scheme.name=mfm --seeds 5
    python benchmarks/taylor_green_error.py --set scheme.name=mfm --set scheme.low_mach=0.1
    python benchmarks/taylor_green_error.py --pysph OUT/taylor_green_*.hdf5   # PySPH's own run

Prints, per lattice, the relative error of max|v| against U e^{bt}, b = -2 ν k², at t_end (the
metric of PySPH's example), the largest such error on the way, the error of the amplitude of
the final velocities projected onto the Taylor–Green field at the particles (mass-weighted
least squares; steadier than a maximum over noisy particles), the error of the largest kernel
velocity U (Eq. 4, the fluid element's velocity, on the grid twice as fine) against the same
average of the exact field at the same particles (``taylor_green_kernel_error``: max|v| with
the particle-scale peculiar velocities averaged out), the wall time and particle-updates per
second.

``--series DT`` also prints, every DT of simulated time (from snapshots), the max|v| error, the
projected amplitude's error, the kernel velocity's error, the velocity off the mode,
rms |v - a e| / rms |a e| (a the projected amplitude, e the unit Taylor–Green field at the
particles: the particle noise), and the error of the particles' volumes m/ρ summed over the
box. Started on the lattice, the flow stretches it at the hyperbolic points (by e^{kUt} along
the outflow axis); kernel sums over a lattice stretched ~2x overestimate the number density by
several per cent (Wendland C4, N_NGB = 32: +7 % at 1.87x), so the volumes' sum falls short, the
spurious pressure there pushes the particles apart, and the lattice breaks up into noise at
t ≈ 0.1-0.15 whatever the resolution: the series shows it as a jump of the noise and a dip of
the volumes.

``--seeds K`` runs each lattice K more times, displaced by 1e-6 Δl at random (``lattice.jitter``
and ``lattice.seed`` = 1 … K, set after ``--set``'s), and prints the median and range of the four
errors over those runs. Once the lattice has broken up the particles' motion is chaotic: a
displacement at round-off level moves max|v| at t_end by about a per cent (MFM 100², seeds 1-5:
-1.9 % to -3.1 %) and the projected amplitude by a few tenths (-3.9 % to -4.2 %), and the exact
lattice, symmetric until it breaks up, can fall outside that range (-3.0 %, -4.8 %). The range
says how many of a single run's digits mean something.

``--pysph FILE ...`` measures PySPH's own output instead (``pysph run taylor_green --nx N
--tf 2``, the same vortex: U = 1, ν = 0.01 and L = 1 as in this case; read in its domain
[0, L]²): the same errors of each file's state, measured as ours are (the kernel velocity with
this case's kernel and N_NGB), and the velocity off the mode. PySPH's own L∞ of max|v| is the
first column.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from molstress import config
from molstress.cases.initial import taylor_green_amplitude, taylor_green_errors
from molstress.io.gizmo import read_snapshot, run_snapshots
from molstress.io.timeseries import read_timeseries
from molstress.simulation import Simulation


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, nargs="+", default=[50, 100])
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--series", type=float, default=0.0, metavar="DT",
                   help="also print the errors and the noise every DT of simulated time [s]")
    p.add_argument("--seeds", type=int, default=0, metavar="K",
                   help="also run each lattice K times displaced by 1e-6 Δl (seeds 1 … K) and "
                        "print the median and range of the errors")
    p.add_argument("--pysph", nargs="+", default=None, metavar="FILE",
                   help="measure these outputs of PySPH's taylor_green example instead")
    args = p.parse_args()
    if args.pysph:
        measure_pysph(args.pysph, args.set)
        return
    print(f"taylor-green, Re = 100, overrides: {args.set or 'none'}")
    print(f"{'lattice':>9} {'steps':>6} {'err(t_end)':>10} {'max|err|':>9} {'err(proj)':>9} "
          f"{'err(U)':>8} {'wall s':>7} {'updates/s':>10}")
    for n in args.n:
        print_row(f"{n:>4} x {n:<3}", n, *run(n, args.set, args.series))
        if not args.seeds:
            continue
        runs = []
        for seed in range(1, args.seeds + 1):
            # after the user's overrides, so these two win
            steps, errs, wall = run(n, [*args.set, "lattice.jitter=1e-6", f"lattice.seed={seed}"],
                                    args.series)
            runs.append(errs)
            print_row(f"{'seed':>6} {seed:<2}", n, steps, errs, wall)
        runs = np.array(runs)
        med, lo, hi = np.median(runs, axis=0), runs.min(axis=0), runs.max(axis=0)
        print(f"{'median':>9} {'':6} {error_columns(med)}")
        print(f"{'range':>9} {'':6} {error_columns(hi - lo)}   (max - min over the {args.seeds} "
              f"displaced runs)")


def measure_pysph(paths: list[str], overrides: list[str]) -> None:
    """The errors of each PySPH output file against this case's analytic decay."""
    cfg = config.load("taylor-green", overrides)
    L = cfg.domain.lengths[0]
    print(f"PySPH output against U e^(bt): U = {cfg.initial.amplitude:g} m/s, "
          f"nu = {cfg.fluid.nu:g} m²/s, L = {L:g} m; kernel velocity with {cfg.kernel.name}, "
          f"N_NGB = {cfg.kernel.n_ngb:g}")
    print(f"{'file':>28} {'N':>6} {'t':>6} {'err(max|v|)':>11} {'err(proj)':>9} {'err(U)':>8} "
          f"{'noise':>7}")
    for path in paths:
        snap = read_snapshot(path, domain=[(0.0, L), (0.0, L)])
        e = state_errors(cfg, snap.box, snap.x, snap.v, snap.m, snap.time)
        print(f"{Path(path).name:>28} {snap.n:>6} {snap.time:>6.3f} {state_columns(e)}")


def exact(cfg, t):
    """The analytic amplitude [m/s] of the case ``cfg`` at t [s]."""
    return taylor_green_amplitude(cfg.initial.amplitude, cfg.fluid.nu, cfg.domain.lengths[0], t,
                                  cfg.forcing.mu)


def state_errors(cfg, box, x, v, m, t) -> dict:
    """taylor_green_errors of one state at time t, against the case ``cfg``'s analytic decay."""
    return taylor_green_errors(x, v, m, box, exact(cfg, t), cfg.kernel.n_ngb, cfg.kernel.name)


def state_columns(e: dict) -> str:
    """One state's errors of max|v|, the projected amplitude and U, and the noise."""
    return f"{e['max_v']:>11.4f} {e['projected']:>9.4f} {e['kernel']:>8.4f} {e['noise']:>7.4f}"


def error_columns(errs) -> str:
    """The four errors in the table's columns (err(t_end), max|err|, err(proj), err(U))."""
    return f"{errs[0]:>10.4f} {errs[1]:>9.4f} {errs[2]:>9.4f} {errs[3]:>8.4f}"


def print_row(label: str, n: int, steps: int, errs: tuple, wall: float) -> None:
    """One row of the table: label (9 characters), steps, the four errors, wall time and
    particle-updates per second."""
    print(f"{label} {steps:>6} {error_columns(errs)} {wall:>7.1f} {n * n * steps / wall:>10.3g}")


def run(n: int, overrides: list[str], series: float) -> tuple[int, tuple, float]:
    """One Taylor–Green run on an n x n lattice: (steps, (max|v| error at t_end, largest
    max|v| error on the way, projected-amplitude error at t_end, kernel-velocity error at
    t_end), wall seconds); with series > 0 it also prints the errors, noise and volumes' sum
    every ``series`` seconds. The run's output directory is removed afterwards (--seeds makes
    many)."""
    with tempfile.TemporaryDirectory(prefix="tgv-") as out:
        cfg = config.load("taylor-green", [f"lattice.spacing={1.0 / n!r}", f'output.dir="{out}"',
                                           "output.progress=false",
                                           f"output.snapshot_interval={series!r}", *overrides])
        sim = Simulation(cfg, out)
        t0 = time.perf_counter()
        res = sim.run(progress=False)
        wall = time.perf_counter() - t0
        ts = read_timeseries(f"{out}/timeseries.csv")
        err = ts["max_v"] / exact(cfg, ts["t"]) - 1
        s = res.state
        final = state_errors(cfg, sim.box, s.x3, s.v3, s.m, s.t)
        if series:
            print(f"{'':9} series of the {n} x {n} run: {'t':>6} {'err(max|v|)':>11} "
                  f"{'err(proj)':>9} {'err(U)':>8} {'noise':>7} {'err(ΣV)':>8}")
            for path in run_snapshots(out):
                snap = read_snapshot(path)
                e = state_errors(cfg, sim.box, snap.x, snap.v, snap.m, snap.time)
                vol = np.sum(snap.m / snap.rho) / np.prod(sim.box.lengths) - 1
                print(f"{'':35}{snap.time:>6.3f} {state_columns(e)} {vol:>8.4f}")
    return res.steps, (err[-1], abs(err).max(), final["projected"], final["kernel"]), wall


if __name__ == "__main__":
    main()
