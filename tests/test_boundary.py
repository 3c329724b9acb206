"""Solid walls (taichi_sph/physics/boundary.py, Solver._wall_states) and a hydrostatic water column (docs/scheme.md §7)."""
import math

import numpy as np
import pytest
import taichi as ti

from taichi_sph.physics import boundary
from taichi_sph.engine.config import SolverConfig
from taichi_sph.engine.particles import FLUID, WALL
from taichi_sph.engine.solver import OK, Solver


# ------------------------------------------------------------------ wrappers
@ti.kernel
def _wall_pressure(sum_pw: float, sx: float, sy: float, sum_w: float, gx: float, gy: float,
                   ax: float, ay: float) -> float:
    return boundary.wall_pressure(sum_pw, ti.Vector([sx, sy]), sum_w, ti.Vector([gx, gy]), ti.Vector([ax, ay]))


@ti.kernel
def _wall_velocity(svx: float, svy: float, sum_w: float, vwx: float, vwy: float, out: ti.types.ndarray()):
    v = boundary.wall_velocity_noslip(ti.Vector([svx, svy]), sum_w, ti.Vector([vwx, vwy]))
    out[0] = v[0]
    out[1] = v[1]


@ti.kernel
def _wall_density(p_w: float, rho0: float, c0: float) -> float:
    return boundary.wall_density(p_w, rho0, c0)


def wall_velocity(sum_vw, sum_w, v_wall):
    out = np.zeros(2)
    _wall_velocity(sum_vw[0], sum_vw[1], sum_w, v_wall[0], v_wall[1], out)
    return out


# ------------------------------------------------------------------ pure functions
def test_wall_pressure_hand_values():
    # (300 + ((0, -9.81) - (1, 0.19)) . (10, -50)) / 2 = (300 + (-10 + 500)) / 2 = 395
    assert _wall_pressure(300.0, 10.0, -50.0, 2.0, 0.0, -9.81, 1.0, 0.19) == pytest.approx(395.0, rel=1e-14)
    # no body force, no acceleration: the Shepard average of the fluid pressures
    assert _wall_pressure(300.0, 10.0, -50.0, 2.0, 0.0, 0.0, 0.0, 0.0) == pytest.approx(150.0, rel=1e-14)
    # a wall below the fluid (r_wf = r_w - r_f points down) under gravity gets MORE than the average:
    # one fluid particle, W = 0.5, p_f = 1000, rho_f = 1000, r_wf = (0, -0.02)
    pw = _wall_pressure(0.5 * 1000.0, 0.0, 0.5 * 1000.0 * -0.02, 0.5, 0.0, -9.81, 0.0, 0.0)
    assert pw == pytest.approx(1000.0 + 1000.0 * 9.81 * 0.02, rel=1e-14)
    # a wall accelerating upward at 9.81 m/s^2: g - a_w = (0, -2 g) doubles the hydrostatic term
    pw_acc = _wall_pressure(0.5 * 1000.0, 0.0, 0.5 * 1000.0 * -0.02, 0.5, 0.0, -9.81, 0.0, 9.81)
    assert pw_acc == pytest.approx(1000.0 + 2 * 1000.0 * 9.81 * 0.02, rel=1e-14)


def test_wall_pressure_without_fluid_is_zero():
    assert _wall_pressure(0.0, 0.0, 0.0, 0.0, 0.0, -9.81, 0.0, 0.0) == 0.0
    assert _wall_pressure(123.0, 4.0, 5.0, 0.0, 0.0, -9.81, 0.0, 0.0) == 0.0


def test_wall_velocity_noslip_mirrors_the_fluid():
    # 2 (1, 0) - (0.6, -0.2)/2 = (1.7, 0.1)
    np.testing.assert_allclose(wall_velocity((0.6, -0.2), 2.0, (1.0, 0.0)), [1.7, 0.1], rtol=1e-14)
    # a wall at rest: minus the Shepard average
    np.testing.assert_allclose(wall_velocity((0.3, 0.9), 3.0, (0.0, 0.0)), [-0.1, -0.3], rtol=1e-14)
    # the average of the wall and fluid velocities is the wall velocity
    avg_f = np.array([0.3, 0.9]) / 3.0
    vw = wall_velocity((0.3, 0.9), 3.0, (0.25, -0.5))
    np.testing.assert_allclose(0.5 * (vw + avg_f), [0.25, -0.5], rtol=1e-14)
    # no fluid in reach: the wall's own velocity
    np.testing.assert_array_equal(wall_velocity((0.0, 0.0), 0.0, (0.4, -0.1)), [0.4, -0.1])


