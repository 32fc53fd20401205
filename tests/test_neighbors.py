"""Box geometry and the cell-list search against brute force, including faces and corners."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from molstress import Box
from molstress.core.box import pad3, padded_box
from molstress import neighbors
from molstress.neighbors import MotionBound, _cells, neighbor_lists


def brute_force(points, x, H, box):
    d = box.minimum_image(points[:, None, :] - x[None, :, :])
    r = np.linalg.norm(d, axis=-1)
    H = np.broadcast_to(H, (points.shape[0],))
    return [set(np.nonzero(r[i] < H[i])[0]) for i in range(points.shape[0])]


def check(points, x, H, box):
    """Both ways of building the lists (one staged gather; count then fill, for crowded cells)
    equal brute force, and so do sorted lists from grids finer than H (a window of several
    cells per axis, wrapping round periodic axes): ascending rows of the same sets."""
    ref = brute_force(box.wrap(points), box.wrap(x), H, box)
    limit = neighbors.STAGE_LIMIT
    H = np.array(np.broadcast_to(H, (len(points),)), dtype=float)
    builds = [lambda: neighbor_lists(points, x, H, box)] + [
        lambda f=f: neighbors.lists_within(pad3(box.wrap(points)), box.wrap(x), H, box,
                                           sort=True, cell_size=f * H.max())
        for f in (0.5, 0.3)]
    for k, build in enumerate(builds):
        for stage_limit in (limit, 0):
            neighbors.STAGE_LIMIT = stage_limit
            try:
                nl = build()
            finally:
                neighbors.STAGE_LIMIT = limit
            assert len(nl) == len(ref)
            for i, r in enumerate(ref):
                got = nl.of(i)
                assert len(got) == len(set(got.tolist())), "a neighbour was listed twice"
                assert set(got.tolist()) == r
                if k > 0:
                    assert np.all(np.diff(got) > 0)


@pytest.mark.nojit
def test_box_minimum_image_and_wrap():
    box = Box([1.0, 2.0], periodic=[True, False])
    np.testing.assert_allclose(box.minimum_image([[0.9, 1.9]]), [[-0.1, 1.9]])
    np.testing.assert_allclose(box.wrap([[-0.25, 1.5], [1.0, 0.0]]), [[0.75, 1.5], [0.0, 0.0]])
    assert box.dim == 2 and box.volume == 2.0
    assert box.mean_spacing(200) == pytest.approx(0.1)                 # 10 x 20 at 0.1 m
    assert Box([0.4, 0.2, 0.1]).mean_spacing(8 * 4 * 2) == pytest.approx(0.05)
    assert box.contains(np.array([[5.0, 2.0]]))[0] and not box.contains(np.array([[0.0, 2.1]]))[0]
    with pytest.raises(ValueError):
        Box([1.0, -1.0])
    with pytest.raises(ValueError):
        Box([1.0, np.inf])


@pytest.mark.nojit
def test_compiled_fold_and_displacement_match_the_box(rng):
    """The run loop's fold (one add or subtract) equals Box.wrap bit for bit for particles that
    left the box by less than a length, tiny negative coordinates included; the largest
    displacement equals the minimum-image brute force, from padded float64 positions and
    from float32 copies of the box's axes."""
    box = Box([1.0, 0.7], periodic=[True, True])
    x = rng.uniform(-0.99, 1.99, (500, 2)) * box.lengths
    x[:4] = [[-1e-17, 0.3], [1.0, 0.7], [0.0, -0.7], [1.9999999, 0.69999]]
    x3 = pad3(x)
    lengths3, periodic3 = padded_box(box)
    _cells.fold(x3, lengths3, periodic3)
    assert np.array_equal(x3[:, :2], box.wrap(x))
    assert np.all((x3[:, :2] >= 0) & (x3[:, :2] < box.lengths))
    y3 = pad3(box.wrap(x + rng.normal(0.0, 0.2, x.shape)))
    z3 = pad3(box.wrap(x + rng.normal(0.0, 0.05, x.shape)))
    dy = box.minimum_image(x3[:, :2] - y3[:, :2])
    dz = box.minimum_image(x3[:, :2] - z3[:, :2])
    assert _cells.max_separations2(x3, y3, z3, lengths3, periodic3) == pytest.approx(
        (np.max(np.sum(dy * dy, axis=1)), np.max(np.sum(dz * dz, axis=1))), rel=1e-14)
    # the run's float32 copies on the box's axes: the separations from the rounded positions
    y, z = y3[:, :2].astype(np.float32), z3[:, :2].astype(np.float32)
    dy = box.minimum_image(x3[:, :2] - y.astype(float))
    dz = box.minimum_image(x3[:, :2] - z.astype(float))
    assert _cells.max_separations2(x3, y, z, lengths3, periodic3) == pytest.approx(
        (np.max(np.sum(dy * dy, axis=1)), np.max(np.sum(dz * dz, axis=1))), rel=1e-14)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("periodic", [True, False])
