"""HDF5 output of a kernel-element analysis (``molstress analyze``)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..analysis import KernelFields, PrincipalStresses
from .hdf5 import put, write_hdf5
from .vtk import write_vtu


#: Roman numerals of the principal stresses, tau_I >= tau_II >= tau_III (Eq. 22).
PRINCIPAL = ("I", "II", "III")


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
    """Write the fields at their points, atomically (datasets named as the attributes, SI)."""
    path = Path(path)
    with write_hdf5(path) as f:
        put(f, "points", fields.points)
        for name, a in _point_fields(fields).items():
            put(f, name, a)
        put(f, "tau_principal", principal.values)
        put(f, "tau_directions", principal.directions)
        f.attrs.update({
            "kernel": fields.kernel, "dim": fields.dim, "box_lengths": fields.box.lengths,
            "periodic": fields.box.periodic.astype(np.int8),
            "meta": json.dumps(meta or {}, sort_keys=True, default=str),
            "reference": "Okraschevski et al., Phys. Rev. E 103, 033304 (2021), Eqs. 2-10, 21-27",
        })
    return path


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
