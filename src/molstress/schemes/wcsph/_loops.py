"""WCSPH particle loops over CSR neighbour lists (compiled; arrays and scalars only).

Gather form: each particle sums over its own list, so results do not depend on the thread
count. ``pair_kernels`` evaluates the kernel once per pair (i < j) of the candidate lists (which
may hold particles beyond H, a skin: skipped on r² >= H² before any square root) and writes it
to both rows through the lists' mirror slots; ``pairs_density`` sums the density per row and
gathers, for every pair inside the support, j and the kernel-gradient factor dWr = (dW/dr)/r in
the row's own slots (``count[i]`` of them, from ``offsets[i]``); the rate passes read those
pairs without a square root or a kernel evaluation. For the Wendland kernels at common H,
``density_pairs_one_piece`` does both in one vectorised pass. The results equal a per-row
evaluation of every pair bit for bit. The rate passes first pack what a neighbour brings into
one record per particle (``_records``), so that a pair costs one or two cache lines, not one
per array.
"""

import functools
import math

import numba as nb
import numpy as np

from ...kernels._eval import piece_and_gradient, shape_and_slope
from ...neighbors._cells import CHUNK, index, longest_row, min_image, separation
from ...physics._terms import (background_pair, cole_pressure, continuity_pair, delta_pair,
                               edac_pair, mcg_pair, morris_pair, pressure_pair,
                               tvf_pressure_pair)
from .._support import (RATE_MATH, piece_args, row_buffers, row_kernels_setup, row_pairs,
                        wraps)

MORRIS = 0
MCG = 1


@nb.njit(cache=True, inline="always")
def _pair_H2(Hi, Hj, adaptive):
    """H_ij² of a pair [m²]: ((H_i + H_j)/2)² with ``adaptive``, else the common H²."""
    if not adaptive:
        return Hi * Hi
    Hm = 0.5 * (Hi + Hj)
    return Hm * Hm


@nb.njit(cache=True, inline="always")
def _pair_kernel(r, inv_h, gnorm, one_piece, b, coefs, rcoefs, n_coef, lead, table):
    """(f(r/H), dWr) of a pair inside the support (inv_h = 1/H, gnorm = σ/H^(d+1)): for a
    one-piece table without a division by r (``piece_and_gradient``), else from the slope."""
    if one_piece:
        f, s = piece_and_gradient(b - r * inv_h, coefs, rcoefs, n_coef, lead)
        return f, gnorm * inv_h * s
    f, df = shape_and_slope(r * inv_h, table)
    return f, gnorm * df / r


@nb.njit(cache=True, parallel=True)
def pair_kernels(x3, H, adaptive, offsets, idx, mirror, lengths3, periodic3, dim, sigma, table,
                 f, g):
    """Kernel values and gradient factors of every candidate pair, each evaluated once, for
    i < j, and written to both its slots q (row i) and mirror[q] (row j): f[q] = f(r/H_i) (the
    unnormalised shape, 0 for r >= H_i), f[mirror[q]] = f(r/H_j), and g = dWr of
    ∇_i W_ij = dWr x_ij [1/m^(dim+2)] in both, the common-H kernel's or with ``adaptive`` the
    symmetrised [∇W(r, H_i) + ∇W(r, H_j)]/2 (Hernquist & Katz 1989). Pairs beyond both supports
    get f = -1 (W >= 0 everywhere else). A self slot gets f = f(0) (g is not written). Every
    slot has one writer (row i writes its self slot and its pairs with j > i), so the pass is
    race-free; the values equal what each row would compute alone (the same separation up to
    sign, and a + b = b + a)."""
    n = x3.shape[0]
    f0 = shape_and_slope(0.0, table)[0]
    # the Wendland tables as in the one-pass rows (``_support.row_pairs``), bit for bit
    one_piece, n_coef, lead, b, coefs, rcoefs = piece_args(table)
    for i in nb.prange(n):
        Hi = H[i]
        H2 = Hi * Hi
        inv_h = 1.0 / Hi
        gnorm_i = sigma / Hi ** (dim + 1)
        for q in range(offsets[i], offsets[i + 1]):
            j = idx[q]
            if j == i:
                f[q] = f0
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
                fi, gi = _pair_kernel(r, inv_h, gnorm_i, one_piece, b, coefs, rcoefs, n_coef,
                                      lead, table)
            if adaptive:
                fj = 0.0
                gj = 0.0
                if r2 < Hj * Hj:                                   # as row j would
                    fj, gj = _pair_kernel(r, 1.0 / Hj, sigma / Hj ** (dim + 1), one_piece, b,
                                          coefs, rcoefs, n_coef, lead, table)
                gij = 0.5 * (gi + gj)
            else:
                fj = fi
                gij = gi
            f[q] = fi
            f[mirror[q]] = fj
            g[q] = gij
            g[mirror[q]] = gij


