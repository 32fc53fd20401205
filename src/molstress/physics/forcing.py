"""Body forcing and Rayleigh drag of the Kolmogorov flow (Eq. 16)."""

from __future__ import annotations

import numpy as np

from . import _forcing


def forcing(x: np.ndarray, chi: float, k2: float) -> np.ndarray:
    """χ sin(k2 x2) e1 [m/s²] at positions x (N, dim); zero in 1D (no x2)."""
    f = np.zeros_like(x)
    if x.shape[1] >= 2 and chi != 0.0:
        f[:, 0] = chi * np.sin(k2 * x[:, 1])
    return f


def add_body_acceleration(x3: np.ndarray, v3: np.ndarray, a3: np.ndarray, chi: float, k2: float,
                          mu: float, dim: int) -> None:
    """a3 += χ sin(k2 x2) e1 - μ v (Eq. 16) [m/s²] in place; x3, v3, a3 (N, 3) padded, one
    compiled pass (the run loop's per-step forcing); nothing to do without forcing and drag
    (the Taylor–Green case)."""
    if chi == 0.0 and mu == 0.0:
        return
    _forcing.add_body_acceleration(x3, v3, float(chi), float(k2), float(mu), int(dim), a3)
