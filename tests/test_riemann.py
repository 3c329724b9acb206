"""Pair Riemann problem (taichi_sph/physics/riemann.py): beta velocities, U*, P*, V* (docs/scheme.md §2)."""
import numpy as np
import pytest
import taichi as ti

from taichi_sph.physics import riemann

KINDS = riemann.BETA_KINDS


# ------------------------------------------------------------------ wrappers
@ti.kernel
def _beta_k(kind: ti.template(), u_l: float, u_r: float, c0: float, eta: float, dv_t: float) -> float:
    # e_ij along x: dv = v_l - v_r has the normal jump U_l - U_r and a tangential jump dv_t
    return riemann.beta_velocity(kind, u_l, u_r, c0, eta, 1.0 / (c0 * c0), ti.Vector([u_l - u_r, dv_t]))


@ti.kernel
def _beta_c0_k(u_l: float, u_r: float, c0: float) -> float:
    return riemann.beta_c0(u_l, u_r, c0)


@ti.kernel
def _beta_zhang_k(u_l: float, u_r: float, c0: float, eta: float) -> float:
    return riemann.beta_zhang(u_l, u_r, c0, eta)


@ti.kernel
def _beta_new_k(u_l: float, u_r: float, c0: float) -> float:
    return riemann.beta_new(u_l, u_r, c0, 1.0 / (c0 * c0))


@ti.kernel
def _beta_relative_k(dvx: float, dvy: float, c0: float) -> float:
    return riemann.beta_relative(ti.Vector([dvx, dvy]), c0, 1.0 / (c0 * c0))


@ti.kernel
def _u_star_k(rho_l: float, rho_r: float, u_l: float, u_r: float, p_l: float, p_r: float,
              c0: float) -> float:
    return riemann.interface_velocity(rho_l, rho_r, u_l, u_r, p_l, p_r, c0)


@ti.kernel
def _p_star_k(rho_l: float, rho_r: float, u_l: float, u_r: float, p_l: float, p_r: float,
              beta: float) -> float:
    return riemann.interface_pressure(rho_l, rho_r, u_l, u_r, p_l, p_r, beta)


@ti.kernel
def _v_star_k(rho_l: float, rho_r: float, v_l: ti.types.ndarray(), v_r: ti.types.ndarray(),
              u_star: float, e: ti.types.ndarray(), out: ti.types.ndarray()):
    vl = ti.Vector([v_l[0], v_l[1]])
    vr = ti.Vector([v_r[0], v_r[1]])
    ee = ti.Vector([e[0], e[1]])
    vs = riemann.interface_vector_velocity(rho_l, rho_r, vl, vr, u_star, ee)
    out[0] = vs[0]
    out[1] = vs[1]


def beta(kind, u_l, u_r, c0, eta=3.0, dv_t=0.0):
    return _beta_k(kind, u_l, u_r, c0, eta, dv_t)


def v_star(rho_l, rho_r, v_l, v_r, u_star, e):
    out = np.zeros(2)
    _v_star_k(rho_l, rho_r, np.asarray(v_l, float), np.asarray(v_r, float), u_star,
              np.asarray(e, float), out)
    return out


def p_star_for(kind, rho_l, rho_r, u_l, u_r, p_l, p_r, c0, eta=3.0):
    return _p_star_k(rho_l, rho_r, u_l, u_r, p_l, p_r, beta(kind, u_l, u_r, c0, eta))


# ------------------------------------------------------------------ equal states
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("u", [0.0, 0.7, -1.3])
def test_equal_states_are_preserved(kind, u):
    rho, p, c0 = 1003.0, 2500.0, 20.0
    assert p_star_for(kind, rho, rho, u, u, p, p, c0) == pytest.approx(p, rel=1e-14)
    assert _u_star_k(rho, rho, u, u, p, p, c0) == pytest.approx(u, rel=1e-14, abs=1e-15)


# ------------------------------------------------------------------ approaching pairs
def _avg_p(rho_l, rho_r, p_l, p_r):
    return (rho_l * p_r + rho_r * p_l) / (rho_l + rho_r)


