"""MUSCL reconstruction of pair states with a Van Leer limiter (paper §II.A; docs/scheme.md §3).

For a pair (i, j) with r_ji = r_j - r_i and centred jump d = phi_j - phi_i, each side's
own slope estimate is s_i = grad(phi_i).r_ji and s_j = grad(phi_j).r_ji. The states at the
pair midpoint are
    phi_l = phi_i + psi(d/s_i)/2 * s_i,    phi_r = phi_j - psi(d/s_j)/2 * s_j,
with the Van Leer limiter psi(tau) = (tau + |tau|)/(1 + |tau|): psi -> 1 for smooth data
(linear fields are reproduced exactly), psi = 0 at extrema (first order).
"""
import taichi as ti


@ti.func
def van_leer(tau):
    """Van Leer limiter psi(tau) = (tau + |tau|) / (1 + |tau|)."""
    return (tau + ti.abs(tau)) / (1.0 + ti.abs(tau))


@ti.func
def limited_half_slope(jump, slope):
    """psi(jump/slope) * slope / 2, written as jump*slope/(jump + slope) when both have the same
    sign (the Van Leer harmonic mean) so that slope -> 0 needs no division by zero."""
    prod = jump * slope
    same_sign = prod > 0.0
    # select, not branch (the sign test is random from pair to pair); the guarded
    # denominator keeps the unused side finite
    return ti.select(same_sign, prod / ti.select(same_sign, jump + slope, 1.0), 0.0)


@ti.func
def reconstruct_pair_scalar(phi_i, phi_j, grad_i, grad_j, r_ji):
    """Left and right midpoint states of a scalar field."""
    jump = phi_j - phi_i
    phi_l = phi_i + limited_half_slope(jump, grad_i.dot(r_ji))
    phi_r = phi_j - limited_half_slope(jump, grad_j.dot(r_ji))
    return phi_l, phi_r


@ti.func
def reconstruct_pair_vector(v_i, v_j, grad_i, grad_j, r_ji):
    """Component-wise reconstruction of a 2-vector; grad[a, b] = d v_a / d x_b."""
    v_l = v_i
    v_r = v_j
    for a in ti.static(range(2)):
        jump = v_j[a] - v_i[a]
        s_i = grad_i[a, 0] * r_ji[0] + grad_i[a, 1] * r_ji[1]
        s_j = grad_j[a, 0] * r_ji[0] + grad_j[a, 1] * r_ji[1]
        v_l[a] = v_i[a] + limited_half_slope(jump, s_i)
        v_r[a] = v_j[a] - limited_half_slope(jump, s_j)
    return v_l, v_r
