"""No-slip walls extrapolated linearly through the wall surface (SolverConfig.wall_noslip = "linear";
boundary.wall_centroid_gap, boundary.wall_velocity_linear; docs/scheme.md §7), and the default
mirror left as it was."""
import types

import numpy as np
import pytest
import taichi as ti

from taichi_sph.engine.config import ConfigError, SolverConfig
from taichi_sph.engine.particles import FLUID, WALL
from taichi_sph.engine.solver import Solver
from taichi_sph.physics import boundary


# ------------------------------------------------------------------ wrappers
@ti.kernel
def _gap(sx: float, sy: float, sum_w: float, nx: float, ny: float, d_wall: float) -> float:
    return boundary.wall_centroid_gap(ti.Vector([sx, sy]), sum_w, ti.Vector([nx, ny]), d_wall)


@ti.kernel
def _linear(svx: float, svy: float, sum_w: float, vwx: float, vwy: float, d_wall: float, d_c: float,
            min_gap: float, out: ti.types.ndarray()):
    v = boundary.wall_velocity_linear(ti.Vector([svx, svy]), sum_w, ti.Vector([vwx, vwy]), d_wall, d_c, min_gap)
    out[0] = v[0]
    out[1] = v[1]


@ti.kernel
def _mirror(svx: float, svy: float, sum_w: float, vwx: float, vwy: float, out: ti.types.ndarray()):
    v = boundary.wall_velocity_noslip(ti.Vector([svx, svy]), sum_w, ti.Vector([vwx, vwy]))
    out[0] = v[0]
    out[1] = v[1]


def linear(sum_vw, sum_w, v_wall, d_wall, d_c, min_gap=0.01):
    out = np.zeros(2)
    _linear(sum_vw[0], sum_vw[1], sum_w, v_wall[0], v_wall[1], d_wall, d_c, min_gap, out)
    return out


# ------------------------------------------------------------------ the functions, by hand
def test_centroid_gap_hand_values():
    # wall particle 0.5 below the surface (normal +y); fluid at 0.75 above it seen with W = 2:
    # r_wf = (0, -1.25) each, sum r W = (0, -2.5); x_c - x_w = (0, 1.25); d_c = 1.25 - 0.5 = 0.75
    assert _gap(0.3, -2.5, 2.0, 0.0, 1.0, 0.5) == pytest.approx(0.75, rel=1e-15)
    # a wall above the fluid (normal -y): fluid 0.6 below the surface, wall particle 1.5 above it
    assert _gap(0.0, 3.0 * 2.1, 3.0, 0.0, -1.0, 1.5) == pytest.approx(0.6, rel=1e-14)
    # a slanted normal: only the normal part of the offset counts
    n = np.array([0.6, 0.8])
    off = 2.0 * n + 5.0 * np.array([0.8, -0.6])  # 2 along n, 5 along the wall
    assert _gap(-0.5 * off[0], -0.5 * off[1], 0.5, n[0], n[1], 0.25) == pytest.approx(1.75, rel=1e-14)
    # no fluid in reach
    assert _gap(0.0, 0.0, 0.0, 0.0, 1.0, 0.5) == 0.0


def test_linear_velocity_hand_values():
    # v_wall (1, 0), v_f = (0.6, -0.2)/2 = (0.3, -0.1), d_w/d_c = 0.5/0.25 = 2:
    # v_w = (1, 0) - 2 ((0.3, -0.1) - (1, 0)) = (2.4, 0.2)
    np.testing.assert_allclose(linear((0.6, -0.2), 2.0, (1.0, 0.0), 0.5, 0.25), [2.4, 0.2], rtol=1e-14)
    # d_c = d_w: the mirror (Adami et al. 2012)
    mirror = np.zeros(2)
    _mirror(0.6, -0.2, 2.0, 1.0, 0.0, mirror)
    np.testing.assert_allclose(linear((0.6, -0.2), 2.0, (1.0, 0.0), 0.7, 0.7), mirror, rtol=1e-14)


def test_linear_velocity_reproduces_a_linear_profile():
    """v = v_wall + G s (s the signed distance in front of the surface): a fluid average at s = d_c
    is extrapolated to the wall particle's s = -d_w exactly, whatever the ratio."""
    v_wall, G = np.array([0.3, -0.1]), np.array([2.5, 0.7])
    for d_w, d_c in ((0.5, 0.745), (1.5, 0.562), (2.5, 0.5), (3.5, 0.05), (0.5, 3.0)):
        sum_w = 1.7
        sum_vw = sum_w * (v_wall + G * d_c)
        np.testing.assert_allclose(linear(sum_vw, sum_w, v_wall, d_w, d_c), v_wall - G * d_w, rtol=1e-13)


