"""The run's time series: a CSV file, one row per output time, flushed as it is written."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from .atomic import atomic_path


def columns(dim: int) -> list[str]:
    mom = [f"momentum_{c}" for c in "xyz"[:dim]]
    return ["step", "t", "dt", "kinetic_energy", "u_rms", "max_v", "max_drho", "total_mass",
            *mom, "injected_power", "drag_power"]


class TimeSeriesWriter:
    """Appends rows to ``path`` (created with a header); ``truncate(step)`` keeps rows <= step
    (used when a run resumes from a checkpoint)."""

    def __init__(self, path: str | os.PathLike, dim: int):
        self.path = Path(path)
        self.cols = columns(dim)
        if not self.path.exists():
            with atomic_path(self.path) as tmp:
                tmp.write_text(",".join(self.cols) + "\n")

    def write(self, row: dict) -> None:
        with open(self.path, "a", newline="") as f:
            f.write(",".join(_fmt(row[c]) for c in self.cols) + "\n")

    def truncate(self, step: int) -> None:
        with open(self.path, newline="") as f:
            rows = list(csv.reader(f))
        keep = [rows[0]] + [r for r in rows[1:] if r and int(r[0]) <= step]
        with atomic_path(self.path) as tmp:
            tmp.write_text("".join(",".join(r) + "\n" for r in keep))


def _fmt(v) -> str:
    return str(int(v)) if isinstance(v, (int, np.integer)) else repr(float(v))


def read_timeseries(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Columns of a time-series file as float arrays (``step`` as int)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty time-series file")
    head, data = rows[0], np.array(rows[1:], dtype=np.float64).reshape(-1, len(rows[0]))
    out = {c: data[:, k] for k, c in enumerate(head)}
    out["step"] = out["step"].astype(np.int64)
    return out
