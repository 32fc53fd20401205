"""molstress beside PySPH 1.0b2 on PySPH's own Taylor–Green example, same particles and steps.

    bash benchmarks/install_pysph.sh /tmp/pysph-venv          # once (PySPH is not a dependency)
    python benchmarks/bench_pysph.py --pysph /tmp/pysph-venv/bin/pysph [--n 100] [--steps 500]
                                     [--pysph-schemes tvf edac] [--schemes wcsph mfm edac]
                                     [--repeat 3]

PySPH runs ``pysph run taylor_green --nx N --max-steps S --disable-output`` (its TVF default,
or any scheme of the example) serially (``--no-openmp``) and with OpenMP on 2 threads; its own
"Run took" line times the steps, without set-up and compilation. molstress runs its
``taylor-green`` case at the same N × N particles for S steps, 1 and 2 threads
(``tvf`` and ``edac``: our WCSPH set up as PySPH's schemes of those names): the same S steps
from the initial state, the median of ``--repeat`` runs after one that compiles.
Prints particle-updates per second (N² × S / wall s) for each, in one run, and each molstress
scheme's ratio to each PySPH scheme at the same thread count. Without ``--pysph`` only molstress
runs.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import tempfile
import time

import numba

from molstress import config
from molstress.simulation import Simulation


def pysph_rate(exe: str, scheme: str, n: int, steps: int, threads: int) -> float:
    """Particle-updates/s of PySPH's taylor_green example (N² real particles, S steps)."""
    out = tempfile.mkdtemp(prefix=f"pysph-{scheme}-")
    cmd = [exe, "run", "taylor_green", "--scheme", scheme, "--nx", str(n), "--max-steps",
           str(steps), "--disable-output", "-d", out]
    cmd.append("--openmp" if threads > 1 else "--no-openmp")
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    text = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env,
                          cwd=out).stdout
    took = re.search(r"Run took: ([0-9.eE+-]+) secs", text)
    if took is None:
        raise RuntimeError(f"no 'Run took' line in PySPH's output:\n{text}")
    return n * n * steps / float(took.group(1))


#: molstress's variants by name: the schemes, and WCSPH set up as PySPH's TVF and EDAC schemes
#: (transport velocity with the background pressure ρ c_s² of PySPH's example)
VARIANTS = {"wcsph": [], "mfm": ["scheme.name=mfm"],
            "tvf": ["scheme.transport_velocity=true", "fluid.p_ref=100"],
            "edac": ["scheme.transport_velocity=true", "scheme.pressure=edac", "fluid.p_ref=100"]}


def molstress_rate(variant: str, n: int, steps: int, threads: int,
                   repeat: int = 3) -> tuple[float, float]:
    """(particle-updates/s, dt) of the taylor-green case at n × n over its first ``steps``
    steps, the steps PySPH runs: the median over ``repeat`` runs, each from the initial state
    (set-up not timed, as PySPH's "Run took" leaves its own out), after one such run that
    compiles, or loads from numba's cache, every function the steps reach (the re-sorting
    every 200 steps, the lists' cell bound and rebuilds: ~40 ms the first time in a run)."""
    out = tempfile.mkdtemp(prefix=f"bench-tgv-{variant}-")
    cfg = config.load("taylor-green", [
        f"lattice.spacing={1.0 / n!r}", *VARIANTS[variant], f'output.dir="{out}"',
        "output.progress=false", "output.snapshot_interval=0", "output.checkpoint_interval=1e9",
        "output.timeseries_interval=1e9"])
    numba.set_num_threads(threads)
    walls = []
    try:
        for k in range(repeat + 1):
            sim = Simulation(cfg, out, overwrite=True)     # each run replaces the last
            t0 = time.perf_counter()
            sim.run(max_steps=steps, progress=False)
            if k:                                   # the first run compiles
                walls.append(time.perf_counter() - t0)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return n * n * steps / statistics.median(walls), sim.dt0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pysph", default="", help="the pysph executable of its own venv")
    p.add_argument("--n", type=int, default=100)
    p.add_argument("--steps", type=int, default=500)
    p.add_argument("--schemes", nargs="+", default=["wcsph", "mfm"], choices=VARIANTS,
                   help="molstress variants: the schemes, or tvf and edac (WCSPH set up as "
                        "PySPH's)")
    p.add_argument("--pysph-schemes", nargs="+", default=["tvf", "edac"])
    p.add_argument("--repeat", type=int, default=3,
                   help="molstress runs per figure (their median); PySPH runs once")
    args = p.parse_args()
    threads = sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)})
    print(f"Taylor–Green, {args.n} x {args.n} particles, {args.steps} steps, "
          f"{numba.config.NUMBA_NUM_THREADS} cores available")
    print(f"{'code':>9} {'scheme':>6} {'threads':>7} {'updates/s':>10}")
    rates = {}
    if args.pysph:
        for scheme in args.pysph_schemes:
            for t in threads:
                rates["pysph", scheme, t] = pysph_rate(args.pysph, scheme, args.n, args.steps, t)
                print(f"{'PySPH':>9} {scheme:>6} {t:>7} {rates['pysph', scheme, t]:>10.3g}")
    for scheme in args.schemes:
        for t in threads:
            rates["ours", scheme, t], dt = molstress_rate(scheme, args.n, args.steps, t,
                                                          args.repeat)
            print(f"{'molstress':>9} {scheme:>6} {t:>7} {rates['ours', scheme, t]:>10.3g}"
                  f"   (dt {dt:.3g} s)")
    if args.pysph:
        print("ratios molstress / PySPH at equal threads:")
        for scheme in args.schemes:
            for ps in args.pysph_schemes:
                r = ", ".join(f"{rates['ours', scheme, t] / rates['pysph', ps, t]:.2f} "
                              f"({t} thr)" for t in threads)
                print(f"  {scheme} / {ps}: {r}")


if __name__ == "__main__":
    main()