def test_linear_velocity_guards():
    # no fluid in reach: the wall's velocity
    np.testing.assert_array_equal(linear((0.0, 0.0), 0.0, (0.4, -0.1), 0.5, 0.0), [0.4, -0.1])
    # the centroid closer than the least gap g, on the surface or behind it: d_c taken as g.
    # v_f = (0.3, -0.1), d_w/g = 0.5/0.25 = 2: v_w = (1, 0) - 2 ((0.3, -0.1) - (1, 0)) = (2.4, 0.2)
    for d_c in (0.1, 1e-9, 0.0, -0.2):
        np.testing.assert_allclose(linear((0.6, -0.2), 2.0, (1.0, 0.0), 0.5, d_c, 0.25), [2.4, 0.2], rtol=1e-14)
    # at d_c = g and above, g plays no part
    np.testing.assert_allclose(linear((0.6, -0.2), 2.0, (1.0, 0.0), 0.5, 0.25, 0.25), [2.4, 0.2], rtol=1e-14)
    np.testing.assert_allclose(linear((0.6, -0.2), 2.0, (1.0, 0.0), 0.5, 0.5, 0.25), [1.7, 0.1], rtol=1e-14)


# ------------------------------------------------------------------ in the solver
def _shear_patch(dp=0.02, jitter=0.2, seed=4):
    """Fluid above a wall at y = 0 (four rows of wall particles below it), periodic in x, the
    fluid in the shear v = v_wall + G y, positions jittered."""
    rng = np.random.default_rng(seed)
    nx, ny, layers = 12, 8, 4
    xs = (np.arange(nx) + 0.5) * dp
    fx, fy = [a.ravel() for a in np.meshgrid(xs, (np.arange(ny) + 0.5) * dp)]
    wx, wy = [a.ravel() for a in np.meshgrid(xs, -(np.arange(layers) + 0.5) * dp)]
    xf = np.column_stack([fx, fy]) + rng.uniform(-jitter * dp, jitter * dp, (len(fx), 2))
    x = np.vstack([xf, np.column_stack([wx, wy])])
    kind = np.concatenate([np.full(len(fx), FLUID), np.full(len(wx), WALL)])
    v_wall, G = np.array([0.25, 0.0]), np.array([3.0, -0.4])
    v = np.where(kind[:, None] == FLUID, v_wall + np.outer(x[:, 1], G), 0.0)
    normal = np.where(kind[:, None] == WALL, [0.0, 1.0], 0.0)
    distance = np.where(kind == WALL, -x[:, 1], 0.0)
    cfg = SolverConfig(dp=dp, c0=10.0, beta="c0", wall_velocity=tuple(v_wall), periodic_x=True,
                       domain_lo=(0.0, -0.1), domain_hi=(nx * dp, 0.3), wall_noslip="linear")
    return cfg, x, v, np.full(len(x), 1000.0), kind, normal, distance, v_wall, G


def _wall_velocities(solver):
    solver._start_stage(0.0, True)
    solver._wall_states()
    d = solver.particles.to_numpy()
    wall = d["kind"] == WALL
    return d["position"][wall], solver.vel.to_numpy()[wall]


def _centroid_gaps(xw, xf, dp, h, period):
    """d_c of each wall particle by hand: the Wendland C2 weights (1 - q/2)^4 (2 q + 1) of the fluid
    within 2h, the minimum image in x; the walls' surface is y = 0, the normal +y."""
    d = xw[:, None, :] - xf[None, :, :]
    d[..., 0] -= period * np.round(d[..., 0] / period)
    q = np.linalg.norm(d, axis=2) / h
    w = np.where(q < 2.0, (1.0 - q / 2.0) ** 4 * (2.0 * q + 1.0), 0.0)
    yc = (w * xf[None, :, 1]).sum(1) / np.maximum(w.sum(1), 1e-300)
    return yc, w.sum(1) > 0.0


def test_solver_linear_walls_continue_a_shear_flow():
    """Every wall particle that sees fluid carries v_wall + G y_w to round-off where its fluid
    centroid is at least dp/2 in front of the wall, and v_wall - G d_w d_c/(dp/2) where it is closer
    (the least gap); a wrong sign or a wrong ratio d_w/d_c fails. The layer out of reach keeps v_wall."""
    cfg, x, v, rho, kind, normal, distance, v_wall, G = _shear_patch()
    solver = Solver(cfg, x, v, rho, kind, normal, distance)
    xw, vw = _wall_velocities(solver)
    d = solver.particles.to_numpy()
    d_c, seen = _centroid_gaps(xw, d["position"][d["kind"] == FLUID], cfg.dp, cfg.h, 12 * cfg.dp)
    d_w = -xw[:, 1]
    expected = v_wall - np.outer(d_w * d_c / np.maximum(d_c, 0.5 * cfg.dp), G)
    assert seen.sum() >= 3 * 12 and np.sum(seen & (d_c < 0.5 * cfg.dp)) > 0  # both branches are tested
    np.testing.assert_allclose(vw[seen], expected[seen], rtol=0, atol=1e-13)
    np.testing.assert_array_equal(vw[~seen], np.tile(v_wall, (np.sum(~seen), 1)))
    exact = seen & (d_c >= 0.5 * cfg.dp)
    np.testing.assert_allclose(vw[exact], v_wall + np.outer(xw[exact, 1], G), rtol=0, atol=1e-13)
    # the default mirror, for comparison, is off by O(dp G) on these rows
    mirror_cfg = SolverConfig(**{**cfg.as_dict(), "wall_noslip": "mirror"})
    xm, vm = _wall_velocities(Solver(mirror_cfg, x, v, rho, kind))
    order_l, order_m = np.lexsort(xw.T), np.lexsort(xm.T)
    gap = np.abs(vm[order_m] - vw[order_l])[seen[order_l]]
    assert gap.max() > 0.1 * cfg.dp * np.linalg.norm(G)