def test_wall_density_inverts_the_eos():
    assert _wall_density(4000.0, 1000.0, 20.0) == pytest.approx(1010.0, rel=1e-15)
    assert _wall_density(0.0, 998.0, 15.0) == 998.0
    assert _wall_density(-225.0, 1000.0, 15.0) == pytest.approx(999.0, rel=1e-15)
    for p in (-500.0, 0.0, 123.4, 5e4):
        rho = _wall_density(p, 1000.0, 30.0)
        assert 30.0 ** 2 * (rho - 1000.0) == pytest.approx(p, rel=1e-9, abs=1e-9)


# ------------------------------------------------------------------ wall states in the solver
def test_solver_wall_states_static_configuration():
    """Solver._wall_states against numpy for random fluid states, a slanted body force and a
    moving wall (no-slip), non-periodic; f64 throughout (rtol 1e-12)."""
    rng = np.random.default_rng(21)
    dp, c0, rho0 = 0.02, 15.0, 1000.0
    xs = (np.arange(12) + 0.5) * dp
    fx, fy = [a.ravel() for a in np.meshgrid(xs, (np.arange(6) + 0.5) * dp)]
    wx, wy = [a.ravel() for a in np.meshgrid(xs, -(np.arange(4) + 0.5) * dp)]
    xf = np.column_stack([fx, fy]) + rng.uniform(-0.2 * dp, 0.2 * dp, (len(fx), 2))
    xw = np.column_stack([wx, wy])
    x = np.vstack([xf, xw])
    kind = np.concatenate([np.full(len(fx), FLUID), np.full(len(wx), WALL)])
    rho = np.where(kind == FLUID, rho0 * (1 + 0.01 * rng.uniform(-1, 1, len(x))) + 1e-7 * rng.standard_normal(len(x)), rho0)
    v = np.where(kind[:, None] == FLUID, rng.normal(0, 0.3, (len(x), 2)), 0.0)
    g = np.array([1.5, -9.81])
    v_wall = np.array([0.4, 0.0])
    cfg = SolverConfig(dp=dp, c0=c0, rho0=rho0, beta="c0", body_force=tuple(g), wall_velocity=tuple(v_wall),
                       domain_lo=(-0.1, -0.2), domain_hi=(0.4, 0.3))
    solver = Solver(cfg, x, v, rho, kind)
    solver._start_stage(0.0, True)
    solver._wall_states()
    d = _state(solver, x)
    f = d["fluid"]
    rho_f, v_f = d["pair_density"][f], d["pair_velocity"][f]
    np.testing.assert_allclose(rho_f, rho[d["id"][f]], rtol=1e-15)  # no time has passed
    pf = c0 ** 2 * (rho_f - rho0)
    np.testing.assert_allclose(d["pressure"][f], pf, rtol=0, atol=1e-9)
    rwf = d["position"][~f][:, None, :] - d["position"][f][None, :, :]
    r = np.linalg.norm(rwf, axis=2)
    W = np.where(r < 2 * cfg.h, _wendland(r, cfg.h), 0.0)
    sw = W.sum(axis=1)
    seen = sw > 0
    assert seen.sum() >= 3 * 12
    pw = np.zeros(len(sw))
    pw[seen] = ((W @ pf) + np.einsum("wf,f,wfa,a->w", W, rho_f, rwf, g))[seen] / sw[seen]
    vw = np.tile(v_wall, (len(sw), 1))
    vw[seen] = 2 * v_wall - (W @ v_f)[seen] / sw[seen][:, None]
    np.testing.assert_allclose(d["pressure"][~f], pw, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(d["pair_velocity"][~f], vw, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(d["pair_density"][~f], rho0 + pw / c0 ** 2, rtol=1e-14)


# ------------------------------------------------------------------ hydrostatic column
DP = 0.025
HF = 0.5          # fluid height [m]
LX = 0.2          # periodic length [m]: two kernel supports, the shortest the grid accepts
G = 9.81
RHO0 = 1000.0
C0 = 20.0
LAYERS = 4
T_END = 0.5
SCALE = RHO0 * G * HF   # hydrostatic pressure at the bottom, 4905 Pa


def _column(muscl=False):
    nx, ny = int(round(LX / DP)), int(round(HF / DP))
    xs = (np.arange(nx) + 0.5) * DP
    yf = (np.arange(ny) + 0.5) * DP
    yw = -(np.arange(LAYERS) + 0.5) * DP
    fx, fy = [a.ravel() for a in np.meshgrid(xs, yf)]
    wx, wy = [a.ravel() for a in np.meshgrid(xs, yw)]
    x = np.column_stack([np.concatenate([fx, wx]), np.concatenate([fy, wy])])
    kind = np.concatenate([np.full(len(fx), FLUID), np.full(len(wx), WALL)])
    rho = np.where(kind == FLUID, RHO0 + RHO0 * G * (HF - x[:, 1]) / C0 ** 2, RHO0)
    cfg = SolverConfig(dp=DP, c0=C0, rho0=RHO0, beta="c0", nu=0.0, muscl=muscl, body_force=(0.0, -G),
                       periodic_x=True, domain_lo=(0.0, -(LAYERS + 1) * DP), domain_hi=(LX, HF + 0.3))
    return Solver(cfg, x, np.zeros_like(x), rho, kind), x


def _pair_fields(solver):
    """The density and velocity fields the pair loops (and the wall states) use: the mid-step
    states of the midpoint integrator where the solver has them, else rho and v."""
    P = solver.particles
    return getattr(solver, "dens", P.rho), getattr(solver, "vel", P.v)


def _state(solver, x0):
    d = solver.particles.to_numpy()
    dens, vel = _pair_fields(solver)
    d["pair_density"], d["pair_velocity"] = dens.to_numpy(), vel.to_numpy()
    d["x0"] = x0[d["id"]]  # initial position of each (permuted) particle
    d["fluid"] = d["kind"] == FLUID
    return d


@pytest.fixture(scope="module")
def column():
    solver, x0 = _column()
    code, msg = solver.initialize()
    assert code == OK, msg
    code, msg = solver.advance(T_END)
    assert code == OK, msg
    return solver, _state(solver, x0)


def test_column_ran(column):
    solver, d = column
    assert solver.time == pytest.approx(T_END, rel=1e-12)
    assert solver.steps > 500  # dt = cfl h / c0 = 6.25e-4 s
    assert solver.grid.periodic_x and solver.grid.size[0] == pytest.approx(LX)
    assert np.all(np.isfinite(d["pressure"]))


def test_column_pressure_is_hydrostatic(column):
    _, d = column
    f = d["fluid"]
    y = d["position"][f, 1]
    p = d["pressure"][f]
    exact = RHO0 * G * (HF - y)
    rms = np.sqrt(np.mean((p - exact) ** 2)) / SCALE
    assert rms < 0.04, rms  # measured 0.022
    # below the free-surface layer (deeper than one support, 2h = 4 dp) the error is small everywhere
    deep = d["x0"][f, 1] < HF - 4 * DP
    err_deep = np.max(np.abs(p - exact)[deep]) / SCALE
    assert err_deep < 0.03, err_deep  # measured 0.018
    # the pressure increases monotonically with depth, row by row
    rows = np.round(d["x0"][f, 1] / DP - 0.5).astype(int)
    row_p = np.array([p[rows == r].mean() for r in range(rows.max() + 1)])
    assert np.all(np.diff(row_p) < 0)
    # and every row is uniform across the periodic direction
    assert max(np.ptp(p[rows == r]) for r in range(rows.max() + 1)) < 1e-6 * SCALE


def test_column_particles_stay_in_their_rows(column):
    _, d = column
    f = d["fluid"]
    disp = d["position"][f] - d["x0"][f]
    dx = (disp[:, 0] + 0.5 * LX) % LX - 0.5 * LX
    assert np.max(np.abs(dx)) < 1e-6 * DP           # symmetric lattice: no sideways motion
    assert np.max(np.abs(disp[:, 1])) < 0.5 * DP     # measured 0.32 dp (top row)
    deep = d["x0"][f, 1] < HF - 4 * DP
    assert np.max(np.abs(disp[deep, 1])) < 0.05 * DP  # measured 0.009 dp
    assert np.max(np.abs(d["velocity"][f])) < 0.05    # measured 0.017 m/s; sqrt(g H) = 2.2 m/s
    # walls never move
    np.testing.assert_array_equal(d["position"][~f], d["x0"][~f])


def test_wall_pressure_matches_hydrostatic_depth(column):
    _, d = column
    w = ~d["fluid"]
    yw = d["position"][w, 1]
    pw = d["pressure"][w]
    exact = RHO0 * G * (HF - yw)
    first = np.isclose(yw, -0.5 * DP)
    assert first.sum() == int(round(LX / DP))
    err_first = np.max(np.abs(pw[first] - exact[first])) / SCALE
    assert err_first < 0.03, err_first  # measured 0.018
    # all layers within one support (4 dp) of the fluid's bottom row; the 4th layer, 4 dp below it,
    # is out of reach of the fluid (it only matters through wall-wall pairs, which are never used)
    reach = yw > 0.5 * DP - 4 * DP + 1e-9
    assert reach.sum() == 3 * int(round(LX / DP))
    err_all = np.max(np.abs(pw[reach] - exact[reach])) / SCALE
    assert err_all < 0.03, err_all  # measured 0.020 (third layer)
    # the wall density is the inverse EOS of the wall pressure
    np.testing.assert_allclose(d["pair_density"][w], RHO0 + pw / C0 ** 2, rtol=1e-14)


def _wendland(r, h):
    q = r / h
    return np.where(q < 2, 7.0 / (4 * math.pi * h * h) * (1 - q / 2) ** 4 * (2 * q + 1), 0.0)


def test_wall_states_equal_adami_extrapolation(column):
    """Recompute the wall states in numpy from the fluid state (minimum image in x)."""
    solver, _ = column
    solver._start_stage(0.0, True)  # re-bin at the current state (no drift) and apply the EOS
    solver._wall_states()
    d = _state(solver, np.zeros((solver.n, 2)))
    f = d["fluid"]
    xf, xw = d["position"][f], d["position"][~f]
    rho_f, v_f = d["pair_density"][f], d["pair_velocity"][f]
    h = solver.cfg.h
    rwf = xw[:, None, :] - xf[None, :, :]                     # r_w - r_f
    rwf[..., 0] -= LX * np.round(rwf[..., 0] / LX)
    r = np.linalg.norm(rwf, axis=2)
    W = np.where(r < 2 * h, _wendland(r, h), 0.0)
    sw = W.sum(axis=1)
    seen = sw > 0
    g = np.array([0.0, -G])
    pw = np.zeros(len(xw))
    pw[seen] = (W @ d["pressure"][f] + np.einsum("wf,f,wfa,a->w", W, rho_f, rwf, g))[seen] / sw[seen]
    assert seen.sum() >= 3 * int(round(LX / DP))
    np.testing.assert_allclose(d["pressure"][~f], pw, rtol=1e-10, atol=1e-9)
    vw = np.zeros((len(xw), 2))
    vw[seen] = -(W @ v_f)[seen] / sw[seen][:, None]
    np.testing.assert_allclose(d["pair_velocity"][~f], vw, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(d["pair_density"][~f], RHO0 + pw / C0 ** 2, rtol=1e-13)


# ------------------------------------------------------------------ hydrostatic column with MUSCL
@pytest.fixture(scope="module")
def muscl_column():
    """The same column with MUSCL: the rates at rest (after initialize) and the state at T_END."""
    solver, x0 = _column(muscl=True)
    code, msg = solver.initialize()
    assert code == OK, msg
    rest = _state(solver, x0)
    rest["drho"] = solver.particles.drho.to_numpy()
    code, msg = solver.advance(T_END)
    assert code == OK, msg
    return rest, _state(solver, x0)


def test_muscl_column_at_rest_has_no_spurious_density_rate_at_the_wall(muscl_column):
    """With MUSCL and exact (corrected) gradients, a fluid pair in a linear pressure field has
    p_l = p_r, so the pressure term of U* vanishes: the interior and the free surface have
    |drho/dt| ~ 1e-13. The rows next to the wall must not be much worse than the first-order scheme
    (|drho/dt| = 3.1 kg/m^3/s there). Measured: 151.7 (row 0), 80.8 (row 1), 14.0 (row 2)."""
    d, _ = muscl_column
    f = d["fluid"]
    y = d["position"][:, 1]
    drho = d["drho"]
    mid = f & (y > 8 * DP) & (y < HF - 8 * DP)
    assert np.max(np.abs(drho[mid])) < 1e-6   # the MUSCL interior is exact
    near_wall = f & (y < 4 * DP)
    assert np.max(np.abs(drho[near_wall])) < 10.0, np.max(np.abs(drho[near_wall]))


def test_muscl_column_wall_pressure_stays_hydrostatic(muscl_column):
    """Same tolerances as the first-order column. Measured: RMS 0.018, bottom wall layer 0.055."""
    _, d = muscl_column
    f = d["fluid"]
    p, y = d["pressure"], d["position"][:, 1]
    rms = np.sqrt(np.mean((p[f] - RHO0 * G * (HF - y[f])) ** 2)) / SCALE
    assert rms < 0.04, rms
    first = ~f & np.isclose(y, -0.5 * DP)
    err_first = np.max(np.abs(p[first] - RHO0 * G * (HF - y[first]))) / SCALE
    assert err_first < 0.03, err_first
    deep = f & (d["x0"][:, 1] < HF - 4 * DP)
    assert np.max(np.abs(d["position"][deep, 1] - d["x0"][deep, 1])) < 0.05 * DP
