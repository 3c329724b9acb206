"""MUSCL reconstruction with the Van Leer limiter (taichi_sph/physics/muscl.py, docs/scheme.md §3)."""
import numpy as np
import pytest
import taichi as ti

from taichi_sph.physics.muscl import limited_half_slope, reconstruct_pair_scalar, reconstruct_pair_vector, van_leer


# ------------------------------------------------------------------ wrappers
@ti.kernel
def _van_leer(tau: ti.types.ndarray(), out: ti.types.ndarray()):
    for k in range(tau.shape[0]):
        out[k] = van_leer(tau[k])


@ti.kernel
def _half_slope(jump: ti.types.ndarray(), slope: ti.types.ndarray(), out: ti.types.ndarray()):
    for k in range(jump.shape[0]):
        out[k] = limited_half_slope(jump[k], slope[k])


@ti.kernel
def _rec_scalar(phi: ti.types.ndarray(), grad: ti.types.ndarray(), rji: ti.types.ndarray(),
                out: ti.types.ndarray()):
    """phi (n, 2): phi_i, phi_j; grad (n, 4): grad_i, grad_j; rji (n, 2); out (n, 2): phi_l, phi_r."""
    for k in range(phi.shape[0]):
        gi = ti.Vector([grad[k, 0], grad[k, 1]])
        gj = ti.Vector([grad[k, 2], grad[k, 3]])
        r = ti.Vector([rji[k, 0], rji[k, 1]])
        pl, pr = reconstruct_pair_scalar(phi[k, 0], phi[k, 1], gi, gj, r)
        out[k, 0] = pl
        out[k, 1] = pr


@ti.kernel
def _rec_vector(v: ti.types.ndarray(), grad: ti.types.ndarray(), rji: ti.types.ndarray(),
                out: ti.types.ndarray()):
    """v (n, 4): v_i, v_j; grad (n, 8): grad_i row-major, grad_j row-major; out (n, 4): v_l, v_r."""
    for k in range(v.shape[0]):
        vi = ti.Vector([v[k, 0], v[k, 1]])
        vj = ti.Vector([v[k, 2], v[k, 3]])
        gi = ti.Matrix([[grad[k, 0], grad[k, 1]], [grad[k, 2], grad[k, 3]]])
        gj = ti.Matrix([[grad[k, 4], grad[k, 5]], [grad[k, 6], grad[k, 7]]])
        r = ti.Vector([rji[k, 0], rji[k, 1]])
        vl, vr = reconstruct_pair_vector(vi, vj, gi, gj, r)
        out[k, 0] = vl[0]
        out[k, 1] = vl[1]
        out[k, 2] = vr[0]
        out[k, 3] = vr[1]


def psi(tau):
    tau = np.atleast_1d(np.asarray(tau, dtype=np.float64))
    out = np.zeros_like(tau)
    _van_leer(tau, out)
    return out


def half_slope(jump, slope):
    jump = np.atleast_1d(np.asarray(jump, dtype=np.float64))
    slope = np.atleast_1d(np.asarray(slope, dtype=np.float64))
    out = np.zeros_like(jump)
    _half_slope(jump, slope, out)
    return out


def rec_scalar(phi_i, phi_j, grad_i, grad_j, rji):
    phi = np.column_stack([phi_i, phi_j]).astype(np.float64)
    g = np.ascontiguousarray(np.column_stack([np.atleast_2d(grad_i), np.atleast_2d(grad_j)]), dtype=np.float64)
    r = np.ascontiguousarray(np.atleast_2d(rji), dtype=np.float64)
    out = np.zeros((len(phi), 2))
    _rec_scalar(phi, g, r, out)
    return out[:, 0], out[:, 1]