def test_solver_linear_walls_need_normals_and_distances():
    cfg, x, v, rho, kind, normal, distance, _, _ = _shear_patch()
    with pytest.raises(ValueError, match="wall_distances"):
        Solver(cfg, x, v, rho, kind, normal)
    with pytest.raises(ValueError, match="wall_distances must be finite and >= 0"):
        Solver(cfg, x, v, rho, kind, normal, -distance)  # signed the wrong way
    with pytest.raises(ValueError, match="unit vectors"):
        Solver(cfg, x, v, rho, kind, 2.0 * normal, distance)


def test_config_rejects_unknown_or_free_slip_linear():
    base = dict(dp=0.02, c0=10.0, domain_lo=(0.0, 0.0), domain_hi=(1.0, 1.0))
    with pytest.raises(ConfigError, match="wall_noslip"):
        SolverConfig(**base, wall_noslip="quadratic").validate()
    with pytest.raises(ConfigError, match="no-slip walls"):
        SolverConfig(**base, wall_noslip="linear", wall_slip="free-slip").validate()
    assert SolverConfig(**base).validate().wall_noslip == "mirror"


# ------------------------------------------------------------------ the default, unchanged
# scenes/poiseuille.py --dp 0.04 --t-end 0.2 --threads 1 --no-pictures --quiet, l2_error, as the
# solver gave it before wall_noslip existed (CPU f64, Taichi 1.7.4; bitwise repeatable on one machine)
MIRROR_L2_DP004_T02 = 0.0004417318775886833


def _poiseuille(wall_noslip, with_geometry):
    from poiseuille import Poiseuille
    scene = Poiseuille()
    args = types.SimpleNamespace(dp=0.04, c0=10.0, h_factor=2.0, beta="new", eta=3.0, muscl=False, cfl=0.25,
                                 beta_stats=False, integrator="midpoint", wall_noslip=wall_noslip)
    cfg, x, v, rho, kind = scene.build(args)
    geometry = (scene.wall_normals, scene.wall_distances) if with_geometry else ()
    solver = Solver(cfg, x, v, rho, kind, *geometry)
    solver.out_dir = None
    assert solver.initialize()[0] == 0
    assert solver.advance(0.2)[0] == 0
    return solver.particles.to_numpy()


def test_default_mirror_walls_bit_identical():
    """The default (mirror) run, with the scene's normals and distances handed over or not, is the
    run it was before the option existed, bit for bit."""
    a = _poiseuille("mirror", True)
    b = _poiseuille("mirror", False)
    for key in ("position", "velocity", "density"):
        np.testing.assert_array_equal(a[key], b[key])
    fluid = a["kind"] == FLUID
    y, u = a["position"][fluid, 1], a["velocity"][fluid, 0]
    err = u - 4.0 * y * (1.0 - y)
    # the scene's l2_error: over the fluid particles, U_max = 1
    assert np.sqrt(np.mean(err ** 2)) == pytest.approx(MIRROR_L2_DP004_T02, rel=1e-12)


# ------------------------------------------------------------------ the scene's flag
def test_poiseuille_flag_recorded_and_checked(tmp_path):
    import json
    from conftest import run_script
    out = tmp_path / "linear"
    proc = run_script("scenes/poiseuille.py", "--dp", "0.04", "--t-end", "0.05", "--wall-noslip", "linear",
                      "--threads", "1", "--out", str(out), "--quiet", "--no-pictures")
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / "summary.json").read_text())["wall_noslip"] == "linear"
    bad = run_script("scenes/poiseuille.py", "--dp", "0.04", "--t-end", "0.05", "--wall-noslip", "quadratic",
                     "--out", str(tmp_path / "bad"), "--quiet", "--no-pictures")
    assert bad.returncode == 2
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1 and "--wall-noslip" in lines[0], bad.stderr
