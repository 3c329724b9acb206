"""Kernel-gradient-corrected MUSCL gradients of the solver (Solver._gradients, docs/scheme.md §3)."""
import math

import numpy as np
import pytest

from taichi_sph.engine.config import SolverConfig
from taichi_sph.engine.particles import FLUID
from taichi_sph.engine.solver import Solver

DP = 0.01
NB = 20  # particles per side of the block
RHO0 = 1000.0
A_P = np.array([1234.0, -567.0])          # grad p
P0 = 250.0
G_V = np.array([[0.8, -1.7], [2.3, 0.45]])  # G[a, b] = d v_a / d x_b
V0 = np.array([0.1, -0.2])


def _w_dwdr(r, h):
    q = r / h
    dw = np.where(q < 2, -7.0 / (4 * math.pi * h ** 3) * 5 * q * (1 - q / 2) ** 3, 0.0)
    return dw


def _pair_density(solver):
    """The density field the pair loops read (the mid-step state of the midpoint integrator where
    the solver has one, else rho)."""
    return getattr(solver, "dens", solver.particles.rho)


def _set_velocity(solver, v):
    """Writes v into the velocity and, where the solver has one, the mid-step velocity the pair
    loops read (they are equal after a zero-length start stage)."""
    solver.particles.v.from_numpy(v)
    vel = getattr(solver, "vel", solver.particles.v)
    if vel is not solver.particles.v:
        vel.from_numpy(v)


@pytest.fixture(scope="module")
def setup():
    rng = np.random.default_rng(12345)
    k = np.arange(NB)
    gx, gy = np.meshgrid((k + 0.5) * DP, (k + 0.5) * DP)
    x0 = np.column_stack([gx.ravel(), gy.ravel()])
    x0 = x0 + rng.uniform(-0.1 * DP, 0.1 * DP, x0.shape)
    n = len(x0)
    rho = RHO0 * (1.0 + 0.002 * rng.standard_normal(n))  # non-uniform volumes m/rho
    cfg = SolverConfig(dp=DP, c0=10.0, domain_lo=(-0.5, -0.5), domain_hi=(0.7, 0.7), rho0=RHO0,
                       muscl=True, beta="c0")
    solver = Solver(cfg, x0, np.zeros((n, 2)), rho, np.full(n, FLUID))
    solver._start_stage(0.0, True)  # bins and permutes by cell
    P = solver.particles
    x = P.x.to_numpy()
    p = P0 + x @ A_P
    v = V0 + x @ G_V.T
    P.p.from_numpy(p)
    _set_velocity(solver, v)
    solver._gradients()
    out = dict(solver=solver, x=x, p=p, v=v, rho=_pair_density(solver).to_numpy(), h=cfg.h, mass=cfg.mass,
               grad_p=P.grad_p.to_numpy(), grad_v=P.grad_v.to_numpy(), corr=P.correction.to_numpy())
    lo, hi = 0.5 * DP, (NB - 0.5) * DP  # lattice edges of the block
    margin = 4 * DP + 0.1 * DP
    out["interior"] = np.all((x > lo + margin) & (x < hi - margin), axis=1)
    return out


