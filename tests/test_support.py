"""Kernel number densities shared by the schemes, against brute force."""

import numba as nb
import numpy as np
import pytest

from molstress import kernels
from molstress.cases.synthetic import lattice
from molstress.core.box import Box, pad3
from molstress import _lanes
from molstress.neighbors import _cells
from molstress.schemes import _support
from molstress.simulation import _Lists


@pytest.mark.nojit
@pytest.mark.parametrize("kernel, dim", [("wendland_c4", 2), ("wendland_c2", 3),
                                         ("wendland_c6", 2)])
def test_one_piece_number_density_is_the_sum_over_the_support(kernel, dim):
    """The vectorised number density of the Wendland kernels at common H is Σ_j W(r_ij, H)
    (self included) over lists with a skin, across a periodic and a closed axis, and equals
    the general pass bit for bit; n_eff = C_d H^d Σ_j W."""
    box = Box([1.0, 0.9, 0.8][:dim], periodic=[True, True, False][:dim])
    x = lattice([7, 6, 6][:dim] if dim == 3 else [12, 11], box, jitter=0.3, seed=5)
    n = len(x)
    H = np.full(n, kernels.support_radius(32, 0.14 if dim == 3 else 0.085, dim))
    sigma, table = kernels.get(kernel).tables(dim)
    Cd_sigma = kernels.NGB_FACTOR[dim] * sigma
    lists = _Lists(0.3, box)
    x3 = pad3(x)
    nl, _ = lists.get(x3, float(H[0]))
    nd, n_eff = np.empty(n), np.empty(n)
    _support.number_density_one_piece(x3, H, nl.offsets, nl.indices, lists.lengths3,
                                      lists.periodic3, dim, sigma, Cd_sigma, table, nd, n_eff)
    d = box.minimum_image(x[:, None, :] - x[None, :, :])
    r = np.sqrt(np.einsum("ijk,ijk->ij", d, d))
    np.testing.assert_allclose(nd, kernels.get(kernel).w(r, H[0], dim).sum(axis=1), rtol=1e-13)
    np.testing.assert_allclose(n_eff, kernels.NGB_FACTOR[dim] * H[0] ** dim * nd, rtol=1e-13)
    nd2, n_eff2 = np.empty(n), np.empty(n)
    max_row = int(np.max(np.diff(nl.offsets)))
    _support.number_density(x3, H.copy(), 1.0, False, nl.offsets, nl.indices, lists.lengths3,
                            lists.periodic3, dim, sigma, Cd_sigma, table, 32.0, 1e-9, max_row,
                            nd2, n_eff2)
    assert np.array_equal(nd, nd2) and np.array_equal(n_eff, n_eff2)


@nb.njit
def _keep_inside(r2, H2, idx, i, out_j, out_r2):
    """Compact the entries of a row with r2 < H2 and idx != i, four lanes at a time and the
    rest one by one, as ``_support.row_pairs_one_piece`` does; returns their count."""
    k = idx.shape[0]
    c = nb.uint64(0)                # unsigned, as the passes' counts (``_cells.index``)
    whole = k - k % _lanes.LANES
    for q0 in range(0, whole, _lanes.LANES):
        bits = _lanes.inside_bits(r2, q0, H2, idx, q0, i)
        _lanes.compress(idx, q0, bits, out_j, c)
        _lanes.compress(r2, q0, bits, out_r2, c)
        c += _lanes.popcount(bits)
    for q in range(whole, k):
        out_j[c] = idx[q]
        out_r2[c] = r2[q]
        c += nb.uint64(1) if r2[q] < H2 and idx[q] != i else nb.uint64(0)
    return c


