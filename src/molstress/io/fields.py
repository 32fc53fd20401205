"""HDF5 output of a kernel-element analysis (``molstress analyze``): ``write_fields`` and
``read_fields``, which gives back what was written, checked."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ..analysis import KernelFields, PrincipalStresses
from ..core.box import Box
from .hdf5 import put, read_array, read_hdf5, read_own, seal, text, write_hdf5
from .vtk import write_vtu

#: Roman numerals of the principal stresses, tau_I >= tau_II >= tau_III (Eq. 22).
PRINCIPAL = ("I", "II", "III")

PREFIX = "molstress-fields-"     # the format attribute of every version's fields files
MAGIC = PREFIX + "1"
#: the reference attribute of every fields file, the first (which had no format) too
REFERENCE = "Okraschevski et al., Phys. Rev. E 103, 033304 (2021), Eqs. 2-10, 21-27"

#: each dataset's shape after its first axis (one row per point), in units of dim: a scalar,
#: a vector or a tensor; "vorticity" (written for dim >= 2) is grad_U's and is not read back
LAYOUT = {"points": 1, "H": 0, "rho": 0, "momentum": 1, "U": 1, "grad_U": 2, "tau": 2,
          "div_tau": 1, "spherical_force": 1, "n_eff": 0, "tau_principal": 1,
          "tau_directions": 2}
OPTIONAL = {"a_avg": 1}
POSITIVE = ("H", "rho")


@dataclass(frozen=True)
class FieldsFile:
    """What ``write_fields`` wrote: the kernel-element fields at their points, their principal
    stresses, and meta, the analysis' own record (for ``molstress analyze``: the snapshot, its
    time in s and how H was chosen)."""

    fields: KernelFields
    principal: PrincipalStresses
    meta: dict


def _point_fields(fields: KernelFields) -> dict[str, np.ndarray]:
    """The kernel-element fields at the points, named as KernelFields' attributes."""
    out = {name: getattr(fields, name) for name in (
        "H", "rho", "momentum", "U", "grad_U", "tau", "div_tau", "spherical_force", "n_eff")}
    if fields.a_avg is not None:
        out["a_avg"] = fields.a_avg
    if fields.dim >= 2:
        out["vorticity"] = fields.vorticity
    return out


def write_fields(path: str | os.PathLike, fields: KernelFields, principal: PrincipalStresses,
                 meta: dict | None = None) -> Path:
    """Write the fields at their points, atomically (datasets named as the attributes, SI;
    tau_principal and tau_directions are ``principal``'s values and directions), with the
    checksums of ``io.hdf5``: Fletcher-32 of the data, a CRC-32 of the attributes."""
    path = Path(path)
    with write_hdf5(path) as f:
        put(f, "points", fields.points)
        for name, a in _point_fields(fields).items():
            put(f, name, a)
        put(f, "tau_principal", principal.values)
        put(f, "tau_directions", principal.directions)
        f.attrs.update({
            "format": MAGIC, "kernel": fields.kernel, "dim": fields.dim,
            "box_lengths": fields.box.lengths, "periodic": fields.box.periodic.astype(np.int8),
            "meta": json.dumps(meta or {}, sort_keys=True, default=str),
            "reference": REFERENCE,
        })
        seal(f)
    return path


def is_fields(f: h5py.File) -> bool:
    """Whether an open HDF5 file is a kernel-element analysis of ``write_fields`` (of any
    version: the first had no format attribute, but the reference of all of them)."""
    fmt = text(f.attrs.get("format"))
    if fmt is not None:
        return fmt.startswith(PREFIX)
    return text(f.attrs.get("reference")) == REFERENCE and "tau" in f


