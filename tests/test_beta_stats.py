"""beta statistics on a hand-checkable pair of particles (the Fig 2 study's collector).

The statistics are recorded by the force loop itself (the beta eq. 2 used), so these expected
values also pin the force path's beta call: U_l and U_r swapped there would show as zhang
acting on the separating pair below and new on the approaching one."""
import numpy as np
import pytest

from taichi_sph.engine.config import SolverConfig
from taichi_sph.engine.particles import FLUID


_SOLVERS = {}  # one solver (one compilation) per beta kind, reused with new velocities


X_PAIR = np.array([[0.0, 0.0], [0.1, 0.0]])  # e_01 = (1, 0): U_l = v0_x, U_r = v1_x seen from particle 0


def _solver(beta, c0=10.0, eta=3.0, integrator="midpoint"):
    from taichi_sph.engine.solver import Solver
    key = (beta, integrator)
    if key not in _SOLVERS:
        cfg = SolverConfig(dp=0.1, c0=c0, beta=beta, eta=eta, domain_lo=(-1.0, -1.0), domain_hi=(1.0, 1.0),
                           collect_beta_stats=True, integrator=integrator)
        _SOLVERS[key] = Solver(cfg, X_PAIR, np.zeros((2, 2)), np.full(2, 1000.0), np.full(2, FLUID))
    return _SOLVERS[key]


def _pair_solver(beta, v0, v1, integrator="midpoint"):
    s = _solver(beta, integrator=integrator)
    s.particles.load(X_PAIR, np.array([v0, v1], dtype=float), np.full(2, 1000.0), np.full(2, FLUID))
    s.initialize()  # a zero-length step: the force loop runs at exactly these states
    pid = s.particles.pid.to_numpy()
    stats = s.beta_statistics()
    return {k: a[np.argsort(pid)] for k, a in stats.items()}


PAIRS = [
    ("new", (0.5, 0.0), (2.0, 0.0), 10.0 * 0.5 ** 2 / 10.0 ** 2),   # separating: c0 Ma^2, Ma^2 = 0.25/100
    ("new", (2.0, 0.0), (0.5, 0.0), 0.0),                            # approaching: 0
    ("zhang", (2.0, 0.0), (0.5, 0.0), 3.0 * 1.5),                    # approaching: eta (U_l - U_r)
    ("zhang", (0.5, 0.0), (2.0, 0.0), 0.0),                          # separating: 0
    ("zhang", (9.0, 0.0), (-9.0, 0.0), 10.0),                        # capped at c0
    ("c0", (0.3, 0.7), (-0.1, 0.2), 10.0),
    ("new", (0.5, 3.0), (2.0, -1.0), 0.025),                         # tangential velocity plays no part
]
# verlet records in its momentum loop, symplectic in its corrector's rates loop
CASES = [p + ("midpoint",) for p in PAIRS] + [PAIRS[i] + (integ,) for i in (0, 2) for integ in ("midpoint-split", "symplectic")]


@pytest.mark.parametrize("beta, v0, v1, expected, integrator", CASES)
def test_beta_of_one_pair(beta, v0, v1, expected, integrator):
    stats = _pair_solver(beta, v0, v1, integrator)
    # both particles see the same pair, so the same beta, once each
    np.testing.assert_allclose(stats["count"], [1, 1])
    for key in ("min", "max", "mean"):
        np.testing.assert_allclose(stats[key], [expected, expected], rtol=1e-12, atol=1e-15)


def test_statistics_are_off_by_default():
    from taichi_sph.engine.solver import Solver
    cfg = SolverConfig(dp=0.1, c0=10.0, domain_lo=(-1.0, -1.0), domain_hi=(1.0, 1.0))
    s = Solver(cfg, np.array([[0.0, 0.0], [0.1, 0.0]]), np.zeros((2, 2)), np.full(2, 1000.0), np.zeros(2))
    assert not hasattr(s, "beta_stats")  # no field, no recording code: no cost when off
    assert not hasattr(s, "recording_beta") and not hasattr(s, "RateRecordingAcc")
    assert "lo" not in s.RateAcc.members
    with pytest.raises(RuntimeError):
        s.beta_statistics()