@nb.njit(cache=True, inline="always")
def _density_sum(i, m, H, o, c, pair_j, f, f0, dim, sigma, rho_ref, p_ref, c_s, rho, p):
    """ρ_i = σ/H_i^dim (m_i f(0) + Σ_k m_j f_k) and its Cole p from row i's c pairs inside the
    support (j = pair_j[o + k], shapes f[k]; f0 = f(0), the self term), summed in four lanes
    k mod 4 and added up in a fixed order: a chain of one sum per row held the pass to the
    adds' latency. The pairs are the same, in the same order (the rows are sorted),
    whenever the lists were built and however far they reach, and so is ρ to the bit."""
    a0 = 0.0; a1 = 0.0; a2 = 0.0; a3 = 0.0
    whole = c - c % index(4)
    for k in range(0, whole, 4):
        a0 += m[index(pair_j[o + k])] * f[k]
        a1 += m[index(pair_j[o + k + 1])] * f[k + 1]
        a2 += m[index(pair_j[o + k + 2])] * f[k + 2]
        a3 += m[index(pair_j[o + k + 3])] * f[k + 3]
    for k in range(whole, c):
        a0 += m[index(pair_j[o + k])] * f[k]
    rho[i] = sigma / H[i] ** dim * (m[i] * f0 + ((a0 + a1) + (a2 + a3)))
    p[i] = cole_pressure(rho[i], rho_ref, p_ref, c_s)


@nb.njit(cache=True, parallel=True)
def pairs_density(m, H, offsets, idx, f, g, dim, sigma, table, rho_ref, p_ref, c_s, rho, p,
                  count, pair_j, pair_dWr):
    """Summation density ρ_i = Σ_j m_j W(r_ij, H_i) (Eq. 1/2, self included) and Cole p
    (Eq. 17) from the slots of ``pair_kernels``, and the pairs inside the support gathered for
    the rate passes: for row i, pair_j[offsets[i] + k] and pair_dWr[offsets[i] + k],
    k < count[i] (self excluded). H (N,) [m]; pair_j, pair_dWr as long as idx."""
    n = m.shape[0]
    f0 = shape_and_slope(0.0, table)[0]
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        lo = ch * CHUNK
        hi = min(n, lo + CHUNK)
        kept = np.empty(longest_row(offsets, None, lo, hi))
        for i in range(lo, hi):
            o = index(offsets[i])
            k = index(offsets[i + 1]) - o
            c = index(0)
            # each slot written, the count advanced inside the support: whether a candidate
            # lies inside is as good as random once the flow has stirred the particles, and
            # a branch on it took a third of the pass
            for q in range(k):
                j = idx[o + q]
                fq = f[o + q]
                pair_j[o + c] = j
                pair_dWr[o + c] = g[o + q]
                kept[c] = fq
                c += index(1) if fq >= 0.0 and j != i else index(0)
            count[i] = c
            _density_sum(i, m, H, o, c, pair_j, kept, f0, dim, sigma, rho_ref, p_ref, c_s, rho,
                         p)


