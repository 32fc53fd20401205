"""Support radii, kernel number densities and the vectorised kernel rows shared by the schemes
(compiled; arrays and scalars only)."""

import math

import numba as nb
import numpy as np

from ..kernels._eval import (BREAK, LEAD, NCOEF, piece_and_gradient, piece_coefs, shape,
                             slope_over_q_coefs, solve_support)
from ..neighbors._cells import CHUNK, index, longest_row, min_image, separation
from ..physics._terms import cole_pressure
from .._lanes import LANES, compress, inside_bits, popcount


#: LLVM may reorder the rate passes' sums (and contract a * b + c) so that it can vectorise
#: them over a row's pairs (the WCSPH force pass: 0.94 against 1.47 ms at TGV 100²). Each
#: row is still summed by one thread in an order fixed by the compiled code, so results do
#: not depend on the thread count, and a restart continues bit for bit as long as what is
#: summed is the row's pairs inside the support in row order (a reordered sum over the
#: lists' candidates, or a kernel evaluated under these flags, depends on where a pair falls
#: among them, so on how far the lists reach); NaN and inf keep their meaning (the blow-up
#: checks need them).
#: A parallel pass under these flags is compiled in every process (``cache=False``; each
#: process compiles only the copy for its flags, ~2 s before a run, where all took ~7 s): numba's
#: cached code of such a pass is optimised otherwise than the code it compiles in the process
#: (the TVF and EDAC passes gave different round-off loaded from the cache than freshly
#: compiled), so a run resumed from the cache would not continue a freshly compiled one bit
#: for bit. A serial function under these flags, called from a parallel pass (the MFM
#: gradient sums), agrees either way; the rate passes' pair loops, moved into one, lost their
#: vectorised gathers (1.3-1.9 times slower), so they stay in the parallel pass, uncached.
RATE_MATH = {"reassoc", "contract", "nsz", "arcp"}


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


@nb.njit(cache=True, inline="always")
def wraps(lengths3, periodic3):
    """(wrap0, wrap1, wrap2): the lengths at which the axes wrap [m], inf where one is not
    periodic, for a branch-free ``min_image`` (a run-time periodic flag inside a pair loop
    keeps it from vectorising)."""
    return (lengths3[0] if periodic3[0] else math.inf, lengths3[1] if periodic3[1] else math.inf,
            lengths3[2] if periodic3[2] else math.inf)


@nb.njit(cache=True, inline="always")
def row_separations(i, x3, offsets, idx, planar, d):
    """x_i - x_j of row i's candidates into d[:, q] (3, longest), before the minimum image
    (the third axis left out with literal ``planar``); returns the row's length."""
    o = index(offsets[i])
    k = index(offsets[i + 1]) - o
    # x_i read once: the stores into d might alias x3 for all LLVM knows
    xi0 = x3[i, 0]; xi1 = x3[i, 1]; xi2 = x3[i, 2]
    for q in range(k):
        j = index(idx[o + q])
        d[0, q] = xi0 - x3[j, 0]
        d[1, q] = xi1 - x3[j, 1]
        if not planar:
            d[2, q] = xi2 - x3[j, 2]
    return k


@nb.njit(cache=True, inline="always")
def _row_scales(H, i, dim, sigma):
    """(H², 1/H, σ/H^(d+2)) of row i at its H [m]: the support test, q = r/H and the factor
    of dWr = σ/H^(d+2) (df/dq)/q, one expression for ``row_kernels`` and ``row_pairs``, whose
    kernels must be the same bits."""
    Hi = H[i]
    inv_h = 1.0 / Hi
    return Hi * Hi, inv_h, sigma / Hi ** (dim + 1) * inv_h


@nb.njit(cache=True, inline="always")
def row_kernels_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b, coefs,
                          rcoefs, n_coef, lead, planar, f, g, d):
    """Kernels of row i's candidates at common H for a one-piece table (break b, ``coefs``,
    ``rcoefs`` of its slope over q; literal n_coef and lead; literal ``planar``: the third
    axis is empty, as in 2D), k = q - offsets[i]: f[k] = f(r/H) (the unnormalised shape; -1
    beyond the support; f(0) in the self slot, the same bits as ``shape_and_slope``'s) and
    g[k] = dWr of ∇_i W_ij = dWr x_ij [1/m^(dim+2)], σ/H^(d+2) (df/dq)/q without a division
    (``piece_and_gradient``; undefined in the self slot). The neighbours' separations are first
    copied into the buffer d (3, longest, ``row_separations``), so that the kernels are a
    loop over contiguous memory with no branch, which LLVM vectorises (a loop that gathers
    from x3 itself is vectorised or not at the whim of its cost model). The axes wrap at
    wrap0..2 [m] (inf where not periodic)."""
    H2, inv_h, gq_i = _row_scales(H, i, dim, sigma)
    k = row_separations(i, x3, offsets, idx, planar, d)
    for q in range(k):
        d0 = min_image(d[0, q], wrap0, True)
        d1 = min_image(d[1, q], wrap1, True)
        r2 = d0 * d0 + d1 * d1
        if not planar:
            d2 = min_image(d[2, q], wrap2, True)
            r2 += d2 * d2
        r = math.sqrt(r2)
        fi, si = piece_and_gradient(max(b - r * inv_h, 0.0), coefs, rcoefs, n_coef, lead)
        f[q] = fi if r2 < H2 else -1.0
        g[q] = gq_i * si


