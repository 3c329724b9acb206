"""Wendland C2 kernel (taichi_sph/physics/kernel.py): values, derivative, lattice sums, gradient direction."""
import math

import numpy as np
import pytest
import taichi as ti

from taichi_sph.physics.kernel import (SUPPORT_FACTOR, kernel_gradient, kernel_gradient_factor, wendland_c2,
                               wendland_c2_dwdr)


# ------------------------------------------------------------------ wrappers
@ti.kernel
def _w(r: ti.types.ndarray(), h: float, out: ti.types.ndarray()):
    for k in range(r.shape[0]):
        out[k] = wendland_c2(r[k], h)


@ti.kernel
def _dwdr(r: ti.types.ndarray(), h: float, out: ti.types.ndarray()):
    for k in range(r.shape[0]):
        out[k] = wendland_c2_dwdr(r[k], h)


@ti.kernel
def _grad(rij: ti.types.ndarray(), h: float, out: ti.types.ndarray()):
    """rij[k] = r_i - r_j (shape (n, 2)); out[k] = grad_i W_ij."""
    for k in range(rij.shape[0]):
        v = ti.Vector([rij[k, 0], rij[k, 1]])
        g = kernel_gradient(v, v.norm(), h)
        out[k, 0] = g[0]
        out[k, 1] = g[1]


def W(r, h):
    r = np.atleast_1d(np.asarray(r, dtype=np.float64))
    out = np.zeros_like(r)
    _w(r, h, out)
    return out


def dWdr(r, h):
    r = np.atleast_1d(np.asarray(r, dtype=np.float64))
    out = np.zeros_like(r)
    _dwdr(r, h, out)
    return out


def grad(rij, h):
    rij = np.ascontiguousarray(np.atleast_2d(rij), dtype=np.float64)
    out = np.zeros_like(rij)
    _grad(rij, h, out)
    return out


def W_exact(r, h):
    q = np.asarray(r) / h
    return np.where(q < 2, 7.0 / (4 * math.pi * h * h) * (1 - q / 2) ** 4 * (2 * q + 1), 0.0)


# ------------------------------------------------------------------ values
def test_support_factor_is_two():
    assert SUPPORT_FACTOR == 2.0


def test_value_at_origin():
    for h in (0.01, 0.05, 1.0):
        assert W(0.0, h)[0] == pytest.approx(7.0 / (4.0 * math.pi * h * h), rel=1e-14)


def test_value_against_closed_form():
    h = 0.04
    r = np.linspace(0.0, 2.5 * h, 51)
    np.testing.assert_allclose(W(r, h), W_exact(r, h), rtol=1e-13, atol=1e-12)
    # a hand value: q = 1 -> 7/(4 pi h^2) * (1/2)^4 * 3 = 21/(64 pi h^2)
    assert W(h, h)[0] == pytest.approx(21.0 / (64.0 * math.pi * h * h), rel=1e-13)


def test_zero_at_and_beyond_support():
    h = 0.1
    r = np.array([2 * h, 2 * h * (1 + 1e-12), 2.5 * h, 10 * h])
    assert np.all(W(r, h) == 0.0)
    assert np.all(dWdr(r, h) == 0.0)
    # just inside the support it is positive (but tiny)
    assert W(2 * h * (1 - 1e-3), h)[0] > 0.0


def test_positive_and_decreasing_inside_support():
    h = 0.3
    r = np.linspace(0.0, 2 * h, 201)[:-1]
    w = W(r, h)
    assert np.all(w > 0.0)
    assert np.all(np.diff(w) < 0.0)


def test_dwdr_matches_central_difference():
    h = 0.05
    eps = 1e-6 * h
    r = np.array([0.05, 0.3, 0.7, 1.0, 1.3, 1.7, 1.95]) * h
    fd = (W(r + eps, h) - W(r - eps, h)) / (2 * eps)
    d = dWdr(r, h)
    scale = 7.0 / (4 * math.pi * h ** 3)
    np.testing.assert_allclose(d, fd, rtol=1e-6, atol=1e-7 * scale)


def test_dwdr_non_positive_and_zero_at_origin():
    h = 0.02
    r = np.linspace(0.0, 3 * h, 301)
    d = dWdr(r, h)
    assert np.all(d <= 0.0)
    assert d[0] == 0.0
    assert np.all(d[(r > 0) & (r < 2 * h)] < 0.0)


def test_integral_over_plane_is_one():
    """int_0^2h W 2 pi r dr = 1 (midpoint rule, fine)."""
    h = 0.7
    n = 20000
    dr = 2 * h / n
    r = (np.arange(n) + 0.5) * dr
    integral = np.sum(W(r, h) * 2 * math.pi * r) * dr
    assert abs(integral - 1.0) < 1e-7


# ------------------------------------------------------------------ lattice sums
def _lattice(dp, h):
    m = int(math.ceil(2 * h / dp)) + 1
    k = np.arange(-m, m + 1)
    gx, gy = np.meshgrid(k * dp, k * dp)
    rji = np.column_stack([gx.ravel(), gy.ravel()])  # r_j - r_i with i at the origin
    return rji


