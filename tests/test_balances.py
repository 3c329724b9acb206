"""Balances the solver's rates must satisfy on small patches, at t = 0 (after initialize()):
continuity under uniform compression, the viscous term against the body force in the exact
Poiseuille profile, and the guard's density band. Each checks a figure that a wrong factor,
argument or sign in the physics moves well past its tolerance."""
import os
import sys
import types

import numpy as np
import pytest

from taichi_sph.engine.config import SolverConfig
from taichi_sph.engine.particles import FLUID

RHO0 = 1000.0


def _compressed_patch(integrator, muscl, alpha=2.0, ratio=1.1, nb=20, dp=0.01):
    """A square lattice patch at rho = ratio rho0 (spacing dp / sqrt(ratio), so that the
    particle volume m / rho is the lattice cell), velocity v = -alpha (x - c)."""
    from taichi_sph.engine.solver import Solver
    spacing = dp / np.sqrt(ratio)
    k = (np.arange(nb) + 0.5) * spacing
    gx, gy = np.meshgrid(k, k)
    x = np.column_stack([gx.ravel(), gy.ravel()])
    centre = np.array([0.5 * nb * spacing, 0.5 * nb * spacing])
    v = -alpha * (x - centre)
    cfg = SolverConfig(dp=dp, c0=10.0, rho0=RHO0, beta="c0", muscl=muscl, integrator=integrator,
                       domain_lo=(-0.2, -0.2), domain_hi=(0.4, 0.4))
    solver = Solver(cfg, x, v, np.full(len(x), ratio * RHO0), np.full(len(x), FLUID))
    code, msg = solver.initialize()
    assert code == 0, msg
    d = solver.particles.to_numpy()
    margin = 2 * cfg.h + spacing  # one support and a row from the free edges
    lo, hi = 0.5 * spacing + margin, (nb - 0.5) * spacing - margin
    interior = np.all((d["position"] > lo) & (d["position"] < hi), axis=1)
    return solver, d, interior


@pytest.mark.parametrize("integrator", ["midpoint", "midpoint-split"])
@pytest.mark.parametrize("muscl", [False, True], ids=["first_order", "muscl"])
def test_uniform_compression_density_rate(integrator, muscl):
    """div v = -2 alpha, so eq. (3) must give drho/dt = 2 alpha rho (with rho = 1.1 rho0, not
    rho0) in the interior. Measured (f64): 1 - 6.3e-4 on all 64 interior particles, either
    integrator, with or without MUSCL (the lattice error of the kernel sums); rho0 for rho_i
    would give 1/1.1, i.e. 9 % off."""
    alpha, ratio = 2.0, 1.1
    solver, d, interior = _compressed_patch(integrator, muscl, alpha, ratio)
    assert interior.sum() >= 64
    rate = solver.particles.drho.to_numpy()[interior] / (2 * alpha * d["density"][interior])
    np.testing.assert_allclose(rate, 1.0, atol=0.01)
    # uniform pressure: no acceleration in the interior (eq. 4 with P* = p)
    acc = solver.particles.acc.to_numpy()[interior]
    assert np.max(np.abs(acc)) < 1e-6 * alpha * alpha


def _poiseuille_at_rest_state(dp, beta="zhang", eta=0.0):
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scenes"))
    from poiseuille import Poiseuille
    from taichi_sph.engine.solver import Solver
    scene = Poiseuille()
    args = types.SimpleNamespace(dp=dp, c0=10.0, h_factor=2.0, beta=beta, eta=eta, muscl=False, cfl=0.25,
                                 beta_stats=False, integrator="midpoint")
    cfg, x, v, rho, kind = scene.build(args)
    solver = Solver(cfg, x, v, rho, kind)
    code, msg = solver.initialize()
    assert code == 0, msg
    d = solver.particles.to_numpy()
    return cfg, solver, d


@pytest.mark.parametrize("dp", [0.04, 0.02])
def test_exact_poiseuille_profile_is_steady(dp):
    """u = 4 U y (H - y)/H^2 with g = 8 nu U / H^2: the Morris viscous term nu u'' = -g balances
    the body force, so a_x / g_x = 0 (zhang with eta = 0: beta = 0, and p = 0, so the Riemann
    terms vanish and only viscosity and g remain). Measured (f64): 0.01508 on every particle
    more than a support from the walls, at dp 0.04 and 0.02 alike (the Morris term's
    0.01 h^2 regularisation makes it 1.5 % weak); a viscous term 10 % off gives -0.083 or
    +0.11. (Within a support of the walls the mirrored wall velocity is only an average and
    the balance is off by up to O(1) at t = 0: not tested.)"""
    cfg, solver, d = _poiseuille_at_rest_state(dp)
    fluid = d["kind"] == FLUID
    y = d["position"][fluid, 1]
    ratio = solver.particles.acc.to_numpy()[fluid, 0] / cfg.body_force[0]
    support = 2 * cfg.h
    interior = (y > support) & (y < 1.0 - support)
    assert interior.sum() >= 60
    assert abs(ratio[interior].mean()) < 0.04, ratio[interior].mean()
    assert np.ptp(ratio[interior]) < 1e-6  # the lattice is uniform there: one value
    # and nothing across the channel
    assert np.max(np.abs(solver.particles.acc.to_numpy()[fluid, 1])) < 1e-9


def test_density_band_guard():
    """The guard trips exactly when |rho/rho0 - 1| exceeds density_band."""
    from taichi_sph.engine.solver import DENSITY_OUT_OF_BAND, OK, Solver
    x = np.array([[0.0, 0.0], [0.05, 0.0], [0.0, 0.05]])
    results = {}
    solver = None  # one compilation: density_band is a run-time value, each case a restart
    for ratio, band in ((1.4, 0.5), (1.6, 0.5), (0.55, 0.5), (0.45, 0.5), (1.25, 0.2)):
        cfg = SolverConfig(dp=0.05, c0=10.0, rho0=RHO0, domain_lo=(-1.0, -1.0), domain_hi=(1.0, 1.0),
                           density_band=band)
        state = (x, np.zeros((3, 2)), np.full(3, ratio * RHO0), np.full(3, FLUID))
        if solver is None:
            solver = Solver(cfg, *state)
        else:
            solver.restart(cfg, *state)
        results[ratio, band] = solver.initialize()
    assert results[1.4, 0.5] == (OK, None) and results[0.55, 0.5] == (OK, None)
    for key in ((1.6, 0.5), (0.45, 0.5), (1.25, 0.2)):
        code, msg = results[key]
        assert code == DENSITY_OUT_OF_BAND and "density outside the sane band" in msg, (key, msg)
