"""Meshless finite-mass particle loops over CSR neighbour lists (compiled; arrays and scalars
only). Gather form throughout: particle i sums over its own row, so results do not depend on the
thread count; each face is solved once, for i < j, and written to both rows through the lists'
mirror slots (``faces``), so the momentum a pair exchanges cancels exactly (``face_sums``).

Positions and vectors are padded to three columns; matrices are (N, 3, 3) with only the leading
dim × dim block used. Separations follow neighbors._cells.separation: d = x_i - x_j.
"""

import math

import numba as nb
import numpy as np

from ...kernels._eval import shape
from ...neighbors._cells import CHUNK, separation
from ...physics._riemann import cell_limiter, hllc_pressure, pair_limiter

#: T is regularised (T + λ I, λ = tr T / (100 d)) when cond(T) = |T|_F |T⁻¹|_F / d exceeds this.
COND_MAX = 1000.0


@nb.njit(cache=True, inline="always")
def _invert(t00, t01, t02, t11, t12, t22, dim, B, i):
    """B[i] = T⁻¹ of the symmetric dim × dim block (left as it is when singular); returns the
    determinant."""
    if dim == 1:
        if t00 != 0.0:
            B[i, 0, 0] = 1.0 / t00
        return t00
    if dim == 2:
        det = t00 * t11 - t01 * t01
        if det == 0.0:
            return det
        B[i, 0, 0] = t11 / det
        B[i, 0, 1] = -t01 / det
        B[i, 1, 0] = -t01 / det
        B[i, 1, 1] = t00 / det
        return det
    c00 = t11 * t22 - t12 * t12
    c01 = t02 * t12 - t01 * t22
    c02 = t01 * t12 - t02 * t11
    det = t00 * c00 + t01 * c01 + t02 * c02
    if det == 0.0:
        return det
    B[i, 0, 0] = c00 / det
    B[i, 0, 1] = c01 / det
    B[i, 0, 2] = c02 / det
    B[i, 1, 0] = c01 / det
    B[i, 1, 1] = (t00 * t22 - t02 * t02) / det
    B[i, 1, 2] = (t01 * t02 - t00 * t12) / det
    B[i, 2, 0] = c02 / det
    B[i, 2, 1] = (t01 * t02 - t00 * t12) / det
    B[i, 2, 2] = (t00 * t11 - t01 * t01) / det
    return det


@nb.njit(cache=True, parallel=True)
def gradients(x3, v3, rho, p, H, offsets, idx, lengths3, periodic3, dim, sigma, table, limiter,
              eta, B, g_rho, g_p, g_v, Pi, cond):
    """Least-squares gradients (Hopkins 2015, Eqs. 6–7; self excluded):
    T_i = Σ_j W_ij(H_i) x_ji x_ji^T, B_i = T_i⁻¹, ∇f_i = B_i Σ_j (f_j - f_i) x_ji W_ij(H_i),
    exact for linear f on any arrangement. Writes B (N,3,3) [1/m²·m^dim], g_rho (N,3), g_p (N,3),
    g_v (N,3,3) with g_v[i, a, b] = ∂v_a/∂x_b, cond (N,) and the viscous stress
    Pi = η (∇v + ∇v^T) - (2η/d)(∇·v) I (N,3,3) [Pa] from the limited gradients.

    Each gradient is scaled by GIZMO's cell limiter (physics._riemann.cell_limiter):
    reconstruction to alim H_i stays within the neighbours' range, with limiter = (c, s_p, s_v)
    (schemes.mfm.LIMITERS): alim = c/4, rising to c/2 for cond > 100, overshoot 0 for ρ, s_p
    for p and s_v for v.
    """
    n = x3.shape[0]
    nchunks = (n + CHUNK - 1) // CHUNK
    for ch in nb.prange(nchunks):
        sr = np.empty(3)
        sp = np.empty(3)
        sv = np.empty((3, 3))
        lo = np.empty(5)      # smallest f_j - f_i of rho, p, v0, v1, v2 (<= 0)
        hi = np.empty(5)      # largest (>= 0)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            _gradient(i, x3, v3, rho, p, H, offsets, idx, lengths3, periodic3, dim, sigma,
                      table, limiter, eta, B, g_rho, g_p, g_v, Pi, cond, sr, sp, sv, lo, hi)


