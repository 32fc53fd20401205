"""WCSPH particle loops over CSR neighbour lists (compiled; arrays and scalars only).

Gather form: each particle sums over its own list, so results do not depend on the thread
count. ``pair_kernels`` evaluates the kernel once per pair (i < j) of the candidate lists (which
may hold particles beyond H, a skin: skipped on r² >= H² before any square root) and writes it
to both rows through the lists' mirror slots; ``pairs_density`` sums the density per row and
gathers, for every pair inside the support, j and the kernel-gradient factor dWr = (dW/dr)/r in
the row's own slots (``count[i]`` of them, from ``offsets[i]``); the rate passes read those
pairs without a square root or a kernel evaluation. For the Wendland kernels at common H,
``density_pairs_one_piece`` does both in one vectorised pass. The results equal a per-row
evaluation of every pair bit for bit.
"""

import math

import numba as nb
import numpy as np

from ...kernels._eval import shape_and_slope
from ...neighbors._cells import CHUNK, index, min_image, separation
from ...physics._terms import (background_pair, cole_pressure, continuity_pair, delta_pair,
                               edac_pair, mcg_pair, morris_pair, pressure_pair,
                               tvf_pressure_pair)
from .._support import longest_row, row_buffers, row_kernels, row_kernels_setup, wraps

MORRIS = 0
MCG = 1

#: LLVM may reorder the force passes' sums (and contract a * b + c) so that it can vectorise
#: them over a row's pairs: about a fifth off those passes. Each row is still summed
#: by one thread in an order fixed by the compiled code, so results do not depend on the
#: thread count and a restart continues bit for bit; NaN and inf keep their meaning (the
#: blow-up checks need them).
RATE_MATH = {"reassoc", "contract", "nsz", "arcp"}


@nb.njit(cache=True, inline="always")
def _pair_H2(Hi, Hj, adaptive):
    """H_ij² of a pair [m²]: ((H_i + H_j)/2)² with ``adaptive``, else the common H²."""
    if not adaptive:
        return Hi * Hi
    Hm = 0.5 * (Hi + Hj)
    return Hm * Hm


@nb.njit(cache=True, parallel=True)
def pair_kernels(x3, H, adaptive, offsets, idx, mirror, lengths3, periodic3, dim, sigma, table,
                 f, g):
    """Kernel values and gradient factors of every candidate pair, each evaluated once, for
    i < j, and written to both its slots q (row i) and mirror[q] (row j): f[q] = f(r/H_i) (the
    unnormalised shape, 0 for r >= H_i), f[mirror[q]] = f(r/H_j), and g = dWr of
    ∇_i W_ij = dWr x_ij [1/m^(dim+2)] in both, the common-H kernel's or with ``adaptive`` the
    symmetrised [∇W(r, H_i) + ∇W(r, H_j)]/2 (Hernquist & Katz 1989). Pairs beyond both supports
    get f = -1 (W >= 0 everywhere else). Self slots are not written. Every slot has one writer
    (row i writes its pairs with j > i), so the pass is race-free; the values equal what each
    row would compute alone (the same separation up to sign, and a + b = b + a)."""
    n = x3.shape[0]
    for i in nb.prange(n):
        Hi = H[i]
        H2 = Hi * Hi
        inv_h = 1.0 / Hi
        gnorm_i = sigma / Hi ** (dim + 1)
        for q in range(offsets[i], offsets[i + 1]):
            j = idx[q]
            if j <= i:
                continue
            d0, d1, d2, r2 = separation(x3, i, x3, j, lengths3, periodic3)
            Hj = H[j] if adaptive else Hi
            if r2 >= H2 and r2 >= Hj * Hj:
                f[q] = -1.0
                f[mirror[q]] = -1.0
                continue
            r = math.sqrt(r2)
            fi = 0.0
            gi = 0.0
            if r2 < H2:
                fi, dfi = shape_and_slope(r * inv_h, table)
                gi = gnorm_i * dfi / r
            if adaptive:
                fj = 0.0
                gj = 0.0
                if r2 < Hj * Hj:
                    fj, dfj = shape_and_slope(r * (1.0 / Hj), table)   # as row j would
                    gj = sigma / Hj ** (dim + 1) * dfj / r
                gij = 0.5 * (gi + gj)
            else:
                fj = fi
                gij = gi
            f[q] = fi
            f[mirror[q]] = fj
            g[q] = gij
            g[mirror[q]] = gij