def rec_vector(v_i, v_j, G_i, G_j, rji):
    v = np.ascontiguousarray(np.column_stack([np.atleast_2d(v_i), np.atleast_2d(v_j)]), dtype=np.float64)
    n = len(v)
    g = np.ascontiguousarray(np.column_stack([np.reshape(G_i, (n, 4)), np.reshape(G_j, (n, 4))]), dtype=np.float64)
    r = np.ascontiguousarray(np.atleast_2d(rji), dtype=np.float64)
    out = np.zeros((n, 4))
    _rec_vector(v, g, r, out)
    return out[:, :2], out[:, 2:]


# ------------------------------------------------------------------ limiter
def test_van_leer_values():
    v = psi([1.0, 0.0, -1.0, 3.0, 1e6, -1e6, 0.5])
    assert v[0] == 1.0
    assert v[1] == 0.0
    assert v[2] == 0.0
    assert v[3] == pytest.approx(1.5, rel=1e-15)
    assert v[4] == pytest.approx(2.0, rel=1e-5)
    assert v[4] < 2.0
    assert v[5] == 0.0
    assert v[6] == pytest.approx(2.0 / 3.0, rel=1e-15)


def test_van_leer_symmetry_and_range():
    """psi(tau)/tau = psi(1/tau) (symmetric limiter) and 0 <= psi < 2."""
    tau = np.geomspace(1e-3, 1e3, 61)
    p = psi(tau)
    np.testing.assert_allclose(p / tau, psi(1.0 / tau), rtol=1e-13)
    assert np.all(p >= 0) and np.all(p < 2)
    assert np.all(psi(-tau) == 0.0)


def test_limited_half_slope_equals_limiter_form():
    rng = np.random.default_rng(11)
    jump = rng.uniform(0.01, 3.0, 200) * rng.choice([-1, 1], 200)
    slope = rng.uniform(0.01, 3.0, 200) * rng.choice([-1, 1], 200)
    got = half_slope(jump, slope)
    tau = jump / slope
    expected = np.where(jump * slope > 0, psi(tau) * slope / 2.0, 0.0)
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-15)
    same = jump * slope > 0
    assert same.sum() > 50 and (~same).sum() > 50
    assert np.all(got[~same] == 0.0)
    # the increment has the sign of the data and is never larger than the jump nor the slope
    assert np.all(np.sign(got[same]) == np.sign(jump[same]))
    assert np.all(np.abs(got[same]) <= np.minimum(np.abs(jump[same]), np.abs(slope[same])) + 1e-15)


def test_limited_half_slope_hand_values_and_zero_inputs():
    got = half_slope([1.0, 1.0, 2.0, 0.0, 1.0, -2.0], [1.0, 3.0, 1.0, 1.0, 0.0, -2.0])
    np.testing.assert_allclose(got, [0.5, 0.75, 2.0 / 3.0, 0.0, 0.0, -1.0], rtol=1e-15)
    assert np.all(np.isfinite(got))


# ------------------------------------------------------------------ reconstruction
def test_scalar_linear_field_reproduced_at_midpoint():
    rng = np.random.default_rng(3)
    n = 100
    a = np.array([1.7, -0.6])
    c = 4.2
    xi = rng.uniform(-1, 1, (n, 2))
    xj = xi + rng.uniform(-0.1, 0.1, (n, 2))
    phi = lambda x: c + x @ a  # noqa: E731
    grad = np.tile(a, (n, 1))
    pl, pr = rec_scalar(phi(xi), phi(xj), grad, grad, xj - xi)
    mid = phi(0.5 * (xi + xj))
    np.testing.assert_allclose(pl, mid, rtol=0, atol=1e-13)
    np.testing.assert_allclose(pr, mid, rtol=0, atol=1e-13)


