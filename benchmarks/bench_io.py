"""Writing and reading one 336 x 336 snapshot and checkpoint (what a run writes every output
interval and reads on a resume): wall time of each, median of ``--repeat``, and the sizes.

    python benchmarks/bench_io.py [--n 336] [--repeat 21]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from molstress.cases import synthetic_flow
from molstress.core.box import pad3
from molstress.io import read_snapshot, write_snapshot
from molstress.io.checkpoint import Checkpoint, read_checkpoint, write_checkpoint


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=336)
    p.add_argument("--repeat", type=int, default=21)
    args = p.parse_args()
    out = Path(tempfile.mkdtemp(prefix="bench-io-"))
    snap = synthetic_flow(n=args.n, length=0.042)
    n = snap.n
    pad = np.zeros((n, 3))
    ck = Checkpoint(x3=pad3(snap.x), v3=pad3(snap.v), a3=pad, ab3=pad, rho=snap.rho,
                    p=snap.rho, m=snap.m, H=snap.H, vsig=snap.H, ids=np.arange(1, n + 1),
                    t=0.0, step=0, counters={}, config={})
    snap_path, ck_path = out / "snapshot_000.hdf5", out / "checkpoint.hdf5"
    cases = [("write_snapshot", lambda: write_snapshot(snap_path, snap)),
             ("read_snapshot", lambda: read_snapshot(snap_path)),
             ("write_checkpoint", lambda: write_checkpoint(ck_path, ck)),
             ("read_checkpoint", lambda: read_checkpoint(ck_path))]
    print(f"{n} particles ({args.n} x {args.n}), median and min of {args.repeat} [ms]")
    for name, call in cases:
        call()                                    # the first call imports and warms the cache
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            call()
            times.append(1e3 * (time.perf_counter() - t0))
        path = snap_path if "snapshot" in name else ck_path
        print(f"{name:>17} {statistics.median(times):8.1f} {min(times):8.1f}   "
              f"{path.stat().st_size / 1e6:6.2f} MB")


if __name__ == "__main__":
    main()
