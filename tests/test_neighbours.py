"""Cell-linked list (taichi_sph/engine/neighbours.py) against brute force in numpy."""
import inspect
import math

import numpy as np
import pytest
import taichi as ti

from taichi_sph.engine.neighbours import SCAN_BLOCK, CellGrid


@ti.data_oriented
class Collector:
    """Neighbour lists of every particle: nb[i, k] = j and rij[i, k] = r_i - r_j."""

    def __init__(self, n, cap):
        self.n, self.cap = n, cap
        self.nb = ti.field(ti.i32, (n, cap))
        self.rij = ti.Vector.field(2, float, (n, cap))
        self.cnt = ti.field(ti.i32, n)

    @ti.func
    def _task(self, i, j, r_ij, r, acc: ti.template()):
        k = ti.atomic_add(self.cnt[i], 1)
        if k < self.cap:
            self.nb[i, k] = j
            self.rij[i, k] = r_ij
        acc += 1

    @ti.kernel
    def collect(self, grid: ti.template()):
        for i in range(self.n):
            self.cnt[i] = 0
        for i in range(self.n):
            visits = 0
            grid.for_each_neighbour(i, self._task, visits)


# cells are support/reach wide where the grid has a `reach` (cells scanned either side); test each
HAS_REACH = "reach" in inspect.signature(CellGrid.__init__).parameters
REACHES = [1, 2, 4] if HAS_REACH else [1]


def grid_kwargs(reach):
    return {"reach": reach} if HAS_REACH else {}


def expected_cells(size, support, reach):
    return max(1, int(math.floor(size / (support / reach))))


def make_grid(x, lo, hi, support, periodic=False, reach=1):
    x = np.asarray(x, dtype=np.float64)
    pos = ti.Vector.field(2, float, len(x))
    pos.from_numpy(x)
    return pos, CellGrid(pos, lo, hi, support, periodic_x=periodic, **grid_kwargs(reach))


def bin_and_permute(pos, grid, x):
    grid.bin()
    order = grid.order.to_numpy()
    assert np.array_equal(np.sort(order), np.arange(len(x)))  # a permutation
    pos.from_numpy(np.ascontiguousarray(np.asarray(x, dtype=np.float64)[order]))
    return order


def brute_force(x, support, period=None):
    d = x[:, None, :] - x[None, :, :]
    if period is not None:
        d[..., 0] -= period * np.round(d[..., 0] / period)
    r2 = np.einsum("ija,ija->ij", d, d)
    m = r2 < support * support
    np.fill_diagonal(m, False)
    return [set(np.nonzero(m[i])[0].tolist()) for i in range(len(x))], d


def grid_neighbours(pos, grid, x, cap=None):
    """Neighbour sets in ORIGINAL indices, and the pairs (i, j, r_ij) the grid handed to the task."""
    n = len(x)
    order = bin_and_permute(pos, grid, x)
    cap = cap or n
    col = Collector(n, cap)
    col.collect(grid)
    cnt = col.cnt.to_numpy()
    assert cnt.max() <= cap, "neighbour list overflow in the test collector"
    nb = col.nb.to_numpy()
    rij = col.rij.to_numpy()
    sets = [None] * n
    for k in range(n):
        js = order[nb[k, :cnt[k]]]
        assert len(set(js.tolist())) == cnt[k], f"particle {order[k]}: a neighbour visited twice"
        sets[order[k]] = set(js.tolist())
    mask = np.arange(cap)[None, :] < cnt[:, None]
    pi = np.broadcast_to(order[:, None], (n, cap))[mask]
    pj = order[nb[mask]]
    return sets, (pi, pj, rij[mask]), order


def assert_rij(pairs, d, atol):
    """The r_ij handed to the task is r_i - r_j (minimum image when periodic)."""
    pi, pj, r = pairs
    np.testing.assert_allclose(r, d[pi, pj], rtol=0, atol=atol)


