"""Solver-level check of the rates: after initialize(), every particle's dv/dt and drho/dt on
a small random patch against numpy written from the equations (the package's riemann, muscl
and kernel functions are not used here), for each beta, two eta, first order and MUSCL.

    U* = (rho_l U_l + rho_r U_r)/(rho_l + rho_r) + (P_l - P_r)/(c0 (rho_l + rho_r))          (1)
    P* = (rho_l P_r + rho_r P_l)/(rho_l + rho_r) + beta rho_l rho_r (U_l - U_r)/(rho_l + rho_r)  (2)
    drho_i/dt = 2 rho_i sum_j m_j/rho_j (v_i - V*) . grad_i W_ij                             (3)
    dv_i/dt = -2 sum_j m_j P*/(rho_i rho_j) grad_i W_ij                                       (4)
    V* = U* e_ij + (v_bar - (v_bar . e_ij) e_ij),  e_ij = (r_j - r_i)/|r_j - r_i|,  U = v . e_ij
    beta: c0;  zhang min(eta max(U_l - U_r, 0), c0) (5);  new c0 min(1, Ma^2) if U_l < U_r (6)
MUSCL (docs/scheme.md §3): corrected gradients, phi_l = phi_i + psi(tau_i)/2 s_i, phi_r = phi_j - psi(tau_j)/2 s_j
with s_k = grad(phi_k) . (r_j - r_i), tau_k = (phi_j - phi_i)/s_k and the Van Leer limiter
psi(tau) = (tau + |tau|)/(1 + |tau|), for p and each velocity component; densities first order.
"""
import math

import numpy as np
import pytest

from taichi_sph.engine.config import SolverConfig
from taichi_sph.engine.particles import FLUID

DP, H_FACTOR, C0, RHO0 = 0.1, 2.0, 10.0, 1000.0
H = H_FACTOR * DP


def _patch(seed=5):
    rng = np.random.default_rng(seed)
    k = np.arange(5)
    gx, gy = np.meshgrid(k * DP, k * DP)
    x = np.column_stack([gx.ravel(), gy.ravel()]) + rng.uniform(-0.15 * DP, 0.15 * DP, (25, 2))
    v = rng.normal(0.0, 2.5, (25, 2))
    rho = RHO0 * (1.0 + 0.01 * rng.standard_normal(25))
    return x, v, rho


# ------------------------------------------------------------------ reference, from the equations
def wendland_grad(r_ij):
    """grad_i W_ij of W = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1): dW/dr = -7/(4 pi h^3) 5q (1 - q/2)^3."""
    r = np.linalg.norm(r_ij)
    q = r / H
    if r == 0.0 or q >= 2.0:
        return np.zeros(2)
    dwdr = -7.0 / (4.0 * math.pi * H ** 3) * 5.0 * q * (1.0 - 0.5 * q) ** 3
    return dwdr * r_ij / r


def van_leer(tau):
    return (tau + abs(tau)) / (1.0 + abs(tau))


def limited(jump, slope):
    """psi(jump/slope)/2 * slope, its limit 0 when the slope vanishes."""
    return 0.0 if slope == 0.0 else 0.5 * van_leer(jump / slope) * slope


def beta_of(kind, u_l, u_r, eta):
    if kind == "c0":
        return C0
    if kind == "zhang":
        return min(eta * max(u_l - u_r, 0.0), C0)
    return C0 * min(1.0, min(u_l ** 2, u_r ** 2) / C0 ** 2) if u_l < u_r else 0.0


