"""The blocks' bound on how much closer two particles have come since the lists' build
(pair_approach.py), against displacements set by hand, and the lists it keeps alive: a flow
moving in one piece outlives the classical bound (2 max|d| < skin) with no pair missed."""
import numpy as np
import pytest

from taichi_sph.physics.kernel import SUPPORT_FACTOR
from test_verlet_lists import DP, ListProbe, brute_force_pairs, make_solver, scattered_block


def displaced(s, d):
    """Positions x_built + d (d: n x 2), then the guard's launch, which sets the bound."""
    s.particles.x.from_numpy(s.pairs.x_built.to_numpy() + d)
    s.check()
    return s._approach, 2.0 * np.sqrt(s._displacement2)


def block_of(s, positions):
    """The block (bx, by) of each built position."""
    g, a = s.grid, s.approach
    cx = np.clip(np.floor((positions[:, 0] - g.lo[0]) / g.cell_w[0]).astype(int), 0, g.nx - 1)
    cy = np.clip(np.floor((positions[:, 1] - g.lo[1]) / g.cell_w[1]).astype(int), 0, g.ny - 1)
    return np.minimum(cx // a.m, a.nbx - 1), np.minimum(cy // a.m, a.nby - 1)


def test_the_bound_is_the_widest_difference_of_displacements_by_hand():
    """Uniform d0: 0 (to round-off) where 2 max|d| is 2 |d0|; one particle further by (0.3, -0.4) mm:
    exactly 0.5 mm, the box of its block; two particles of blocks not adjacent, one +a, one -a,
    the rest still: a (each against its still neighbours), not 2a; boxes of adjacent blocks
    compared component by component."""
    rng = np.random.default_rng(5)
    x, v = scattered_block(rng, n_side=30, speed=0.0)
    s = make_solver(x, v, skin=0.3)
    assert s.initialize()[0] == 0
    n = s.n
    d0 = np.array([1.0e-3, 2.0e-3])
    approach, twice_d = displaced(s, np.tile(d0, (n, 1)))
    assert approach < 1e-15 and twice_d == pytest.approx(2 * np.linalg.norm(d0), rel=1e-12)
    d = np.tile(d0, (n, 1))
    d[17] += [3.0e-4, -4.0e-4]
    approach, _ = displaced(s, d)
    assert approach == pytest.approx(5.0e-4, rel=1e-9)
    built = s.pairs.x_built.to_numpy()
    bx, by = block_of(s, built)
    a_, b_ = np.argmin(built.sum(1)), np.argmax(built.sum(1))  # opposite corners of the block
    assert max(abs(bx[a_] - bx[b_]), abs(by[a_] - by[b_])) >= 2, "the corners' blocks must not be adjacent"
    a = 7.0e-4
    d = np.zeros((n, 2))
    d[a_], d[b_] = [a, 0.0], [-a, 0.0]
    approach, twice_d = displaced(s, d)
    assert approach == pytest.approx(a, rel=1e-9) and twice_d == pytest.approx(2 * a, rel=1e-9)
    # two blocks side by side: (-a, -a) and (a, -a) in one, (-a, a) in the next; its boxes
    # [(-a, -a), (a, 0)] and [(-a, 0), (0, a)] differ by at most (2a, 2a) a component: 2 sqrt(2) a
    # (one block's box alone: sqrt(5) a; the largest pair, (a, -a) against (-a, a): 2 sqrt(2) a too)
    first = np.flatnonzero((bx == bx[a_]) & (by == by[a_]))
    second = np.flatnonzero((bx == bx[a_] + 1) & (by == by[a_]))
    assert len(first) >= 2 and len(second) >= 1
    d = np.zeros((n, 2))
    d[first[0]], d[first[1]], d[second[0]] = [-a, -a], [a, -a], [-a, a]
    approach, _ = displaced(s, d)
    assert approach == pytest.approx(2 * np.sqrt(2) * a, rel=1e-9)


@pytest.mark.parametrize("muscl", [False, True])
def test_a_flow_in_one_piece_outlives_the_classical_bound_and_misses_no_pair(muscl):
    """A block moving at 16 m/s with random velocities up to 1 m/s on top: at every pair loop's
    stage the lists hand each particle exactly the brute-force neighbours, and they live on past
    2 max|d| = skin, where the classical test would have rebuilt them (about every step here)."""
    rng = np.random.default_rng(11)
    x, v = scattered_block(rng, speed=1.0)
    v = v + np.array([16.0, 0.0])
    s = make_solver(x, v, skin=0.3, muscl=muscl)
    probe = ListProbe(s)
    support = SUPPORT_FACTOR * s.cfg.h
    checked = []

    def check_stage(*args, _original=s.integrator._rates_and_update):
        got, listed = probe.pairs()
        pos, pid = s.particles.x.to_numpy(), s.particles.pid.to_numpy()
        count, pid_sum = brute_force_pairs(pos, pid, support)
        assert np.array_equal(got[:, 0], count) and np.array_equal(got[:, 1], pid_sum), len(checked)
        assert np.array_equal(listed[:, 0], count) and np.array_equal(listed[:, 1], pid_sum), len(checked)
        checked.append(int(count.sum()))
        return _original(*args)
    s.integrator._rates_and_update = check_stage
    assert s.initialize()[0] == 0
    builds0, outlived = s.list_builds, 0
    for _ in range(30):
        s.step(s.time_step())
        assert s._verdict()[0] == 0
        outlived += 2.0 * np.sqrt(s._displacement2) > s.skin
    assert len(checked) >= 30 and min(checked) > 0
    assert outlived >= 10, outlived
    assert s.list_builds - builds0 <= 10, s.list_builds - builds0
