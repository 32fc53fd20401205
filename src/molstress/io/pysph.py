"""PySPH output files (``pysph.solver.output``: what ``pysph run`` dumps), read as a Snapshot.

PySPH writes HDF5 when h5py is installed (groups ``solver_data``, with the time ``t`` as an
attribute, and ``particles/NAME/arrays/PROP``, one dataset per property, an empty one where its
``stored`` attribute is false), and otherwise a NumPy ``.npz`` (format version 2: ``particles``
and ``solver_data`` as pickled dicts of arrays; version 1 kept the arrays under ``arrays``).
The properties read are x, y, z (m), u, v, w (m/s), m (kg), rho, p and, in a detailed output,
au, av, aw (m/s², as ``Snapshot.a``); gid (when set) gives the IDs, and only real particles
(tag 0) are kept. PySPH has no units: the values are taken as SI.

Two things the files do not hold must come from the user:
- the domain (PySPH's DomainManager): ``domain`` = ((xmin, xmax), ...) per axis, which also
  gives the dimension; positions are returned relative to its lower corner, since a Box is
  [0, L) per axis;
- the kernel's support radius: PySPH's h is its kernel's scale (the support is 2h or 3h by
  kernel), so no H is returned and an analysis takes its own (N_NGB and the mean spacing).

The pickles of a ``.npz`` are read with an unpickler that builds NumPy arrays, dtypes and
scalars and the builtin containers, and refuses anything else: a file cannot run code.
"""

from __future__ import annotations

import contextlib
import pickle
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np
from numpy.lib import format as npy

from .._errors import did_you_mean
from ..core.box import Box, from_domain
from .gizmo import Snapshot
from .hdf5 import read_data, read_hdf5

try:  # numpy >= 2
    from numpy._core import multiarray as _multiarray
except ImportError:  # pragma: no cover - numpy 1.x
    from numpy.core import multiarray as _multiarray

#: gid of a particle PySPH has not numbered (UINT_MAX: serial runs).
UNSET_GID = 2**32 - 1

#: What a PySPH pickle may build: arrays, their dtypes and scalars, under either numpy name.
_PICKLE_GLOBALS = {
    (mod, name): obj
    for mod in ("numpy.core.multiarray", "numpy._core.multiarray")
    for name, obj in (("_reconstruct", _multiarray._reconstruct),
                      ("scalar", _multiarray.scalar))
} | {("numpy", "ndarray"): np.ndarray, ("numpy", "dtype"): np.dtype}


class _Refused(pickle.UnpicklingError):
    """A pickle that would build something other than arrays."""


class _ArraysOnly(pickle.Unpickler):
    def find_class(self, module, name):
        try:
            return _PICKLE_GLOBALS[(module, name)]
        except KeyError:
            raise _Refused(f"{module}.{name} is not an array") from None


def is_pysph(path: Path) -> bool:
    """Whether ``path`` (an existing file) is laid out as PySPH output: a zip (``.npz``), or an
    HDF5 file with the groups ``particles`` and ``solver_data``. A file that HDF5 cannot open
    (truncated, say) is not, and is left to the snapshot reader to report with its name."""
    if zipfile.is_zipfile(path):
        return True
    if not h5py.is_hdf5(path):
        return False
    try:
        with read_hdf5(path) as f:
            return "particles" in f and "solver_data" in f
    except ValueError:
        return False


