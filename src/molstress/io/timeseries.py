"""The run's time series: a CSV file, one row per output time, flushed as it is written."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from .atomic import raise_naming, write_text


def columns(dim: int) -> list[str]:
    mom = [f"momentum_{c}" for c in "xyz"[:dim]]
    return ["step", "t", "dt", "kinetic_energy", "u_rms", "max_v", "max_drho", "total_mass",
            *mom, "injected_power", "drag_power"]


class TimeSeriesWriter:
    """Appends rows to ``path`` (created with a header); ``truncate(step)`` keeps rows <= step
    (used when a run resumes from a checkpoint) and returns how many."""

    def __init__(self, path: str | os.PathLike, dim: int):
        self.path = Path(path)
        self.cols = columns(dim)
        if not self.path.exists():
            write_text(self.path, ",".join(self.cols) + "\n")

    def write(self, row: dict) -> None:
        try:
            with open(self.path, "a", newline="", encoding="utf-8") as f:
                f.write(",".join(_fmt(row[c]) for c in self.cols) + "\n")
        except OSError as exc:
            raise_naming(exc, self.path)

    def truncate(self, step: int) -> int:
        # a file that is not a time series of this run is an error, not lost
        rows, dim, _ = _checked(self.path)
        if rows[0] != self.cols:
            raise ValueError(f"{self.path}: the time series of a {dim}D run")
        keep = [rows[0]] + [r for r in rows[1:] if int(r[0]) <= step]
        write_text(self.path, "".join(",".join(r) + "\n" for r in keep))
        return len(keep) - 1


def _fmt(v) -> str:
    return str(int(v)) if isinstance(v, (int, np.integer)) else repr(float(v))


def read_timeseries(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Columns of a time-series file as float arrays (``step`` as int).

    A last line without its newline is a row still being written (the run is going) or cut off
    by a crash, and is left out. ValueError, naming the file, for one that is not a time series
    of ours: no header of ``columns``' names, a row of another length, a field not a number.
    """
    rows, _, data = _checked(Path(path))
    out = {c: data[:, k] for k, c in enumerate(rows[0])}
    out["step"] = out["step"].astype(np.int64)
    return out


def _checked(path: Path) -> tuple[list[list[str]], int, np.ndarray]:
    """(rows as read, dim, the data rows as an (n, columns) float array) of a time-series file,
    or the ValueError of ``read_timeseries``."""
    rows = _rows(path)
    if not rows:
        raise ValueError(f"{path}: empty time-series file")
    head = rows[0]
    dims = [dim for dim in (1, 2, 3) if head == columns(dim)]
    if not dims:
        raise ValueError(f"{path}: not a molstress time series (its header is "
                         f"{','.join(head)[:60]!r})")
    for k, r in enumerate(rows[1:], start=2):
        if len(r) != len(head):
            raise ValueError(f"{path}: line {k} has {len(r)} fields, the header {len(head)}")
    try:
        data = np.array(rows[1:], dtype=np.float64).reshape(-1, len(head))
    except ValueError:
        k = next(k for k, r in enumerate(rows[1:], start=2) if not _numbers(r))
        raise ValueError(f"{path}: line {k} is not all numbers") from None
    return rows, dims[0], data


def _rows(path: Path) -> list[list[str]]:
    """The file's lines split at commas, without a last line that lacks its newline (a row
    being written, or one a crash cut off: it is neither read nor kept on resume)."""
    with open(path, newline="", encoding="utf-8") as f:
        text = f.read()
    return list(csv.reader(text[:text.rfind("\n") + 1].splitlines()))


def _numbers(row: list[str]) -> bool:
    try:
        [float(v) for v in row]
    except ValueError:
        return False
    return True
