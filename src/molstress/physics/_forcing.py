"""Body forcing and Rayleigh drag of the Kolmogorov flow (Eq. 16) per particle (compiled;
arrays and scalars only)."""

import math

import numba as nb


@nb.njit(cache=True, inline="always")
def kolmogorov_forcing(x2, chi, k2):
    """χ sin(k2 x2): the e1 component of the forcing [m/s²] at height x2 [m]."""
    return chi * math.sin(k2 * x2)


@nb.njit(cache=True, parallel=True)
def add_body_acceleration(x3, v3, chi, k2, mu, dim, a3):
    """a3 += χ sin(k2 x2) e1 - μ v (Eq. 16) for padded (N, 3) positions and velocities; no
    forcing in 1D (no x2)."""
    for i in nb.prange(x3.shape[0]):
        for a in range(dim):
            b = kolmogorov_forcing(x3[i, 1], chi, k2) if a == 0 and dim >= 2 else 0.0
            if mu != 0.0:
                b -= mu * v3[i, a]
            a3[i, a] += b
