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
from ...neighbors._cells import CHUNK, index, min_image, separation
from ...physics._riemann import cell_limiter, hllc_pressure, pair_limiter
from .._support import (RATE_MATH, piece_args, row_buffers, row_kernels, row_shapes,
                       wraps)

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

    A row's kernels come from ``_support.row_kernels`` (vectorised, for the tables of
    ONE_PIECE) or ``row_shapes``; its neighbours inside the support are gathered into a buffer
    and summed in one branch-free loop (``_gradient_sums``), compiled on its own under
    RATE_MATH so that LLVM vectorises it. The kernels must stay outside those flags (an
    inlined function takes its caller's): reassociated, a candidate's kernel would depend on
    where in its row it falls, so on how far the lists reach, and a restart would not
    continue bit for bit.
    """
    n = x3.shape[0]
    planar = dim == 2
    wrap0, wrap1, wrap2 = wraps(lengths3, periodic3)
    one_piece, n_coef, lead, b, coefs, rcoefs = piece_args(table)     # used when one_piece
    rec = np.empty((n, 5))              # what a neighbour brings: ρ, p, v0, v1, v2
    for i in nb.prange(n):
        rec[i, 0] = rho[i]; rec[i, 1] = p[i]
        rec[i, 2] = v3[i, 0]; rec[i, 3] = v3[i, 1]; rec[i, 4] = v3[i, 2]
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        lo = ch * CHUNK
        hi = min(n, lo + CHUNK)
        f, g, d = row_buffers(offsets, lo, hi)
        sums = np.empty(SUMS)
        nbuf = np.empty((9, d.shape[1]))
        for i in range(lo, hi):
            if one_piece:
                row_kernels(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b, coefs,
                            rcoefs, n_coef, lead, f, g, d)
            else:
                row_shapes(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, table, f, d)
            wnorm = sigma / H[i] ** dim
            if planar:
                _gradient_sums(i, rec, idx, offsets, f, d, wnorm, wrap0, wrap1, wrap2, True,
                               sums, nbuf)
            else:
                _gradient_sums(i, rec, idx, offsets, f, d, wnorm, wrap0, wrap1, wrap2, False,
                               sums, nbuf)
            _gradient(i, sums, H, dim, limiter, eta, B, g_rho, g_p, g_v, Pi, cond)


#: ``_gradient_sums``' results: T (t00 t01 t02 t11 t12 t22), the sums of ρ (3), p (3) and
#: v (3 x 3, [a, b] at 12 + 3 a + b), and the extremes of f_j - f_i (lo: 21-25, hi: 26-30)
#: of ρ, p, v0, v1, v2
SUMS = 31


@nb.njit(cache=True, fastmath=RATE_MATH)
def _gradient_sums(i, rec, idx, offsets, f, d, wnorm, wrap0, wrap1, wrap2, planar, sums,
                   nbuf):
    """Row i's least-squares sums (``SUMS``) over its neighbours inside the support (f >= 0,
    the kernels and separations of ``row_kernels``): those are first gathered, in row order,
    into nbuf (9, longest row: W, d, and f_j - f_i of ρ, p, v), then summed in one loop that
    vectorises (literal ``planar``: no third axis). The order of the sums so depends on the
    neighbours only, not on how far the lists reach (a restart rebuilds them). The self slot
    adds nothing (d = 0, f_i - f_i = 0)."""
    o = offsets[i]
    k = offsets[i + 1] - o
    row = idx[o:o + k]
    ri = rec[i, 0]; pi = rec[i, 1]
    vi0 = rec[i, 2]; vi1 = rec[i, 3]; vi2 = rec[i, 4]
    c = 0
    for q in range(k):
        # every candidate written, the count advanced inside the support: no branch to
        # mispredict once the flow has stirred the particles
        j = index(row[q])
        nbuf[0, c] = wnorm * f[q]
        nbuf[1, c] = d[0, q]
        nbuf[2, c] = d[1, q]
        nbuf[4, c] = rec[j, 0] - ri
        nbuf[5, c] = rec[j, 1] - pi
        nbuf[6, c] = rec[j, 2] - vi0
        nbuf[7, c] = rec[j, 3] - vi1
        if not planar:
            nbuf[3, c] = d[2, q]
            nbuf[8, c] = rec[j, 4] - vi2
        c += 1 if f[q] >= 0.0 else 0
    t00 = 0.0; t01 = 0.0; t02 = 0.0; t11 = 0.0; t12 = 0.0; t22 = 0.0
    r0 = 0.0; r1 = 0.0; r2 = 0.0; p0 = 0.0; p1 = 0.0; p2 = 0.0
    s00 = 0.0; s01 = 0.0; s02 = 0.0; s10 = 0.0; s11 = 0.0; s12 = 0.0
    s20 = 0.0; s21 = 0.0; s22 = 0.0
    for q in range(c):
        w = nbuf[0, q]
        d0 = min_image(nbuf[1, q], wrap0, True)
        d1 = min_image(nbuf[2, q], wrap1, True)
        d2 = 0.0 if planar else min_image(nbuf[3, q], wrap2, True)
        t00 += w * d0 * d0; t01 += w * d0 * d1; t02 += w * d0 * d2
        t11 += w * d1 * d1; t12 += w * d1 * d2; t22 += w * d2 * d2
        # x_ji = -d
        e0 = -w * d0; e1 = -w * d1; e2 = -w * d2
        df = nbuf[4, q]
        r0 += df * e0; r1 += df * e1; r2 += df * e2
        df = nbuf[5, q]
        p0 += df * e0; p1 += df * e1; p2 += df * e2
        df = nbuf[6, q]
        s00 += df * e0; s01 += df * e1; s02 += df * e2
        df = nbuf[7, q]
        s10 += df * e0; s11 += df * e1; s12 += df * e2
        if not planar:
            df = nbuf[8, q]
            s20 += df * e0; s21 += df * e1; s22 += df * e2
    sums[0] = t00; sums[1] = t01; sums[2] = t02; sums[3] = t11; sums[4] = t12; sums[5] = t22
    sums[6] = r0; sums[7] = r1; sums[8] = r2; sums[9] = p0; sums[10] = p1; sums[11] = p2
    sums[12] = s00; sums[13] = s01; sums[14] = s02; sums[15] = s10; sums[16] = s11
    sums[17] = s12; sums[18] = s20; sums[19] = s21; sums[20] = s22
    _gradient_extremes(c, nbuf, planar, sums)


@nb.njit(cache=True, inline="always")
def _gradient_extremes(c, nbuf, planar, sums):
    """The extremes of f_j - f_i over the row's c neighbours (nbuf, from ``_gradient_sums``)
    into ``SUMS``, in a loop of their own: LLVM vectorises a min or max only where it may
    assume no NaN, which these passes must not (a NaN reaches the gradients and the blow-up
    check), and in the loop of the sums they kept it scalar (4.2 against 3.0 ms for the pass
    at TGV 100²)."""
    lr = 0.0; lp = 0.0; l0 = 0.0; l1 = 0.0; l2 = 0.0
    hr = 0.0; hp = 0.0; h0 = 0.0; h1 = 0.0; h2 = 0.0
    for q in range(c):
        lr = min(lr, nbuf[4, q]); hr = max(hr, nbuf[4, q])
        lp = min(lp, nbuf[5, q]); hp = max(hp, nbuf[5, q])
        l0 = min(l0, nbuf[6, q]); h0 = max(h0, nbuf[6, q])
        l1 = min(l1, nbuf[7, q]); h1 = max(h1, nbuf[7, q])
        if not planar:
            l2 = min(l2, nbuf[8, q]); h2 = max(h2, nbuf[8, q])
    sums[21] = lr; sums[22] = lp; sums[23] = l0; sums[24] = l1; sums[25] = l2
    sums[26] = hr; sums[27] = hp; sums[28] = h0; sums[29] = h1; sums[30] = h2


@nb.njit(cache=True, inline="always")
def _gradient(i, sums, H, dim, limiter, eta, B, g_rho, g_p, g_v, Pi, cond):
    """The gradients of particle i (see ``gradients``) from its sums (``_gradient_sums``)."""
    Hi = H[i]
    t00 = sums[0]; t01 = sums[1]; t02 = sums[2]; t11 = sums[3]; t12 = sums[4]; t22 = sums[5]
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
            g_rho[i, a] += B[i, a, b] * sums[6 + b]
            g_p[i, a] += B[i, a, b] * sums[9 + b]
            for e in range(dim):
                g_v[i, e, a] += B[i, a, b] * sums[12 + 3 * e + b]
    alim = 0.25
    if c > 100.0:
        alim = min(0.5, 0.25 + 0.25 * (c - 100.0) / 100.0)
    alim *= limiter[0]
    s = cell_limiter(math.sqrt(g_rho[i, 0] ** 2 + g_rho[i, 1] ** 2 + g_rho[i, 2] ** 2),
                     sums[26], sums[21], alim, Hi, 0.0)
    for a in range(3):
        g_rho[i, a] *= s
    s = cell_limiter(math.sqrt(g_p[i, 0] ** 2 + g_p[i, 1] ** 2 + g_p[i, 2] ** 2),
                     sums[27], sums[22], alim, Hi, limiter[1])
    for a in range(3):
        g_p[i, a] *= s
    for e in range(dim):
        s = cell_limiter(math.sqrt(g_v[i, e, 0] ** 2 + g_v[i, e, 1] ** 2 + g_v[i, e, 2] ** 2),
                         sums[28 + e], sums[23 + e], alim, Hi, limiter[2])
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
          periodic3, dim, sigma, table, c_s, psi1, psi2, z, F, S):
    """The face force of every pair (Hopkins 2015, Eqs. 10–18, zero mass flux), each face
    solved once (i < j) and written to both rows through the lists' mirror slots:
    F[q] = (P*_ij I - Π_ij) · A_ij [N] for slot q of (i, j), F[mirror[q]] = -F[q], over all pairs
    with r < max(H_i, H_j) (0 beyond), with the effective face
    A_ij = [V_i W_ij(H_i) B_i + V_j W_ij(H_j) B_j] (x_j - x_i) (= -A_ji), P* the HLLC star
    pressure of the states reconstructed at the midpoint with the limited gradients and the
    pairwise limiter (psi1, psi2; velocities in the face frame) and the low-Mach factor z
    (physics._riemann.hllc_pressure; 1: none), Π_ij = (Π_i + Π_j)/2 the viscous face stress.
    S (both slots): the pair's signal speed 2 c_s - min(0, v_ij · x_ij / r_ij) [m/s] of GIZMO's
    time-step criterion (0 where there is no face). F (size, 3), S (size,) as long as idx; self
    slots are not written. One writer per slot: race-free, and the momentum exchanged by a pair
    cancels exactly."""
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
            P = hllc_pressure(rho_L, p_L, u_L, rho_R, p_R, u_R, c_s, z)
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