@nb.njit(cache=True, inline="always")
def _density_row(i, m, H, offsets, idx, f, g, base, f0, dim, sigma, rho_ref, p_ref, c_s, rho,
                 p, count, pair_j, pair_dWr):
    """Row i of ``pairs_density`` from kernels f, g of its slots q held at q - base (the self
    slot's taken as f0). The row is read and written through slices and unsigned indices
    (``_cells.index``)."""
    o = offsets[i]
    k = offsets[i + 1] - o
    row = idx[o:o + k]
    fr = f[o - base:o - base + k]
    gr = g[o - base:o - base + k]
    out_j = pair_j[o:o + k]
    out_g = pair_dWr[o:o + k]
    acc = 0.0
    c = index(0)
    for q in range(k):
        j = row[q]
        if j == i:
            acc += m[i] * f0
            continue
        if fr[q] < 0.0:
            continue
        acc += m[index(j)] * fr[q]
        out_j[c] = j
        out_g[c] = gr[q]
        c += index(1)
    count[i] = c
    rho[i] = sigma / H[i] ** dim * acc
    p[i] = cole_pressure(rho[i], rho_ref, p_ref, c_s)


@nb.njit(cache=True, parallel=True)
def pairs_density(m, H, offsets, idx, f, g, dim, sigma, table, rho_ref, p_ref, c_s, rho, p,
                  count, pair_j, pair_dWr):
    """Summation density ρ_i = Σ_j m_j W(r_ij, H_i) (Eq. 1/2, self included) and Cole p
    (Eq. 17) from the slots of ``pair_kernels``, and the pairs inside the support gathered for
    the rate passes: for row i, pair_j[offsets[i] + k] and pair_dWr[offsets[i] + k],
    k < count[i] (self excluded). H (N,) [m]; pair_j, pair_dWr as long as idx."""
    f0 = shape_and_slope(0.0, table)[0]
    for i in nb.prange(m.shape[0]):
        _density_row(i, m, H, offsets, idx, f, g, 0, f0, dim, sigma, rho_ref, p_ref, c_s, rho,
                     p, count, pair_j, pair_dWr)


@nb.njit(cache=True, parallel=True)
def density_pairs_one_piece(x3, m, H, offsets, idx, lengths3, periodic3, dim, sigma, table,
                            rho_ref, p_ref, c_s, rho, p, count, pair_j, pair_dWr):
    """``pair_kernels`` and ``pairs_density`` in one pass for a one-piece table of
    ``ONE_PIECE`` at common H: each row evaluates its own candidates (twice the kernels of
    the pairs i < j, but vectorised, ``_support.row_kernels``) into buffers of its chunk,
    then sums the density and gathers the pairs inside the support as ``pairs_density`` does,
    with the same results."""
    n = x3.shape[0]
    n_coef, lead, b, coefs, wrap0, wrap1, wrap2 = row_kernels_setup(table, lengths3, periodic3)
    f0 = shape_and_slope(0.0, table)[0]
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        lo = ch * CHUNK
        hi = min(n, lo + CHUNK)
        f, g, d = row_buffers(offsets, lo, hi)
        for i in range(lo, hi):
            row_kernels(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b, coefs,
                        n_coef, lead, f, g, d)
            _density_row(i, m, H, offsets, idx, f, g, offsets[i], f0, dim, sigma, rho_ref,
                         p_ref, c_s, rho, p, count, pair_j, pair_dWr)


