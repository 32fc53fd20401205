"""Support radius per point from the effective neighbour number, as GIZMO sets it."""

from __future__ import annotations

import numpy as np

from .. import kernels as _kernels
from ..core import validate
from ..core.box import Box, pad3
from ..neighbors import CellList
from . import _smoothing


def adaptive_H(x, box: Box, n_ngb: float = 32.0, kernel: str = "wendland_c4", points=None,
               H_max: float | None = None, rtol: float = 1e-10) -> np.ndarray:
    """H (n,) [m] with N_eff = C_d H^d Σ_j W(x - x_j, H) = n_ngb at each point (GIZMO's
    ``density.c`` convention: a number density, self included, no masses).

    x: (N, dim) particles; points: (n, dim), default x. H_max bounds the search (default: twice
    the H of a uniform set at this mean spacing, at most half the smallest periodic length).
    """
    validate.check_box(box)
    k = _kernels.get(kernel)
    dim = box.dim
    x = validate.inside("x", validate.vectors("x", x, dim), box)
    pts = x if points is None else validate.inside(
        "points", validate.vectors("points", points, dim), box)
    if not (np.isfinite(n_ngb) and n_ngb > 0):
        raise ValueError(f"n_ngb must be finite and > 0, got {n_ngb!r}")
    if H_max is None:
        spacing = box.mean_spacing(x.shape[0])
        H_max = 2.0 * _kernels.support_radius(n_ngb, spacing, dim)
        per = box.lengths[box.periodic]
        if per.size:
            H_max = min(H_max, 0.5 * float(per.min()))
    validate.support_fits(np.array([H_max]), box)
    sigma, table = k.tables(dim)
    cells = CellList.build(x, box, H_max)
    H = np.empty(pts.shape[0])
    n_eff = np.empty(pts.shape[0])
    _smoothing.solve_H(pad3(pts), H_max, cells.x3, cells.start, cells.lengths3, cells.periodic3,
                       cells.ncell3, cells.capacity(H_max), _kernels.NGB_FACTOR[dim] * sigma, table,
                       float(n_ngb), rtol, 100, H, n_eff)
    bad = ~(np.abs(n_eff - n_ngb) <= max(rtol, 1e-6) * n_ngb)
    if np.any(bad):
        raise ValueError(f"{int(bad.sum())} points have fewer than N_NGB = {n_ngb:g} effective "
                         f"neighbours within H_max = {H_max:g} m; pass a larger H_max")
    return H