@nb.njit(cache=True, parallel=True)
def density_pairs_one_piece(x3, m, H, offsets, idx, lengths3, periodic3, dim, sigma, table,
                            rho_ref, p_ref, c_s, rho, p, count, pair_j, pair_dWr):
    """``pair_kernels`` and ``pairs_density`` in one pass for a one-piece table of
    ``ONE_PIECE`` at common H, with the same results: each row picks its pairs inside the
    support and evaluates their kernels (``_support.row_pairs``: twice the kernels of the
    pairs i < j, but vectorised), then sums its density."""
    n = x3.shape[0]
    n_coef, lead, b, coefs, rcoefs, wrap0, wrap1, wrap2 = row_kernels_setup(table, lengths3,
                                                                            periodic3)
    f0 = piece_and_gradient(b, coefs, rcoefs, n_coef, lead)[0]      # f(0), as the rows have it
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        lo = ch * CHUNK
        hi = min(n, lo + CHUNK)
        f, r2, d = row_buffers(offsets, lo, hi)
        for i in range(lo, hi):
            c = row_pairs(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b, coefs,
                          rcoefs, n_coef, lead, pair_j, pair_dWr, r2, f, d)
            count[i] = c
            _density_sum(i, m, H, index(offsets[i]), c, pair_j, f, f0, dim, sigma, rho_ref,
                         p_ref, c_s, rho, p)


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
def _records(x3, v3, m, rho, s, H, dv3, dim, over_rho2=False):
    """What a neighbour brings to a rate pass, one record per particle (a cache line for the
    force pass in the plane) instead of five to seven arrays, where the gathers of the pair
    loops went: x (D columns), v (D), m, ρ, s (the pass's per-particle pressure term; with
    literal ``over_rho2`` s/ρ², taken here rather than in an array of its own), H, and
    with dv3 (not None) ṽ - v (D); D = 2 in the plane (dim 2), else 3. H None: its column is
    not filled."""
    n = x3.shape[0]
    D = 2 if dim == 2 else 3
    rec = np.empty((n, 2 * D + 4 + (0 if dv3 is None else D)))
    for i in nb.prange(n):
        for a in range(D):
            rec[i, a] = x3[i, a]
            rec[i, D + a] = v3[i, a]
        rec[i, 2 * D] = m[i]
        rec[i, 2 * D + 1] = rho[i]
        rec[i, 2 * D + 2] = s[i] / (rho[i] * rho[i]) if over_rho2 else s[i]
        if H is not None:
            rec[i, 2 * D + 3] = H[i]
        if dv3 is not None:
            for a in range(D):
                rec[i, 2 * D + 4 + a] = dv3[i, a]
    return rec


@nb.njit(cache=True, inline="always")
def _separation(rec, i, j, wrap0, wrap1, wrap2, planar):
    """(d0, d1, d2, r2): x_i - x_j of two records under the minimum image (wrap lengths, inf
    where an axis is closed)."""
    d0 = min_image(rec[i, 0] - rec[j, 0], wrap0, True)
    d1 = min_image(rec[i, 1] - rec[j, 1], wrap1, True)
    d2 = 0.0 if planar else min_image(rec[i, 2] - rec[j, 2], wrap2, True)
    return d0, d1, d2, d0 * d0 + d1 * d1 + d2 * d2