@nb.njit(cache=True, parallel=True)
def density_rate(x3, v3, m, rho, H, adaptive, offsets, count, pair_j, pair_dWr, lengths3,
                 periodic3, delta, c_s, drho):
    """dρ_i/dt [kg/m^dim/s] of the continuity equation, Σ_j m_j v_ij · ∇_i W_ij, plus δ-SPH
    diffusion δ (H/2) c_s ∇²ρ (delta = δ; 0 switches it off), over the pairs of
    ``pairs_density``."""
    n = x3.shape[0]
    for i in nb.prange(n):
        acc = 0.0
        ri = rho[i]
        Hi = H[i]
        for q in range(offsets[i], offsets[i] + count[i]):
            j = index(pair_j[q])
            dWr = pair_dWr[q]
            d0, d1, d2, r2 = separation(x3, i, x3, j, lengths3, periodic3)
            vx = ((v3[i, 0] - v3[j, 0]) * d0 + (v3[i, 1] - v3[j, 1]) * d1
                  + (v3[i, 2] - v3[j, 2]) * d2)
            acc += continuity_pair(m[j], dWr, vx)
            if delta > 0.0:
                H2 = _pair_H2(Hi, H[j], adaptive)
                acc += delta_pair(ri, rho[j], m[j] / rho[j], dWr, delta * math.sqrt(H2) * c_s)
        drho[i] = acc


@nb.njit(cache=True, inline="always")
def _gather_neighbours(i, o, k, x3, v3, m, rho, s, H, pair_j, planar, adaptive, buf):
    """Row i's k pairs (from slot o) gathered into the rows of buf for a contiguous pair
    loop: 0-2 x_i - x_j, 3-5 v_i - v_j (rows 2 and 5 left alone when ``planar``), 6 m_j,
    7 ρ_j, 8 s_j (the pass's per-particle pressure term), and 9 H_j when ``adaptive``
    (literal flags)."""
    row = pair_j[o:o + k]
    for q in range(k):
        j = index(row[q])
        buf[0, q] = x3[i, 0] - x3[j, 0]
        buf[1, q] = x3[i, 1] - x3[j, 1]
        buf[3, q] = v3[i, 0] - v3[j, 0]
        buf[4, q] = v3[i, 1] - v3[j, 1]
        if not planar:
            buf[2, q] = x3[i, 2] - x3[j, 2]
            buf[5, q] = v3[i, 2] - v3[j, 2]
        buf[6, q] = m[j]
        buf[7, q] = rho[j]
        buf[8, q] = s[j]
        if adaptive:
            buf[9, q] = H[j]


@nb.njit(cache=True, inline="always", fastmath=RATE_MATH)
def _row_acceleration(i, x3, v3, m, rho, P, H, adaptive, offsets, count, pair_j, pair_dWr,
                      wrap0, wrap1, wrap2, planar, dim, nu, viscosity, a3, buf):
    """Row i of ``accelerations``, called with literal ``planar`` and ``viscosity`` (and
    ``adaptive`` for the default, Morris at common H in the plane) so that each copy is one
    branch-free loop. The neighbours' data are first gathered into the rows of buf (10,
    longest row, ``_gather_neighbours``), so that the pair loop reads contiguous memory only
    and LLVM vectorises it."""
    o = offsets[i]
    k = count[i]
    _gather_neighbours(i, o, k, x3, v3, m, rho, P, H, pair_j, planar, adaptive, buf)
    dWr_row = pair_dWr[o:o + k]
    a0 = 0.0; a1 = 0.0; a2 = 0.0
    Pi = P[i]; ri = rho[i]
    Hi = H[i]
    for q in range(k):
        dWr = dWr_row[q]
        d0 = min_image(buf[0, q], wrap0, True)
        d1 = min_image(buf[1, q], wrap1, True)
        d2 = 0.0 if planar else min_image(buf[2, q], wrap2, True)
        r2 = d0 * d0 + d1 * d1 + d2 * d2
        w0 = buf[3, q]; w1 = buf[4, q]; w2 = 0.0 if planar else buf[5, q]
        mj = buf[6, q]
        Hj = buf[9, q] if adaptive else Hi
        eta2 = 0.01 * _pair_H2(Hi, Hj, adaptive) / 4.0      # 0.01 h², h = H/2 (Morris 1997)
        s = pressure_pair(Pi, buf[8, q], mj, dWr)
        a0 += s * d0; a1 += s * d1; a2 += s * d2
        if viscosity == MORRIS:
            c = morris_pair(ri, buf[7, q], mj, nu, dWr, r2, eta2)
            a0 += c * w0; a1 += c * w1; a2 += c * w2
        else:
            c = mcg_pair(ri, buf[7, q], mj, nu, dWr, w0 * d0 + w1 * d1 + w2 * d2, r2, eta2,
                         dim)
            a0 += c * d0; a1 += c * d1; a2 += c * d2
    a3[i, 0] = a0; a3[i, 1] = a1; a3[i, 2] = a2


