"""Neighbour lists (taichi_sph/engine/neighbour_list.py): the same pairs, in the same order, as the
cell grid; overflow falls back to the grid and is reported, never truncated."""
import types

import numpy as np
import pytest
import taichi as ti

from taichi_sph.engine.neighbour_list import NeighbourList, default_capacity
from taichi_sph.engine.neighbours import CellGrid


@ti.data_oriented
class PairLog:
    """Every (j, r_ij) a traversal hands to the task, per particle, in the order handed."""

    def __init__(self, n, cap):
        self.cap = cap
        self.j = ti.field(ti.i32, (n, cap))
        self.rij = ti.Vector.field(2, float, (n, cap))
        self.cnt = ti.field(ti.i32, n)

    @ti.func
    def _task(self, i, j, r_ij, r, k: ti.template()):
        if k < self.cap:
            self.j[i, k] = j
            self.rij[i, k] = r_ij
        k += 1

    @ti.kernel
    def from_grid(self, grid: ti.template()):
        for i in range(self.cnt.shape[0]):
            k = 0
            grid.for_each_neighbour(i, self._task, k)
            self.cnt[i] = k

    @ti.kernel
    def from_list(self, pairs: ti.template()):
        for i in range(self.cnt.shape[0]):
            k = 0
            pairs.for_each_neighbour(i, self._task, k)
            self.cnt[i] = k

    def arrays(self):
        return self.cnt.to_numpy(), self.j.to_numpy(), self.rij.to_numpy()


def setup(x, lo, hi, support, periodic, capacity):
    pos = ti.Vector.field(2, float, len(x))
    pos.from_numpy(np.ascontiguousarray(x, dtype=np.float64))
    grid = CellGrid(pos, lo, hi, support, periodic_x=periodic, reach=4)
    grid.bin()
    order = grid.order.to_numpy()
    pos.from_numpy(np.ascontiguousarray(x[order]))  # the permutation the solver applies
    pairs = NeighbourList(grid, capacity)
    pairs.build()
    return grid, pairs


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("capacity", [200, 12])  # 12: many particles overflow
def test_list_hands_out_the_grids_pairs_in_the_grids_order(periodic, capacity):
    rng = np.random.default_rng(7)
    lo, hi, s = (0.0, 0.0), (1.0, 0.6), 0.09
    x = np.vstack([rng.uniform(lo, hi, (700, 2)), rng.normal([0.3, 0.3], 0.03, (150, 2)).clip(lo, hi)])
    grid, pairs = setup(x, lo, hi, s, periodic, capacity)
    want, got = PairLog(len(x), 256), PairLog(len(x), 256)
    want.from_grid(grid)
    got.from_list(pairs)
    cw, jw, rw = want.arrays()
    cg, jg, rg = got.arrays()
    assert cw.max() < 256
    np.testing.assert_array_equal(cg, cw)
    mask = np.arange(256)[None, :] < cw[:, None]
    np.testing.assert_array_equal(jg[mask], jw[mask])
    np.testing.assert_array_equal(rg[mask], rw[mask])  # bit for bit, minimum image included
    stats = pairs.statistics()
    assert stats["max_neighbours"] == cw.max() and stats["capacity"] == capacity
    assert stats["overflowing_particles"] == int((cw > capacity).sum())
    if capacity == 12:
        assert stats["overflowing_particles"] > 100  # the fallback really was exercised
    else:
        assert stats["overflowing_particles"] == 0


def test_default_capacity_covers_the_lattice_with_margin():
    assert default_capacity(4.0, 1.0) == 64  # h = 2 dp: pi 16 = 50.3 neighbours, x 1.25, to 8
    assert default_capacity(2.6, 1.0) % 8 == 0 and default_capacity(2.6, 1.0) >= 1.25 * np.pi * 2.6 ** 2
    # on a square lattice (the scenes' start) the count never reaches the capacity
    n = np.arange(-5, 6)
    X, Y = np.meshgrid(n, n)
    assert int(((X ** 2 + Y ** 2) < 16).sum()) - 1 < default_capacity(4.0, 1.0)


def test_solver_results_do_not_depend_on_the_capacity():
    """A jet run where every particle overflows (capacity 4: the grid serves them all), and one
    where some do (capacity 66: list and grid side by side, particles passing from one to the
    other), give the same state as the default list: the same pairs, so the same sums up to the
    last bits (the compiler contracts the arithmetic of the loops differently, and MUSCL's
    refreshed lists may hold a pair that came back within the support out of the grid's order)."""
    from jet_impact import JetImpact
    from taichi_sph.engine.solver import Solver
    args = types.SimpleNamespace(dp=0.04, speed=1.0, t_end=0.01, c0=20.0, h_factor=2.0, beta="new",
                                 eta=3.0, muscl=True, cfl=0.25, beta_stats=False)
    states = []
    for capacity in (0, 4, 66):
        cfg, x, v, rho, kind = JetImpact().build(args)
        cfg.neighbour_capacity = capacity
        s = Solver(cfg, x, v, rho, kind)
        s.initialize()
        code, msg = s.advance(0.01)
        assert code == 0, msg
        st = s.particles.to_numpy()
        states.append((st, dict(s.pairs.statistics(), builds=s.list_builds)))
    (a, sa), (b, sb), (c, sc) = states
    assert sa["overflowing_particles"] == 0 and sb["overflowing_particles"] == len(a["id"])
    # over the run: every particle at every build with capacity 4, none with the default
    assert sa["overflows"] == 0 and sb["overflows"] == len(a["id"]) * sb["builds"]
    assert sc["overflowing_particles"] <= sc["overflows"] < sb["overflows"]
    assert 0.1 * len(a["id"]) < sc["overflowing_particles"] < 0.9 * len(a["id"])  # a mix
    # an overflowing build rebuilds on the classical bound (pair_approach.py), so the lists of the
    # three runs are rebuilt at other steps: their particles are compared by id
    ia = np.argsort(a["id"])
    for other in (b, c):
        io = np.argsort(other["id"])
        for key, scale in (("position", 1.0), ("velocity", 1.0), ("density", 1000.0), ("pressure", 2e4)):
            np.testing.assert_allclose(a[key][ia], other[key][io], rtol=0, atol=1e-12 * scale)


OVERFLOWING_RUN = """
import sys
sys.path.insert(0, sys.argv[1])
from jet_impact import JetImpact
from taichi_sph.run import simulation

class FewSlots(JetImpact):
    def build(self, args):
        cfg, *state = super().build(args)
        cfg.neighbour_capacity = 8  # far fewer than the ~50 candidates: every particle overflows
        return (cfg, *state)

sys.exit(simulation.run(FewSlots(), sys.argv[2:]))
"""


def test_a_run_says_once_that_its_lists_overflowed(tmp_path):
    import json
    import os
    import subprocess
    import sys
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    proc = subprocess.run([sys.executable, "-c", OVERFLOWING_RUN, os.path.join(root, "scenes"), "--dp", "0.04",
                           "--t-end", "0.004", "--snapshot-every", "0.001", "--no-pictures", "--quiet",
                           "--out", str(tmp_path)], capture_output=True, text=True, cwd=root, timeout=600)
    assert proc.returncode == 0, proc.stderr
    said = [line for line in proc.stderr.splitlines() if "grid search" in line]
    assert len(said) == 1 and "more than 8 list candidates" in said[0]  # once, though 5 snapshots saw it
    stats = json.loads((tmp_path / "summary.json").read_text())["neighbour_list"]
    assert stats["capacity"] == 8 and stats["overflows"] >= stats["overflowing_particles"] > 0
