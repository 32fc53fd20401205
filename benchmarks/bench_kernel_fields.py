"""Time ``kernel_fields`` at every particle of periodic 2D sets (N_NGB = 32), 1 and 2 threads.

    python benchmarks/bench_kernel_fields.py [--repeat 5] [--sizes 10000 112896 1000000]

Prints one table: N, threads, median / min wall time of the whole call (validation, binning,
both passes) after compilation, and ns per particle pair. 112,896 = 336², the paper's case.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numba
import numpy as np

from molstress import Box, kernels
from molstress.analysis import kernel_fields
from molstress.cases import lattice
from molstress.neighbors import neighbor_lists


def particle_set(n: int, L: float = 0.042):
    side = int(round(np.sqrt(n)))
    box = Box([L, L])
    x = lattice(side, box, jitter=0.2, seed=1)
    rng = np.random.default_rng(2)
    v = rng.normal(size=x.shape)
    dl = L / side
    return x, v, 1000.0 * dl * dl, kernels.support_radius(32, dl, 2), box


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--sizes", type=int, nargs="+", default=[10_000, 112_896, 1_000_000])
    args = p.parse_args()
    max_threads = numba.config.NUMBA_NUM_THREADS
    threads = sorted({1, min(2, max_threads)})
    print(f"kernel_fields, 2D periodic jittered lattice, Wendland C4, N_NGB = 32, "
          f"{max_threads} cores available, median of {args.repeat}")
    print(f"{'N':>9} {'threads':>7} {'median s':>9} {'min s':>8} {'pairs/pt':>8} "
          f"{'ns/pair':>8} {'us/particle':>11}")
    for n in args.sizes:
        x, v, m, H, box = particle_set(n)
        kernel_fields(x, v, m, H, box)                # compile (or load the cache) first
        npairs = neighbor_lists(x, x, H, box).indices.size
        for t in threads:
            numba.set_num_threads(t)
            times = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                kernel_fields(x, v, m, H, box)
                times.append(time.perf_counter() - t0)
            med = statistics.median(times)
            print(f"{x.shape[0]:>9} {t:>7} {med:>9.4f} {min(times):>8.4f} "
                  f"{npairs / x.shape[0]:>8.1f} {1e9 * med / npairs:>8.2f} "
                  f"{1e6 * med / x.shape[0]:>11.3f}")
        numba.set_num_threads(max_threads)
    # the reference the issue quotes: scipy's k-d tree, k = 32 query only, one worker
    from scipy.spatial import cKDTree

    x, v, m, H, box = particle_set(112_896)
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        cKDTree(x, boxsize=box.lengths).query(x, k=32, workers=1)
        times.append(time.perf_counter() - t0)
    print(f"reference: scipy cKDTree build + k=32 query, N = {x.shape[0]}, 1 worker: "
          f"median {statistics.median(times):.4f} s")


if __name__ == "__main__":
    main()