@nb.njit(cache=True, inline="always")
def row_kernels(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b, coefs, rcoefs,
                n_coef, lead, f, g, d):
    """``row_kernels_one_piece`` with literal arguments for the one-piece tables of
    ``ONE_PIECE`` (the Wendland kernels), in the plane and in space."""
    planar = dim == 2
    if n_coef == 3 and lead == 6 and planar:                # Wendland C4 (the default)
        row_kernels_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, 2, sigma, b,
                              coefs, rcoefs, 3, 6, True, f, g, d)
    elif n_coef == 3 and lead == 6:
        row_kernels_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b,
                              coefs, rcoefs, 3, 6, False, f, g, d)
    elif n_coef == 2 and lead == 4 and planar:              # Wendland C2
        row_kernels_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, 2, sigma, b,
                              coefs, rcoefs, 2, 4, True, f, g, d)
    elif n_coef == 2 and lead == 4:
        row_kernels_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b,
                              coefs, rcoefs, 2, 4, False, f, g, d)
    elif n_coef == 4 and lead == 8 and planar:              # Wendland C6
        row_kernels_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, 2, sigma, b,
                              coefs, rcoefs, 4, 8, True, f, g, d)
    else:
        row_kernels_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b,
                              coefs, rcoefs, 4, 8, False, f, g, d)


@nb.njit(cache=True, inline="always")
def row_pairs_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b, coefs,
                        rcoefs, n_coef, lead, planar, pair_j, pair_dWr, r2, f, d):
    """Row i's pairs inside the support at common H for a one-piece table (the arguments of
    ``row_kernels_one_piece``): their count c, with pair_j[o:o + c] = j in row order (o =
    offsets[i], self left out), pair_dWr[o:o + c] = dWr of ∇_i W_ij = dWr x_ij [1/m^(dim+2)]
    and f[:c] = f(r/H) (the unnormalised shape). The pairs are picked first, four candidates
    at a time (``_lanes``), so that the kernels are evaluated inside the support only (a
    quarter of the candidates lie in the skin) and are written where they are read, with the
    same bits as ``row_kernels``'. Buffers of the longest row: r2 [m²] and d (3, longest),
    the separations; pair_j and pair_dWr as long as idx."""
    o = index(offsets[i])
    H2, inv_h, gq_i = _row_scales(H, i, dim, sigma)
    k = row_separations(i, x3, offsets, idx, planar, d)
    for q in range(k):
        d0 = min_image(d[0, q], wrap0, True)
        d1 = min_image(d[1, q], wrap1, True)
        r2[q] = d0 * d0 + d1 * d1
        if not planar:
            d2 = min_image(d[2, q], wrap2, True)
            r2[q] += d2 * d2
    c = index(0)
    whole = k - k % index(LANES)
    # c <= q0: a block's whole store stays inside the row, below what is still to be read
    for q0 in range(0, whole, LANES):
        bits = inside_bits(r2, q0, H2, idx, o + q0, i)
        compress(idx, o + q0, bits, pair_j, o + c)
        compress(r2, q0, bits, r2, c)
        c += popcount(bits)
    for q in range(whole, k):
        j = idx[o + q]
        pair_j[o + c] = j
        r2[c] = r2[q]
        c += index(1) if r2[q] < H2 and j != i else index(0)
    for q in range(c):
        fi, si = piece_and_gradient(max(b - math.sqrt(r2[q]) * inv_h, 0.0), coefs, rcoefs,
                                    n_coef, lead)
        f[q] = fi
        pair_dWr[o + q] = gq_i * si
    return c


@nb.njit(cache=True, inline="always")
def row_pairs(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b, coefs, rcoefs,
              n_coef, lead, pair_j, pair_dWr, r2, f, d):
    """``row_pairs_one_piece`` with literal arguments for the tables of ``ONE_PIECE``, in
    the plane and in space (as ``row_kernels``)."""
    planar = dim == 2
    if n_coef == 3 and lead == 6 and planar:                # Wendland C4 (the default)
        return row_pairs_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, 2, sigma, b,
                                   coefs, rcoefs, 3, 6, True, pair_j, pair_dWr, r2, f, d)
    elif n_coef == 3 and lead == 6:
        return row_pairs_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b,
                                   coefs, rcoefs, 3, 6, False, pair_j, pair_dWr, r2, f, d)
    elif n_coef == 2 and lead == 4 and planar:              # Wendland C2
        return row_pairs_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, 2, sigma, b,
                                   coefs, rcoefs, 2, 4, True, pair_j, pair_dWr, r2, f, d)
    elif n_coef == 2 and lead == 4:
        return row_pairs_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b,
                                   coefs, rcoefs, 2, 4, False, pair_j, pair_dWr, r2, f, d)
    elif n_coef == 4 and lead == 8 and planar:              # Wendland C6
        return row_pairs_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, 2, sigma, b,
                                   coefs, rcoefs, 4, 8, True, pair_j, pair_dWr, r2, f, d)
    return row_pairs_one_piece(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b,
                               coefs, rcoefs, 4, 8, False, pair_j, pair_dWr, r2, f, d)