def assert_same_sets(got, want):
    for i, (g, w) in enumerate(zip(got, want)):
        assert g == w, f"particle {i}: missing {sorted(w - g)}, extra {sorted(g - w)}"


# ------------------------------------------------------------------ correctness
@pytest.mark.parametrize("reach", REACHES)
def test_random_box_non_periodic_with_corner_particles(reach):
    rng = np.random.default_rng(0)
    lo, hi, s = (0.0, 0.0), (1.05, 0.73), 0.1  # cells wider than support/reach
    x = rng.uniform(lo, hi, (600, 2))
    corners = np.array([[0.0, 0.0], [1.05, 0.73], [0.0, 0.73], [1.05, 0.0], [0.0, 0.3], [0.5, 0.0],
                        [0.02, 0.03], [1.04, 0.72], [1.05, 0.5], [0.4, 0.73], [0.05, 0.0]])
    x = np.vstack([corners, x])
    pos, grid = make_grid(x, lo, hi, s, reach=reach)
    assert (grid.nx, grid.ny) == ({1: (10, 7), 2: (21, 14), 4: (42, 29)}[reach])
    got, rijs, _ = grid_neighbours(pos, grid, x)
    want, d = brute_force(x, s)
    assert_same_sets(got, want)
    assert grid.outside[None] == 0
    assert_rij(rijs, d, 1e-15)
    assert sum(len(w) for w in want) > 5000  # a meaningful test: many pairs
    assert len(want[0]) > 0 and len(want[1]) > 0


@pytest.mark.parametrize("reach", REACHES)
def test_periodic_wrap_neighbours(reach):
    rng = np.random.default_rng(1)
    lo, hi, s = (0.0, 0.0), (1.0, 0.5), 0.1
    L = hi[0] - lo[0]
    x = rng.uniform(lo, hi, (400, 2))
    special = np.array([[0.01, 0.25], [0.97, 0.25], [0.0, 0.1], [0.95, 0.12], [0.999, 0.4], [0.03, 0.42]])
    x = np.vstack([special, x])
    pos, grid = make_grid(x, lo, hi, s, periodic=True, reach=reach)
    assert grid.nx == 10 * reach
    got, rijs, _ = grid_neighbours(pos, grid, x)
    want, d = brute_force(x, s, period=L)
    assert_same_sets(got, want)
    # pairs that are neighbours only through the wrap
    for i, j in [(0, 1), (2, 3), (4, 5)]:
        assert j in got[i] and i in got[j]
    pi, pj, r = rijs
    np.testing.assert_allclose(r[(pi == 0) & (pj == 1)], [[0.01 - 0.97 + 1.0, 0.0]], atol=1e-14)
    np.testing.assert_allclose(r[(pi == 1) & (pj == 0)], [[-(0.01 - 0.97 + 1.0), 0.0]], atol=1e-14)
    assert_rij(rijs, d, 1e-14)
    n_wrap = sum(1 for i in range(len(x)) for j in want[i] if abs(x[i, 0] - x[j, 0]) > 0.5)
    assert n_wrap > 50


SHORT = [(f, 1) for f in (2.0, 2.05, 3.1)] + [(f, 2) for f in (2.05, 2.95, 3.1) if 2 in REACHES]


@pytest.mark.parametrize("length_factor, reach", SHORT)
def test_periodic_short_lengths_count_each_neighbour_once(length_factor, reach):
    """Periodic lengths of 2 to 3 supports: few cells in x (reach 1: nx = 2, 2, 3; reach 2:
    nx = 4, 5, 6), where the wrapped cells would overlap the direct ones if visited naively."""
    rng = np.random.default_rng(2)
    s = 0.1
    L = length_factor * s
    lo, hi = (0.0, 0.0), (L, 0.6)
    x = rng.uniform(lo, hi, (300, 2))
    x = np.vstack([[[0.0, 0.3], [L * 0.999, 0.3], [0.5 * L, 0.3]], x])
    pos, grid = make_grid(x, lo, hi, s, periodic=True, reach=reach)
    assert grid.nx == expected_cells(L, s, reach)
    assert grid.nx == {1: {2.0: 2, 2.05: 2, 2.95: 2, 3.1: 3}, 2: {2.0: 4, 2.05: 4, 2.95: 5, 3.1: 6}}[reach][length_factor]
    got, rijs, _ = grid_neighbours(pos, grid, x)  # asserts no neighbour is visited twice
    want, d = brute_force(x, s, period=L)
    assert_same_sets(got, want)
    assert 1 in got[0]
    assert_rij(rijs, d, 1e-14)