@nb.njit(cache=True, inline="always")
def _gradient(i, x3, v3, rho, p, H, offsets, idx, lengths3, periodic3, dim, sigma, table,
              limiter, eta, B, g_rho, g_p, g_v, Pi, cond, sr, sp, sv, lo, hi):
    """The gradients of particle i (see ``gradients``) with scratch arrays sr, sp, sv, lo, hi."""
    sr[:] = 0.0
    sp[:] = 0.0
    sv[:, :] = 0.0
    lo[:] = 0.0
    hi[:] = 0.0
    Hi = H[i]
    H2 = Hi * Hi
    inv_h = 1.0 / Hi
    wnorm = sigma / Hi ** dim
    t00 = 0.0; t01 = 0.0; t02 = 0.0; t11 = 0.0; t12 = 0.0; t22 = 0.0
    for q in range(offsets[i], offsets[i + 1]):
        j = idx[q]
        if j == i:
            continue
        d0, d1, d2, r2 = separation(x3, i, x3, j, lengths3, periodic3)
        if r2 >= H2:
            continue
        w = wnorm * shape(math.sqrt(r2) * inv_h, table)
        t00 += w * d0 * d0; t01 += w * d0 * d1; t02 += w * d0 * d2
        t11 += w * d1 * d1; t12 += w * d1 * d2; t22 += w * d2 * d2
        # x_ji = -d
        e0 = -w * d0; e1 = -w * d1; e2 = -w * d2
        df = rho[j] - rho[i]
        sr[0] += df * e0; sr[1] += df * e1; sr[2] += df * e2
        lo[0] = min(lo[0], df); hi[0] = max(hi[0], df)
        df = p[j] - p[i]
        sp[0] += df * e0; sp[1] += df * e1; sp[2] += df * e2
        lo[1] = min(lo[1], df); hi[1] = max(hi[1], df)
        for a in range(dim):
            df = v3[j, a] - v3[i, a]
            sv[a, 0] += df * e0; sv[a, 1] += df * e1; sv[a, 2] += df * e2
            lo[2 + a] = min(lo[2 + a], df); hi[2 + a] = max(hi[2 + a], df)
    for a in range(3):
        for b in range(3):
            B[i, a, b] = 0.0
    tr = t00 + (t11 if dim > 1 else 0.0) + (t22 if dim > 2 else 0.0)
    det = _invert(t00, t01, t02, t11, t12, t22, dim, B, i)
    tn = t00 * t00 + (2 * t01 * t01 + t11 * t11 if dim > 1 else 0.0) + \
        (2 * t02 * t02 + 2 * t12 * t12 + t22 * t22 if dim > 2 else 0.0)
    bn = 0.0
    for a in range(dim):
        for b in range(dim):
            bn += B[i, a, b] * B[i, a, b]
    c = math.sqrt(tn * bn) / dim if det != 0.0 else math.inf
    if not (c <= COND_MAX):            # ill-conditioned (or singular: NaN)
        lam = tr / (100.0 * dim)
        t00 += lam; t11 += lam; t22 += lam
        _invert(t00, t01, t02, t11, t12, t22, dim, B, i)
    cond[i] = c
    for a in range(3):
        g_rho[i, a] = 0.0; g_p[i, a] = 0.0
        for b in range(3):
            g_v[i, a, b] = 0.0
    for a in range(dim):
        for b in range(dim):
            g_rho[i, a] += B[i, a, b] * sr[b]
            g_p[i, a] += B[i, a, b] * sp[b]
            for e in range(dim):
                g_v[i, e, a] += B[i, a, b] * sv[e, b]
    alim = 0.25
    if c > 100.0:
        alim = min(0.5, 0.25 + 0.25 * (c - 100.0) / 100.0)
    alim *= limiter[0]
    s = cell_limiter(math.sqrt(g_rho[i, 0] ** 2 + g_rho[i, 1] ** 2 + g_rho[i, 2] ** 2),
                     hi[0], lo[0], alim, Hi, 0.0)
    for a in range(3):
        g_rho[i, a] *= s
    s = cell_limiter(math.sqrt(g_p[i, 0] ** 2 + g_p[i, 1] ** 2 + g_p[i, 2] ** 2),
                     hi[1], lo[1], alim, Hi, limiter[1])
    for a in range(3):
        g_p[i, a] *= s
    for e in range(dim):
        s = cell_limiter(math.sqrt(g_v[i, e, 0] ** 2 + g_v[i, e, 1] ** 2 + g_v[i, e, 2] ** 2),
                         hi[2 + e], lo[2 + e], alim, Hi, limiter[2])
        for a in range(3):
            g_v[i, e, a] *= s
    div = 0.0
    for a in range(dim):
        div += g_v[i, a, a]
    for a in range(3):
        for b in range(3):
            Pi[i, a, b] = eta * (g_v[i, a, b] + g_v[i, b, a])
        if a < dim:
            Pi[i, a, a] -= 2.0 * eta / dim * div