def _numpy_sums(s):
    """Plain (uncorrected) difference-form sums and the moment matrix, in numpy."""
    x, p, v, rho, h, m = s["x"], s["p"], s["v"], s["rho"], s["h"], s["mass"]
    rij = x[:, None, :] - x[None, :, :]          # r_i - r_j
    r = np.linalg.norm(rij, axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where((r > 0) & (r < 2 * h), _w_dwdr(r, h) / r, 0.0)
    gw = f[..., None] * rij                       # grad_i W_ij
    vol = m / rho
    M = np.einsum("j,ija,ijb->iab", vol, -rij, gw)
    gp = np.einsum("j,ij,ija->ia", vol, p[None, :] - p[:, None], gw)
    gv = np.einsum("j,ija,ijb->iab", vol, v[None, :, :] - v[:, None, :], gw)
    return M, gp, gv


def test_interior_block_is_meaningful(setup):
    assert setup["interior"].sum() >= 100
    assert setup["solver"].grid.outside[None] == 0


def test_corrected_gradients_exact_for_linear_fields(setup):
    inter = setup["interior"]
    gp = setup["grad_p"][inter]
    gv = setup["grad_v"][inter]
    err_p = np.max(np.linalg.norm(gp - A_P, axis=1)) / np.linalg.norm(A_P)
    err_v = np.max(np.linalg.norm(gv - G_V, axis=(1, 2))) / np.linalg.norm(G_V)
    assert err_p < 1e-8, err_p
    assert err_v < 1e-8, err_v


def test_correction_also_exact_near_the_edge_when_applied(setup):
    """The correction is exact wherever the moment matrix was inverted (det > 0.1), even with a
    truncated support; elsewhere the plain sum is kept."""
    M, gp_plain, gv_plain = _numpy_sums(setup)
    det = np.linalg.det(M)
    applied = det > 0.1
    assert applied.sum() > setup["interior"].sum()  # some edge particles are corrected too
    gp = setup["grad_p"]
    np.testing.assert_allclose(gp[applied], np.broadcast_to(A_P, gp[applied].shape), rtol=0,
                               atol=1e-8 * np.linalg.norm(A_P))
    # where it is not applied, the solver keeps the plain sums
    keep = ~applied
    if keep.any():
        np.testing.assert_allclose(gp[keep], gp_plain[keep], rtol=1e-10, atol=1e-8)
        np.testing.assert_allclose(setup["grad_v"][keep], gv_plain[keep], rtol=1e-10, atol=1e-10)


def test_moment_matrix_and_correction_match_numpy(setup):
    M, _, _ = _numpy_sums(setup)
    corr = setup["corr"]
    applied = np.linalg.det(M) > 0.1
    np.testing.assert_allclose(corr[applied], np.linalg.inv(M[applied]), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(corr[~applied], np.broadcast_to(np.eye(2), corr[~applied].shape))
    # interior moment matrices are close to, but not exactly, the identity (the jitter)
    inter = setup["interior"]
    dev = np.abs(M[inter] - np.eye(2)).max()
    assert 1e-4 < dev < 0.2


def test_plain_sum_is_not_exact(setup):
    """Without the correction the jittered lattice gives visibly wrong gradients: the correction matters."""
    inter = setup["interior"]
    _, gp_plain, gv_plain = _numpy_sums(setup)
    err_plain_p = np.max(np.linalg.norm(gp_plain[inter] - A_P, axis=1)) / np.linalg.norm(A_P)
    err_plain_v = np.max(np.linalg.norm(gv_plain[inter] - G_V, axis=(1, 2))) / np.linalg.norm(G_V)
    err_p = np.max(np.linalg.norm(setup["grad_p"][inter] - A_P, axis=1)) / np.linalg.norm(A_P)
    assert err_plain_p > 1e-3 and err_plain_v > 1e-3, (err_plain_p, err_plain_v)
    assert err_plain_p > 1e4 * max(err_p, 1e-16)
    # the solver's grad is corr @ plain (pressure) and plain @ corr (velocity)
    corr = setup["corr"]
    np.testing.assert_allclose(setup["grad_p"][inter], np.einsum("iab,ib->ia", corr, gp_plain)[inter],
                               rtol=1e-10)
    np.testing.assert_allclose(setup["grad_v"][inter], np.einsum("iab,ibc->iac", gv_plain, corr)[inter],
                               rtol=1e-10)


def test_velocity_gradient_pass_reuses_the_correction(setup):
    """_velocity_gradients (used after the kick) gives the same exact gradient with a new field."""
    s = setup["solver"]
    G2 = np.array([[-0.3, 0.9], [0.2, -1.1]])
    v2 = np.array([0.5, 0.5]) + setup["x"] @ G2.T
    _set_velocity(s, v2)
    s._velocity_gradients()
    gv = s.particles.grad_v.to_numpy()[setup["interior"]]
    assert np.max(np.abs(gv - G2)) < 1e-8 * np.linalg.norm(G2)
    _set_velocity(s, setup["v"])  # leave the module fixture's state as it was
