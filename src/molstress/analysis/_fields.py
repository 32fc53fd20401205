"""Kernel-element fields at evaluation points (compiled; arrays and scalars only).

Gather form: each point sums over the particles inside its support, twice — first the kernel
density, momentum and their gradients (Eqs. 2–4), then, with U known, the peculiar velocities
(Eq. 5) and the molecular stress, its divergence and the spherical-part force (Eqs. 10, 27).
Positions are padded to three columns (see neighbors._cells), so absent components are zero.
"""

import math

import numba as nb
import numpy as np

from ..kernels._eval import shape_and_slope
from ..neighbors._cells import CHUNK, gather, min_image


@nb.njit(cache=True, inline="always")
def _pair(p0, p1, p2, j, xs3, lengths3, periodic3, inv_h, table):
    """Minimum-image separation p - x_j, kernel shape f(q) and f'(q) / r (0 at r = 0)."""
    d0 = min_image(p0 - xs3[j, 0], lengths3[0], periodic3[0])
    d1 = min_image(p1 - xs3[j, 1], lengths3[1], periodic3[1])
    d2 = min_image(p2 - xs3[j, 2], lengths3[2], periodic3[2])
    r = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)   # points are scalars here, not rows
    f, df = shape_and_slope(r * inv_h, table)
    return d0, d1, d2, f, (df / r if r > 0.0 else 0.0)


