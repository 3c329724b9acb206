"""beta statistics on a hand-checkable pair of particles (the Fig 2 study's collector)."""
import numpy as np
import pytest

from taichi_sph.config import SolverConfig
from taichi_sph.particles import FLUID


_SOLVERS = {}  # one solver (one compilation) per beta kind, reused with new velocities


def _pair_solver(beta, v0, v1, c0=10.0, eta=3.0):
    from taichi_sph.solver import Solver
    if beta not in _SOLVERS:
        dp = 0.1
        x = np.array([[0.0, 0.0], [dp, 0.0]])  # e_01 = (1, 0): U_l = v0_x, U_r = v1_x seen from particle 0
        cfg = SolverConfig(dp=dp, c0=c0, beta=beta, eta=eta, domain_lo=(-1.0, -1.0), domain_hi=(1.0, 1.0),
                           collect_beta_stats=True)
        s = Solver(cfg, x, np.zeros((2, 2)), np.full(2, 1000.0), np.full(2, FLUID))
        s.initialize()
        _SOLVERS[beta] = s
    s = _SOLVERS[beta]
    pid = s.particles.pid.to_numpy()
    v = np.array([v0, v1], dtype=float)[pid]  # the arrays are in cell order
    s.vel.from_numpy(v)  # the states the pair loops read
    return s.beta_statistics()


@pytest.mark.parametrize("beta, v0, v1, expected", [
    ("new", (0.5, 0.0), (2.0, 0.0), 10.0 * 0.5 ** 2 / 10.0 ** 2),   # separating: c0 Ma^2, Ma^2 = 0.25/100
    ("new", (2.0, 0.0), (0.5, 0.0), 0.0),                            # approaching: 0
    ("zhang", (2.0, 0.0), (0.5, 0.0), 3.0 * 1.5),                    # approaching: eta (U_l - U_r)
    ("zhang", (0.5, 0.0), (2.0, 0.0), 0.0),                          # separating: 0
    ("zhang", (9.0, 0.0), (-9.0, 0.0), 10.0),                        # capped at c0
    ("c0", (0.3, 0.7), (-0.1, 0.2), 10.0),
    ("new", (0.5, 3.0), (2.0, -1.0), 0.025),                         # tangential velocity plays no part
])
def test_beta_of_one_pair(beta, v0, v1, expected):
    stats = _pair_solver(beta, v0, v1)
    # both particles see the same pair, so the same beta, once each
    np.testing.assert_allclose(stats["count"], [1, 1])
    for key in ("min", "max", "mean"):
        np.testing.assert_allclose(stats[key], [expected, expected], rtol=1e-12, atol=1e-15)


def test_statistics_are_off_by_default():
    from taichi_sph.solver import Solver
    cfg = SolverConfig(dp=0.1, c0=10.0, domain_lo=(-1.0, -1.0), domain_hi=(1.0, 1.0))
    s = Solver(cfg, np.array([[0.0, 0.0], [0.1, 0.0]]), np.zeros((2, 2)), np.full(2, 1000.0), np.zeros(2))
    assert not hasattr(s, "beta_stats")  # no field, no pass: no cost when off
    with pytest.raises(RuntimeError):
        s.beta_statistics()
