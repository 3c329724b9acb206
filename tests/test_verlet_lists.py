"""Neighbour lists with a skin (Verlet lists, SolverConfig.neighbour_skin): no pair closer than
the support is ever missed at any stage of a step, under fast motion too; the lists are reused
(rebuilt only when the displacement says so); the physics is that of lists rebuilt every step
to round-off, and exactly that with no skin."""
import numpy as np
import pytest
import taichi as ti

from taichi_sph.engine.config import SolverConfig
from taichi_sph.physics.kernel import SUPPORT_FACTOR, wendland_c2
from taichi_sph.engine.particles import FLUID

DP, C0, RHO0 = 0.01, 20.0, 1000.0


@ti.data_oriented
class ListProbe:
    """Per particle: how many neighbours the lists hand to a pair loop, and the sum of their pids."""

    def __init__(self, solver):
        self.s = solver
        self.out = ti.Vector.field(2, ti.i32, solver.n)
        self.listed = ti.Vector.field(2, ti.i32, solver.n)  # the same through for_each_listed, within the support

    @ti.func
    def _task(self, i, j, r_ij, r, acc: ti.template()):
        acc += ti.Vector([1, self.s.particles.pid[j]])

    @ti.func
    def _listed_task(self, i, j, r_ij, r, acc: ti.template()):
        # a physics task sees the skin's candidates too, and weighs them by W = 0: count only W > 0
        if wendland_c2(r, self.s.h) > 0.0:
            acc += ti.Vector([1, self.s.particles.pid[j]])

    @ti.kernel
    def _run(self):
        for i in range(self.s.n):
            acc = ti.Vector([0, 0])
            self.s.pairs.for_each_neighbour(i, self._task, acc)
            self.out[i] = acc
            acc2 = ti.Vector([0, 0])
            self.s.pairs.for_each_listed(i, self._listed_task, acc2)
            self.listed[i] = acc2

    def pairs(self):
        self._run()
        return self.out.to_numpy(), self.listed.to_numpy()


def brute_force_pairs(x, pid, support):
    """(count, sum of neighbour pids) per particle, from all pair distances."""
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    near = (d < support) & ~np.eye(len(x), dtype=bool)
    return near.sum(axis=1), (near * pid[None, :]).sum(axis=1)


SPEED = 8.0  # [m/s] U/c0 = 0.4