@nb.njit(cache=True, inline="always", fastmath=RATE_MATH)
def _row_acceleration(i, rec, offsets, count, pair_j, pair_dWr, wrap0, wrap1, wrap2, planar,
                      adaptive, dim, nu, viscosity, a3):
    """Row i of ``accelerations`` from the records (``_records``), called with literal
    ``planar``, ``adaptive`` and ``viscosity`` so that each copy is one branch-free loop. In
    the plane the third component is not summed at all: its terms s · 0 are not 0 to LLVM
    (s may be inf or NaN), and summing them cost 4 % of the pass; a3[:, 2] is then 0."""
    D = 2 if planar else 3
    o = offsets[i]
    k = count[i]
    row = pair_j[o:o + k]
    dWr_row = pair_dWr[o:o + k]
    vi0 = rec[i, D]; vi1 = rec[i, D + 1]; vi2 = 0.0 if planar else rec[i, D + 2]
    ri = rec[i, 2 * D + 1]; Pi = rec[i, 2 * D + 2]; Hi = rec[i, 2 * D + 3]
    a0 = 0.0; a1 = 0.0; a2 = 0.0
    for q in range(k):
        j = index(row[q])
        dWr = dWr_row[q]
        d0, d1, d2, r2 = _separation(rec, i, j, wrap0, wrap1, wrap2, planar)
        w0 = vi0 - rec[j, D]; w1 = vi1 - rec[j, D + 1]
        w2 = 0.0 if planar else vi2 - rec[j, D + 2]
        mj = rec[j, 2 * D]
        Hj = rec[j, 2 * D + 3] if adaptive else Hi
        eta2 = 0.01 * _pair_H2(Hi, Hj, adaptive) / 4.0      # 0.01 h², h = H/2 (Morris 1997)
        s = pressure_pair(Pi, rec[j, 2 * D + 2], mj, dWr)
        a0 += s * d0; a1 += s * d1
        if not planar:
            a2 += s * d2
        if viscosity == MORRIS:
            c = morris_pair(ri, rec[j, 2 * D + 1], mj, nu, dWr, r2, eta2)
            a0 += c * w0; a1 += c * w1
            if not planar:
                a2 += c * w2
        else:
            c = mcg_pair(ri, rec[j, 2 * D + 1], mj, nu, dWr, w0 * d0 + w1 * d1 + w2 * d2, r2,
                         eta2, dim)
            a0 += c * d0; a1 += c * d1
            if not planar:
                a2 += c * d2
    a3[i, 0] = a0; a3[i, 1] = a1; a3[i, 2] = a2


def accelerations(x3, v3, m, rho, p, H, adaptive, offsets, count, pair_j, pair_dWr, lengths3,
                  periodic3, dim, nu, viscosity, a3):
    """Pressure and viscous accelerations a3 (N, 3) [m/s²] (pair terms in physics._terms)
    over the pairs of ``pairs_density``; p (N,) [Pa] (the pair terms take P = p/ρ², formed
    once per particle); H (N,) [m]. Runs the pass compiled for the flags
    (``_accelerations_pass``)."""
    _accelerations_pass(dim == 2, bool(adaptive), int(viscosity))(
        x3, v3, m, rho, p, H, offsets, count, pair_j, pair_dWr, lengths3, periodic3, dim, nu,
        a3)


@functools.cache
def _accelerations_pass(planar, adaptive, viscosity):
    """``accelerations`` compiled for one set of flags, held as constants, so that its pair
    loop is one branch-free copy of ``_row_acceleration`` and a process compiles only the copy
    it runs (the pass is compiled in every process: see RATE_MATH)."""
    @nb.njit(cache=False, parallel=True, fastmath=RATE_MATH)
    def run(x3, v3, m, rho, p, H, offsets, count, pair_j, pair_dWr, lengths3, periodic3, dim,
            nu, a3):
        n = x3.shape[0]
        wrap0, wrap1, wrap2 = wraps(lengths3, periodic3)
        rec = _records(x3, v3, m, rho, p, H, None, dim, True)
        for i in nb.prange(n):
            _row_acceleration(i, rec, offsets, count, pair_j, pair_dWr, wrap0, wrap1, wrap2,
                              planar, adaptive, 2 if planar else dim, nu, viscosity, a3)
    return run


