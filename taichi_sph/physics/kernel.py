"""Wendland C2 smoothing kernel in 2D, support radius 2h (docs/scheme.md §4)."""
import math

import taichi as ti

SUPPORT_FACTOR = 2.0  # kernel support radius = 2 h


@ti.func
def wendland_c2(r, h):
    """W(r, h) = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1), q = r/h <= 2."""
    q = r * (1.0 / h)
    w = 0.0
    if q < 2.0:
        t = 1.0 - 0.5 * q
        w = 7.0 / (4.0 * math.pi * h * h) * t * t * t * t * (2.0 * q + 1.0)
    return w


@ti.func
def wendland_c2_dwdr(r, h):
    """dW/dr = -7/(4 pi h^2) * 5 q (1 - q/2)^3 / h (always <= 0)."""
    q = r * (1.0 / h)
    dw = 0.0
    if q < 2.0:
        t = 1.0 - 0.5 * q
        dw = -7.0 / (4.0 * math.pi * h * h * h) * 5.0 * q * t * t * t
    return dw


@ti.func
def kernel_gradient(r_ij, r, h):
    """grad_i W_ij for r_ij = r_i - r_j: dW/dr * r_ij / r. It points from i towards j."""
    g = ti.Vector.zero(float, 2)
    if r > 0.0:
        g = wendland_c2_dwdr(r, h) * (1.0 / r) * r_ij
    return g


@ti.func
def kernel_gradient_factor(r, h):
    """F(r) = (dW/dr) / r = -35/(4 pi h^4) (1 - q/2)^3, so that grad_i W_ij = F r_ij.

    The 1/r of the gradient cancels the q of dW/dr, so the pair loops need neither a
    division nor an r > 0 test for it; 0 beyond the support (branch-free)."""
    t = ti.max(1.0 - r * (0.5 / h), 0.0)
    return -35.0 / (4.0 * math.pi * h * h * h * h) * t * t * t