def scattered_block(rng, n_side=20, speed=SPEED):
    """A block of fluid with jittered positions and random velocities up to `speed`: pairs
    approach and separate at up to 2 speed, a good part of the skin every step."""
    g = (np.arange(n_side) + 0.5) * DP
    gx, gy = np.meshgrid(g, g, indexing="ij")
    x = np.column_stack([gx.ravel(), gy.ravel()]) + rng.uniform(-0.2, 0.2, (n_side * n_side, 2)) * DP
    angle = rng.uniform(0, 2 * np.pi, len(x))
    v = speed * rng.uniform(0.2, 1.0, len(x))[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    return x, v


def make_solver(x, v, skin, integrator="midpoint", cfl=0.25, muscl=False):
    from taichi_sph.engine.solver import Solver
    cfg = SolverConfig(dp=DP, c0=C0, rho0=RHO0, domain_lo=(-0.5, -0.5), domain_hi=(0.7, 0.7),
                       integrator=integrator, neighbour_skin=skin, density_band=0.9, cfl=cfl, muscl=muscl)
    n = len(x)
    return Solver(cfg, x, v, np.full(n, RHO0), np.full(n, FLUID))


@pytest.mark.parametrize("integrator,muscl", [("midpoint", False), ("symplectic", False), ("midpoint", True),
                                              ("symplectic", True)])
def test_no_pair_inside_the_support_is_missed_under_fast_motion(integrator, muscl):
    """At every stage where a pair loop runs (midpoint: x^h; symplectic: x^n and x^h), the
    lists hand each particle exactly the neighbours a brute-force search finds: through the
    exact traversal, and through the physics' (all candidates, or with MUSCL the refreshed
    ones) counting the pairs with W > 0."""
    rng = np.random.default_rng(3)
    x, v = scattered_block(rng, speed=SPEED)
    # each particle drifts up to dt/2 |v| = 0.07 dp to a stage, half of skin/2: lists last ~2 steps
    s = make_solver(x, v, skin=0.3, integrator=integrator, muscl=muscl)
    assert s.pairs.refreshed == muscl
    probe = ListProbe(s)
    support = SUPPORT_FACTOR * s.cfg.h
    checked = []

    def check_stage():
        got, listed = probe.pairs()
        pos, pid = s.particles.x.to_numpy(), s.particles.pid.to_numpy()
        count, pid_sum = brute_force_pairs(pos, pid, support)
        assert np.array_equal(got[:, 0], count), f"missed or extra pairs at stage {len(checked)}"
        assert np.array_equal(got[:, 1], pid_sum)
        assert np.array_equal(listed[:, 0], count) and np.array_equal(listed[:, 1], pid_sum)
        checked.append(int(count.sum()))

    kernels = ("_rates_and_update",) if integrator == "midpoint" else ("_predictor", "_corrector")
    for name in kernels:  # check right before each pair loop of the step, at its positions
        original = getattr(s.integrator, name)

        def wrapped(*args, _original=original):
            check_stage()
            return _original(*args)
        setattr(s.integrator, name, wrapped)
    code, msg = s.initialize()
    assert code == 0, msg
    builds0 = s.list_builds
    steps = 30
    for _ in range(steps):
        s.step(s.time_step())
        code, msg = s._verdict()
        assert code == 0, msg
    rebuilds = s.list_builds - builds0
    assert 2 <= rebuilds < steps * len(kernels), rebuilds  # the skin is used, and outrun often
    assert len(checked) >= steps * len(kernels) and min(checked) > 0


def test_lists_are_reused_and_the_physics_is_that_of_every_step_lists():
    """Slow flow: the lists last several steps; positions, velocities and densities agree with
    lists rebuilt every step (skin 0) to round-off after 40 steps."""
    rng = np.random.default_rng(8)
    x, v = scattered_block(rng, speed=0.5)
    runs = {}
    for skin in (0.0, 0.3):
        s = make_solver(x, v, skin)
        assert s.initialize()[0] == 0
        b0 = s.list_builds
        for _ in range(40):
            s.step(s.time_step())
        assert s._verdict()[0] == 0
        d = s.particles.to_numpy()
        order = np.argsort(d["id"])
        runs[skin] = ({k: d[k][order] for k in ("position", "velocity", "density")}, s.list_builds - b0)
    assert runs[0.0][1] == 40
    assert runs[0.3][1] <= 10, runs[0.3][1]  # 0.5 m/s, dt ~ 4e-4 s: 0.02 dp a step against 0.15 dp
    for k in ("position", "velocity", "density"):
        scale = np.max(np.abs(runs[0.0][0][k])) or 1.0
        assert np.max(np.abs(runs[0.3][0][k] - runs[0.0][0][k])) < 1e-10 * scale, k


def test_rebuild_criterion_counts_the_drift_to_the_stage():
    """Rebuild when a pair may have closed in by the skin (hand-computed: skin 0.3 dp = 3 mm):
    by min(2 max|x - x_built|, the blocks' bound) + dt max|v|. Particles moving apart (bound 2 mm):
    2.0 + 0.8 mm stays, 2.0 + 1.2 mm rebuilds, 3.2 mm rebuilds; moving together (bound 0.2 mm), 2 mm
    each stays, until 2 max|d| + dt max|v| passes far_gap (pairs of blocks not adjacent), or the
    last build overflowed (its grid wants the classical bound); no skin always rebuilds."""
    rng = np.random.default_rng(1)
    x, v = scattered_block(rng, n_side=4, speed=0.0)
    s = make_solver(x, v, skin=0.3)
    s.initialize()
    dt = 1e-4
    s._displacement2, s._approach = 1.0e-3 ** 2, 2.0e-3
    s._v_max2 = 8.0 ** 2  # dt |v| = 0.8 mm
    assert not s._list_needs_rebuild(dt)
    s._v_max2 = 12.0 ** 2  # 1.2 mm
    assert s._list_needs_rebuild(dt)
    s._v_max2 = 0.0
    s._displacement2, s._approach = 1.6e-3 ** 2, 3.2e-3
    assert s._list_needs_rebuild(dt)
    s._approach = 0.2e-3  # the same displacements, nearly in one piece
    assert not s._list_needs_rebuild(dt)
    s._build_overflowed = True
    assert s._list_needs_rebuild(dt)
    s._build_overflowed = False
    far = s.approach.far_gap  # a block, 8 cells of (support + skin)/4 or a little more, less the support
    support = SUPPORT_FACTOR * s.cfg.h
    assert 2 * (support + 0.3 * DP) - support <= far < 1.05 * (2 * (support + 0.3 * DP) - support)
    s._displacement2 = (0.501 * far) ** 2
    assert s._list_needs_rebuild(dt)
    s._displacement2 = (0.49 * far) ** 2
    assert not s._list_needs_rebuild(dt)
    # the symplectic corrector's stage after a rebuild at x^n: dt/2 |v| alone against skin/2
    s._v_max2 = 20.0 ** 2  # 1.0 mm
    assert not s._half_step_needs_rebuild(dt, True)
    assert not s._half_step_needs_rebuild(4 * dt, False)  # not rebuilt: vouched for at the start
    assert s._half_step_needs_rebuild(4 * dt, True)      # 4 mm
    s0 = make_solver(x, v, skin=0.0)
    s0.initialize()
    assert s0._list_needs_rebuild(dt) and s0._half_step_needs_rebuild(dt, False)


def test_skin_is_refused_out_of_range():
    from taichi_sph.engine.config import ConfigError
    for bad in (-0.1, -2.0, 3.0, float("nan")):  # (-1 alone asks for this CPU's skin)
        with pytest.raises(ConfigError, match="neighbour_skin"):
            SolverConfig(dp=DP, c0=C0, domain_lo=(0, 0), domain_hi=(1, 1), neighbour_skin=bad).validate()