@nb.njit(cache=True, inline="always", fastmath=RATE_MATH)
def _row_acceleration_tvf(i, rec, p0, offsets, count, pair_j, pair_dWr, wrap0, wrap1, wrap2,
                          planar, nu, p_b, eta2, a3, ab3):
    """Row i of ``accelerations_tvf`` from the records (``_records`` with ṽ - v; literal
    ``planar``)."""
    D = 2 if planar else 3
    U = 2 * D + 4                   # the first column of ṽ - v
    o = offsets[i]
    k = count[i]
    row = pair_j[o:o + k]
    dWr_row = pair_dWr[o:o + k]
    a0 = 0.0; a1 = 0.0; a2 = 0.0
    b0 = 0.0; b1 = 0.0; b2 = 0.0
    mi = rec[i, 2 * D]; ri = rec[i, 2 * D + 1]; Vi = mi / ri
    # the row's reference read once, ahead of the loop (read inside, it kept the loop scalar)
    p0i = p0[i]
    pi = rec[i, 2 * D + 2] - p0i
    vi0 = rec[i, D]; vi1 = rec[i, D + 1]; vi2 = 0.0 if planar else rec[i, D + 2]
    ui0 = rec[i, U]; ui1 = rec[i, U + 1]; ui2 = 0.0 if planar else rec[i, U + 2]
    for q in range(k):
        j = index(row[q])
        dWr = dWr_row[q]
        d0, d1, d2, r2 = _separation(rec, i, j, wrap0, wrap1, wrap2, planar)
        vj0 = rec[j, D]; vj1 = rec[j, D + 1]; vj2 = 0.0 if planar else rec[j, D + 2]
        uj0 = rec[j, U]; uj1 = rec[j, U + 1]; uj2 = 0.0 if planar else rec[j, U + 2]
        mj = rec[j, 2 * D]; rj = rec[j, 2 * D + 1]; Vj = mj / rj
        s = tvf_pressure_pair(pi, ri, Vi, rec[j, 2 * D + 2] - p0i, rj, Vj, mi, dWr)
        # ½ (A_i + A_j) · ∇W with A_ab = ρ v_a (ṽ - v)_b
        g = 0.5 * (Vi * Vi + Vj * Vj) / mi * dWr
        ei = ri * (ui0 * d0 + ui1 * d1 + ui2 * d2)
        ej = rj * (uj0 * d0 + uj1 * d1 + uj2 * d2)
        cv = morris_pair(ri, rj, mj, nu, dWr, r2, eta2)
        sb = background_pair(p_b, Vi, Vj, mi, dWr)
        a0 += s * d0; a1 += s * d1
        a0 += g * (ei * vi0 + ej * vj0)
        a1 += g * (ei * vi1 + ej * vj1)
        a0 += cv * (vi0 - vj0)
        a1 += cv * (vi1 - vj1)
        b0 += sb * d0; b1 += sb * d1
        if not planar:
            a2 += s * d2
            a2 += g * (ei * vi2 + ej * vj2)
            a2 += cv * (vi2 - vj2)
            b2 += sb * d2
    a3[i, 0] = a0; a3[i, 1] = a1; a3[i, 2] = a2
    ab3[i, 0] = b0; ab3[i, 1] = b1; ab3[i, 2] = b2


def accelerations_tvf(x3, v3, dv3, m, rho, p, p0, H, offsets, count, pair_j, pair_dWr,
                      lengths3, periodic3, dim, nu, p_b, a3, ab3):
    """Transport-velocity formulation (Adami, Hu & Adams 2013): momentum a3 with the pair
    pressure, the extra stress A = ρ v (ṽ - v)^T (dv3 = ṽ - v) and Morris viscosity; ab3 is
    the background-pressure acceleration of the transport velocity ṽ; over the pairs of
    ``pairs_density``. Row i takes the pressures p (N,) [Pa] from p0[i] (p_b, or with EDAC
    the mean of its neighbourhood); H is the common support radius [m]. Runs the pass
    compiled for the plane or for space (``_tvf_pass``)."""
    _tvf_pass(dim == 2)(x3, v3, dv3, m, rho, p, p0, H, offsets, count, pair_j, pair_dWr,
                        lengths3, periodic3, dim, nu, p_b, a3, ab3)


@functools.cache
def _tvf_pass(planar):
    """``accelerations_tvf`` compiled for ``planar`` (see ``_accelerations_pass``)."""
    @nb.njit(cache=False, parallel=True, fastmath=RATE_MATH)
    def run(x3, v3, dv3, m, rho, p, p0, H, offsets, count, pair_j, pair_dWr, lengths3,
            periodic3, dim, nu, p_b, a3, ab3):
        n = x3.shape[0]
        eta2 = 0.01 * H * H / 4.0
        wrap0, wrap1, wrap2 = wraps(lengths3, periodic3)
        rec = _records(x3, v3, m, rho, p, None, dv3, dim)
        for i in nb.prange(n):
            _row_acceleration_tvf(i, rec, p0, offsets, count, pair_j, pair_dWr, wrap0, wrap1,
                                  wrap2, planar, nu, p_b, eta2, a3, ab3)
    return run