@nb.njit(cache=True, inline="always")
def row_shapes(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, table, f, d):
    """``row_kernels``' f and d for any table (the pieces' branches keep its kernel loop
    from vectorising), without g."""
    Hi = H[i]
    H2 = Hi * Hi
    inv_h = 1.0 / Hi
    k = row_separations(i, x3, offsets, idx, False, d)
    for q in range(k):
        d0 = min_image(d[0, q], wrap0, True)
        d1 = min_image(d[1, q], wrap1, True)
        d2 = min_image(d[2, q], wrap2, True)
        r2 = d0 * d0 + d1 * d1 + d2 * d2
        f[q] = shape(math.sqrt(r2) * inv_h, table) if r2 < H2 else -1.0


#: (coefficients, leading power) of the one-piece tables with vectorised kernel rows
#: (``row_kernels``): Wendland C4, C2, C6
ONE_PIECE = ((3, 6), (2, 4), (4, 8))


@nb.njit(cache=True)
def is_one_piece(table):
    """Whether ``row_kernels`` has a copy for ``table`` (a one-piece table of ONE_PIECE)."""
    if table.shape[0] != 1:
        return False
    n_coef = int(table[0, NCOEF])
    lead = int(table[0, LEAD])
    for c, l in ONE_PIECE:
        if n_coef == c and lead == l:
            return True
    return False


@nb.njit(cache=True, inline="always")
def piece_args(table):
    """(one_piece, n_coef, lead, b, coefs, rcoefs): whether ``row_kernels`` has a copy for
    ``table`` (``is_one_piece``), and its first piece as ``piece_and_gradient`` takes it
    (rcoefs zeros where it has no copy: a slope over q exists only for those tables)."""
    one_piece = is_one_piece(table)
    rcoefs = slope_over_q_coefs(table, 0) if one_piece else (0.0, 0.0, 0.0)
    return (one_piece, int(table[0, NCOEF]), int(table[0, LEAD]), table[0, BREAK],
            piece_coefs(table, 0), rcoefs)


@nb.njit(cache=True)
def row_kernels_setup(table, lengths3, periodic3):
    """(n_coef, lead, b, coefs, rcoefs, wrap0, wrap1, wrap2): the arguments of
    ``row_kernels`` that hold for every row; a table it has no copy for is refused."""
    one_piece, n_coef, lead, b, coefs, rcoefs = piece_args(table)
    if not one_piece:
        raise ValueError("the vectorised kernel rows need a one-piece table of ONE_PIECE")
    wrap0, wrap1, wrap2 = wraps(lengths3, periodic3)
    return n_coef, lead, b, coefs, rcoefs, wrap0, wrap1, wrap2


@nb.njit(cache=True, inline="always")
def row_buffers(offsets, lo, hi):
    """(f, g, d): ``row_kernels``' buffers for the rows lo <= i < hi."""
    longest = longest_row(offsets, None, lo, hi)
    return np.empty(longest), np.empty(longest), np.empty((3, longest))


@nb.njit(cache=True, parallel=True)
def number_density_one_piece(x3, H, offsets, idx, lengths3, periodic3, dim, sigma, Cd_sigma,
                             table, nd, n_eff):
    """``number_density`` at common H for a table of ONE_PIECE, vectorised (``row_kernels``),
    with the same results: nd_i = Σ_j W(r_ij, H_i) (self included) and n_eff."""
    n = x3.shape[0]
    n_coef, lead, b, coefs, rcoefs, wrap0, wrap1, wrap2 = row_kernels_setup(table, lengths3,
                                                                            periodic3)
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        lo = ch * CHUNK
        hi = min(n, lo + CHUNK)
        f, g, d = row_buffers(offsets, lo, hi)
        for i in range(lo, hi):
            row_kernels(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b, coefs,
                        rcoefs, n_coef, lead, f, g, d)
            acc = 0.0
            for k in range(offsets[i + 1] - offsets[i]):
                if f[k] >= 0.0:
                    acc += f[k]
            N = Cd_sigma * acc
            n_eff[i] = N
            nd[i] = N / Cd_sigma * sigma / H[i] ** dim


@nb.njit(cache=True, parallel=True)
def pressure(rho, rho_ref, p_ref, c_s, p):
    """Cole pressure (Eq. 17) per particle."""
    for i in nb.prange(rho.shape[0]):
        p[i] = cole_pressure(rho[i], rho_ref, p_ref, c_s)