def test_statistics_are_those_of_the_step_forces():
    """After a real step the statistics hold the beta of the step's force evaluation: at the
    midpoint's mid-step states (x^h = x^0 + dt/2 v^0, v^h = v^0 + dt/2 a^0), not at the end
    state. The pair shears past itself (tangential 4 m/s, dt = 0.01 s), so e_ij turns by ~10
    degrees over the step and the end state's U_l - U_r differs by ~25 %."""
    c0, eta, dt = 10.0, 3.0, 0.01
    s = _solver("zhang", c0=c0, eta=eta)
    v0 = np.array([[1.0, 2.0], [-1.0, -2.0]])
    s.particles.load(X_PAIR, v0, np.full(2, 1000.0), np.full(2, FLUID))
    s.initialize()
    order = np.argsort(s.particles.pid.to_numpy())
    a0 = s.particles.acc.to_numpy()[order]
    s.step(dt)
    xh = X_PAIR + 0.5 * dt * v0
    vh = v0 + 0.5 * dt * a0
    e = (xh[1] - xh[0]) / np.linalg.norm(xh[1] - xh[0])
    expected = min(eta * max(vh[0] @ e - vh[1] @ e, 0.0), c0)
    x1 = s.particles.x.to_numpy()[order]
    e1 = (x1[1] - x1[0]) / np.linalg.norm(x1[1] - x1[0])
    at_end = min(eta * max(vh[0] @ e1 - vh[1] @ e1, 0.0), c0)
    assert abs(at_end / expected - 1) > 0.1  # the check below can tell the two apart
    stats = s.beta_statistics()
    np.testing.assert_allclose(stats["mean"], [expected, expected], rtol=1e-12)
    np.testing.assert_allclose(stats["count"], [1, 1])


@pytest.mark.parametrize("muscl", [False, True])
def test_statistics_count_the_pairs_within_the_support_only(muscl):
    """First order, the force loop also runs over the lists' candidates up to the skin beyond
    the support (their terms vanish there); the statistics must not count them. A pair 1.05
    supports apart is such a candidate (skin 0.5 dp = 0.125 support); one 0.95 apart a pair."""
    from taichi_sph.physics.kernel import SUPPORT_FACTOR
    from taichi_sph.engine.solver import Solver
    s = None  # one compilation, restarted for the second pair (Solver.restart: a new solver's state)
    for gap, expected in ((1.05, 0), (0.95, 1)):
        cfg = SolverConfig(dp=0.1, c0=10.0, beta="zhang", domain_lo=(-1.0, -1.0), domain_hi=(1.0, 1.0),
                           collect_beta_stats=True, muscl=muscl, neighbour_skin=0.5)
        support = SUPPORT_FACTOR * cfg.h
        assert cfg.neighbour_skin * cfg.dp > 0.05 * support
        x = np.array([[0.0, 0.0], [gap * support, 0.0]])
        state = (x, np.array([[1.0, 0.0], [-1.0, 0.0]]), np.full(2, 1000.0), np.full(2, FLUID))
        if s is None:
            s = Solver(cfg, *state)
        else:
            s.restart(cfg, *state)
        s.initialize()
        np.testing.assert_array_equal(s.beta_statistics()["count"], [expected, expected])


@pytest.mark.parametrize("integrator", ["midpoint", "midpoint-split", "symplectic"])
def test_advance_records_its_last_step_alone(integrator):
    """advance() records the statistics on its last step only (recording costs 3x a first-order
    rates loop): the state and the statistics at its end are those of a solver that records
    every step, and only the last step records. Not bitwise: the recording pair loop is compiled
    apart (it does not vectorise), so its sums round otherwise in the last bit."""
    from taichi_sph.engine.solver import Solver
    rng = np.random.default_rng(7)
    g = np.arange(8) * 0.1
    x = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2) + 0.02 * rng.standard_normal((64, 2))
    v = rng.standard_normal((64, 2))
    cfg = SolverConfig(dp=0.1, c0=10.0, beta="zhang", eta=1.0, domain_lo=(-2.0, -2.0), domain_hi=(3.0, 3.0),
                       collect_beta_stats=True, integrator=integrator)
    # one solver (one compilation): the run recording every step, then, restarted (Solver.restart:
    # bitwise a new solver's run), the run as advance() records it
    s = Solver(cfg, x, v, np.full(64, 1000.0), np.full(64, FLUID))
    record_next = s._record_beta_next
    flags = []
    out = []
    for every in (True, False):
        if every:
            s._record_beta_next = lambda record: record_next(True)
        else:
            s.restart(cfg, x, v, np.full(64, 1000.0), np.full(64, FLUID))
            s._record_beta_next = lambda record: (flags.append(record), record_next(record))
        s.initialize()
        flags.clear()
        assert s.advance(0.02)[0] == 0
        order = np.argsort(s.particles.pid.to_numpy())
        out.append((s.particles.x.to_numpy()[order], {k: a[order] for k, a in s.beta_statistics().items()}))
    assert len(flags) >= 5 and flags == [False] * (len(flags) - 1) + [True]
    (x_every, st_every), (x_last, st_last) = out
    np.testing.assert_allclose(x_every, x_last, rtol=0, atol=1e-15)
    assert np.sum(st_last["count"]) > 64 and np.ptp(st_last["mean"]) > 0.1  # pairs were recorded, not all alike
    for k in st_every:
        np.testing.assert_allclose(st_every[k], st_last[k], rtol=1e-12, atol=1e-12, err_msg=k)