@pytest.mark.nojit
@pytest.mark.parametrize("k", [0, 3, 4, 9, 42, 64])
def test_lanes_keep_the_pairs_inside_the_support_in_order(rng, k):
    """The four-lane masks and compression keep exactly the entries with r² < H² (not at
    H², not NaN) and j != i, in row order, against numpy's boolean mask: every block's bits,
    lane order and count matter."""
    H2 = 1.0
    r2 = rng.uniform(0.0, 2.0, k)
    r2[rng.random(k) < 0.15] = H2                           # on the support's edge: outside
    r2[rng.random(k) < 0.05] = np.nan
    idx = rng.permutation(200)[:k].astype(np.int64)
    i = int(idx[k // 2]) if k else 0
    keep = (r2 < H2) & (idx != i)
    out_j = np.full(k + _lanes.LANES, -1, np.int64)
    out_r2 = np.full(k + _lanes.LANES, -1.0)
    c = _keep_inside(r2, H2, idx, i, out_j, out_r2)
    assert c == keep.sum()
    np.testing.assert_array_equal(out_j[:c], idx[keep])
    np.testing.assert_array_equal(out_r2[:c], r2[keep])
    assert _lanes.popcount(0b1011) == 3


@nb.njit
def _near_bits_all(p0, p1, xs, wrap0, wrap1, H2, out):
    for q in range(xs.shape[0]):
        out[q] = _lanes.near_bits(p0, p1, xs[q, 0], xs[q, 1], wrap0, wrap1, H2)


@pytest.mark.nojit
@pytest.mark.parametrize("wrap1", [0.8, np.inf])
def test_lanes_test_four_points_against_a_candidate(rng, wrap1):
    """``near_bits`` sets lane l exactly where the minimum-image r² of point l and the
    candidate is below H2[l] (not at it, not NaN), as ``_cells.separation`` takes it, on a
    periodic axis and one that is periodic or closed (wrap inf): separations of exactly half
    a box and beyond it, a candidate at about the edge of lane 0's support (0.3 away)."""
    L = np.array([1.0, 0.8 if np.isfinite(wrap1) else 1.0, 1.0])
    periodic = np.array([True, bool(np.isfinite(wrap1)), False])
    xs = rng.uniform(0, 1, (400, 2)) * L[:2]
    p0, p1 = rng.uniform(0, 1, 4) * L[0], rng.uniform(0, 1, 4) * L[1]
    xs[:4, 0], xs[:4, 1] = (p0 + 0.5) % 1.0, p1                 # half a box along axis 0
    xs[4:8] = np.c_[p0, p1] + [0.3, 0.0]
    xs[4:8, 0] %= 1.0
    xs[8, 0] = np.nan
    H2 = np.array([0.09, 0.01, 0.25, 0.04])
    out = np.empty(len(xs), dtype=np.uint64)
    _near_bits_all(p0, p1, xs, 1.0, wrap1, H2, out)
    x3, p3 = pad3(xs), pad3(np.c_[p0, p1])
    for q in range(len(xs)):
        want = 0
        for lane in range(4):
            r2 = _cells.separation(p3, lane, x3, q, L, periodic)[3]
            if r2 < H2[lane]:
                want |= 1 << lane
        assert int(out[q]) == want, q
    assert out[:8].any() and not out[8]


def _both_rows(x3, H, offsets, idx, lengths3, periodic3, dim, sigma, table, f, g, count,
               pair_j, pair_dWr, kept_f):
    """Every row through ``row_kernels`` (f, g of all candidates) and ``row_pairs`` (the
    pairs inside, into pair_j, pair_dWr and kept_f at the row's offset). A Python loop over
    compiled calls: a jitted one inlines both row functions, which took numba 43 s to compile
    on 2 cores, and these calls compile (and cache) each once on its own."""
    n_coef, lead, b, coefs, rcoefs, wrap0, wrap1, wrap2 = _support.row_kernels_setup(
        table, lengths3, periodic3)
    fb, gb, d = _support.row_buffers(offsets, 0, x3.shape[0])
    for i in range(x3.shape[0]):
        o, e = offsets[i], offsets[i + 1]
        _support.row_kernels(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b,
                             coefs, rcoefs, n_coef, lead, fb, gb, d)
        f[o:e], g[o:e] = fb[:e - o], gb[:e - o]
        c = _support.row_pairs(i, x3, H, offsets, idx, wrap0, wrap1, wrap2, dim, sigma, b,
                               coefs, rcoefs, n_coef, lead, pair_j, pair_dWr, gb, fb, d)
        count[i] = c = int(c)         # an unsigned count, as the passes' (``_cells.index``)
        kept_f[o:o + c] = fb[:c]


@pytest.mark.nojit
@pytest.mark.parametrize("kernel, dim", [("wendland_c4", 2), ("wendland_c4", 3),
                                         ("wendland_c2", 2), ("wendland_c6", 3)])
def test_row_pairs_are_the_candidates_inside_with_their_kernels_bit_for_bit(kernel, dim):
    """``row_pairs`` picks, in row order, exactly the candidates that ``row_kernels`` finds
    inside the support (f >= 0) but the row's own particle, with the same f and dWr to the
    bit, out of lists with a skin across a periodic and a closed axis."""
    box = Box([1.0, 0.9, 0.8][:dim], periodic=[True, True, False][:dim])
    x = lattice([7, 6, 6][:dim] if dim == 3 else [12, 11], box, jitter=0.3, seed=9)
    n = len(x)
    H = np.full(n, kernels.support_radius(32, 0.14 if dim == 3 else 0.085, dim))
    sigma, table = kernels.get(kernel).tables(dim)
    lists = _Lists(0.3, box)
    x3 = pad3(x)
    nl, _ = lists.get(x3, float(H[0]))
    size = nl.indices.size
    f, g, pair_dWr, kept_f = (np.full(size, np.nan) for _ in range(4))
    count, pair_j = np.empty(n, np.int64), np.full(size, -1, np.int64)
    _both_rows(x3, H, nl.offsets, nl.indices, lists.lengths3, lists.periodic3, dim, sigma,
               table, f, g, count, pair_j, pair_dWr, kept_f)
    assert count.sum() > 20 * n                              # the rows do hold pairs
    for i in range(n):
        o, e = nl.offsets[i], nl.offsets[i + 1]
        inside = (f[o:e] >= 0.0) & (nl.indices[o:e] != i)
        c = count[i]
        assert c == inside.sum() < e - o                    # and candidates beyond H
        np.testing.assert_array_equal(pair_j[o:o + c], nl.indices[o:e][inside])
        np.testing.assert_array_equal(kept_f[o:o + c], f[o:e][inside])
        np.testing.assert_array_equal(pair_dWr[o:o + c], g[o:e][inside])