@nb.njit(cache=True, parallel=True, fastmath=RATE_MATH)
def accelerations(x3, v3, m, rho, P, H, adaptive, offsets, count, pair_j, pair_dWr, lengths3,
                  periodic3, dim, nu, viscosity, a3):
    """Pressure and viscous accelerations a3 (N, 3) [m/s²] (pair terms in physics._terms)
    over the pairs of ``pairs_density``; P = p/ρ² per particle; H (N,) [m]."""
    n = x3.shape[0]
    wrap0, wrap1, wrap2 = wraps(lengths3, periodic3)
    planar = dim == 2
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        lo = ch * CHUNK
        hi = min(n, lo + CHUNK)
        buf = np.empty((10, longest_row(offsets, count, lo, hi)))
        for i in range(lo, hi):
            if viscosity == MORRIS and planar and not adaptive:
                _row_acceleration(i, x3, v3, m, rho, P, H, False, offsets, count, pair_j,
                                  pair_dWr, wrap0, wrap1, wrap2, True, 2, nu, MORRIS, a3, buf)
            elif viscosity == MORRIS and planar:
                _row_acceleration(i, x3, v3, m, rho, P, H, adaptive, offsets, count, pair_j,
                                  pair_dWr, wrap0, wrap1, wrap2, True, 2, nu, MORRIS, a3, buf)
            elif viscosity == MORRIS:
                _row_acceleration(i, x3, v3, m, rho, P, H, adaptive, offsets, count, pair_j,
                                  pair_dWr, wrap0, wrap1, wrap2, False, dim, nu, MORRIS, a3,
                                  buf)
            elif planar:
                _row_acceleration(i, x3, v3, m, rho, P, H, adaptive, offsets, count, pair_j,
                                  pair_dWr, wrap0, wrap1, wrap2, True, 2, nu, MCG, a3, buf)
            else:
                _row_acceleration(i, x3, v3, m, rho, P, H, adaptive, offsets, count, pair_j,
                                  pair_dWr, wrap0, wrap1, wrap2, False, dim, nu, MCG, a3, buf)