@nb.njit(cache=True, inline="always", fastmath=RATE_MATH)
def _row_pressure_rate(i, rec, offsets, count, pair_j, pair_dWr, wrap0, wrap1, wrap2, planar,
                       c_s, nu_e, eps2, dp):
    """Row i of ``pressure_rate`` from the records (``_records``; literal ``planar``)."""
    D = 2 if planar else 3
    o = offsets[i]
    k = count[i]
    row = pair_j[o:o + k]
    dWr_row = pair_dWr[o:o + k]
    vi0 = rec[i, D]; vi1 = rec[i, D + 1]; vi2 = 0.0 if planar else rec[i, D + 2]
    mi = rec[i, 2 * D]; ri = rec[i, 2 * D + 1]; pi = rec[i, 2 * D + 2]
    Vi = mi / ri
    acc = 0.0
    for q in range(k):
        j = index(row[q])
        d0, d1, d2, r2 = _separation(rec, i, j, wrap0, wrap1, wrap2, planar)
        vx = (vi0 - rec[j, D]) * d0 + (vi1 - rec[j, D + 1]) * d1
        if not planar:
            vx += (vi2 - rec[j, D + 2]) * d2
        mj = rec[j, 2 * D]; rj = rec[j, 2 * D + 1]
        acc += edac_pair(ri, rj, pi, rec[j, 2 * D + 2], Vi, mj / rj, mi, mj, c_s, nu_e,
                         dWr_row[q], vx, r2, eps2)
    dp[i] = acc


def pressure_rate(x3, v3, m, rho, p, H, offsets, count, pair_j, pair_dWr, lengths3, periodic3,
                  dim, c_s, nu_e, dp):
    """dp_i/dt [Pa/s] of EDAC (physics._terms.edac_pair) over the pairs of ``pairs_density``,
    with ε² = 0.01 h², h = H/2 as in the Morris viscosity; H is the common support radius
    [m], nu_e the pressure diffusivity [m²/s]. Runs the pass compiled for the plane or for
    space (``_pressure_rate_pass``)."""
    _pressure_rate_pass(dim == 2)(x3, v3, m, rho, p, H, offsets, count, pair_j, pair_dWr,
                                  lengths3, periodic3, dim, c_s, nu_e, dp)


@functools.cache
def _pressure_rate_pass(planar):
    """``pressure_rate`` compiled for ``planar`` (see ``_accelerations_pass``)."""
    @nb.njit(cache=False, parallel=True, fastmath=RATE_MATH)
    def run(x3, v3, m, rho, p, H, offsets, count, pair_j, pair_dWr, lengths3, periodic3, dim,
            c_s, nu_e, dp):
        n = x3.shape[0]
        eps2 = 0.01 * H * H / 4.0
        wrap0, wrap1, wrap2 = wraps(lengths3, periodic3)
        rec = _records(x3, v3, m, rho, p, None, None, dim)
        for i in nb.prange(n):
            _row_pressure_rate(i, rec, offsets, count, pair_j, pair_dWr, wrap0, wrap1, wrap2,
                               planar, c_s, nu_e, eps2, dp)
    return run


@nb.njit(cache=True, parallel=True)
def neighbour_mean(p, offsets, count, pair_j, mean):
    """mean[i]: the mean of p over particle i and its neighbours inside the support (the
    reference pressure of Basa, Quinlan & Lastiwka 2009) from the pairs of ``pairs_density``."""
    for i in nb.prange(p.shape[0]):
        acc = p[i]
        for q in range(offsets[i], offsets[i] + count[i]):
            acc += p[index(pair_j[q])]
        mean[i] = acc / (count[i] + 1)
