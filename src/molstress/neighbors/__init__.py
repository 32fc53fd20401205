"""Cell-list neighbour search in 1, 2 and 3 D, periodic or not per axis (gather form).

For each evaluation point p_i with support H_i, the neighbours are all particles j with
|p_i - x_j| < H_i under the minimum-image convention.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import validate
from ..core.box import Box, pad3, padded_box
from . import _cells


#: Largest staging array (entries: points x the candidate bound of one point) for which the
#: lists are built with one gather; beyond it (crowded cells) they are counted first.
STAGE_LIMIT = 2**27


def grid_shape(box: Box, cell_size: float, limit: int) -> np.ndarray:
    """Cells per axis (3,) int64, padded with 1: cells of side >= cell_size [m], halved on every
    axis until there are at most ``limit`` of them."""
    ncell3 = np.ones(3, dtype=np.int64)
    # clipped to the limit before the cast: a tiny cell (an H of 1e-150 m) gives a count past
    # int64, whose cast is undefined (negative here: a ValueError, a hang or a crash later),
    # and three such axes' product must not wrap either
    with np.errstate(over="ignore"):                 # to inf, then clipped
        ncell3[:box.dim] = np.clip(np.floor(box.lengths / cell_size), 1, limit).astype(np.int64)
    while math.prod(ncell3.tolist()) > limit:
        ncell3[:box.dim] = np.maximum(1, ncell3[:box.dim] // 2)
    return ncell3


@dataclass(frozen=True)
class CellList:
    """Particles binned into cells of side >= ``cell_size``.

    ``order`` (N,) lists particle indices cell by cell; ``x3`` (N, 3) are the folded positions in
    that order; ``start`` (ncells + 1,) delimits the cells; ``lengths3``, ``periodic3``,
    ``ncell3`` describe the grid padded to three axes; ``fullest`` is the most particles in one
    cell.
    """

    order: np.ndarray
    x3: np.ndarray
    start: np.ndarray
    lengths3: np.ndarray
    periodic3: np.ndarray
    ncell3: np.ndarray
    fullest: int

    def capacity(self, H: float) -> int:
        """A bound on the candidates ``_cells.gather`` visits for one point of radius <= H
        [m]: the cells within its reach on every axis times the fullest cell (3^dim of them
        for cells of side >= H)."""
        spans = [min(2 * _cells.reach(H, self.lengths3[a], self.ncell3[a]) + 1, self.ncell3[a])
                 for a in range(3)]
        return max(1, min(self.order.size, int(np.prod(spans)) * self.fullest))

    @classmethod
    def build(cls, x: np.ndarray, box: Box, cell_size: float) -> CellList:
        """Bin positions ``x`` (N, dim), already inside ``box``, into cells of side >= cell_size."""
        n = x.shape[0]
        lengths3, periodic3 = padded_box(box)
        # a tiny H must not ask for more cells than there are particles to put in them
        ncell3 = grid_shape(box, cell_size, max(8, 2 * n))
        x3 = pad3(x)
        cell = _cells.cell_of(x3, lengths3, ncell3)
        order, start = _cells.bin_by_cell(cell, int(np.prod(ncell3)))
        fullest = int(np.max(np.diff(start), initial=0))
        return cls(order, np.ascontiguousarray(x3[order]), start, lengths3, periodic3, ncell3,
                   fullest)


@dataclass(frozen=True)
class NeighborLists:
    """CSR neighbour lists: the neighbours of point i are ``indices[offsets[i]:offsets[i+1]]``
    (original particle numbering, in cell order)."""

    offsets: np.ndarray
    indices: np.ndarray

    def __len__(self) -> int:
        return self.offsets.size - 1

    def of(self, i: int) -> np.ndarray:
        return self.indices[self.offsets[i]: self.offsets[i + 1]]

    def renumbered(self, order: np.ndarray) -> NeighborLists:
        """The same lists for the particles renumbered so that new particle r is old particle
        ``order[r]`` (lists over the particles themselves), rows sorted ascending: what
        ``neighbor_lists(x[order], x[order], H, box, sort=True)`` would build from the same
        positions, without the search."""
        n = len(self)
        if order.shape != (n,) or self.indices.size and self.indices.max() >= n:
            raise ValueError("renumbering needs lists over the particles themselves and a "
                             f"permutation of their {n} indices")
        inv = np.empty(n, dtype=np.int64)
        inv[order] = np.arange(n)
        offsets = np.empty(n + 1, dtype=np.int64)
        indices = np.empty_like(self.indices)
        _cells.renumber_rows(self.offsets, self.indices, order, inv, offsets, indices)
        return NeighborLists(offsets, indices)

    def mirror(self) -> np.ndarray:
        """(len(indices),) int64: for the slot q of pair (i, j), the slot of (j, i) in row j,
        so that a pass over the pairs i < j can fill both rows (symmetric lists with sorted
        rows: ``neighbor_lists(x, x, H, box, sort=True)`` with one H). Raises ValueError on
        lists that are not symmetric (every slot it returns is checked, not assumed)."""
        out = np.empty(self.indices.size, dtype=np.int64)
        missing = _cells.mirror_slots(self.offsets, self.indices, out)
        if missing:
            raise ValueError("neighbour lists are not symmetric (a pair (i, j) without (j, i)): "
                             "build them over the particles themselves with one H and sort=True")
        return out


def neighbor_lists(points, x, H, box: Box, sort: bool = False) -> NeighborLists:
    """All particles within H of each point.

    points: (n, dim) m; x: (N, dim) m; H: scalar or (n,) m; box: Box. With ``sort`` each row
    is in ascending particle order (else in cell order).
    """
    validate.check_box(box)
    x = validate.inside("x", validate.vectors("x", x, box.dim), box)
    points = validate.inside("points", validate.vectors("points", points, box.dim), box)
    H = validate.positive("H", H, points.shape[0])
    validate.support_fits(H, box)
    return lists_within(pad3(points), x, H, box, sort)


class Staging:
    """The staging array of ``lists_within`` and the lists' own indices, kept by a caller
    that builds lists again and again (the run loop) and grown as needed: a fresh one each
    build paid the page faults of the stretch the gather touches, in the run a third of the
    gather at TGV 100² (1 thread) and half of it at 2 threads, where the faults do not run in
    parallel. The lists of a build through it hold its indices array until the next build,
    which overwrites them."""

    def __init__(self):
        self._array = np.empty(0, dtype=np.int64)
        self._indices = np.empty(0, dtype=np.int64)

    def get(self, size: int) -> np.ndarray:
        """The staging array: int64, ``size`` entries (contents undefined)."""
        if self._array.size < size:
            self._array = np.empty(size, dtype=np.int64)
        return self._array[:size]

    def indices(self, size: int) -> np.ndarray:
        """The lists' indices: int64, ``size`` entries (contents undefined; the last lists'
        entries)."""
        if self._indices.size < size:
            self._indices = np.empty(size, dtype=np.int64)
        return self._indices[:size]


def lists_within(p3: np.ndarray, x: np.ndarray, H: np.ndarray, box: Box, sort: bool = False,
                 cell_size: float | None = None,
                 staging: Staging | None = None) -> NeighborLists:
    """``neighbor_lists`` without its checks, for callers that hold them true (the run loop,
    whose particles are folded into the box every step): points p3 (n, 3) padded, x (N, dim)
    inside the box, H (n,) positive and within half the box [m]. The particles are binned in
    cells of ``cell_size`` [m] (default max H): a finer grid visits fewer candidates, and
    with cells of the spacing that the particles are kept in order by, the rows come out
    (nearly) sorted. ``staging`` keeps the staging array and the lists' indices between calls
    (default: new ones), so that the lists of its last call are overwritten."""
    H_max = float(H.max())
    cells = CellList.build(x, box, H_max if cell_size is None else min(cell_size, H_max))
    capacity = cells.capacity(H_max)
    n = p3.shape[0]
    offsets = np.zeros(n + 1, dtype=np.int64)
    # one gather when the staging array is affordable: each chunk's rows go to a stretch of it
    # reserved for the worst case but touched only as far as the rows reach, and are copied in
    # place; with crowded cells count first, then gather again into the exact size
    staged = n * capacity <= STAGE_LIMIT
    planar = box.dim == 2                 # padded: every third coordinate is 0
    if staged:
        stage = (staging or Staging()).get(n * capacity + _cells.CHUNK * capacity)
        counts = np.empty(n, dtype=np.int64)
        _cells.gather_staged(p3, H, cells.x3, cells.start, cells.lengths3, cells.periodic3,
                             cells.ncell3, capacity, planar, cells.order, stage, counts)
    else:
        counts = _cells.count_neighbors(p3, H, cells.x3, cells.start, cells.lengths3,
                                        cells.periodic3, cells.ncell3, capacity, planar)
    np.cumsum(counts, out=offsets[1:])
    size = int(offsets[-1])
    indices = np.empty(size, dtype=np.int64) if staging is None else staging.indices(size)
    if staged and sort:
        _cells.sort_staged(stage, capacity, offsets, indices)
        return NeighborLists(offsets, indices)
    if staged:
        _cells.copy_staged(stage, capacity, offsets, indices)
    else:
        _cells.fill_neighbors(p3, H, cells.x3, cells.start, cells.lengths3, cells.periodic3,
                              cells.ncell3, capacity, planar, offsets, cells.order, indices)
    if sort:
        _cells.sort_rows(offsets, indices)
    return NeighborLists(offsets, indices)


class MotionBound:
    """How close two particles may be now that were not within R of each other when lists of
    radius R were built at x_ref: a bound from cells of the build, not the worst case R - 2
    max|u| of the fastest particle. The build's positions are binned into cells of side >= R/2.
    The displacements u = x - x_ref of the particles of every block of 4 cells per axis lie in
    one box, so two particles fewer than 4 cells apart on every axis differ in u by at most the
    largest such box diagonal D_4, and started >= R apart if they are not in the lists: they are
    still R - D_4 apart. Pairs up to 7 cells apart started at least 3 widths apart and differ by
    at most D_8 (blocks of 8); pairs farther apart started 7 widths apart and differ by at most
    the diagonal of all displacements. In a smooth flow D_4 is the velocity difference across
    two R times the time since the build, so lists built with a skin last several times longer
    than the fastest particle allows."""

    #: cells per R, and the spans (cells per axis) of the blocks, each twice the last
    PER_R, SPANS = 2, (4, 8)

    def __init__(self, x_ref3: np.ndarray, box: Box, radius: float):
        lengths3, periodic3 = padded_box(box)
        # the cost goes with the cells: a tiny R must not ask for many more than particles
        ncell3 = grid_shape(box, radius / self.PER_R, max(8, 8 * x_ref3.shape[0]))
        self.ncell3, self.lengths3, self.periodic3 = ncell3, lengths3, periodic3
        self.radius, self.x_ref3 = radius, x_ref3
        self.cell = _cells.cell_of(x_ref3, lengths3, ncell3)
        # gaps[k]: the smallest start distance of the pairs no block of SPANS[k] holds (None
        # when there are none): they are >= span cells apart on an axis of more than
        # 2 (span - 1) + 1 cells with wrap, more than span - 1 without
        widths = lengths3 / ncell3
        farthest = np.where(periodic3, ncell3 // 2, ncell3 - 1)
        self.gaps = [float((span - 1) * widths[farthest >= span].min())
                     if np.any(farthest >= span) else None for span in self.SPANS]
        ncells = int(np.prod(ncell3))
        self._boxes = [np.empty((ncells, 3)) for _ in range(4)]
        # the positions the every-step test measures from, as float32 on the box's axes (a
        # third of the bytes of padded float64 in the plane): each within half a float32
        # spacing of the true one per axis, which the bounds give away; a blown-up state's
        # positions past float32 become inf, quietly: the step's blow-up check stops the run
        with np.errstate(over="ignore"):
            self._ref = np.array(x_ref3[:, :box.dim], dtype=np.float32)
        self._slack = math.sqrt(box.dim) * float(np.spacing(np.float32(np.max(box.lengths))))
        self._x_cells = np.empty_like(self._ref)    # where the cells' bound was last taken
        self._cells = None                          # and that bound [m]

    def cover(self, x3: np.ndarray, need: float) -> float:
        """Distance [m] within which every pair at positions x3 (N, 3) is in the lists built at
        x_ref3 to ``radius`` (negative when they no longer bound anything): R - 2 max|u| when
        that reaches ``need`` [m] (one pass, no cells); else C - 2 max|x - x_C| when that
        does, from the cells' bound C last taken at x_C (a pair closer than that now was
        closer than C there: one pass); else the larger of R - 2 max|u| and the cells' bound
        taken now."""
        # both displacements in one sweep once there is a cells' bound (then the first test
        # mostly fails); before, x_C is x_ref
        x_c = self._ref if self._cells is None else self._x_cells
        moved2, since2 = _cells.max_separations2(x3, self._ref, x_c, self.lengths3,
                                                 self.periodic3)
        worst = self.radius - 2.0 * (math.sqrt(moved2) + self._slack)
        if worst >= need:
            return worst
        if self._cells is not None:
            since = self._cells - 2.0 * (math.sqrt(since2) + self._slack)
            if since >= need:
                return since
        self._cells = max(worst, self._cells_cover(x3))
        with np.errstate(over="ignore"):                # as for _ref
            self._x_cells[...] = x3[:, :self._ref.shape[1]]
        return self._cells

    def _cells_cover(self, x3: np.ndarray) -> float:
        """The bound from the cells' displacement boxes (class docstring) [m]."""
        lo, hi, lo2, hi2 = self._boxes
        spread = _cells.displacement_boxes(x3, self.x_ref3, self.cell, self.lengths3,
                                           self.periodic3, lo, hi)
        cover, gap, last = np.inf, 0.0, 1
        for span, beyond in zip(self.SPANS, self.gaps, strict=True):
            for axis in range(3):
                n = int(self.ncell3[axis])
                if n > 1:
                    # blocks of `span` from blocks of `last`; a short axis is merged whole
                    count, spacing = (span // last, last) if n >= span else (n, 1)
                    _cells.merge_along(lo, hi, self.ncell3, axis, count, spacing, lo2, hi2)
                    lo, lo2, hi, hi2 = lo2, lo, hi2, hi
            cover = min(cover, max(self.radius, gap) - _cells.largest_diagonal(lo, hi))
            if beyond is None:
                return cover
            gap, last = beyond, span
        return min(cover, max(self.radius, gap) - spread)


__all__ = ["CellList", "MotionBound", "NeighborLists", "Staging", "grid_shape", "lists_within",
           "neighbor_lists", "pad3"]
