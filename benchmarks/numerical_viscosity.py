"""Numerical viscosity of WCSPH and MFM from the free decay of the Kolmogorov mode.

    python benchmarks/numerical_viscosity.py [--schemes wcsph mfm] [--spacing 420e-6 125e-6]
                                             [--t-fit 0.02] [--set ...]

Table I fluid in the ``kolmogorov`` box (L = 0.042 m), started on the lattice with
u1 = A sin(k2 x2), A = χ/(ν k2² + μ) (the laminar amplitude), no forcing and no drag. The
amplitude A(t), the mass-weighted projection onto sin(k2 x2) e1 (``kolmogorov_mode``), is
sampled every t_fit/20 and ln A fitted by a straight line over [0, t_fit]:
A ∝ exp(-ν_eff k2² t). Prints ν_eff and the scheme's numerical viscosity ν_eff - ν per scheme
and spacing.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from molstress import config
from molstress.cases.initial import kolmogorov_mode
from molstress.simulation import Simulation


def decay(scheme: str, spacing: float, t_fit: float, sets: list[str]):
    """(ν_eff, ν, n particles, steps, wall s) of one run."""
    out = tempfile.mkdtemp(prefix=f"nu-{scheme}-")
    base = config.load("kolmogorov")
    f = base.forcing
    A0 = f.chi / (base.fluid.nu * f.k2**2 + f.mu)
    cfg = config.load("kolmogorov", [
        f"scheme.name={scheme}", f"lattice.spacing={spacing!r}", "initial.velocity=kolmogorov",
        f"initial.amplitude={A0!r}", "forcing.chi=0", "forcing.mu=0", f"time.t_end={t_fit!r}",
        f'output.dir="{out}"', "output.progress=false", "output.snapshot_interval=0",
        "output.checkpoint_interval=1e9", f"output.timeseries_interval={t_fit / 20!r}", *sets])
    sim = Simulation(cfg, out)
    k = cfg.forcing.k2
    t, A = [], []
    t0 = time.perf_counter()
    for target in np.linspace(0.0, t_fit, 21):
        # one run call per sample (each ends with a checkpoint), as many steps as reach it
        while sim.state.t < target * (1 - 1e-12):
            sim.run(max_steps=max(1, int((target - sim.state.t) / sim.time_step())),
                    progress=False)
        s = sim.state
        t.append(s.t)
        A.append(kolmogorov_mode(s.x3, s.v3, s.m, k)[0])
    wall = time.perf_counter() - t0
    slope = np.polyfit(np.array(t), np.log(np.array(A)), 1)[0]
    return -slope / k**2, cfg.fluid.nu, len(s.m), s.step, wall


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--schemes", nargs="+", default=["wcsph", "mfm"])
    p.add_argument("--spacing", type=float, nargs="+", default=[420e-6, 125e-6])
    p.add_argument("--t-fit", type=float, default=0.02)
    p.add_argument("--set", action="append", default=[])
    args = p.parse_args()
    print(f"decaying Kolmogorov mode, k2 = 1047.2 1/m, fit over {args.t_fit * 1e3:g} ms, "
          f"overrides: {args.set or 'none'}")
    print(f"{'scheme':>6} {'Δl µm':>6} {'k Δl':>6} {'N':>7} {'steps':>6} {'ν_eff m²/s':>11} "
          f"{'ν_num m²/s':>11} {'ν_num/ν':>8} {'wall s':>7}")
    for scheme in args.schemes:
        for dl in args.spacing:
            nu_eff, nu, n, steps, wall = decay(scheme, dl, args.t_fit, args.set)
            print(f"{scheme:>6} {dl * 1e6:>6.0f} {1047.2 * dl:>6.3f} {n:>7} {steps:>6} "
                  f"{nu_eff:>11.3e} {nu_eff - nu:>11.3e} {(nu_eff - nu) / nu:>8.2f} {wall:>7.1f}")


if __name__ == "__main__":
    main()