def test_random_sets(rng, dim, periodic):
    box = Box([1.0, 0.8, 1.2][:dim], periodic=periodic)
    n = {1: 300, 2: 800, 3: 1500}[dim]
    x = rng.uniform(0, 1, (n, dim)) * box.lengths
    pts = rng.uniform(0, 1, (200, dim)) * box.lengths
    H = rng.uniform(0.05, 0.25, 200)
    check(pts, x, H, box)
    check(x, x, 0.15, box)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_particles_on_and_across_faces(dim):
    """Particles exactly at 0 and at L (= 0 after wrapping), at corners, and points beside them."""
    L = 1.0
    box = Box([L] * dim, periodic=True)
    ax = np.array([0.0, 1e-12, 0.05, 0.5, L - 0.05, L - 1e-12, L])
    x = np.stack(np.meshgrid(*([ax] * dim), indexing="ij"), -1).reshape(-1, dim)
    check(x, x, 0.1, box)
    check(x + 0.03, x, 0.1, box)
    # non-periodic: the same positions on the closed box [0, L]
    check(x, x, 0.1, Box([L] * dim, periodic=False))


@pytest.mark.parametrize("periodic", [True, False, [True, False], [False, True]])
def test_points_in_cell_order_four_at_a_time(rng, periodic):
    """Points in cell order on a jittered lattice, as the run keeps them, are gathered four at
    a time over their common window (``_cells.gather4``): the lists equal brute force, and,
    unsorted, the lists of the one-point gather entry for entry (the count-then-fill path),
    for groups of four inside the box, across its periodic seams and at its closed faces,
    with H varying from point to point and groups too far apart for one window (shuffled
    stretches)."""
    box = Box([0.5, 0.37], periodic=periodic)
    dx = 0.01
    ax0, ax1 = np.arange(0, 0.5, dx), np.arange(0, 0.37, dx)
    x = np.stack(np.meshgrid(ax0, ax1, indexing="ij"), -1).reshape(-1, 2)
    x = box.wrap(x + rng.uniform(-0.3, 0.3, x.shape) * dx)
    x = np.minimum(np.maximum(x, 0.0), np.nextafter(box.lengths, 0.0))
    order = np.argsort((x[:, 0] // dx) * 1000 + x[:, 1] // dx, kind="stable")
    x = x[order]
    x[400:440] = x[400:440][rng.permutation(40)]
    H = rng.uniform(3.0, 4.0, len(x)) * dx
    ref = brute_force(x, x, H, box)
    p3 = pad3(x)
    limit = neighbors.STAGE_LIMIT
    for cell_size in (dx * (1 - 1e-9), 2 * dx):
        four = neighbors.lists_within(p3, x, H, box, cell_size=cell_size)
        neighbors.STAGE_LIMIT = 0
        try:
            one = neighbors.lists_within(p3, x, H, box, cell_size=cell_size)
        finally:
            neighbors.STAGE_LIMIT = limit
        np.testing.assert_array_equal(four.offsets, one.offsets)
        np.testing.assert_array_equal(four.indices, one.indices)
        for i, r in enumerate(ref):
            assert set(four.of(i).tolist()) == r


def test_mixed_periodicity_and_few_cells(rng):
    """Periodic axes with one or two cells (H close to L/2) must not double-count."""
    for lengths, H in (([1.0, 1.0], 0.5), ([1.0, 3.0], 0.45), ([1.0, 1.0, 1.0], 0.34)):
        for periodic in (True, False, [True, False, True][: len(lengths)]):
            box = Box(lengths, periodic=periodic)
            x = rng.uniform(0, 1, (300, len(lengths))) * box.lengths
            check(x, x, H, box)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), dim=st.integers(1, 3), n=st.integers(1, 60),
       periodic=st.booleans(), H=st.floats(0.01, 0.5))