@nb.njit(cache=True, inline="always", fastmath=RATE_MATH)
def _row_acceleration_tvf(i, x3, v3, dv3, m, rho, p, p0, offsets, count, pair_j, pair_dWr,
                          wrap0, wrap1, wrap2, planar, nu, p_b, eta2, a3, ab3, buf):
    """Row i of ``accelerations_tvf`` (literal ``planar``): the neighbours' data gathered
    into the rows of buf (12, longest row), then one contiguous pair loop that vectorises."""
    o = offsets[i]
    k = count[i]
    row = pair_j[o:o + k]
    dWr_row = pair_dWr[o:o + k]
    for q in range(k):
        j = index(row[q])
        buf[0, q] = x3[i, 0] - x3[j, 0]
        buf[1, q] = x3[i, 1] - x3[j, 1]
        buf[3, q] = v3[j, 0]
        buf[4, q] = v3[j, 1]
        buf[6, q] = dv3[j, 0]
        buf[7, q] = dv3[j, 1]
        if not planar:
            buf[2, q] = x3[i, 2] - x3[j, 2]
            buf[5, q] = v3[j, 2]
            buf[8, q] = dv3[j, 2]
        buf[9, q] = m[j]
        buf[10, q] = rho[j]
        buf[11, q] = p[j]
    a0 = 0.0; a1 = 0.0; a2 = 0.0
    b0 = 0.0; b1 = 0.0; b2 = 0.0
    ri = rho[i]; mi = m[i]; Vi = mi / ri
    p0i = p0[i]
    pi = p[i] - p0i
    vi0 = v3[i, 0]; vi1 = v3[i, 1]; vi2 = v3[i, 2]
    ui0 = dv3[i, 0]; ui1 = dv3[i, 1]; ui2 = dv3[i, 2]
    for q in range(k):
        dWr = dWr_row[q]
        d0 = min_image(buf[0, q], wrap0, True)
        d1 = min_image(buf[1, q], wrap1, True)
        d2 = 0.0 if planar else min_image(buf[2, q], wrap2, True)
        r2 = d0 * d0 + d1 * d1 + d2 * d2
        vj0 = buf[3, q]; vj1 = buf[4, q]; vj2 = 0.0 if planar else buf[5, q]
        uj0 = buf[6, q]; uj1 = buf[7, q]; uj2 = 0.0 if planar else buf[8, q]
        mj = buf[9, q]; rj = buf[10, q]; Vj = mj / rj
        s = tvf_pressure_pair(pi, ri, Vi, buf[11, q] - p0i, rj, Vj, mi, dWr)
        a0 += s * d0; a1 += s * d1; a2 += s * d2
        # ½ (A_i + A_j) · ∇W with A_ab = ρ v_a (ṽ - v)_b
        g = 0.5 * (Vi * Vi + Vj * Vj) / mi * dWr
        ei = ri * (ui0 * d0 + ui1 * d1 + ui2 * d2)
        ej = rj * (uj0 * d0 + uj1 * d1 + uj2 * d2)
        a0 += g * (ei * vi0 + ej * vj0)
        a1 += g * (ei * vi1 + ej * vj1)
        a2 += g * (ei * vi2 + ej * vj2)
        cv = morris_pair(ri, rj, mj, nu, dWr, r2, eta2)
        a0 += cv * (vi0 - vj0)
        a1 += cv * (vi1 - vj1)
        a2 += cv * (vi2 - vj2)
        sb = background_pair(p_b, Vi, Vj, mi, dWr)
        b0 += sb * d0; b1 += sb * d1; b2 += sb * d2
    a3[i, 0] = a0; a3[i, 1] = a1; a3[i, 2] = a2
    ab3[i, 0] = b0; ab3[i, 1] = b1; ab3[i, 2] = b2


@nb.njit(cache=True, parallel=True, fastmath=RATE_MATH)
def accelerations_tvf(x3, v3, dv3, m, rho, p, p0, H, offsets, count, pair_j, pair_dWr,
                      lengths3, periodic3, dim, nu, p_b, a3, ab3):
    """Transport-velocity formulation (Adami, Hu & Adams 2013): momentum a3 with the pair
    pressure, the extra stress A = ρ v (ṽ - v)^T (dv3 = ṽ - v) and Morris viscosity; ab3 is
    the background-pressure acceleration of the transport velocity ṽ; over the pairs of
    ``pairs_density``. Row i takes the pressures p (N,) [Pa] from p0[i] (p_b, or with EDAC
    the mean of its neighbourhood); H is the common support radius [m]."""
    n = x3.shape[0]
    eta2 = 0.01 * H * H / 4.0
    wrap0, wrap1, wrap2 = wraps(lengths3, periodic3)
    planar = dim == 2
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        lo = ch * CHUNK
        hi = min(n, lo + CHUNK)
        buf = np.empty((12, longest_row(offsets, count, lo, hi)))
        for i in range(lo, hi):
            if planar:
                _row_acceleration_tvf(i, x3, v3, dv3, m, rho, p, p0, offsets, count, pair_j,
                                      pair_dWr, wrap0, wrap1, wrap2, True, nu, p_b, eta2, a3,
                                      ab3, buf)
            else:
                _row_acceleration_tvf(i, x3, v3, dv3, m, rho, p, p0, offsets, count, pair_j,
                                      pair_dWr, wrap0, wrap1, wrap2, False, nu, p_b, eta2, a3,
                                      ab3, buf)


