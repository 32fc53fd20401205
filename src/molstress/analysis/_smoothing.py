"""GIZMO-style support radius per point from the effective neighbour number (compiled).

N_eff(H) = C_d H^d Σ_j W(r_j, H) = C_d σ_d Σ_j f(r_j / H) grows monotonically with H; each point
solves N_eff(H) = N_NGB (kernels._eval.solve_support) over the candidates within H_max,
gathered once.
"""

import math

import numba as nb
import numpy as np

from ..kernels._eval import solve_support
from ..neighbors._cells import CHUNK, gather, min_image


@nb.njit(cache=True, parallel=True)
def solve_H(points3, H_max, xs3, start, lengths3, periodic3, ncell3, capacity, Cd_sigma, table,
            n_ngb, rtol, max_iter, H_out, n_out):
    """H_out[i] with |N_eff - n_ngb| <= rtol n_ngb (or max_iter Newton/bisection steps);
    n_out[i] = N_eff(H_out[i]), short of n_ngb when N_eff(H_max) < n_ngb."""
    n = points3.shape[0]
    nchunks = (n + CHUNK - 1) // CHUNK
    for ch in nb.prange(nchunks):
        buf = np.empty(capacity, dtype=np.int64)
        r = np.empty(capacity)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            p0, p1, p2 = points3[i, 0], points3[i, 1], points3[i, 2]
            k = gather(p0, p1, p2, H_max, xs3, start, lengths3, periodic3, ncell3, buf)
            for q in range(k):
                j = buf[q]
                d0 = min_image(p0 - xs3[j, 0], lengths3[0], periodic3[0])
                d1 = min_image(p1 - xs3[j, 1], lengths3[1], periodic3[1])
                d2 = min_image(p2 - xs3[j, 2], lengths3[2], periodic3[2])
                r[q] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            H_out[i], n_out[i] = solve_support(r, k, H_max, H_max, Cd_sigma, table, n_ngb,
                                               rtol, max_iter)