def test_lattice_normalisation_zeroth_moment():
    dp = 0.01
    h = 2 * dp
    rji = _lattice(dp, h)
    r = np.linalg.norm(rji, axis=1)
    s = np.sum(W(r, h)) * dp * dp
    # the discrete sum of Wendland C2 on a square lattice with h = 2 dp is 1.0012058 (a property of
    # the kernel and the lattice, not an implementation error): 2e-3 is the honest tolerance, and the
    # sum must equal the closed form's sum to round-off
    assert abs(s - 1.0) < 2e-3, s
    assert s == pytest.approx(np.sum(W_exact(r, h)) * dp * dp, rel=1e-12)


def test_lattice_first_moment_vanishes():
    dp = 0.01
    h = 2 * dp
    rji = _lattice(dp, h)
    r = np.linalg.norm(rji, axis=1)
    m1 = (rji * W(r, h)[:, None]).sum(axis=0) * dp * dp
    assert np.all(np.abs(m1) < 1e-12 * dp)


def test_lattice_gradient_consistency_is_identity():
    """sum_j V_j (r_j - r_i) (x) grad_i W_ij = I on a full lattice (h = 2 dp)."""
    dp = 0.01
    h = 2 * dp
    rji = _lattice(dp, h)
    g = grad(-rji, h)  # grad_i W_ij takes r_ij = r_i - r_j = -rji
    M = np.einsum("ka,kb->ab", rji, g) * dp * dp
    np.testing.assert_allclose(M, np.eye(2), atol=2e-3)  # diagonal is 0.99920 on this lattice
    assert abs(M[0, 1]) < 1e-12 and abs(M[1, 0]) < 1e-12
    # the sum of gradients over a symmetric neighbourhood vanishes
    assert np.all(np.abs(g.sum(axis=0)) * dp * dp * h < 1e-12)


# ------------------------------------------------------------------ gradient direction
def test_gradient_points_from_i_towards_j():
    h = 0.05
    rng = np.random.default_rng(1)
    rji = rng.uniform(-2 * h, 2 * h, size=(200, 2)) / math.sqrt(2)  # |r| < 2h
    rji = rji[np.linalg.norm(rji, axis=1) > 1e-3 * h]
    g = grad(-rji, h)
    assert np.all(np.einsum("ka,ka->k", g, rji) > 0.0)
    # parallel to r_j - r_i with magnitude |dW/dr|
    r = np.linalg.norm(rji, axis=1)
    np.testing.assert_allclose(g, -dWdr(r, h)[:, None] * rji / r[:, None], rtol=1e-13, atol=1e-10)
    cross = g[:, 0] * rji[:, 1] - g[:, 1] * rji[:, 0]
    assert np.all(np.abs(cross) < 1e-12 * np.abs(g).max() * h)


def test_gradient_antisymmetric():
    h = 0.05
    rng = np.random.default_rng(2)
    rij = rng.uniform(-1.4 * h, 1.4 * h, size=(100, 2))
    gi = grad(rij, h)    # grad_i W_ij
    gj = grad(-rij, h)   # grad_j W_ji
    np.testing.assert_array_equal(gi, -gj)


def test_gradient_zero_at_origin_and_outside_support():
    h = 0.05
    g = grad(np.array([[0.0, 0.0], [2 * h, 0.0], [0.0, -3 * h], [1.5 * h, 1.5 * h]]), h)
    assert np.all(g == 0.0)
    assert np.all(np.isfinite(g))



@ti.kernel
def _factor(r: ti.types.ndarray(), h: float, out: ti.types.ndarray()):
    for k in range(r.shape[0]):
        out[k] = kernel_gradient_factor(r[k], h)


def test_gradient_factor_is_dwdr_over_r():
    """F(r) = (dW/dr)/r, what the pair loops use (grad W = F r_ij): equal to the textbook
    form inside the support, finite at r = 0 (its limit), zero at and beyond 2h."""
    h = 0.03
    r = np.array([1e-9, 0.05, 0.3, 0.7, 1.0, 1.5, 1.99, 2.0, 2.3]) * h
    f = np.zeros_like(r)
    _factor(r, h, f)
    inside = r < 2 * h
    np.testing.assert_allclose(f[inside], dWdr(r[inside], h) / r[inside], rtol=1e-12)
    assert np.all(f[~inside] == 0.0)
    f0 = np.zeros(1)
    _factor(np.zeros(1), h, f0)
    assert f0[0] == pytest.approx(-35.0 / (4.0 * math.pi * h ** 4), rel=1e-14)
    # and F r_ij is the gradient
    rij = np.array([[0.4 * h, -0.9 * h], [-1.2 * h, 0.3 * h]])
    fr = np.zeros(2)
    _factor(np.linalg.norm(rij, axis=1), h, fr)
    np.testing.assert_allclose(fr[:, None] * rij, grad(rij, h), rtol=1e-12)


def test_geometry_support_factor_is_the_kernels():
    from taichi_sph.engine import geometry
    from taichi_sph.physics import kernel
    assert geometry.SUPPORT_FACTOR == kernel.SUPPORT_FACTOR