@pytest.mark.parametrize("kind", ["c0", "zhang", "relative"])
def test_approaching_pair_raises_pressure(kind):
    rho_l, rho_r, p_l, p_r, c0 = 1000.0, 1010.0, 100.0, 300.0, 20.0
    u_l, u_r = 0.4, -0.2  # U_l > U_r: compression
    ps = p_star_for(kind, rho_l, rho_r, u_l, u_r, p_l, p_r, c0)
    avg = _avg_p(rho_l, rho_r, p_l, p_r)
    assert ps > avg + 0.1
    b = {"c0": c0, "zhang": min(3.0 * (u_l - u_r), c0), "relative": (u_l - u_r) ** 2 / c0}[kind]
    assert ps == pytest.approx(avg + b * rho_l * rho_r * (u_l - u_r) / (rho_l + rho_r), rel=1e-14)


def test_approaching_pair_new_beta_is_zero():
    rho_l, rho_r, p_l, p_r, c0 = 1000.0, 1010.0, 100.0, 300.0, 20.0
    u_l, u_r = 0.4, -0.2
    assert beta("new", u_l, u_r, c0) == 0.0
    assert p_star_for("new", rho_l, rho_r, u_l, u_r, p_l, p_r, c0) == pytest.approx(
        _avg_p(rho_l, rho_r, p_l, p_r), rel=1e-14)


# ------------------------------------------------------------------ beta values
def test_beta_c0():
    assert _beta_c0_k(0.3, -0.1, 17.0) == 17.0
    assert _beta_c0_k(-0.3, 5.0, 17.0) == 17.0
    assert beta("c0", 1.0, 2.0, 12.5) == 12.5


def test_beta_zhang_values():
    assert _beta_zhang_k(1.0, 0.5, 10.0, 3.0) == pytest.approx(1.5, rel=1e-14)
    assert beta("zhang", 1.0, 0.5, 10.0, 3.0) == pytest.approx(1.5, rel=1e-14)
    assert _beta_zhang_k(0.25, -0.25, 10.0, 0.1) == pytest.approx(0.05, rel=1e-14)
    # capped at c0 when eta (U_l - U_r) > c0
    assert _beta_zhang_k(3.0, -1.0, 10.0, 3.0) == 10.0
    assert beta("zhang", 3.0, -1.0, 10.0, 3.0) == 10.0
    # separating or equal normal velocities: no dissipation
    assert _beta_zhang_k(0.5, 1.0, 10.0, 3.0) == 0.0
    assert _beta_zhang_k(-2.0, 2.0, 10.0, 3.0) == 0.0
    assert _beta_zhang_k(0.7, 0.7, 10.0, 3.0) == 0.0


def test_beta_new_values():
    # U_l < U_r (separating): c0 min(1, min(U_l^2, U_r^2)/c0^2) = 10 * 0.25/100
    assert _beta_new_k(0.5, 2.0, 10.0) == pytest.approx(0.025, rel=1e-14)
    assert beta("new", 0.5, 2.0, 10.0) == pytest.approx(0.025, rel=1e-14)
    # the smaller |U| decides, whatever the sign
    assert _beta_new_k(-3.0, 1.0, 10.0) == pytest.approx(10.0 * 1.0 / 100.0, rel=1e-14)
    # U_l >= U_r: zero
    assert _beta_new_k(2.0, 0.5, 10.0) == 0.0
    assert _beta_new_k(1.0, 1.0, 10.0) == 0.0
    assert beta("new", 2.0, 0.5, 10.0) == 0.0
    # capped at c0 when min(U^2) > c0^2
    assert _beta_new_k(11.0, 15.0, 10.0) == 10.0
    assert _beta_new_k(-20.0, 12.0, 10.0) == 10.0


def test_beta_relative_values():
    # c0 min(1, |dv|^2/c0^2): |dv| = (0.3, 0.4) -> 0.25/10 = 0.025
    assert _beta_relative_k(0.3, 0.4, 10.0) == pytest.approx(0.025, rel=1e-14)
    assert beta("relative", 0.5, 0.2, 10.0, dv_t=0.4) == pytest.approx(0.025, rel=1e-14)
    # approaching and separating alike: |dv| alone decides (U_l - U_r = -0.3 here)
    assert beta("relative", 0.2, 0.5, 10.0, dv_t=0.4) == pytest.approx(0.025, rel=1e-14)
    # the tangential jump counts: a pure shear pair
    assert _beta_relative_k(0.0, 2.0, 10.0) == pytest.approx(0.4, rel=1e-14)
    # equal velocities: zero
    assert _beta_relative_k(0.0, 0.0, 10.0) == 0.0
    # capped at c0 when |dv| > c0
    assert _beta_relative_k(12.0, 9.0, 10.0) == 10.0
    assert beta("relative", 8.0, -4.0, 10.0) == 10.0
    # c0 enters squared: 0.5^2/20
    assert _beta_relative_k(0.5, 0.0, 20.0) == pytest.approx(0.0125, rel=1e-14)


