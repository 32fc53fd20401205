"""Report generation for one 336 x 336 snapshot (grid 672 x 672, spectrum, kernel fields at the
672² grid points, all figures): wall time of ``build_report``, median of ``--repeat``.

    python benchmarks/bench_report.py [--n 336] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from molstress.cases import synthetic_flow
from molstress.io import write_snapshot
from molstress.report import build_report


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=336)
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    run = Path(tempfile.mkdtemp(prefix="bench-report-"))
    snap = synthetic_flow(n=args.n, length=0.042)
    write_snapshot(run / "snapshot_000.hdf5", snap)
    build_report(run, run / "report", interval=(0, 1), t_star=0.0)   # compile / cache first
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        build_report(run, run / "report", interval=(0, 1), t_star=0.0)
        times.append(time.perf_counter() - t0)
    print(f"report of one {args.n} x {args.n} snapshot (grid {2 * args.n} x {2 * args.n}): "
          f"median {statistics.median(times):.2f} s, min {min(times):.2f} s over {args.repeat}")


if __name__ == "__main__":
    main()
