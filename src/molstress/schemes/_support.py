"""Support radii and kernel number densities shared by the schemes (compiled; arrays and
scalars only)."""

import math

import numba as nb
import numpy as np

from ..kernels._eval import shape, solve_support
from ..neighbors._cells import CHUNK, separation
from ..physics._terms import cole_pressure


@nb.njit(cache=True, parallel=True)
def number_density(x3, H, grow, adaptive, offsets, idx, lengths3, periodic3, dim, sigma,
                   Cd_sigma, table, n_ngb, rtol, max_row, nd, n_eff):
    """Kernel number density nd_i = Σ_j W(r_ij, H_i) [1/m^dim] (self included; GIZMO's
    ``density.c``). With ``adaptive`` H_i [m] is first solved, in place from its current value,
    for N_eff = C_d H_i^d nd_i = n_ngb inside (0, grow H_i); n_eff returns N_eff, which misses
    n_ngb where H_i must grow further. The lists must be complete to grow max H; only
    neighbours within grow H_i enter, so the result does not depend on how far the lists reach
    (a restart rebuilds them). max_row bounds a row."""
    n = x3.shape[0]
    nchunks = (n + CHUNK - 1) // CHUNK
    for ch in nb.prange(nchunks):
        r = np.empty(max_row)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            reach = grow * H[i] if adaptive else H[i]
            reach2 = reach * reach
            k = 0
            for q in range(offsets[i], offsets[i + 1]):
                d0, d1, d2, r2 = separation(x3, i, x3, idx[q], lengths3, periodic3)
                if r2 < reach2:
                    r[k] = math.sqrt(r2)
                    k += 1
            if adaptive:
                H[i], N = solve_support(r, k, H[i], reach, Cd_sigma, table, n_ngb, rtol, 100)
            else:
                inv_h = 1.0 / H[i]
                acc = 0.0
                for q in range(k):
                    acc += shape(r[q] * inv_h, table)
                N = Cd_sigma * acc
            n_eff[i] = N
            nd[i] = N / Cd_sigma * sigma / H[i] ** dim


@nb.njit(cache=True, parallel=True)
def pressure(rho, rho_ref, p_ref, c_s, p):
    """Cole pressure (Eq. 17) per particle."""
    for i in nb.prange(rho.shape[0]):
        p[i] = cole_pressure(rho[i], rho_ref, p_ref, c_s)