@nb.njit(cache=True, inline="always", fastmath=RATE_MATH)
def _row_pressure_rate(i, x3, v3, m, rho, p, offsets, count, pair_j, pair_dWr, wrap0, wrap1,
                       wrap2, planar, c_s, nu_e, eps2, dp, buf):
    """Row i of ``pressure_rate`` (literal ``planar``): the neighbours' data gathered into
    the rows of buf (9, longest row, ``_gather_neighbours``), then one contiguous pair loop
    that vectorises."""
    o = offsets[i]
    k = count[i]
    _gather_neighbours(i, o, k, x3, v3, m, rho, p, None, pair_j, planar, False, buf)
    dWr_row = pair_dWr[o:o + k]
    acc = 0.0
    ri = rho[i]; Vi = m[i] / ri
    for q in range(k):
        d0 = min_image(buf[0, q], wrap0, True)
        d1 = min_image(buf[1, q], wrap1, True)
        d2 = 0.0 if planar else min_image(buf[2, q], wrap2, True)
        r2 = d0 * d0 + d1 * d1 + d2 * d2
        vx = buf[3, q] * d0 + buf[4, q] * d1 + (0.0 if planar else buf[5, q] * d2)
        mj = buf[6, q]; rj = buf[7, q]
        acc += edac_pair(ri, rj, p[i], buf[8, q], Vi, mj / rj, m[i], mj, c_s, nu_e,
                         dWr_row[q], vx, r2, eps2)
    dp[i] = acc


@nb.njit(cache=True, parallel=True, fastmath=RATE_MATH)
def pressure_rate(x3, v3, m, rho, p, H, offsets, count, pair_j, pair_dWr, lengths3, periodic3,
                  dim, c_s, nu_e, dp):
    """dp_i/dt [Pa/s] of EDAC (physics._terms.edac_pair) over the pairs of ``pairs_density``,
    with ε² = 0.01 h², h = H/2 as in the Morris viscosity; H is the common support radius
    [m], nu_e the pressure diffusivity [m²/s]."""
    n = x3.shape[0]
    eps2 = 0.01 * H * H / 4.0
    wrap0, wrap1, wrap2 = wraps(lengths3, periodic3)
    planar = dim == 2
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        lo = ch * CHUNK
        hi = min(n, lo + CHUNK)
        buf = np.empty((9, longest_row(offsets, count, lo, hi)))
        for i in range(lo, hi):
            if planar:
                _row_pressure_rate(i, x3, v3, m, rho, p, offsets, count, pair_j, pair_dWr,
                                   wrap0, wrap1, wrap2, True, c_s, nu_e, eps2, dp, buf)
            else:
                _row_pressure_rate(i, x3, v3, m, rho, p, offsets, count, pair_j, pair_dWr,
                                   wrap0, wrap1, wrap2, False, c_s, nu_e, eps2, dp, buf)


@nb.njit(cache=True, parallel=True)
def neighbour_mean(p, offsets, count, pair_j, mean):
    """mean[i]: the mean of p over particle i and its neighbours inside the support (the
    reference pressure of Basa, Quinlan & Lastiwka 2009) from the pairs of ``pairs_density``."""
    for i in nb.prange(p.shape[0]):
        acc = p[i]
        for q in range(offsets[i], offsets[i] + count[i]):
            acc += p[index(pair_j[q])]
        mean[i] = acc / (count[i] + 1)
