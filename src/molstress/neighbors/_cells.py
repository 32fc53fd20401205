"""Cell-list neighbour search (compiled; arrays and scalars only).

Positions arrive padded to three columns (absent axes are zero, length 1, not periodic, one
cell), so one code path serves 1, 2 and 3 D. Particles are binned by a stable counting sort;
``gather`` collects, for one evaluation point, the binned indices (ascending) of all particles
with r < H, on a grid of cells as fine as the caller likes (the window spans ceil(H / width)
cells each way).
"""

import math

import numba as nb
import numpy as np
from numba.cpython.unsafe.numbers import trailing_zeros
from numba.extending import overload

from .._lanes import near_bits


@nb.njit(cache=True)
def cell_of(x3, lengths3, ncell3):
    """Flat cell index (N,) of positions (N, 3) already folded into the box."""
    n = x3.shape[0]
    out = np.empty(n, dtype=np.int64)
    for i in range(n):
        flat = 0
        for a in range(3):
            flat = flat * ncell3[a] + _home(x3[i, a], lengths3[a], ncell3[a])
        out[i] = flat
    return out


@nb.njit(cache=True)
def bin_by_cell(cell, ncells):
    """Stable counting sort: (order (N,), start (ncells + 1,)) with particles of cell c at
    order[start[c]:start[c + 1]]."""
    start = np.zeros(ncells + 1, dtype=np.int64)
    for i in range(cell.shape[0]):
        start[cell[i] + 1] += 1
    for c in range(ncells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(cell.shape[0], dtype=np.int64)
    for i in range(cell.shape[0]):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return order, start


@nb.njit(cache=True, inline="always")
def _home(x, L, n):
    """Cell index of coordinate x along an axis of length L cut into n cells (clamped)."""
    k = int(x / L * n)
    return min(max(k, 0), n - 1)


@nb.njit(cache=True, inline="always")
def _runs(c, w, n, periodic, c_hi=-1):
    """The cells within w of cell c (of the cells c..c_hi, when given) along an axis of n
    cells, each once, as up to two ascending runs of cell indices (lo1, hi1, lo2, hi2); the
    second is empty (lo2 > hi2) unless the window wraps round a periodic axis."""
    c_hi = c if c_hi < 0 else c_hi
    if periodic and c_hi - c + 2 * w + 1 >= n:
        return 0, n - 1, 1, 0
    lo = c - w
    hi = c_hi + w
    if not periodic:
        return max(lo, 0), min(hi, n - 1), 1, 0
    if lo < 0:
        return 0, hi, lo + n, n - 1
    if hi >= n:
        return 0, hi - n, lo, n - 1
    return lo, hi, 1, 0


@nb.njit(cache=True)
def reach(H, L, n):
    """How many cells of an axis of length L cut into n a radius H spans: ceil(H / width),
    1 for H up to the width (the grid's cells are >= the radius they were cut for, which
    rounding must not make 2)."""
    return max(1, int(math.ceil(H * n / L * (1.0 - 1e-12))))


@nb.njit(cache=True, inline="always")
def index(j):
    """A particle index j >= 0 read from memory (a neighbour list), as unsigned: numba wraps a
    negative signed index with a test and select at every access, which LLVM cannot drop for
    a value loaded from memory and which keeps a pair loop from vectorising (the density
    pass ran 30 % faster without it). Loop counters need no cast: LLVM knows their range, so
    a row is read through a slice, ``row = idx[o:o + k]``, indexed by the counter, or, where
    a row is short and read often, at ``idx[o + q]`` with o = index(offsets[i]), which spares
    the slice's reference count (two atomic operations per slice and row: the WCSPH density
    pass's five slices cost 3 % of it)."""
    return nb.uint64(j)


@nb.njit(cache=True, inline="always")
def min_image(d, L, periodic):
    """Nearest-image displacement on one axis; inputs lie in [0, L) so |d| < L (no round())."""
    if periodic:
        if d > 0.5 * L:
            return d - L
        if d < -0.5 * L:
            return d + L
    return d


@nb.njit(cache=True, inline="always")
def separation(x3, i, y3, j, lengths3, periodic3):
    """Minimum-image separation x_i - y_j of two padded positions and its square."""
    d0 = min_image(x3[i, 0] - y3[j, 0], lengths3[0], periodic3[0])
    d1 = min_image(x3[i, 1] - y3[j, 1], lengths3[1], periodic3[1])
    d2 = min_image(x3[i, 2] - y3[j, 2], lengths3[2], periodic3[2])
    return d0, d1, d2, d0 * d0 + d1 * d1 + d2 * d2


@nb.njit(cache=True, inline="always")
def _gather_run(p0, p1, p2, H2, xs3, a, b, wrap0, wrap1, wrap2, buf, n, planar):
    """``gather`` over the binned particles a <= j < b (a run of cells); returns the count.
    With literal ``planar`` the third axis is left out."""
    for j in range(a, b):
        d0 = min_image(p0 - xs3[index(j), 0], wrap0, True)
        d1 = min_image(p1 - xs3[index(j), 1], wrap1, True)
        r2 = d0 * d0 + d1 * d1
        if not planar:
            d2 = min_image(p2 - xs3[index(j), 2], wrap2, True)
            r2 += d2 * d2
        # written always, kept when inside: no branch to mispredict on about half the
        # candidates (buf holds every candidate, so it cannot overflow)
        buf[index(n)] = j
        n += r2 < H2
    return n


@nb.njit(cache=True, inline="always")
def gather(p0, p1, p2, H, xs3, start, lengths3, periodic3, ncell3, buf, planar=False):
    """Fill buf with the binned indices j of the particles with |p - x_j| < H, in ascending
    order; return their count. The cells within reach of p are visited in ascending order,
    those along the last axis of more than one cell (where the flat index runs on) as one
    stretch of binned particles per run of cells, so that a fine grid costs few loops.
    ``planar``: the third coordinates are all 0 (2D, padded), so the third axis is left out
    (the same neighbours: its terms are 0; a 2D list build 3.6 -> 2.8 ms at TGV 100²)."""
    n0 = ncell3[0]; n1 = ncell3[1]; n2 = ncell3[2]
    r0 = _runs(_home(p0, lengths3[0], n0), reach(H, lengths3[0], n0), n0, periodic3[0])
    r1 = _runs(_home(p1, lengths3[1], n1), reach(H, lengths3[1], n1), n1, periodic3[1])
    r2 = _runs(_home(p2, lengths3[2], n2), reach(H, lengths3[2], n2), n2, periodic3[2])
    wrap0 = lengths3[0] if periodic3[0] else math.inf
    wrap1 = lengths3[1] if periodic3[1] else math.inf
    wrap2 = lengths3[2] if periodic3[2] else math.inf
    H2 = H * H
    n = 0
    if n2 == 1 and n1 == 1:                     # the cells run on along axis 0
        for s in range(2):
            lo = r0[2 * s]; hi = r0[2 * s + 1]
            if lo <= hi:
                n = _gather_run(p0, p1, p2, H2, xs3, start[lo], start[hi + 1], wrap0, wrap1,
                                wrap2, buf, n, False)
        return n
    for s0 in range(2):
        for k0 in range(r0[2 * s0], r0[2 * s0 + 1] + 1):
            if n2 == 1:                         # along axis 1
                for s in range(2):
                    lo = r1[2 * s]; hi = r1[2 * s + 1]
                    if lo <= hi:
                        a = start[k0 * n1 + lo]
                        b = start[k0 * n1 + hi + 1]
                        if planar:
                            n = _gather_run(p0, p1, p2, H2, xs3, a, b, wrap0, wrap1, wrap2,
                                            buf, n, True)
                        else:
                            n = _gather_run(p0, p1, p2, H2, xs3, a, b, wrap0, wrap1, wrap2,
                                            buf, n, False)
                continue
            for s1 in range(2):                 # along axis 2
                for k1 in range(r1[2 * s1], r1[2 * s1 + 1] + 1):
                    base = (k0 * n1 + k1) * n2
                    for s in range(2):
                        lo = r2[2 * s]; hi = r2[2 * s + 1]
                        if lo <= hi:
                            n = _gather_run(p0, p1, p2, H2, xs3, start[base + lo],
                                            start[base + hi + 1], wrap0, wrap1, wrap2, buf,
                                            n, False)
    return n


@nb.njit(cache=True, inline="always")
def _gather_run4(p0, p1, H2, xs3, a, b, wrap0, wrap1, order, buf, n):
    """``_gather_run`` in the plane for four points at once (p0, p1, H2 (4,): their
    coordinates and H²; n (4,) their counts so far), the candidates a <= j < b written as
    order[j] (original numbering) into buf[l] (4, ...): each candidate is loaded once and
    tested against the four points in one vector (``_lanes.near_bits``)."""
    n0 = index(n[0]); n1 = index(n[1]); n2 = index(n[2]); n3 = index(n[3])
    one = index(1)
    for j in range(a, b):
        bits = near_bits(p0, p1, xs3[index(j), 0], xs3[index(j), 1], wrap0, wrap1, H2)
        o = order[index(j)]
        buf[0, n0] = o; buf[1, n1] = o; buf[2, n2] = o; buf[3, n3] = o
        n0 += bits & one
        n1 += bits >> index(1) & one
        n2 += bits >> index(2) & one
        n3 += bits >> index(3)
    n[0] = n0; n[1] = n1; n[2] = n2; n[3] = n3


@nb.njit(cache=True, inline="always")
def gather4(points3, i, H, xs3, start, lengths3, periodic3, ncell3, order, p0, p1, H2, buf,
            n):
    """``gather`` for the four points i..i + 3 in the plane (ncell3[2] == 1) over one window
    of cells, the union of theirs, when their cells lie within a reach of each other on both
    axes (points next to each other in cell order: 4 consecutive cells of a line make a
    window of 9 x 12 candidates against 4 x 9 x 9): n (4,) their counts, buf[l, :n[l]] point
    i + l's neighbours in the original numbering (order[j] of the binned j, in the order
    ``gather`` gives them: the same set, the window's cells visited in ascending order).
    Returns False, with nothing gathered, for points further apart. p0, p1, H2 (4,),
    scratch; buf (4, capacity + 1)."""
    c0 = ncell3[0]; c1 = ncell3[1]
    lo0 = c0; hi0 = -1; lo1 = c1; hi1 = -1
    H_max = 0.0
    for l in range(4):
        p0[l] = points3[i + l, 0]
        p1[l] = points3[i + l, 1]
        k0 = _home(p0[l], lengths3[0], c0)
        k1 = _home(p1[l], lengths3[1], c1)
        lo0 = min(lo0, k0); hi0 = max(hi0, k0)
        lo1 = min(lo1, k1); hi1 = max(hi1, k1)
        H2[l] = H[i + l] * H[i + l]
        H_max = max(H_max, H[i + l])
    w0 = reach(H_max, lengths3[0], c0)
    w1 = reach(H_max, lengths3[1], c1)
    if hi0 - lo0 > w0 or hi1 - lo1 > w1:
        return False
    r0 = _runs(lo0, w0, c0, periodic3[0], hi0)
    r1 = _runs(lo1, w1, c1, periodic3[1], hi1)
    wrap0 = lengths3[0] if periodic3[0] else math.inf
    wrap1 = lengths3[1] if periodic3[1] else math.inf
    n[:] = 0
    for s0 in range(2):
        for k0 in range(r0[2 * s0], r0[2 * s0 + 1] + 1):
            for s in range(2):
                lo = r1[2 * s]; hi = r1[2 * s + 1]
                if lo <= hi:
                    _gather_run4(p0, p1, H2, xs3, start[k0 * c1 + lo], start[k0 * c1 + hi + 1],
                                 wrap0, wrap1, order, buf, n)
    return True


CHUNK = 256  # points per parallel task; each task owns one scratch buffer


@nb.njit(cache=True, parallel=True)
def count_neighbors(points3, H, xs3, start, lengths3, periodic3, ncell3, capacity, planar):
    """Number of particles within H[i] of each point (n,) (``planar``: as ``gather``'s)."""
    n = points3.shape[0]
    counts = np.empty(n, dtype=np.int64)
    nchunks = (n + CHUNK - 1) // CHUNK
    for ch in nb.prange(nchunks):
        buf = np.empty(capacity, dtype=np.int64)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            counts[i] = gather(points3[i, 0], points3[i, 1], points3[i, 2], H[i], xs3, start,
                               lengths3, periodic3, ncell3, buf, planar)
    return counts


@nb.njit(cache=True, parallel=True)
def fill_neighbors(points3, H, xs3, start, lengths3, periodic3, ncell3, capacity, planar, offsets,
                   order, out):
    """CSR column indices (original particle numbering) into out, rows given by offsets."""
    n = points3.shape[0]
    nchunks = (n + CHUNK - 1) // CHUNK
    for ch in nb.prange(nchunks):
        buf = np.empty(capacity, dtype=np.int64)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            k = gather(points3[i, 0], points3[i, 1], points3[i, 2], H[i], xs3, start,
                       lengths3, periodic3, ncell3, buf, planar)
            base = offsets[i]
            for q in range(k):
                out[base + q] = order[buf[q]]


@nb.njit(cache=True, parallel=True)
def gather_staged(points3, H, xs3, start, lengths3, periodic3, ncell3, capacity, planar, order,
                  stage, counts):
    """One gather per point (in the plane four at a time where four points in a row lie close,
    ``gather4``: a TGV 100² build, 1 thread, 2.65 -> 1.36 ms): counts (n,) and the neighbours
    (original numbering) of chunk c's points, one after another in point order, from
    stage[c * CHUNK * capacity] on (a stretch no chunk can overflow); ``copy_staged`` or
    ``sort_staged`` then moves each chunk's run into the CSR array."""
    n = points3.shape[0]
    nchunks = (n + CHUNK - 1) // CHUNK
    four = planar and ncell3[2] == 1 and ncell3[1] > 1
    for ch in nb.prange(nchunks):
        buf = np.empty(capacity, dtype=np.int64)
        buf4 = np.empty((4, capacity + 1), dtype=np.int64)
        p0 = np.empty(4)
        p1 = np.empty(4)
        H2 = np.empty(4)
        n4 = np.empty(4, dtype=np.int64)
        w = ch * CHUNK * capacity
        hi = min(n, (ch + 1) * CHUNK)
        i = ch * CHUNK
        while i < hi:
            if four and i + 4 <= hi and gather4(points3, i, H, xs3, start, lengths3,
                                                periodic3, ncell3, order, p0, p1, H2, buf4,
                                                n4):
                for l in range(4):
                    k = n4[l]
                    counts[i + l] = k
                    stage[w:w + k] = buf4[l, :k]
                    w += k
                i += 4
                continue
            k = gather(points3[i, 0], points3[i, 1], points3[i, 2], H[i], xs3, start,
                       lengths3, periodic3, ncell3, buf, planar)
            counts[i] = k
            run = stage[w:w + k]
            for q in range(k):
                run[q] = order[index(buf[q])]
            w += k
            i += 1


@nb.njit(cache=True, parallel=True)
def copy_staged(stage, capacity, offsets, out):
    """CSR column indices from the chunk runs of ``gather_staged`` (rows given by offsets)."""
    n = offsets.shape[0] - 1
    nchunks = (n + CHUNK - 1) // CHUNK
    for ch in nb.prange(nchunks):
        lo = offsets[ch * CHUNK]
        size = offsets[min(n, (ch + 1) * CHUNK)] - lo
        src = ch * CHUNK * capacity
        out[lo: lo + size] = stage[src: src + size]


@nb.njit(cache=True, inline="always")
def longest_row(offsets, count, lo, hi):
    """The longest row among lo <= i < hi: count[i], or offsets[i + 1] - offsets[i] when count
    is None."""
    longest = 0
    for i in range(lo, hi):
        longest = max(longest, offsets[i + 1] - offsets[i] if count is None else count[i])
    return longest


def _trailing_zeros(b):
    """The number of trailing zero bits of b > 0 (uint64); pure Python where numba is off,
    one instruction in compiled code (the overload below)."""
    b = int(b)
    return (b & -b).bit_length() - 1


@overload(_trailing_zeros)
def _trailing_zeros_compiled(b):
    return lambda b: trailing_zeros(b)


@nb.njit(cache=True, inline="always")
def _sort_row_bits(src, s, k, lo, nw, bits, dst, o):
    """Row src[s:s + k] sorted into dst[o:o + k] (the same stretch or another) through a
    bitmap: entry v sets bit v - lo of bits[:nw] (all 0 on entry, and again on return), read
    back in order, word by word (distinct entries)."""
    for q in range(k):
        v = nb.uint64(src[s + q] - lo)
        bits[v >> nb.uint64(6)] |= nb.uint64(1) << (v & nb.uint64(63))
    w = index(0)
    for word in range(nw):
        b = bits[word]
        bits[word] = 0
        while b:
            dst[o + w] = lo + 64 * word + _trailing_zeros(b)
            w += index(1)
            b &= b - nb.uint64(1)


@nb.njit(cache=True, inline="always")
def _sort_row_merge(idx, o, k, keep, stray, top_value):
    """Row idx[o:o + k] split, without a branch, into the entries that keep up with the
    running maximum (ascending) and the strays; the strays, sorted by insertion, are merged
    back without a branch (keep, stray: buffers of k + 1 entries; top_value a sentinel past
    every index). Indices are distinct, so the result is the sorted row whatever the split."""
    nk = index(0)
    ns = index(0)
    top = idx[o]
    for q in range(k):
        v = idx[o + q]
        up = v >= top
        keep[nk] = v
        stray[ns] = v
        nk += index(1) if up else index(0)
        ns += index(0) if up else index(1)
        top = max(top, v)
    if ns == 0:
        return                                                  # already sorted
    for a in range(1, int(ns)):
        v = stray[a]
        b = a
        while b > 0 and stray[b - 1] > v:
            stray[b] = stray[b - 1]
            b -= 1
        stray[b] = v
    keep[nk] = top_value
    stray[ns] = top_value
    a = index(0)
    b = index(0)
    for q in range(k):
        u = keep[a]
        w = stray[b]
        first = u < w
        idx[o + q] = u if first else w
        a += index(1) if first else index(0)
        b += index(0) if first else index(1)


@nb.njit(cache=True, inline="always")
def _sort_row(src, s, k, dst, o, keep, stray, bits, top_value):
    """Row src[s:s + k] (distinct entries) sorted ascending into dst[o:o + k], which may be
    the same stretch: through a bitmap of the row's span when it spans at most 128 times its
    length (``_sort_row_bits``), else split and merged in place (``_sort_row_merge``); keep,
    stray: buffers of k + 1 entries, bits of 2 k + 1 words, all zero."""
    if k < 2:
        if k == 1:
            dst[o] = src[s]
        return
    lo = src[s]
    hi = src[s]
    for q in range(k):
        lo = min(lo, src[s + q])
        hi = max(hi, src[s + q])
    nw = index((hi - lo) >> 6) + index(1)
    if nw <= index(2) * k:
        _sort_row_bits(src, s, k, lo, nw, bits, dst, o)
        return
    for q in range(k):
        dst[o + q] = src[s + q]
    _sort_row_merge(dst, o, k, keep, stray, top_value)


@nb.njit(cache=True, parallel=True)
def sort_rows(offsets, idx):
    """Sort each CSR row ascending (distinct entries), so the summation order of a
    particle's neighbours does not depend on when (or from which cell layout) the list was
    built. A row whose entries span at most 128 times its length (in the plane, every row
    but those across the periodic seam of the numbering's first axis) is sorted through a
    bitmap of that span (``_sort_row_bits``): no comparisons, and no moves, which in a row
    out of order by a few places cost an insertion sort its mispredicted ends. The others
    are split and merged (``_sort_row_merge``). A TGV 100² build 50 or 200 steps after the
    particles were last put in cell order (47 or 74 inversions a row of 42; rows come out of
    the gather sorted only right after): 1.8 or 2.2 -> 1.4 ms (sorted rows 0.35 -> 1.15 ms:
    a test for order cost more than it saved)."""
    n = offsets.shape[0] - 1
    top_value = np.iinfo(idx.dtype).max           # a sentinel past every index
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        lo_i = ch * CHUNK
        hi_i = min(n, lo_i + CHUNK)
        keep, stray, bits = _sort_buffers(offsets, lo_i, hi_i, idx.dtype)
        for i in range(lo_i, hi_i):
            o = index(offsets[i])
            k = index(offsets[i + 1]) - o
            _sort_row(idx, o, k, idx, o, keep, stray, bits, top_value)


@nb.njit(cache=True, inline="always")
def _sort_buffers(offsets, lo, hi, dtype):
    """(keep, stray, bits): ``_sort_row``'s buffers for the rows lo <= i < hi."""
    longest = longest_row(offsets, None, lo, hi)
    return (np.empty(longest + 1, dtype=dtype), np.empty(longest + 1, dtype=dtype),
            np.zeros(2 * longest + 1, dtype=np.uint64))


@nb.njit(cache=True, parallel=True)
def sort_staged(stage, capacity, offsets, out):
    """``copy_staged`` and ``sort_rows`` in one pass: each row of ``gather_staged``'s chunk
    runs sorted straight into its CSR place (a pass over the lists fewer: a build in the run,
    TGV 100², 1 thread: copy 0.60 + sort 1.48 -> 1.69 ms)."""
    n = offsets.shape[0] - 1
    top_value = np.iinfo(out.dtype).max
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        lo_i = ch * CHUNK
        hi_i = min(n, lo_i + CHUNK)
        keep, stray, bits = _sort_buffers(offsets, lo_i, hi_i, out.dtype)
        shift = ch * CHUNK * capacity - offsets[lo_i]       # stage slot - CSR slot
        for i in range(lo_i, hi_i):
            o = index(offsets[i])
            k = index(offsets[i + 1]) - o
            _sort_row(stage, index(offsets[i] + shift), k, out, o, keep, stray, bits, top_value)


@nb.njit(cache=True, parallel=True)
def renumber_rows(offsets, idx, order, inv, new_offsets, new_idx):
    """The CSR lists of particles renumbered so that new particle r is old particle order[r]
    (inv[order[r]] = r): new row r holds inv of old row order[r], sorted ascending. new_offsets
    (N + 1,), new_idx as long as idx."""
    n = order.shape[0]
    new_offsets[0] = 0
    for r in range(n):
        o = order[r]
        new_offsets[r + 1] = new_offsets[r] + offsets[o + 1] - offsets[o]
    for r in nb.prange(n):
        o = order[r]
        k = new_offsets[r]
        for q in range(offsets[o], offsets[o + 1]):
            new_idx[k] = inv[idx[q]]
            k += 1
    sort_rows(new_offsets, new_idx)


@nb.njit(cache=True, inline="always")
def _fold(x, L, periodic):
    """x folded into [0, L) on a periodic axis (one add or subtract; a tiny negative x + L
    rounds to L, which is 0)."""
    if not periodic:
        return x
    y = x - L if x >= L else (x + L if x < 0.0 else x)
    return 0.0 if y >= L else y


@nb.njit(cache=True, parallel=True)
def fold(x3, lengths3, periodic3):
    """Fold padded positions (N, 3) back into [0, L) in place on periodic axes, for particles
    that left the box by less than one length in a step: one add or subtract, no mod or round
    (x - L is exact for L <= x < 2L, so this equals the mod). The axes' lengths and flags are
    read once, ahead of the loop (18 -> 14 µs at TGV 100²)."""
    L0 = lengths3[0]; L1 = lengths3[1]; L2 = lengths3[2]
    p0 = periodic3[0]; p1 = periodic3[1]; p2 = periodic3[2]
    for i in nb.prange(x3.shape[0]):
        x3[i, 0] = _fold(x3[i, 0], L0, p0)
        x3[i, 1] = _fold(x3[i, 1], L1, p1)
        x3[i, 2] = _fold(x3[i, 2], L2, p2)


@nb.njit(cache=True, parallel=True)
def max_separations2(x3, y, z, lengths3, periodic3):
    """(max_i |x_i - y_i|², max_i |x_i - z_i|²) under the minimum image [m²]: x3 (N, 3)
    padded positions, y and z (N, D) earlier ones on the first D axes (x3's others are 0),
    float64 or float32 (the run's lists test their reuse against two earlier positions every
    step, both in one sweep, and keep them as float32 in the plane: a third of the bytes)."""
    out_y = 0.0
    out_z = 0.0
    wrap0, wrap1, wrap2 = lengths3[0], lengths3[1], lengths3[2]
    p0, p1, p2 = periodic3[0], periodic3[1], periodic3[2]
    D = y.shape[1]
    for i in nb.prange(x3.shape[0]):
        a0 = min_image(x3[i, 0] - y[i, 0], wrap0, p0)
        b0 = min_image(x3[i, 0] - z[i, 0], wrap0, p0)
        r2y = a0 * a0
        r2z = b0 * b0
        if D > 1:
            a1 = min_image(x3[i, 1] - y[i, 1], wrap1, p1)
            b1 = min_image(x3[i, 1] - z[i, 1], wrap1, p1)
            r2y += a1 * a1
            r2z += b1 * b1
        if D > 2:
            a2 = min_image(x3[i, 2] - y[i, 2], wrap2, p2)
            b2 = min_image(x3[i, 2] - z[i, 2], wrap2, p2)
            r2y += a2 * a2
            r2z += b2 * b2
        out_y = max(out_y, r2y)
        out_z = max(out_z, r2z)
    return out_y, out_z


@nb.njit(cache=True)
def mirror_slots(offsets, idx, mirror):
    """mirror[q] = the slot of pair (j, i) in row j for every slot q holding pair (i, j), of
    symmetric CSR lists with sorted rows; -1 where the partner is missing. The transpose of
    sorted CSR rows in one sweep: visiting the rows in ascending i, the entries equal to i in
    each row j come in ascending order too, so a cursor per row finds them (no search).
    Returns 0 (always so for lists of one radius over the particles themselves), or, where a
    partner is missing, the number of slots left unpaired when the sweep stopped there."""
    n = offsets.shape[0] - 1
    cursor = offsets[:-1].copy()
    mirror[:] = -1
    for i in range(n):
        for q in range(offsets[i], offsets[i + 1]):
            j = idx[q]
            c = cursor[j]
            if c >= offsets[j + 1] or idx[c] != i:
                missing = 0
                for k in range(mirror.shape[0]):
                    if mirror[k] < 0:
                        missing += 1
                return missing
            mirror[q] = c
            cursor[j] = c + 1
    return 0


@nb.njit(cache=True)
def displacement_boxes(x3, x_ref3, cell, lengths3, periodic3, lo, hi):
    """Bounding box [lo[c], hi[c]] (ncells, 3) [m] of the displacements u_i = x_i - x_ref_i
    (minimum image) of the particles that were in cell c at x_ref (cell (N,)); an empty cell
    gets lo > hi. Returns the diagonal of the box of all displacements [m]."""
    lo[:, :] = np.inf
    hi[:, :] = -np.inf
    g_lo = np.full(3, np.inf)
    g_hi = np.full(3, -np.inf)
    for i in range(x3.shape[0]):
        d0, d1, d2, r2 = separation(x3, i, x_ref3, i, lengths3, periodic3)
        c = cell[i]
        lo[c, 0] = min(lo[c, 0], d0); hi[c, 0] = max(hi[c, 0], d0)
        lo[c, 1] = min(lo[c, 1], d1); hi[c, 1] = max(hi[c, 1], d1)
        lo[c, 2] = min(lo[c, 2], d2); hi[c, 2] = max(hi[c, 2], d2)
        g_lo[0] = min(g_lo[0], d0); g_hi[0] = max(g_hi[0], d0)
        g_lo[1] = min(g_lo[1], d1); g_hi[1] = max(g_hi[1], d1)
        g_lo[2] = min(g_lo[2], d2); g_hi[2] = max(g_hi[2], d2)
    e = 0.0
    for a in range(3):
        e += (g_hi[a] - g_lo[a]) ** 2
    return np.sqrt(e)


@nb.njit(cache=True, parallel=True)
def merge_along(lo, hi, ncell3, axis, count, spacing, lo_out, hi_out):
    """lo_out, hi_out: the componentwise min of lo and max of hi over each cell and the cells
    spacing, 2 spacing, ..., (count - 1) spacing after it along ``axis`` (wrapping round;
    (count - 1) spacing < 2 ncell3[axis]). One task per line of cells along the axis, so that
    a cell's place on it needs no division (two integer divisions per cell took most of the
    pass)."""
    n1, n2 = ncell3[1], ncell3[2]
    n_ax = ncell3[axis]
    step = n1 * n2 if axis == 0 else (n2 if axis == 1 else 1)
    for line in nb.prange(ncell3[0] * n1 * n2 // n_ax):
        first = line // step * (n_ax * step) + line % step      # the line's cell at k = 0
        for k in range(n_ax):
            c = first + k * step
            l0 = lo[c, 0]; l1 = lo[c, 1]; l2 = lo[c, 2]
            h0 = hi[c, 0]; h1 = hi[c, 1]; h2 = hi[c, 2]
            for m in range(1, count):
                kb = k + m * spacing
                b = first + (kb if kb < n_ax else kb - n_ax) * step
                l0 = min(l0, lo[b, 0]); l1 = min(l1, lo[b, 1]); l2 = min(l2, lo[b, 2])
                h0 = max(h0, hi[b, 0]); h1 = max(h1, hi[b, 1]); h2 = max(h2, hi[b, 2])
            lo_out[c, 0] = l0; lo_out[c, 1] = l1; lo_out[c, 2] = l2
            hi_out[c, 0] = h0; hi_out[c, 1] = h1; hi_out[c, 2] = h2


@nb.njit(cache=True)
def largest_diagonal(lo, hi):
    """max_c |hi[c] - lo[c]| over the boxes that hold a particle [m]."""
    out = 0.0
    for c in range(lo.shape[0]):
        e0 = hi[c, 0] - lo[c, 0]
        if e0 < 0.0:            # empty
            continue
        e1 = hi[c, 1] - lo[c, 1]
        e2 = hi[c, 2] - lo[c, 2]
        out = max(out, e0 * e0 + e1 * e1 + e2 * e2)
    return np.sqrt(out)