@pytest.mark.parametrize("reach", REACHES)
def test_count_neighbours_matches_brute_force(reach):
    rng = np.random.default_rng(3)
    for periodic in (False, True):
        lo, hi, s = (-0.3, 0.2), (0.9, 1.0), 0.07
        x = rng.uniform(lo, hi, (500, 2))
        pos, grid = make_grid(x, lo, hi, s, periodic=periodic, reach=reach)
        order = bin_and_permute(pos, grid, x)
        out = ti.field(ti.i32, len(x))
        grid.count_neighbours(out)
        counts = np.zeros(len(x), int)
        counts[order] = out.to_numpy()
        want, _ = brute_force(x, s, period=(hi[0] - lo[0]) if periodic else None)
        np.testing.assert_array_equal(counts, [len(w) for w in want])


# ------------------------------------------------------------------ binning internals
def _numpy_cells(x, grid):
    cx = np.clip(np.floor((x[:, 0] - grid.lo[0]) / grid.cell_w[0]).astype(int), 0, grid.nx - 1)
    cy = np.clip(np.floor((x[:, 1] - grid.lo[1]) / grid.cell_w[1]).astype(int), 0, grid.ny - 1)
    return cy * grid.nx + cx


@pytest.mark.parametrize("hi", [(3.0, 1.0), (1.6, 0.8)])  # 60x20 = 1200 cells; 32x16 = 512 = 2 blocks
def test_prefix_sum_over_several_blocks(hi):
    rng = np.random.default_rng(4)
    lo, s = (0.0, 0.0), 0.05
    # clustered particles so that many cells are empty and others crowded
    x = np.vstack([rng.uniform(lo, hi, (1500, 2)),
                   rng.normal([0.4, 0.4], 0.05, (800, 2)).clip(lo, hi),
                   np.full((37, 2), 0.77)])
    pos, grid = make_grid(x, lo, hi, s)
    assert grid.n_cells > SCAN_BLOCK
    counts = np.bincount(_numpy_cells(x, grid), minlength=grid.n_cells)
    for _ in range(2):  # a second binning must start from cleared counts
        grid.bin()
        # the counts are consumed by the scan (left at zero for the next binning)
        assert not grid.cell_count.to_numpy().any()
    start = grid.cell_start.to_numpy()
    np.testing.assert_array_equal(np.diff(start), counts)
    assert len(start) == grid.n_cells + 1
    np.testing.assert_array_equal(start[:-1], np.concatenate([[0], np.cumsum(counts)[:-1]]))
    assert start[-1] == len(x)
    assert (counts == 0).sum() > 10 and counts.max() >= 37
    assert grid.max_occupancy[None] == counts.max()
    # every particle of a cell's slice of order lies in that cell
    order = grid.order.to_numpy()
    pc = grid.particle_cell.to_numpy()
    np.testing.assert_array_equal(pc, _numpy_cells(x, grid))
    for c in np.nonzero(counts)[0]:
        assert np.all(pc[order[start[c]:start[c + 1]]] == c)