@pytest.mark.parametrize("kind", KINDS)
def test_beta_under_a_uniform_velocity(kind):
    """A uniform velocity W added to both states (a moving frame), on a separating and an
    approaching pair: every beta but the paper's new is unchanged; new's Ma^2 reads the velocities
    themselves (docs/scheme.md §2). Here relative's dv is built from U_l - U_r, so its invariance
    in the pair loop is tests/test_frame.py's."""
    c0, w, dv_t = 10.0, 0.5, 0.2
    for u_l, u_r in ((0.3, 0.7), (0.7, 0.3)):
        rest, moving = beta(kind, u_l, u_r, c0, 1.0, dv_t), beta(kind, u_l + w, u_r + w, c0, 1.0, dv_t)
        if kind == "new" and u_l < u_r:  # new acts on separating pairs only
            assert moving != pytest.approx(rest, rel=1e-3)
        else:
            assert moving == pytest.approx(rest, rel=1e-12)  # (u + w) - (u_r + w) rounds
        if kind == "zhang" and u_l > u_r:
            assert rest == pytest.approx(0.4, rel=1e-12)  # eta (U_l - U_r): not a trivial zero


def test_beta_dispatch_matches_each_formula():
    rng = np.random.default_rng(5)
    for _ in range(20):
        u_l, u_r = rng.normal(0, 3, 2)
        c0, eta = 10.0, 2.0
        assert beta("c0", u_l, u_r, c0, eta) == _beta_c0_k(u_l, u_r, c0)
        assert beta("zhang", u_l, u_r, c0, eta) == _beta_zhang_k(u_l, u_r, c0, eta)
        assert beta("new", u_l, u_r, c0, eta) == _beta_new_k(u_l, u_r, c0)
        dv_t = rng.normal(0, 3)
        assert beta("relative", u_l, u_r, c0, eta, dv_t) == _beta_relative_k(u_l - u_r, dv_t, c0)


# ------------------------------------------------------------------ eqs. (1), (2)
def test_interface_velocity_hand_value():
    # rho_l = 1000, rho_r = 1050, U_l = 0.3, U_r = -0.2, P_l = 500, P_r = 200, c0 = 20
    # (1000*0.3 + 1050*(-0.2))/2050 + 300/(20*2050) = 90/2050 + 15/2050 = 105/2050
    u = _u_star_k(1000.0, 1050.0, 0.3, -0.2, 500.0, 200.0, 20.0)
    assert u == pytest.approx(105.0 / 2050.0, rel=1e-13)
    # swapping the pressures changes the sign of the pressure term: 90/2050 - 15/2050
    u2 = _u_star_k(1000.0, 1050.0, 0.3, -0.2, 200.0, 500.0, 20.0)
    assert u2 == pytest.approx(75.0 / 2050.0, rel=1e-13)


def test_interface_pressure_hand_value():
    # (1000*200 + 1050*500)/2050 + beta*1000*1050*0.5/2050, beta = 20
    # = 725000/2050 + 10500000/2050 = 11225000/2050
    p = _p_star_k(1000.0, 1050.0, 0.3, -0.2, 500.0, 200.0, 20.0)
    assert p == pytest.approx(11225000.0 / 2050.0, rel=1e-13)
    # with beta = 0 only the density-weighted average remains (P_r weighted by rho_l)
    p0 = _p_star_k(1000.0, 1050.0, 0.3, -0.2, 500.0, 200.0, 0.0)
    assert p0 == pytest.approx(725000.0 / 2050.0, rel=1e-13)
    # separating pair: the dissipative term lowers P*
    p_sep = _p_star_k(1000.0, 1050.0, -0.2, 0.3, 500.0, 200.0, 20.0)
    assert p_sep == pytest.approx((725000.0 - 10500000.0) / 2050.0, rel=1e-13)


