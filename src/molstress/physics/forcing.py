"""Body forcing and Rayleigh drag of the Kolmogorov flow (Eq. 16), vectorised over particles."""

from __future__ import annotations

import numpy as np


def forcing(x: np.ndarray, chi: float, k2: float) -> np.ndarray:
    """χ sin(k2 x2) e1 [m/s²] at positions x (N, dim); zero in 1D (no x2)."""
    f = np.zeros_like(x)
    if x.shape[1] >= 2 and chi != 0.0:
        f[:, 0] = chi * np.sin(k2 * x[:, 1])
    return f


def body_acceleration(x: np.ndarray, v: np.ndarray, chi: float, k2: float, mu: float) -> np.ndarray:
    """Eq. (16): χ sin(k2 x2) e1 - μ v  [m/s²]."""
    a = forcing(x, chi, k2)
    if mu != 0.0:
        a -= mu * v
    return a