def read_pysph(path: str | Path, domain, periodic=True, array: str | None = None):
    """The particle array ``array`` of PySPH output ``path`` as a Snapshot (source "pysph").

    domain: ((xmin, xmax), ...) [m], 1 to 3 axes, PySPH's DomainManager bounds; periodic: one
    bool or one per axis; array: the particle array's name (default: the only one, else
    "fluid"). Positions are relative to (xmin, ...). Raises ValueError for files that are not
    PySPH output, pickles of anything but arrays, and data that does not fit the domain."""
    path = Path(path)
    try:
        lo, box = _domain(domain, periodic)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    dim = box.dim
    t, arrays = read_arrays(path)
    if not arrays:
        raise ValueError(f"{path}: PySPH output without particle arrays")
    if array is None:
        if len(arrays) == 1:
            array = next(iter(arrays))
        elif "fluid" in arrays:
            array = "fluid"
        else:
            raise ValueError(f"{path}: holds the particle arrays {', '.join(sorted(arrays))}; "
                             "say which (array=, CLI --array)")
    # PySPH stores an empty array for a property it did not keep
    props = {name: np.asarray(a) for name, a in named_array(path, arrays, array).items()
             if np.size(a)}
    if "x" not in props:
        raise ValueError(f"{path}: particle array {array!r} lacks the property x")
    n = props["x"].shape[0]
    for name in ("x", "y", "z", "u", "v", "w", "m", "rho", "p", "au", "av", "aw", "gid",
                 "tag"):
        if name in props and props[name].shape != (n,):
            raise ValueError(f"{path}: property {name} of {array!r} has shape "
                             f"{props[name].shape}, expected ({n},)")
        if name in props and props[name].dtype.kind not in "iuf":
            raise ValueError(f"{path}: property {name} of {array!r} holds "
                             f"{props[name].dtype}, not numbers")
    # real particles only (PySPH's tag 0), as its output keeps them by default
    keep = props["tag"] == 0 if "tag" in props else slice(None)

    def prop(name: str, required: bool = True) -> np.ndarray | None:
        """The real particles' values of a property; None where it is not kept."""
        if name not in props:
            if required:
                raise ValueError(f"{path}: particle array {array!r} lacks the property {name}")
            return None
        return props[name][keep]

    axes, vel, acc = "xyz", "uvw", ("au", "av", "aw")
    for a in range(dim, 3):          # the axes the domain leaves out must be empty
        c = prop(axes[a], False)
        if c is not None and np.any(c != 0.0):
            raise ValueError(f"{path}: {axes[a]} is not 0 everywhere, but the domain has "
                             f"{dim} axes")
    a3 = [prop(acc[a], False) for a in range(dim)]
    ids = prop("gid", False)
    if ids is not None and (np.any(ids == UNSET_GID) or np.unique(ids).size != ids.size):
        ids = None
    # read before the try, whose errors get the path: prop's name the file already
    x = np.column_stack([prop(axes[a]) for a in range(dim)]) - lo
    v, m = np.column_stack([prop(vel[a]) for a in range(dim)]), prop("m")
    rho, p = prop("rho", False), prop("p", False)
    try:
        return Snapshot(
            x=x, v=v, m=m, box=box, time=t, rho=rho, p=p,
            a=None if any(c is None for c in a3) else np.column_stack(a3),
            ids=ids, source="pysph").validated()
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def named_array(path: Path, arrays: dict[str, dict], array: str) -> dict[str, np.ndarray]:
    """``arrays[array]`` of ``read_arrays(path)``; ValueError, with a did-you-mean and the
    arrays there are, where the file has no such particle array."""
    if array not in arrays:
        raise ValueError(f"{path}: no particle array {array!r}{did_you_mean(array, arrays)}; "
                         f"it holds {', '.join(sorted(arrays))}")
    return arrays[array]


def _domain(domain, periodic) -> tuple[np.ndarray, Box]:
    if domain is None:
        raise ValueError("PySPH output does not record its domain: give it as "
                         "domain=((xmin, xmax), ...) (CLI: --domain XMIN XMAX [YMIN YMAX ...])")
    return from_domain(domain, periodic)


def read_arrays(path: Path) -> tuple[float, dict[str, dict[str, np.ndarray]]]:
    """PySPH output's time t [s] and its particle arrays, each {property: values} (an empty
    array for a property that PySPH did not keep), as the file holds them."""
    return _read_npz(path) if zipfile.is_zipfile(path) else _read_hdf5(path)


def read_time(path: Path) -> float:
    """The time t [s] of PySPH output (either format), from its solver_data alone."""
    if zipfile.is_zipfile(path):
        with _open_zip(path) as z:
            return _time(_member(z, _members(z, path)["solver_data"], path), path)
    with read_hdf5(path) as f:
        _check_hdf5(f, path)
        return _time(dict(f["solver_data"].attrs), path)


def _check_hdf5(f: h5py.File, path: Path) -> None:
    if not all(isinstance(f.get(g), h5py.Group) for g in ("particles", "solver_data")):
        raise ValueError(f"{path}: not PySPH output (needs the groups particles and "
                         "solver_data)")


def _read_hdf5(path: Path) -> tuple[float, dict]:
    with read_hdf5(path) as f:
        _check_hdf5(f, path)
        t = _time(dict(f["solver_data"].attrs), path)
        arrays = {}
        for name, grp in f["particles"].items():
            if not isinstance(grp, h5py.Group) or not isinstance(grp.get("arrays"), h5py.Group):
                raise ValueError(f"{path}: particles/{name} has no group arrays")
            arrays[name] = {p: read_data(ds, path, "PySPH output")
                            for p, ds in grp["arrays"].items() if isinstance(ds, h5py.Dataset)}
    return t, arrays