def reference_rates(x, v, rho, beta, eta, muscl):
    n, m = len(x), RHO0 * DP * DP
    p = C0 ** 2 * (rho - RHO0)
    nbrs = [[j for j in range(n) if j != i and np.linalg.norm(x[i] - x[j]) < 2 * H] for i in range(n)]
    grad_p, grad_v = np.zeros((n, 2)), np.zeros((n, 2, 2))
    info = {"corrected": 0, "plain": 0}
    if muscl:
        for i in range(n):
            M, gp, gv = np.zeros((2, 2)), np.zeros(2), np.zeros((2, 2))
            for j in nbrs[i]:
                gw, vol = wendland_grad(x[i] - x[j]), m / rho[j]
                M += vol * np.outer(x[j] - x[i], gw)        # sum V_j (r_j - r_i) (x) grad W
                gp += vol * (p[j] - p[i]) * gw
                gv += vol * np.outer(v[j] - v[i], gw)
            if np.linalg.det(M) > 0.1:  # a linear field phi = g.x gives gp = M^T g
                grad_p[i], grad_v[i] = np.linalg.solve(M.T, gp), gv @ np.linalg.inv(M)
                info["corrected"] += 1
            else:
                grad_p[i], grad_v[i] = gp, gv
                info["plain"] += 1
            assert abs(np.linalg.det(M) - 0.1) > 1e-3  # no particle on the switch's edge (rounding)
    acc, drho = np.zeros((n, 2)), np.zeros(n)
    betas = []
    for i in range(n):
        for j in nbrs[i]:
            r_ji = x[j] - x[i]
            e = r_ji / np.linalg.norm(r_ji)
            gw = wendland_grad(x[i] - x[j])
            p_l, p_r, v_l, v_r = p[i], p[j], v[i].copy(), v[j].copy()
            if muscl:
                jump = p[j] - p[i]
                p_l = p[i] + limited(jump, grad_p[i] @ r_ji)
                p_r = p[j] - limited(jump, grad_p[j] @ r_ji)
                for a in range(2):
                    jump = v[j, a] - v[i, a]
                    v_l[a] = v[i, a] + limited(jump, grad_v[i, a] @ r_ji)
                    v_r[a] = v[j, a] - limited(jump, grad_v[j, a] @ r_ji)
            rl, rr = rho[i], rho[j]
            u_l, u_r = v_l @ e, v_r @ e
            b = beta_of(beta, u_l, u_r, eta)
            betas.append((b, u_l - u_r))
            u_star = (rl * u_l + rr * u_r) / (rl + rr) + (p_l - p_r) / (C0 * (rl + rr))      # (1)
            p_star = (rl * p_r + rr * p_l) / (rl + rr) + b * rl * rr * (u_l - u_r) / (rl + rr)  # (2)
            v_bar = (rl * v_l + rr * v_r) / (rl + rr)
            v_star = u_star * e + (v_bar - (v_bar @ e) * e)
            drho[i] += 2.0 * rho[i] * m / rho[j] * (v[i] - v_star) @ gw                      # (3)
            acc[i] += -2.0 * m * p_star / (rho[i] * rho[j]) * gw                              # (4)
    info["betas"] = np.array(betas)
    return acc, drho, info


# ------------------------------------------------------------------ the solver
_SOLVERS = {}


def solver_rates(x, v, rho, beta, eta, muscl, integrator="midpoint"):
    from taichi_sph.engine.solver import Solver
    key = (beta, eta, muscl, integrator)
    if key not in _SOLVERS:
        cfg = SolverConfig(dp=DP, c0=C0, rho0=RHO0, h_factor=H_FACTOR, beta=beta, eta=eta, muscl=muscl,
                           integrator=integrator, domain_lo=(-1.0, -1.0), domain_hi=(1.5, 1.5))
        _SOLVERS[key] = Solver(cfg, x, v, rho, np.full(len(x), FLUID))
    s = _SOLVERS[key]
    s.particles.load(x, v, rho, np.full(len(x), FLUID))
    code, msg = s.initialize()
    assert code == 0, msg
    order = np.argsort(s.particles.pid.to_numpy())
    return s.particles.acc.to_numpy()[order], s.particles.drho.to_numpy()[order]


CASES = [(beta, eta, muscl, "midpoint") for beta in ("c0", "zhang", "new") for eta in (0.5, 3.0)
         for muscl in (False, True)]
CASES += [("zhang", 3.0, True, "midpoint-split"), ("zhang", 3.0, True, "symplectic")]  # verlet: its own loops


@pytest.mark.parametrize("beta, eta, muscl, integrator", CASES)
def test_rates_equal_equations_1_to_4(beta, eta, muscl, integrator):
    x, v, rho = _patch()
    acc_ref, drho_ref, info = reference_rates(x, v, rho, beta, eta, muscl)
    acc, drho = solver_rates(x, v, rho, beta, eta, muscl, integrator)
    np.testing.assert_allclose(acc, acc_ref, rtol=0, atol=1e-10 * np.abs(acc_ref).max())
    np.testing.assert_allclose(drho, drho_ref, rtol=0, atol=1e-10 * np.abs(drho_ref).max())
    # the patch exercises every branch: approaching and separating pairs, zhang's cap (eta = 3)
    b, du = info["betas"].T
    assert (du > 0).sum() > 20 and (du < 0).sum() > 20
    if beta == "zhang":
        assert ((b == C0).sum() > 0) == (eta == 3.0) and ((b > 0) & (b < C0)).sum() > 20
    if muscl:
        assert info["corrected"] > 0 and info["plain"] > 0