def test_property_equals_brute_force(seed, dim, n, periodic, H):
    rng = np.random.default_rng(seed)
    box = Box(rng.uniform(1.0, 2.0, dim), periodic=periodic)
    x = rng.uniform(0, 1, (n, dim)) * box.lengths
    pts = rng.uniform(0, 1, (7, dim)) * box.lengths
    check(pts, x, H, box)


@pytest.mark.nojit
def test_bad_input():
    box = Box([1.0, 1.0])
    x = np.full((5, 2), 0.5)
    with pytest.raises(ValueError, match="larger than half the periodic box"):
        neighbor_lists(x, x, 0.6, box)
    with pytest.raises(ValueError, match="shape"):
        neighbor_lists(x, np.zeros((5, 3)), 0.1, box)
    with pytest.raises(ValueError, match="outside the non-periodic box"):
        neighbor_lists(x + 1.0, x, 0.1, Box([1.0, 1.0], periodic=False))
    with pytest.raises(ValueError, match=r"H = 1e-100 m is too small for float64: the "
                                         r"kernel's 1/H\^3 overflows below 2.15e-97 m"):
        neighbor_lists(x, x, 1e-100, box)


@pytest.mark.nojit
def test_a_tiny_cell_gives_the_grid_the_limit_of_cells():
    """Cells of 1e-30 m (or 1e-300 m, a tiny H) in a 1 m box are more than int64 counts: the
    count per axis is clipped to the limit before its cast, and the halving stops at the limit
    as for any fine grid. The cast's undefined value (-2^63 here) made the grid a ValueError
    ('negative dimensions not allowed'), a hang, or a crash of the compiled binning."""
    for dim, limit in ((1, 8), (2, 1000), (3, 10**6)):
        box = Box(np.ones(dim))
        for cell in (1e-30, 1e-300, 5e-324):
            n3 = neighbors.grid_shape(box, cell, limit)
            assert np.all(n3[:dim] >= 1) and np.all(n3[dim:] == 1)
            assert limit // 2**dim < np.prod(n3) <= limit, (dim, cell, n3)
    # a fine grid of a normal size is what it was: the floor of L / cell, halved to the limit
    np.testing.assert_array_equal(neighbors.grid_shape(Box([1.0, 2.0]), 0.1, 1000), [10, 20, 1])
    np.testing.assert_array_equal(neighbors.grid_shape(Box([1.0, 2.0]), 0.01, 1000), [12, 25, 1])


def test_sorted_rows(rng):
    """sort=True gives each row in ascending particle order (what makes a list's summation order
    independent of when it was built, and so resume bit-identical), with the same members."""
    box = Box([1.0, 1.0])
    x = rng.uniform(0, 1, (500, 2))
    plain = neighbor_lists(x, x, 0.12, box)
    tidy = neighbor_lists(x, x, 0.12, box, sort=True)
    np.testing.assert_array_equal(plain.offsets, tidy.offsets)
    for i in range(len(tidy)):
        row = tidy.of(i)
        assert np.all(np.diff(row) > 0)
        np.testing.assert_array_equal(row, np.sort(plain.of(i)))