def _read_npz(path: Path) -> tuple[float, dict]:
    with _open_zip(path) as z:
        members = _members(z, path)
        held = _member(z, members["version"], path)
        version = int(held) if np.shape(held) == () and np.asarray(held).dtype.kind in "iu" \
            else None
        solver = _dict(_member(z, members["solver_data"], path), "solver_data", path)
        if version == 2 and "particles" in members:
            particles = _dict(_member(z, members["particles"], path), "particles", path, True)
            arrays = {name: _dict(info.get("arrays", {}), f"particles' {name} arrays", path)
                      for name, info in particles.items()}
        elif version == 1 and "arrays" in members:
            arrays = _dict(_member(z, members["arrays"], path), "arrays", path, True)
        else:
            raise ValueError(f"{path}: PySPH output of unknown format version {held!r}")
    return _time(solver, path), arrays


def _dict(obj, name: str, path: Path, of_dicts: bool = False) -> dict:
    """``obj``, a member of a .npz, checked to be what PySPH pickles there: a dict (of dicts,
    where ``of_dicts``)."""
    if not isinstance(obj, dict) or (of_dicts and not all(isinstance(v, dict)
                                                          for v in obj.values())):
        raise ValueError(f"{path}: its {name} is not what PySPH writes (a dict"
                         f"{' of dicts' if of_dicts else ''})")
    return dict(obj)


@contextlib.contextmanager
def _open_zip(path: Path) -> Iterator[zipfile.ZipFile]:
    """The zip archive ``path`` (a .npz), once each member has passed its CRC check; a damaged
    archive is a ValueError naming ``path``. zipfile checks a member's CRC only at its end,
    after the unpickler has read garbage, so the whole archive is checked first (an archive
    of 96 MB, twelve properties of 10⁶ particles, takes 35 ms here, from the page cache)."""
    try:
        with zipfile.ZipFile(path) as z:
            bad = z.testzip()
            if bad is not None:
                raise ValueError(f"{path}: damaged zip file ({bad} fails its CRC check)")
            yield z
    except (zipfile.BadZipFile, zlib.error, NotImplementedError, EOFError, OSError) as exc:
        # NotImplementedError: a compression method that zipfile does not have; OSError: a
        # member's offset beyond the file (EINVAL), as well as a failing disk
        raise ValueError(f"{path}: unreadable zip file ({exc})") from None


def _members(z: zipfile.ZipFile, path: Path) -> dict[str, str]:
    """The archive's .npy files by name, version and solver_data among them."""
    members = {m.removesuffix(".npy"): m for m in z.namelist()}
    if "version" not in members or "solver_data" not in members:
        raise ValueError(f"{path}: a zip file, but not PySPH output (needs version and "
                         "solver_data)")
    return members


def _member(z: zipfile.ZipFile, name: str, path: Path):
    """One .npy of the archive: an array, or the object a 0-d object array holds (a dict)."""
    with z.open(name) as fh:
        try:
            version = npy.read_magic(fh)
            shape, fortran, dtype = (npy.read_array_header_1_0(fh) if version == (1, 0)
                                     else npy.read_array_header_2_0(fh))
            if not dtype.hasobject:
                count = int(np.prod(shape))
                a = np.frombuffer(fh.read(count * dtype.itemsize), dtype=dtype, count=count)
                return a.reshape(shape, order="F" if fortran else "C")
            obj = _ArraysOnly(fh).load()
        except _Refused as exc:
            raise ValueError(f"{path}: {name} holds more than arrays ({exc}); not reading "
                             "it") from None
        except Exception as exc:  # noqa: BLE001 - bytes that passed the CRC but are no pickle
            # of arrays (the unpickler builds nothing else) fail as the unpickler stops:
            # UnpicklingError, EOFError, ValueError, TypeError, ...
            raise ValueError(f"{path}: {name} is not a NumPy array file ({exc})") from None
    if isinstance(obj, np.ndarray) and obj.dtype.hasobject and obj.size == 1:
        obj = obj.reshape(()).item()
    return obj


def _time(solver: dict, path: Path) -> float:
    if "t" not in solver:
        raise ValueError(f"{path}: PySPH output without the time t in its solver_data")
    try:
        t = float(solver["t"])
    except (TypeError, ValueError):
        t = np.nan
    if not np.isfinite(t):
        raise ValueError(f"{path}: its solver_data's time t is {solver['t']!r}, not a finite "
                         "number")
    return t