def test_vector_linear_field_reproduced_at_midpoint():
    rng = np.random.default_rng(4)
    n = 100
    G = np.array([[0.3, -1.2], [2.0, 0.5]])  # G[a, b] = d v_a / d x_b
    b0 = np.array([0.1, -0.4])
    xi = rng.uniform(-1, 1, (n, 2))
    xj = xi + rng.uniform(-0.1, 0.1, (n, 2))
    vel = lambda x: b0 + x @ G.T  # noqa: E731
    Gs = np.tile(G.ravel(), (n, 1))
    vl, vr = rec_vector(vel(xi), vel(xj), Gs, Gs, xj - xi)
    mid = vel(0.5 * (xi + xj))
    np.testing.assert_allclose(vl, mid, rtol=0, atol=1e-13)
    np.testing.assert_allclose(vr, mid, rtol=0, atol=1e-13)
    # a transposed gradient (d v_b / d x_a) would not reproduce the field
    GsT = np.tile(G.T.ravel(), (n, 1))
    vlT, _ = rec_vector(vel(xi), vel(xj), GsT, GsT, xj - xi)
    assert np.max(np.abs(vlT - mid)) > 1e-3


def test_first_order_at_extremum():
    # phi has a maximum at i: the jump to j is negative, i's own slope towards j positive
    rji = np.array([[0.1, 0.0]])
    pl, pr = rec_scalar([1.0], [0.8], [[2.0, 0.0]], [[-3.0, 0.0]], rji)
    assert pl[0] == 1.0      # phi_l = phi_i: first order
    # j's slope (-0.3) has the jump's sign (-0.2): phi_r = 0.8 - (-0.2)(-0.3)/(-0.5) = 0.92
    assert pr[0] == pytest.approx(0.8 + 0.06 / 0.5, rel=1e-14)
    # both slopes against the jump: both sides first order
    pl, pr = rec_scalar([1.0], [0.8], [[2.0, 0.0]], [[1.0, 0.0]], rji)
    assert pl[0] == 1.0 and pr[0] == 0.8
    # vector: component 0 at an extremum, component 1 smooth (linear)
    vl, vr = rec_vector([[1.0, 0.0]], [[0.8, 0.2]], [[2.0, 0.0, 2.0, 0.0]], [[1.0, 0.0, 2.0, 0.0]], rji)
    assert vl[0, 0] == 1.0 and vr[0, 0] == 0.8
    assert vl[0, 1] == pytest.approx(0.1, rel=1e-14) and vr[0, 1] == pytest.approx(0.1, rel=1e-14)


def test_monotone_states_between_neighbours():
    rng = np.random.default_rng(7)
    n = 500
    xi = rng.uniform(-1, 1, (n, 2))
    rji = rng.uniform(-0.1, 0.1, (n, 2))
    phi_i = rng.normal(0, 1, n)
    jump = rng.uniform(0.001, 1.0, n) * rng.choice([-1, 1], n)
    phi_j = phi_i + jump
    # gradients whose slope along r_ji has the jump's sign, with magnitudes up to 10x the jump
    def grad_with_slope(s):
        return rji * (s / np.einsum("ka,ka->k", rji, rji))[:, None]
    s_i = jump * rng.uniform(0.01, 10.0, n)
    s_j = jump * rng.uniform(0.01, 10.0, n)
    gi = grad_with_slope(s_i) + np.column_stack([-rji[:, 1], rji[:, 0]]) * rng.normal(0, 5, n)[:, None]
    gj = grad_with_slope(s_j)
    pl, pr = rec_scalar(phi_i, phi_j, gi, gj, rji)
    lo = np.minimum(phi_i, phi_j) - 1e-14
    hi = np.maximum(phi_i, phi_j) + 1e-14
    assert np.all((pl >= lo) & (pl <= hi))
    assert np.all((pr >= lo) & (pr <= hi))
    # reconstruction really happened (not first order everywhere)
    assert np.all(pl != phi_i) and np.all(pr != phi_j)
    # Van Leer harmonic mean: phi_l - phi_i = jump s_i/(jump + s_i)
    np.testing.assert_allclose(pl - phi_i, jump * s_i / (jump + s_i), rtol=1e-9, atol=1e-14)