@nb.njit(cache=True, parallel=True)
def kernel_fields(points3, H, xs3, vs3, ms, as3, has_a, start, lengths3, periodic3, ncell3,
                  capacity, dim, sigma, table,
                  rho, sumW, U, gradU, tau, div_tau, f_sph, a_avg):
    """Fill the per-point outputs (n,), (n, 3), (n, 3, 3); particles in cell order.

    rho = Σ m W; U = Σ m v W / rho; gradU[a, b] = ∂_b U_a; tau = -Σ m w w^T W;
    div_tau_a = -Σ m w_a (w · ∇W)  (exact, by Σ m w W = 0, App. A);
    f_sph = (1/dim) Σ m |w|^2 ∇W  (= -div(tr(tau)/dim I), Eq. 27);
    a_avg = Σ m a W / rho  (so that rho dU/dt = div tau + rho a_avg, Eq. 9).
    Points with no particle inside their support get rho = 0 and NaN for the rest.
    """
    n = points3.shape[0]
    nchunks = (n + CHUNK - 1) // CHUNK
    for ch in nb.prange(nchunks):
        buf = np.empty(capacity, dtype=np.int64)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            p0, p1, p2 = points3[i, 0], points3[i, 1], points3[i, 2]
            h = H[i]
            k = gather(p0, p1, p2, h, xs3, start, lengths3, periodic3, ncell3, buf, dim == 2)
            wnorm = sigma / h**dim
            gnorm = sigma / h ** (dim + 1)
            inv_h = 1.0 / h

            # pass 1: density, momentum, their gradients, accelerations
            r_ = 0.0; sw = 0.0
            m0 = 0.0; m1 = 0.0; m2 = 0.0
            g0 = 0.0; g1 = 0.0; g2 = 0.0
            q00 = 0.0; q01 = 0.0; q02 = 0.0
            q10 = 0.0; q11 = 0.0; q12 = 0.0
            q20 = 0.0; q21 = 0.0; q22 = 0.0
            A0 = 0.0; A1 = 0.0; A2 = 0.0
            for q in range(k):
                j = buf[q]
                d0, d1, d2, f, dfr = _pair(p0, p1, p2, j, xs3, lengths3, periodic3, inv_h,
                                           table)
                W = wnorm * f
                dWr = gnorm * dfr                          # ∇W = (dW/dr / r) (x - x_j)
                mj = ms[j]
                mW = mj * W
                v0 = vs3[j, 0]; v1 = vs3[j, 1]; v2 = vs3[j, 2]
                r_ += mW; sw += W
                m0 += mW * v0; m1 += mW * v1; m2 += mW * v2
                e0 = mj * dWr * d0; e1 = mj * dWr * d1; e2 = mj * dWr * d2
                g0 += e0; g1 += e1; g2 += e2
                q00 += v0 * e0; q01 += v0 * e1; q02 += v0 * e2
                q10 += v1 * e0; q11 += v1 * e1; q12 += v1 * e2
                q20 += v2 * e0; q21 += v2 * e1; q22 += v2 * e2
                if has_a:
                    A0 += mW * as3[j, 0]; A1 += mW * as3[j, 1]; A2 += mW * as3[j, 2]
            rho[i] = r_
            sumW[i] = sw
            if r_ <= 0.0:
                for a in range(3):
                    U[i, a] = np.nan; div_tau[i, a] = np.nan; f_sph[i, a] = np.nan
                    a_avg[i, a] = np.nan
                    for b in range(3):
                        gradU[i, a, b] = np.nan; tau[i, a, b] = np.nan
                continue
            inv_rho = 1.0 / r_
            u0 = m0 * inv_rho; u1 = m1 * inv_rho; u2 = m2 * inv_rho
            U[i, 0] = u0; U[i, 1] = u1; U[i, 2] = u2
            # ∂_b U_a = (∂_b p_a - U_a ∂_b rho) / rho
            gradU[i, 0, 0] = (q00 - u0 * g0) * inv_rho
            gradU[i, 0, 1] = (q01 - u0 * g1) * inv_rho
            gradU[i, 0, 2] = (q02 - u0 * g2) * inv_rho
            gradU[i, 1, 0] = (q10 - u1 * g0) * inv_rho
            gradU[i, 1, 1] = (q11 - u1 * g1) * inv_rho
            gradU[i, 1, 2] = (q12 - u1 * g2) * inv_rho
            gradU[i, 2, 0] = (q20 - u2 * g0) * inv_rho
            gradU[i, 2, 1] = (q21 - u2 * g1) * inv_rho
            gradU[i, 2, 2] = (q22 - u2 * g2) * inv_rho
            a_avg[i, 0] = A0 * inv_rho; a_avg[i, 1] = A1 * inv_rho; a_avg[i, 2] = A2 * inv_rho

            # pass 2: peculiar velocities w_j = v_j - U (Eq. 5)
            t00 = 0.0; t01 = 0.0; t02 = 0.0; t11 = 0.0; t12 = 0.0; t22 = 0.0
            s0 = 0.0; s1 = 0.0; s2 = 0.0
            c0 = 0.0; c1 = 0.0; c2 = 0.0
            for q in range(k):
                j = buf[q]
                d0, d1, d2, f, dfr = _pair(p0, p1, p2, j, xs3, lengths3, periodic3, inv_h,
                                           table)
                mW = ms[j] * wnorm * f
                mdWr = ms[j] * gnorm * dfr
                w0 = vs3[j, 0] - u0; w1 = vs3[j, 1] - u1; w2 = vs3[j, 2] - u2
                t00 += mW * w0 * w0; t01 += mW * w0 * w1; t02 += mW * w0 * w2
                t11 += mW * w1 * w1; t12 += mW * w1 * w2; t22 += mW * w2 * w2
                wg = mdWr * (w0 * d0 + w1 * d1 + w2 * d2)       # m (w · ∇W)
                s0 += w0 * wg; s1 += w1 * wg; s2 += w2 * wg
                ww = mdWr * (w0 * w0 + w1 * w1 + w2 * w2)       # m |w|^2 |∇W| / r
                c0 += ww * d0; c1 += ww * d1; c2 += ww * d2
            tau[i, 0, 0] = -t00; tau[i, 0, 1] = -t01; tau[i, 0, 2] = -t02
            tau[i, 1, 0] = -t01; tau[i, 1, 1] = -t11; tau[i, 1, 2] = -t12
            tau[i, 2, 0] = -t02; tau[i, 2, 1] = -t12; tau[i, 2, 2] = -t22
            div_tau[i, 0] = -s0; div_tau[i, 1] = -s1; div_tau[i, 2] = -s2
            inv_dim = 1.0 / dim
            f_sph[i, 0] = c0 * inv_dim; f_sph[i, 1] = c1 * inv_dim; f_sph[i, 2] = c2 * inv_dim