@nb.njit(cache=True, parallel=True)
def faces(x3, v3, rho, p, V, H, B, g_rho, g_p, g_v, Pi, offsets, idx, mirror, lengths3,
          periodic3, dim, sigma, table, c_s, psi1, psi2, F, S):
    """The face force of every pair (Hopkins 2015, Eqs. 10–18, zero mass flux), each face
    solved once (i < j) and written to both rows through the lists' mirror slots:
    F[q] = (P*_ij I - Π_ij) · A_ij [N] for slot q of (i, j), F[mirror[q]] = -F[q], over all pairs
    with r < max(H_i, H_j) (0 beyond), with the effective face
    A_ij = [V_i W_ij(H_i) B_i + V_j W_ij(H_j) B_j] (x_j - x_i) (= -A_ji), P* the HLLC star
    pressure of the states reconstructed at the midpoint with the limited gradients and the
    pairwise limiter (psi1, psi2; velocities in the face frame), Π_ij = (Π_i + Π_j)/2 the
    viscous face stress. S (both slots): the pair's signal speed 2 c_s - min(0, v_ij · x_ij /
    r_ij) [m/s] of GIZMO's time-step criterion (0 where there is no face). F (size, 3), S (size,)
    as long as idx; self slots are not written. One writer per slot: race-free, and the momentum
    exchanged by a pair cancels exactly."""
    n = x3.shape[0]
    for i in nb.prange(n):
        Hi = H[i]
        Hi2 = Hi * Hi
        inv_hi = 1.0 / Hi
        cni = V[i] * sigma / Hi ** dim
        rho_i = rho[i]; p_i = p[i]
        # particle i's data, read once (numba cannot prove the arrays do not alias F)
        b00 = B[i, 0, 0]; b01 = B[i, 0, 1]; b02 = B[i, 0, 2]
        b10 = B[i, 1, 0]; b11 = B[i, 1, 1]; b12 = B[i, 1, 2]
        b20 = B[i, 2, 0]; b21 = B[i, 2, 1]; b22 = B[i, 2, 2]
        s00 = Pi[i, 0, 0]; s01 = Pi[i, 0, 1]; s02 = Pi[i, 0, 2]
        s10 = Pi[i, 1, 0]; s11 = Pi[i, 1, 1]; s12 = Pi[i, 1, 2]
        s20 = Pi[i, 2, 0]; s21 = Pi[i, 2, 1]; s22 = Pi[i, 2, 2]
        gr0 = 0.5 * g_rho[i, 0]; gr1 = 0.5 * g_rho[i, 1]; gr2 = 0.5 * g_rho[i, 2]
        gp0 = 0.5 * g_p[i, 0]; gp1 = 0.5 * g_p[i, 1]; gp2 = 0.5 * g_p[i, 2]
        for q in range(offsets[i], offsets[i + 1]):
            j = idx[q]
            if j <= i:
                continue
            qm = mirror[q]
            d0, d1, d2, r2 = separation(x3, i, x3, j, lengths3, periodic3)
            Hj = H[j]
            if r2 >= Hi2 and r2 >= Hj * Hj:
                _no_face(F, S, q, qm)
                continue
            r = math.sqrt(r2)
            wi = shape(r * inv_hi, table) if r2 < Hi2 else 0.0
            # equal H (always so with constant H): one kernel evaluation serves both sides
            wj = wi if Hj == Hi else shape(r / Hj, table)
            ci = cni * wi
            cj = V[j] * sigma / Hj ** dim * wj
            # A = -(ci B_i + cj B_j) d
            A0 = -((ci * b00 + cj * B[j, 0, 0]) * d0 + (ci * b01 + cj * B[j, 0, 1]) * d1
                   + (ci * b02 + cj * B[j, 0, 2]) * d2)
            A1 = -((ci * b10 + cj * B[j, 1, 0]) * d0 + (ci * b11 + cj * B[j, 1, 1]) * d1
                   + (ci * b12 + cj * B[j, 1, 2]) * d2)
            A2 = -((ci * b20 + cj * B[j, 2, 0]) * d0 + (ci * b21 + cj * B[j, 2, 1]) * d1
                   + (ci * b22 + cj * B[j, 2, 2]) * d2)
            Amag = math.sqrt(A0 * A0 + A1 * A1 + A2 * A2)
            if Amag == 0.0:
                _no_face(F, S, q, qm)
                continue
            inv_a = 1.0 / Amag
            n0 = A0 * inv_a; n1 = A1 * inv_a; n2 = A2 * inv_a
            # midpoint face: x_f - x_i = -d/2, x_f - x_j = +d/2
            rho_j = rho[j]; p_j = p[j]
            rho_L = pair_limiter(rho_i - (gr0 * d0 + gr1 * d1 + gr2 * d2), rho_i, rho_j, 0.5,
                                 psi1, psi2)
            rho_R = pair_limiter(rho_j + 0.5 * (g_rho[j, 0] * d0 + g_rho[j, 1] * d1
                                                + g_rho[j, 2] * d2), rho_j, rho_i, 0.5, psi1,
                                 psi2)
            p_L = pair_limiter(p_i - (gp0 * d0 + gp1 * d1 + gp2 * d2), p_i, p_j, 0.5, psi1,
                               psi2)
            p_R = pair_limiter(p_j + 0.5 * (g_p[j, 0] * d0 + g_p[j, 1] * d1 + g_p[j, 2] * d2),
                               p_j, p_i, 0.5, psi1, psi2)
            u_L = 0.0
            u_R = 0.0
            for a in range(dim):
                # boosted to the face frame v_f = (v_i + v_j)/2 before limiting, so that the
                # limiter (which keeps signs) sees w_i = -w_j and the face is Galilean invariant
                w = 0.5 * (v3[i, a] - v3[j, a])
                vL = pair_limiter(w - 0.5 * (g_v[i, a, 0] * d0 + g_v[i, a, 1] * d1
                                             + g_v[i, a, 2] * d2), w, -w, 0.5, psi1, psi2)
                vR = pair_limiter(-w + 0.5 * (g_v[j, a, 0] * d0 + g_v[j, a, 1] * d1
                                              + g_v[j, a, 2] * d2), -w, w, 0.5, psi1, psi2)
                na = n0 if a == 0 else (n1 if a == 1 else n2)
                u_L += vL * na
                u_R += vR * na
            P = hllc_pressure(rho_L, p_L, u_L, rho_R, p_R, u_R, c_s)
            f0 = P * A0 - 0.5 * ((s00 + Pi[j, 0, 0]) * A0 + (s01 + Pi[j, 0, 1]) * A1
                                 + (s02 + Pi[j, 0, 2]) * A2)
            f1 = P * A1 - 0.5 * ((s10 + Pi[j, 1, 0]) * A0 + (s11 + Pi[j, 1, 1]) * A1
                                 + (s12 + Pi[j, 1, 2]) * A2)
            f2 = P * A2 - 0.5 * ((s20 + Pi[j, 2, 0]) * A0 + (s21 + Pi[j, 2, 1]) * A1
                                 + (s22 + Pi[j, 2, 2]) * A2)
            F[q, 0] = f0; F[q, 1] = f1; F[q, 2] = f2
            F[qm, 0] = -f0; F[qm, 1] = -f1; F[qm, 2] = -f2
            vx = (v3[i, 0] - v3[j, 0]) * d0 + (v3[i, 1] - v3[j, 1]) * d1 + \
                (v3[i, 2] - v3[j, 2]) * d2
            vs = 2.0 * c_s - vx / r if vx < 0.0 else 2.0 * c_s
            S[q] = vs
            S[qm] = vs


@nb.njit(cache=True, inline="always")
def _no_face(F, S, q, qm):
    for a in range(3):
        F[q, a] = 0.0
        F[qm, a] = 0.0
    S[q] = 0.0
    S[qm] = 0.0


@nb.njit(cache=True, parallel=True)
def face_sums(m, offsets, idx, F, S, c_s, a3, vsig):
    """MFM accelerations m_i dv_i/dt = -Σ_j F_ij (a3 (N, 3) [m/s²]) and the signal speed
    vsig_i = max(2 c_s, max_j S_ij) [m/s] from the slots of ``faces``, summed in row order."""
    for i in nb.prange(m.shape[0]):
        f0 = 0.0; f1 = 0.0; f2 = 0.0
        vs = 2.0 * c_s
        for q in range(offsets[i], offsets[i + 1]):
            if idx[q] == i:
                continue
            f0 += F[q, 0]; f1 += F[q, 1]; f2 += F[q, 2]
            vs = max(vs, S[q])
        a3[i, 0] = -f0 / m[i]; a3[i, 1] = -f1 / m[i]; a3[i, 2] = -f2 / m[i]
        vsig[i] = vs