def holds_fields(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a kernel-element analysis (a fields file, or a folder that holds
    fields.hdf5), as against a snapshot or a run; False for a file that cannot be read, of
    which ``read_fields`` or ``read_snapshot`` names the fault."""
    path = Path(path)
    if path.is_dir():
        return (path / "fields.hdf5").is_file()
    try:
        with read_hdf5(path) as f:
            return is_fields(f)
    except (OSError, ValueError):
        return False


def read_fields(path: str | os.PathLike) -> FieldsFile:
    """The ``FieldsFile`` at ``path`` (``molstress analyze``'s fields.hdf5, or a folder that
    holds one); ValueError, naming the file, for one that is not such a file, is of another
    version, or whose parts are not as ``write_fields`` writes them (a damaged or edited
    file): every array float64, one row per point of the shape of its kind, finite, H and
    rho > 0, the points inside the box."""
    path = Path(path)
    if path.is_dir() and (path / "fields.hdf5").is_file():
        path = path / "fields.hdf5"
    with read_own(path, "fields file", is_fields, MAGIC, unversioned=True) as f:
        return _read(f, path)


def _damaged(path: Path, why: str) -> ValueError:
    return ValueError(f"{path}: a damaged fields file ({why})")


def _shown(value):
    """An attribute's value as Python's (4, not np.int64(4); [0.5], not array([0.5]))."""
    return value.tolist() if isinstance(value, (np.ndarray, np.generic)) else value


def _read(f: h5py.File, path: Path) -> FieldsFile:
    dim = f.attrs.get("dim")
    if not (np.ndim(dim) == 0 and np.asarray(dim).dtype.kind in "iu" and 1 <= dim <= 3):
        raise _damaged(path, f"its dim is {_shown(dim)!r}, not 1, 2 or 3")
    dim = int(dim)
    lengths, periodic = f.attrs.get("box_lengths"), f.attrs.get("periodic")
    if not (np.shape(lengths) == (dim,) and np.asarray(lengths).dtype.kind == "f"
            and np.all(np.isfinite(lengths)) and np.all(np.asarray(lengths) > 0)):
        raise _damaged(path, f"its box_lengths are {_shown(lengths)!r}, not {dim} lengths "
                             "> 0")
    if not (np.shape(periodic) == (dim,) and np.isin(periodic, (0, 1)).all()):
        raise _damaged(path, f"its periodic is {_shown(periodic)!r}, not {dim} flags 0 or 1")
    box = Box(lengths, periodic=np.asarray(periodic, dtype=bool))
    kernel = text(f.attrs.get("kernel"))
    if kernel is None:
        raise _damaged(path, "its kernel is not a name")
    try:
        meta = json.loads(text(f.attrs.get("meta")) or "")
    except ValueError:                            # JSONDecodeError
        meta = None
    if not isinstance(meta, dict):
        raise _damaged(path, "its meta is not a JSON object")
    ds = f.get("points")
    if not (isinstance(ds, h5py.Dataset) and ds.ndim == 2 and ds.shape[0] > 0):
        raise _damaged(path, "its points are missing, or not (n, dim) with n > 0")
    n = ds.shape[0]

    def array(name: str, rank: int) -> np.ndarray:
        return read_array(f, name, (n,) + (dim,) * rank, path, "fields file", "point",
                          positive=name in POSITIVE)

    arrays = {name: array(name, rank) for name, rank in LAYOUT.items()}
    arrays.update({name: array(name, rank) if name in f else None
                   for name, rank in OPTIONAL.items()})
    outside = ~Box(box.lengths, periodic=False).contains(arrays["points"])
    if outside.any():
        i = int(np.argmax(outside))
        raise _damaged(path, f"its point {i}, {arrays['points'][i].tolist()} m, lies outside "
                             f"its {box}")
    principal = PrincipalStresses(arrays.pop("tau_principal"), arrays.pop("tau_directions"))
    return FieldsFile(KernelFields(**arrays, kernel=kernel, box=box), principal, meta)


def write_fields_vtu(path: str | os.PathLike, fields: KernelFields, principal: PrincipalStresses,
                     time: float = 0.0) -> Path:
    """The same fields as ``write_fields``, as a VTK ``.vtu`` for ParaView (``io.vtk``), with the
    principal stresses and directions split per eigenvalue: scalars tau_I, tau_II (, tau_III)
    and unit vectors t_I, t_II (, t_III) (Eqs. 21-23), so that t_k glyphs can be scaled by tau_k
    as in the paper's Fig. 5 (Eq. 24)."""
    data = _point_fields(fields)
    for k in range(fields.dim):
        data[f"tau_{PRINCIPAL[k]}"] = principal.values[:, k]
        data[f"t_{PRINCIPAL[k]}"] = principal.directions[:, :, k]
    return write_vtu(path, fields.points, fields.box, data, time=time)
