"""tools/bench/baseline_solver.py solves the same problem as the package's Solver (so that the
speed-up tools/bench/bench.py reports compares like with like).

Tolerance. The integrators differ (the package: its midpoint leapfrog, one fused pair loop a
step, or position Verlet; the baseline: symplectic predictor-corrector, two force evaluations a
step), all second order, so they agree up to the time-discretisation error, not bitwise.
Measured on jets dp = 0.04, t = 0.01 s, beta = new (f64, CPU), max p/(rho0 c0 U) from the final
density, and the relative L2 difference of the pressure fields (particles matched by id):

                   baseline  package midpoint    package verlet    midpoint: cfl/2 vs cfl
    first order    1.1578    1.1513 (0.6 %)     1.1359 (1.9 %)    0.7 %
    MUSCL          1.1811    1.1604 (1.8 %)     1.1622 (1.6 %)    2.3 %
    field L2 diff            1.0 % / 2.2 %      1.7 % / 1.5 %

At cfl/2 baseline and package move towards each other (0.14 % and 0.43 % apart), as two
consistent schemes converging to one solution must. The differences are thus no larger than the
package's own sensitivity to dt; 5 % on the maximum (about twice the worst observed) and 6 % on
the field are allowed.
"""
import os
import sys
import types

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tools"))

P_REF = 1000.0 * 20.0 * 1.0  # rho0 c0 U


def _args(muscl):
    return types.SimpleNamespace(dp=0.04, speed=1.0, t_end=0.01, c0=20.0, h_factor=2.0, beta="new",
                                 eta=3.0, muscl=muscl, cfl=0.25)


def _eos(cfg, rho):
    return cfg.c0 ** 2 * (rho - cfg.rho0) / P_REF


@pytest.fixture(scope="module", params=[False, True], ids=["first_order", "muscl"])
def pair(request):
    from baseline_solver import BaselineSolver
    from jet_impact import JetImpact
    from taichi_sph.engine.solver import Solver
    muscl = request.param
    cfg, x, v, rho, kind = JetImpact().build(_args(muscl))
    pkg = Solver(cfg, x, v, rho, kind)
    pkg.initialize()
    # neighbour sets at t = 0 (identical positions): the baseline's cell list finds the same pairs
    import taichi as ti
    cnt = ti.field(ti.i32, pkg.n)
    pkg.grid.count_neighbours(cnt)
    pkg_counts = np.empty(pkg.n, dtype=np.int64)
    pkg_counts[pkg.particles.pid.to_numpy()] = cnt.to_numpy()
    code, msg = pkg.advance(0.01)
    assert code == 0, msg
    base = BaselineSolver(cfg, x, v, rho, kind)
    base.initialize()
    base_counts = base.count_neighbours()
    base.advance(0.01)
    d = pkg.particles.to_numpy()
    order = np.argsort(d["id"])
    return {"cfg": cfg, "pkg_counts": pkg_counts, "base_counts": base_counts, "pkg": pkg, "base": base,
            "p_pkg": _eos(cfg, d["density"][order]), "v_pkg": d["velocity"][order],
            "p_base": _eos(cfg, base.particles_numpy()["density"]),
            "v_base": base.particles_numpy()["velocity"]}


def test_same_neighbours(pair):
    assert np.array_equal(pair["pkg_counts"], pair["base_counts"])
    # support 2h = 4 dp: about pi 4^2 - 1 = 49 in the bulk, fewer at the free surface of small jets
    assert 30 < pair["base_counts"].mean() < 50


def test_same_end_time_and_steps(pair):
    pkg, base = pair["pkg"], pair["base"]
    assert base.time == pytest.approx(0.01, rel=1e-12) and pkg.time == pytest.approx(0.01, rel=1e-12)
    assert abs(base.steps - pkg.steps) <= 1 and base.steps > 5


def test_max_pressure_agrees(pair):
    p_pkg, p_base = pair["p_pkg"].max(), pair["p_base"].max()
    assert 1.0 < p_pkg < 1.4  # the acoustic impact, with its start-up overshoot
    assert abs(p_base / p_pkg - 1) < 0.05, (p_base, p_pkg)


def test_pressure_field_agrees(pair):
    p_pkg, p_base = pair["p_pkg"], pair["p_base"]
    assert np.linalg.norm(p_base - p_pkg) / np.linalg.norm(p_pkg) < 0.06


def test_baseline_conserves_momentum(pair):
    cfg, v = pair["cfg"], pair["v_base"]
    momentum = cfg.mass * v.sum(axis=0)
    scale = cfg.mass * np.abs(v).sum()
    assert np.all(np.abs(momentum) < 1e-10 * scale), momentum
    assert np.all(np.isfinite(v))


@pytest.mark.parametrize("beta", ["c0", "zhang", "new"])
@pytest.mark.parametrize("muscl", [False, True], ids=["first_order", "muscl"])
def test_rates_agree_on_a_disordered_state(beta, muscl):
    """Both solvers' dv/dt and drho/dt (eqs 1-4, the beta forms, MUSCL) on one state: jittered
    positions, a random density (so p varies) and random velocities (approaching and separating
    pairs). The baseline's physics is written apart from the package's, so this catches a wrong
    sign, factor or argument in either; they agree to round-off (measured: within 7e-16 of the
    largest rate, f64, every case)."""
    from baseline_solver import BaselineSolver
    from jet_impact import JetImpact
    from taichi_sph.engine.solver import Solver
    args = _args(muscl)
    args.beta, args.eta = beta, 0.7
    cfg, x, v, rho, kind = JetImpact().build(args)
    rng = np.random.default_rng(11)
    x = x + 0.1 * cfg.dp * rng.standard_normal(x.shape)
    v = v + 0.5 * rng.standard_normal(v.shape)
    rho = rho * (1.0 + 0.002 * rng.standard_normal(rho.shape))
    pkg = Solver(cfg, x, v, rho, kind)
    assert pkg.initialize()[0] == 0
    order = np.argsort(pkg.particles.pid.to_numpy())
    acc_pkg, drho_pkg = pkg.particles.acc.to_numpy()[order], pkg.particles.drho.to_numpy()[order]
    base = BaselineSolver(cfg, x, v, rho, kind)
    base.initialize()
    acc_base, drho_base = base.acc.to_numpy(), base.drho.to_numpy()
    assert np.abs(acc_pkg).max() > 1.0 and np.abs(drho_pkg).max() > 1.0  # the state is far from rest
    np.testing.assert_allclose(acc_base, acc_pkg, rtol=0, atol=1e-10 * np.abs(acc_pkg).max())
    np.testing.assert_allclose(drho_base, drho_pkg, rtol=0, atol=1e-10 * np.abs(drho_pkg).max())