def test_order_is_deterministic_and_stable():
    rng = np.random.default_rng(5)
    lo, hi, s = (0.0, 0.0), (1.0, 1.0), 0.1
    x = rng.uniform(lo, hi, (2000, 2))  # ~20 per cell: atomics race for ranks
    pos, grid = make_grid(x, lo, hi, s)
    grid.bin()
    order1 = grid.order.to_numpy()
    start = grid.cell_start.to_numpy()
    for c in range(grid.n_cells):
        sl = order1[start[c]:start[c + 1]]
        assert np.all(np.diff(sl) > 0), f"cell {c} slice not increasing: {sl}"
    grid.bin()
    np.testing.assert_array_equal(grid.order.to_numpy(), order1)
    # binning the permuted data again gives the identity
    pos.from_numpy(np.ascontiguousarray(x[order1]))
    grid.bin()
    np.testing.assert_array_equal(grid.order.to_numpy(), np.arange(len(x)))


def test_particle_outside_is_counted():
    rng = np.random.default_rng(6)
    lo, hi, s = (0.0, 0.0), (1.0, 1.0), 0.1
    x = rng.uniform(lo, hi, (200, 2))
    x[7] = [2.0, 0.5]     # right of the grid
    x[20] = [0.5, -0.3]   # below
    x[33] = [-5.0, 7.0]   # far out on both axes
    pos, grid = make_grid(x, lo, hi, s)
    order = bin_and_permute(pos, grid, x)
    assert grid.outside[None] == 3
    assert grid.cell_start.to_numpy()[-1] == len(x)
    out = ti.field(ti.i32, len(x))
    grid.count_neighbours(out)  # must not crash
    counts = np.zeros(len(x), int)
    counts[order] = out.to_numpy()
    want, _ = brute_force(x, s)
    inside = [i for i in range(len(x)) if i not in (7, 20, 33)]
    # the outside particles have no true neighbours; every inside particle is still exact
    assert counts[7] == 0 and counts[20] == 0 and counts[33] == 0
    np.testing.assert_array_equal(counts[inside], [len(want[i]) for i in inside])
    # a fresh binning with all particles inside resets the counter
    x2 = x.copy()
    x2[[7, 20, 33]] = 0.5
    pos.from_numpy(x2)
    grid.bin()
    assert grid.outside[None] == 0


def test_periodic_outside_counts_only_y():
    lo, hi, s = (0.0, 0.0), (1.0, 1.0), 0.1
    x = np.array([[0.5, 0.5], [0.5, 1.2], [0.5, -0.01], [0.3, 1.0], [0.2, 0.0]])
    pos, grid = make_grid(x, lo, hi, s, periodic=True)
    grid.bin()
    assert grid.outside[None] == 2


def test_rejects_bad_regions():
    pos = ti.Vector.field(2, float, 4)
    with pytest.raises(ValueError):
        CellGrid(pos, (0.0, 0.0), (0.0, 1.0), 0.1)
    with pytest.raises(ValueError):
        CellGrid(pos, (0.0, 0.0), (0.19, 1.0), 0.1, periodic_x=True)
    g = CellGrid(pos, (0.0, 0.0), (0.2, 1.0), 0.1, periodic_x=True, **grid_kwargs(1))
    assert g.nx == 2 and math.isclose(g.cell_w[0], 0.1)
    if HAS_REACH:
        with pytest.raises(ValueError):
            CellGrid(pos, (0.0, 0.0), (1.0, 1.0), 0.1, reach=0)


def test_fitting_reach_shrinks_the_reach_only_on_a_large_region():
    from taichi_sph.engine.neighbours import fitting_reach, grid_cells
    lo, s = (0.0, 0.0), 0.04
    compact, large = (1.0, 1.0), (20.0, 20.0)
    assert grid_cells(lo, compact, s, 4) == 100 * 100 and grid_cells(lo, compact, s, 1) == 25 * 25
    assert fitting_reach(lo, compact, s, 4, max_cells=10_000) == 4
    assert fitting_reach(lo, compact, s, 4, max_cells=9_999) == 3       # 75 x 75 = 5625 cells
    assert fitting_reach(lo, large, s, 4, max_cells=10_000) == 1        # never below 1
    assert grid_cells(lo, large, s, fitting_reach(lo, large, s, 4, max_cells=300_000)) <= 300_000
