"""Checkpoints: the complete state of a run (HDF5, written atomically), enough to continue it
bit for bit."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ..core.box import Box
from .hdf5 import dataset, put, put_text, read_array, read_own, seal, text, write_hdf5

PREFIX = "molstress-checkpoint-"    # the format attribute of every version's checkpoints
MAGIC = PREFIX + "2"
ARRAYS = ("x3", "v3", "a3", "ab3", "rho", "p", "m", "H", "ids")
OPTIONAL = ("vsig",)      # stored only by the schemes that have them
POSITIVE = ("m", "rho", "H")


@dataclass
class Checkpoint:
    """x3, v3, a3, ab3 (N, 3); rho, p, m, H (N,); vsig (N,) or None; t, step; schedule
    counters; the resolved config; ids (N,) particle IDs. ab3 is the transport-velocity
    acceleration (zeros when the scheme has none); vsig the signal speeds of schemes whose
    time step needs them."""

    x3: np.ndarray
    v3: np.ndarray
    a3: np.ndarray
    ab3: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    m: np.ndarray
    H: np.ndarray
    vsig: np.ndarray | None
    ids: np.ndarray
    t: float
    step: int
    counters: dict
    config: dict


def write_checkpoint(path: str | os.PathLike, ck: Checkpoint) -> Path:
    path = Path(path)
    with write_hdf5(path) as f:
        for name in ARRAYS:
            put(f, name, getattr(ck, name))
        for name in OPTIONAL:
            if getattr(ck, name) is not None:
                put(f, name, getattr(ck, name))
        f.attrs.update({"t": ck.t, "step": ck.step})
        for key, value in {"format": MAGIC, "counters": json.dumps(ck.counters),
                           "config": json.dumps(ck.config, sort_keys=True)}.items():
            put_text(f, key, value)
        seal(f)
    return path


def is_checkpoint(f: h5py.File) -> bool:
    """Whether an open HDF5 file is a molstress checkpoint (of this version or another)."""
    fmt = text(f.attrs.get("format"))
    return fmt is not None and fmt.startswith(PREFIX)


@dataclass(frozen=True)
class Head:
    """What a checkpoint says of its run besides its particles: t [s], step, n (the number of
    particles) and the resolved config."""

    t: float
    step: int
    n: int
    config: dict


def read_checkpoint(path: str | os.PathLike) -> Checkpoint:
    """The checkpoint at ``path``; ValueError, naming it, for a file that is not one of this
    version's."""
    return _reading(path, _whole)


def read_head(path: str | os.PathLike) -> Head:
    """The checkpoint's ``Head``, without reading its particles: ``molstress info`` of a
    running 256³ run would read all 2.4 GB of them, in the memory the run uses."""
    return _reading(path, lambda f, path: Head(
        _scalar(f, "t", path), int(_scalar(f, "step", path)), _count(f, path),
        _json(f, "config", path)))


def _reading(path: str | os.PathLike, read):
    """read(f, path) of the checkpoint at ``path`` open as f, once it is known to be one."""
    path = Path(path)
    with read_own(path, "checkpoint", is_checkpoint, MAGIC) as f:
        return read(f, path)


def _whole(f: h5py.File, path: Path) -> Checkpoint:
    n = _count(f, path)
    arrays = {name: _array(f, name, n, path) for name in ARRAYS}
    arrays.update({name: _array(f, name, n, path) if name in f else None
                   for name in OPTIONAL})
    return Checkpoint(**arrays, t=_scalar(f, "t", path), step=int(_scalar(f, "step", path)),
                      counters=_json(f, "counters", path), config=_json(f, "config", path))


def check_in_box(ck: Checkpoint, box: Box, path: str | os.PathLike) -> None:
    """Raise ValueError, naming ``path``, where the checkpoint's positions do not lie in the
    run's box (``box``, from its config) as a run leaves them: in [0, L] on every axis (a run
    folds them back each step on periodic ones), and 0, as are the velocities, on the axes
    beyond box.dim of the padded (N, 3) arrays. The compiled loops take a particle outside
    for one inside: one at x = 5.3 in a periodic box of 1 m ran on without an error."""
    d = box.dim
    outside = ~Box(box.lengths, periodic=False).contains(ck.x3[:, :d])   # closed on every axis
    if outside.any():
        i = int(np.argmax(outside))
        raise ValueError(f"{path}: a damaged checkpoint (its x3 at particle {i}, "
                         f"{ck.x3[i, :d].tolist()} m, lies outside the run's {box})")
    for name in ("x3", "v3"):
        off = np.any(getattr(ck, name)[:, d:] != 0.0, axis=1)
        if off.any():
            i = int(np.argmax(off))
            raise ValueError(f"{path}: a damaged checkpoint (its {name} at particle {i}, "
                             f"{getattr(ck, name)[i].tolist()}, is not 0 beyond the run's "
                             f"{d} dimensions)")


# A checkpoint of this format always has what these read, as write_checkpoint wrote it: where
# it is not so, the file was damaged (or edited) after it was written, and the error says which
# part. A run resumed from arrays of another shape or type would fail steps later, in compiled
# code or as a blow-up, or, from float32, go on where its run would not have.
def _count(f: h5py.File, path: Path) -> int:
    """N, the number of particles: the length of the masses m, which every array shares."""
    shape = dataset(f, "m", path, "checkpoint").shape
    if len(shape) != 1 or shape[0] == 0:
        raise ValueError(f"{path}: a damaged checkpoint (its m has shape {shape}, not (N,) "
                         f"with N > 0)")
    return shape[0]


def _array(f: h5py.File, name: str, n: int, path: Path) -> np.ndarray:
    """The dataset ``name`` of n particles as write_checkpoint wrote it (``read_array``):
    float64 (integers for the IDs) of shape (n, 3) for the vectors and (n,) otherwise, finite,
    and positive for the masses, densities and smoothing lengths."""
    return read_array(f, name, (n, 3) if name.endswith("3") else (n,), path, "checkpoint",
                      "particle", positive=name in POSITIVE, integers=name == "ids")


def _json(f: h5py.File, key: str, path: Path) -> dict:
    string = text(f.attrs.get(key))
    try:
        value = json.loads(string) if string is not None else None
    except ValueError as exc:                     # JSONDecodeError
        raise ValueError(f"{path}: a damaged checkpoint (its {key} is not JSON: "
                         f"{exc})") from None
    if not isinstance(value, dict):
        raise ValueError(f"{path}: a damaged checkpoint (its {key} is not a JSON object)")
    return value


def _scalar(f: h5py.File, key: str, path: Path) -> float:
    """The attribute t [s] or step: a finite number, and for the step a whole one ≥ 0."""
    value = f.attrs.get(key)
    ok = np.ndim(value) == 0 and np.asarray(value).dtype.kind in "iuf" and \
        np.isfinite(value) and (key != "step" or (value >= 0 and value == int(value)))
    if not ok:
        shown = value.item() if isinstance(value, np.generic) else value
        raise ValueError(f"{path}: a damaged checkpoint (its {key} is {shown!r})")
    return float(value)