def test_interface_pressure_symmetry_under_swap():
    """Swapping left and right (and reversing e_ij, so U -> -U) leaves P* unchanged."""
    args = dict(rho_l=998.0, rho_r=1013.0, u_l=0.8, u_r=-0.1, p_l=-40.0, p_r=260.0)
    b = 7.0
    a = _p_star_k(args["rho_l"], args["rho_r"], args["u_l"], args["u_r"], args["p_l"], args["p_r"], b)
    s = _p_star_k(args["rho_r"], args["rho_l"], -args["u_r"], -args["u_l"], args["p_r"], args["p_l"], b)
    assert a == pytest.approx(s, rel=1e-14)
    # and U* changes sign
    c0 = 15.0
    ua = _u_star_k(args["rho_l"], args["rho_r"], args["u_l"], args["u_r"], args["p_l"], args["p_r"], c0)
    us = _u_star_k(args["rho_r"], args["rho_l"], -args["u_r"], -args["u_l"], args["p_r"], args["p_l"], c0)
    assert ua == pytest.approx(-us, rel=1e-14)


# ------------------------------------------------------------------ V*
def test_vector_interface_velocity():
    rho_l, rho_r = 1000.0, 1040.0
    theta = 0.6
    e = np.array([np.cos(theta), np.sin(theta)])
    t = np.array([-e[1], e[0]])
    v_l = np.array([0.4, -0.3])
    v_r = np.array([-0.1, 0.9])
    u_star = 0.123
    vs = v_star(rho_l, rho_r, v_l, v_r, u_star, e)
    assert vs @ e == pytest.approx(u_star, rel=1e-13)
    tang = (rho_l * (v_l @ t) + rho_r * (v_r @ t)) / (rho_l + rho_r)
    assert vs @ t == pytest.approx(tang, rel=1e-13)
    # hand value along the axes: e = x
    vs2 = v_star(1000.0, 3000.0, [1.0, 2.0], [3.0, -2.0], -0.5, [1.0, 0.0])
    np.testing.assert_allclose(vs2, [-0.5, (1000 * 2.0 + 3000 * -2.0) / 4000.0], rtol=1e-14)


def test_vector_interface_velocity_consistent_with_u_star_on_equal_states():
    v = np.array([0.3, -0.7])
    e = np.array([0.6, 0.8])
    u = _u_star_k(1000.0, 1000.0, v @ e, v @ e, 50.0, 50.0, 20.0)
    np.testing.assert_allclose(v_star(1000.0, 1000.0, v, v, u, e), v, rtol=1e-14, atol=1e-15)


@ti.kernel
def _v_star_direct_k(rho_l: float, rho_r: float, v_l: ti.types.ndarray(), v_r: ti.types.ndarray(),
                     p_l: float, p_r: float, c0: float, e: ti.types.ndarray(), out: ti.types.ndarray()):
    vs = riemann.interface_vector_velocity_direct(rho_l, rho_r, ti.Vector([v_l[0], v_l[1]]),
                                                  ti.Vector([v_r[0], v_r[1]]), p_l, p_r, 1.0 / c0,
                                                  ti.Vector([e[0], e[1]]))
    out[0] = vs[0]
    out[1] = vs[1]


@pytest.mark.parametrize("theta", [0.0, 0.6, 2.4, -1.1])
def test_direct_vector_velocity_equals_the_textbook_form(theta):
    """The solver's V* (no U* formed) is the same vector as U* e + (v_bar - U_bar e) with U*
    from eq. (1), to round-off, on an unequal, compressive, pressure-jump pair."""
    rho_l, rho_r, p_l, p_r, c0 = 998.0, 1031.0, -40.0, 620.0, 20.0
    e = np.array([np.cos(theta), np.sin(theta)])
    v_l, v_r = np.array([0.7, -0.2]), np.array([-0.3, 0.45])
    u_star = _u_star_k(rho_l, rho_r, v_l @ e, v_r @ e, p_l, p_r, c0)
    direct = np.zeros(2)
    _v_star_direct_k(rho_l, rho_r, v_l, v_r, p_l, p_r, c0, e, direct)
    np.testing.assert_allclose(direct, v_star(rho_l, rho_r, v_l, v_r, u_star, e), rtol=1e-13, atol=1e-15)
    # its normal part is U*, by hand: U* = U_bar + (P_l - P_r)/(c0 (rho_l + rho_r))
    u_bar = (rho_l * (v_l @ e) + rho_r * (v_r @ e)) / (rho_l + rho_r)
    assert direct @ e == pytest.approx(u_bar + (p_l - p_r) / (c0 * (rho_l + rho_r)), rel=1e-13)
