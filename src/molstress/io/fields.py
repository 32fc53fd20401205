"""HDF5 output of a kernel-element analysis (``molstress analyze``)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from ..analysis import KernelFields, PrincipalStresses
from .atomic import atomic_path


def write_fields(path: str | os.PathLike, fields: KernelFields, principal: PrincipalStresses,
                 meta: dict | None = None) -> Path:
    """Write the fields at their points, atomically (datasets named as the attributes, SI)."""
    path = Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        for name in ("points", "H", "rho", "momentum", "U", "grad_U", "tau", "div_tau",
                     "spherical_force", "n_eff"):
            f[name] = getattr(fields, name)
        if fields.a_avg is not None:
            f["a_avg"] = fields.a_avg
        if fields.dim >= 2:
            f["vorticity"] = fields.vorticity
        f["tau_principal"] = principal.values
        f["tau_directions"] = principal.directions
        f.attrs.update({
            "kernel": fields.kernel, "dim": fields.dim, "box_lengths": fields.box.lengths,
            "periodic": fields.box.periodic.astype(np.int8),
            "meta": json.dumps(meta or {}, sort_keys=True, default=str),
            "reference": "Okraschevski et al., Phys. Rev. E 103, 033304 (2021), Eqs. 2-10, 21-27",
        })
    return path