def test_a_kept_staging_array_gives_the_lists_of_a_fresh_one(rng):
    """Lists built one after another through one ``Staging`` (larger sets, then a smaller one
    on the grown array full of the last build's entries) equal lists built afresh."""
    box = Box([1.0, 1.0])
    staging = neighbors.Staging()
    for n, H in ((300, 0.1), (900, 0.08), (200, 0.15), (900, 0.08)):
        x = rng.uniform(0, 1, (n, 2))
        H = np.full(n, H)
        kept = neighbors.lists_within(pad3(x), x, H, box, sort=True, cell_size=0.03,
                                      staging=staging)
        fresh = neighbors.lists_within(pad3(x), x, H, box, sort=True, cell_size=0.03)
        np.testing.assert_array_equal(kept.offsets, fresh.offsets)
        np.testing.assert_array_equal(kept.indices, fresh.indices)


@pytest.mark.nojit
def test_sort_rows_sorts_rows_of_every_shape(rng):
    """``sort_rows`` (in place) and ``sort_staged`` (from the gather's staging array) against
    np.sort row by row, over more rows than a chunk: empty and
    one-entry rows, sorted, reversed, a large first entry (every other one a stray), entries
    on both sides of the bitmap's word boundaries, nearly sorted (adjacent swaps) and
    shuffled rows of lengths up to 300, their entries spread over 10 times their length
    (sorted through a bitmap) or, every fourth row, over 10^6 (split and merged)."""
    rows = [np.array([], dtype=np.int64), np.array([7]), np.array([3, 9]), np.array([9, 3]),
            np.arange(40), np.arange(40)[::-1], np.r_[1000, np.arange(50)],
            np.array([128, 63, 0, 64, 127, 191, 192, 65]), np.r_[10**6, np.arange(9)],
            np.arange(0, 10**6, 10**5)[::-1]]
    while len(rows) < 3 * _cells.CHUNK:
        k = int(rng.integers(0, 300 if len(rows) % 50 == 0 else 60))
        spread = 10**6 if len(rows) % 4 == 0 else 10 * k + 10
        row = np.sort(rng.choice(spread, size=k, replace=False))
        kind = len(rows) % 3
        if kind == 1:                                        # nearly sorted
            for a in rng.integers(0, max(k - 1, 1), size=k // 5):
                if a + 1 < k:
                    row[a], row[a + 1] = row[a + 1], row[a]
        elif kind == 2:
            rng.shuffle(row)
        rows.append(row.astype(np.int64))
    offsets = np.r_[0, np.cumsum([len(r) for r in rows])].astype(np.int64)
    idx = np.concatenate(rows).astype(np.int64)
    # the same rows as gather_staged leaves them, each chunk's from its own stretch on, with
    # stale entries after them, sorted straight into the CSR array
    capacity = 300
    stage = rng.integers(0, 10**6, len(rows) * capacity + _cells.CHUNK * capacity)
    for ch in range(0, len(rows), _cells.CHUNK):
        run = idx[offsets[ch]:offsets[min(len(rows), ch + _cells.CHUNK)]]
        stage[ch * capacity: ch * capacity + len(run)] = run
    out = np.full_like(idx, -1)
    _cells.sort_staged(stage, capacity, offsets, out)
    _cells.sort_rows(offsets, idx)
    for i, row in enumerate(rows):
        np.testing.assert_array_equal(idx[offsets[i]:offsets[i + 1]], np.sort(row))
    np.testing.assert_array_equal(out, idx)


@pytest.mark.nojit
@pytest.mark.parametrize("periodic", [True, False])
def test_mirror_slots_pair_each_slot_with_its_partner(rng, periodic):
    """For symmetric lists (one H over the particles themselves) slot q of (i, j) is paired
    with the slot of (j, i); lists that are not symmetric (H per point) are refused."""
    box = Box([1.0, 0.6, 0.8], periodic=periodic)
    x = rng.uniform(0, 1, (300, 3)) * box.lengths
    nl = neighbor_lists(x, x, 0.2, box, sort=True)
    mirror = nl.mirror()
    rows = np.repeat(np.arange(len(nl)), np.diff(nl.offsets))
    assert np.array_equal(nl.indices[mirror], rows)          # slot mirror[q] holds i ...
    assert np.array_equal(rows[mirror], nl.indices)          # ... in row j
    assert np.array_equal(mirror[mirror], np.arange(mirror.size))
    H = rng.uniform(0.1, 0.2, len(x))
    with pytest.raises(ValueError, match="not symmetric"):
        neighbor_lists(x, x, H, box, sort=True).mirror()


@pytest.mark.nojit
@pytest.mark.parametrize("dim", [2, 3])
def test_renumbered_lists_are_the_lists_of_the_renumbered_particles(rng, dim):
    """Lists renumbered by a permutation equal the lists built afresh from the permuted
    positions (same pairs, rows sorted); a wrong permutation or lists over other points are
    refused."""
    box = Box([1.0, 0.6, 0.8][:dim], periodic=True)
    x = rng.uniform(0, 1, (400, dim)) * box.lengths
    nl = neighbor_lists(x, x, 0.2, box, sort=True)
    order = rng.permutation(len(x))
    back = nl.renumbered(order)
    fresh = neighbor_lists(x[order], x[order], 0.2, box, sort=True)
    np.testing.assert_array_equal(back.offsets, fresh.offsets)
    np.testing.assert_array_equal(back.indices, fresh.indices)
    with pytest.raises(ValueError, match="permutation"):
        nl.renumbered(order[:-1])
    with pytest.raises(ValueError, match="permutation"):
        neighbor_lists(x[:10], x, 0.2, box).renumbered(np.arange(10))


def _pairs_within(x, R, box):
    """Set of pairs (i < j) closer than R (brute force, minimum image)."""
    d = box.minimum_image(x[:, None, :] - x[None, :, :])
    i, j = np.nonzero(np.triu(np.sum(d * d, axis=-1) < R * R, 1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


@pytest.mark.nojit
@pytest.mark.parametrize("dim, periodic", [(1, True), (2, True), (2, False), (3, True),
                                           (3, False)])
@pytest.mark.parametrize("field", ["translation", "vortex", "converging", "noise"])
@pytest.mark.parametrize("wide", [False, True])
def test_motion_bound_never_misses_a_pair(rng, dim, periodic, field, wide):
    """Every pair now closer than MotionBound's cover was within R at the build (brute force),
    for a uniform translation (cover = R exactly: nothing moved relative to anything), a
    smooth vortex plus noise (cover well above the fastest particle's R - 2 max|u|), two halves
    running into each other and pure noise (the cover may go negative, but stays a bound); with
    ``wide`` R is three times larger, so that axes have fewer cells than a block spans."""
    box = Box([1.0, 0.8, 0.9][:dim], periodic=periodic)
    n = {1: 200, 2: 900, 3: 2000}[dim]
    a = {1: 0.02, 2: 0.08, 3: 0.1}[dim]      # the displacements' scale
    R = a * (3 if wide else 1)
    # with walls the particles start inside a margin that no displacement below crosses
    X = (rng.uniform(0, 1, (n, dim)) if periodic else rng.uniform(0.15, 0.85, (n, dim)))
    X *= box.lengths
    k = 2 * np.pi / box.lengths
    if field == "translation":
        u = np.tile(0.7 * a * rng.normal(size=dim) / np.sqrt(dim), (n, 1))
    elif field == "vortex":
        u = 0.5 * a * np.sin(k * X[:, ::-1]) * np.array([1.0, -1.0, 0.5][:dim])
        u += rng.normal(0.0, 0.01 * a, u.shape)
    elif field == "converging":
        u = np.zeros((n, dim))
        u[:, 0] = np.where(X[:, 0] < 0.5 * box.lengths[0], 0.3 * a, -0.3 * a)
    else:
        u = rng.normal(0.0, 0.1 * a, (n, dim))
    x = box.wrap(X + u)
    assert np.allclose(box.minimum_image(x - X), u)
    cover = MotionBound(pad3(X), box, R).cover(pad3(x), np.inf)   # need = inf: cells always
    listed = _pairs_within(X, R, box)
    assert _pairs_within(x, max(cover, 0.0), box) <= listed
    worst = R - 2 * np.max(np.linalg.norm(u, axis=1))
    if field == "translation":
        assert cover == pytest.approx(R, rel=1e-12)
    elif field == "vortex" and not wide:
        assert cover > worst + 0.3 * R
    assert cover <= R * (1 + 1e-12)


@pytest.mark.nojit
def test_motion_bound_carries_its_cells_bound_forward(rng):
    """Once the cells' bound C was taken at x1, the cover at x2 is C - 2 max|x2 - x1| (one
    pass, no cells; less the float32 rounding of x1) while that reaches the need, and it is
    still a bound: every pair closer than it at x2 was within R at the build (brute force).
    When the margin is used up, the cells' bound is taken afresh at the new positions."""
    box = Box([1.0, 0.8])
    n, R = 900, 0.08
    X = rng.uniform(0, 1, (n, 2)) * box.lengths
    u = 0.25 * R * np.sin(2 * np.pi / box.lengths * X[:, ::-1]) * np.array([1.0, -1.0])
    x1 = box.wrap(X + u)
    bound = MotionBound(pad3(X), box, R)
    C = bound.cover(pad3(x1), np.inf)
    worst = R - 2 * np.max(np.linalg.norm(u, axis=1))
    need = 0.5 * (C + worst)
    assert need > worst             # the fastest particle's bound is used up: cells needed
    listed = _pairs_within(X, R, box)
    du = rng.normal(0.0, 0.01 * (C - need), (n, 2))
    x2 = box.wrap(x1 + du)
    cover = bound.cover(pad3(x2), need)
    # measured from float32 copies of the positions, whose rounding the bound gives away
    # (at most half a float32 spacing an axis, for either end of the sweep)
    exact = C - 2 * np.max(np.linalg.norm(du, axis=1))
    slack = np.sqrt(2) * np.spacing(np.float32(box.lengths.max()))
    assert exact - 4 * slack <= cover <= exact
    assert need <= cover < C
    assert _pairs_within(x2, cover, box) <= listed
    # a step that uses up the margin: the cells' bound is taken at x3, not carried from x1
    x3 = box.wrap(x1 + 0.6 * (C - need) * np.array([1.0, 0.0]) * np.sin(7 * X[:, 1:]))
    fresh = MotionBound(pad3(X), box, R).cover(pad3(x3), np.inf)
    assert bound.cover(pad3(x3), need) == fresh
    assert _pairs_within(x3, max(fresh, 0.0), box) <= listed


@pytest.mark.nojit
@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("count, spacing", [(2, 1), (2, 2), (4, 1), (2, 4)])
def test_merge_along_is_the_min_and_max_over_the_shifted_cells(rng, axis, count, spacing):
    """MotionBound's block boxes: each cell's lo (hi) is the min (max) over it and the cells
    spacing, 2 spacing, ... after it along the axis, wrapping round, on a grid of unequal
    sides (against numpy's roll)."""
    ncell3 = np.array([5, 7, 6])
    ncells = int(np.prod(ncell3))
    lo, hi = rng.normal(size=(ncells, 3)), rng.normal(size=(ncells, 3))
    lo_out, hi_out = np.empty_like(lo), np.empty_like(hi)
    _cells.merge_along(lo, hi, ncell3, axis, count, spacing, lo_out, hi_out)
    grid_lo, grid_hi = lo.reshape(*ncell3, 3), hi.reshape(*ncell3, 3)
    want_lo = np.min([np.roll(grid_lo, -m * spacing, axis) for m in range(count)], axis=0)
    want_hi = np.max([np.roll(grid_hi, -m * spacing, axis) for m in range(count)], axis=0)
    np.testing.assert_array_equal(lo_out, want_lo.reshape(ncells, 3))
    np.testing.assert_array_equal(hi_out, want_hi.reshape(ncells, 3))
