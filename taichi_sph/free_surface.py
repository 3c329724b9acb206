"""Free-surface detection by the divergence of position, and the fields the shifting uses.

    div r_i = -sum_j V_j r_ij . grad_i W_ij                                (Lind et al. 2012)
    grad C_i = sum_j V_j [1 + R (W_ij / W(dp))^n] grad_i W_ij              (ibid., R = 0.2, n = 4)

div r is 2 (the dimension) wherever the kernel support is full and drops where it is truncated:
on a square lattice (h = 2 dp) 1.998 in the bulk, 1.18 on the edge row, 1.63 on the next, 1.94
on the third, 1.29 diagonally inside a corner (tests/test_shifting.py). A particle is on the free SURFACE when div r < SURFACE_DIVERGENCE (1.5,
DualSPHysics' ShiftTFS for 2D), NEAR it when a neighbour within the support is on it (the band
where the kernel is truncated and grad C points into the fluid), INTERIOR otherwise. Walls are
neighbours like any other (a fluid particle at a wall has a full support); walls are never
classified (INTERIOR).

grad C is the concentration gradient of Lind et al.'s Fickian shifting (shifting.py), kept in
two parts: the neighbours closer than CLOSE_PAIR dp (clumped partners; none on a lattice) and the
rest, which holds the kernel's truncation at a surface (shifting.py corrects only that one). The
bracket is their anti-clustering term, after Monaghan's tensile correction: it grows for a
pair closer than dp, so that a clumped pair is pushed apart harder. It points towards more
particles: into the fluid near the surface, -grad C/|grad C| is the outward normal.

FreeSurface gathers over the solver's neighbour list in the list's order: no atomics, bitwise
repeatable. fields() runs the detection at snapshots, on lists made current at the current positions
(`surface`, `div_r` are written to particles.h5 as free_surface and position_divergence); with
shifting on, every step runs detect_loops in its last launch, at the stage's positions
(shifting.py).
"""
import numpy as np
import taichi as ti

from .kernel import kernel_gradient_factor, wendland_c2
from .particles import FLUID

INTERIOR, NEAR, SURFACE = 0, 1, 2
SURFACE_DIVERGENCE = 1.5   # div r below this: on the free surface (2D)
BULK_DIVERGENCE = 2.0      # div r with a full support (2D)
TENSILE_R = 0.2            # anti-clustering term of grad C: R (W_ij / W(dp))^n
TENSILE_N = 4
CLOSE_PAIR = 0.75          # [dp] neighbours closer than this make grad C's close part (grad_c_close)


@ti.func
def position_divergence_term(vol_j, f, r):
    """-V_j r_ij . grad_i W_ij of one pair, with grad_i W_ij = F(r) r_ij: -V_j F r^2."""
    return -vol_j * f * r * r


@ti.func
def concentration_gradient_term(vol_j, w, w_dp, grad_w):
    """V_j [1 + R (W_ij/W(dp))^n] grad_i W_ij of one pair (Lind et al. 2012)."""
    ratio = w / w_dp
    t = ratio * ratio
    return vol_j * (1.0 + TENSILE_R * t * t) * grad_w  # n = 4


@ti.func
def surface_class(div_r, surface_neighbours):
    """SURFACE when div r < SURFACE_DIVERGENCE, NEAR with a surface neighbour, else INTERIOR."""
    c = INTERIOR
    if div_r < SURFACE_DIVERGENCE:
        c = SURFACE
    elif surface_neighbours > 0:
        c = NEAR
    return c


@ti.func
def outward_normal(smoothed_grad_c):
    """n = -<grad C>/|<grad C>|, <grad C> = sum_j V_j W_ij grad C_j over the particle and its
    neighbours, grad C without the close part (a clumped partner does not turn it): the
    direction of the surface over a support. Zero where the sum vanishes (a lattice's bulk).
    (The neighbours' kernel-weighted centroid was tried instead: its normal keeps more of the
    far part's shift in the surface band, and the jets with MUSCL at U = 5 then went unstable
    at t = 0.087 s, every beta, density 1.5 rho0 at the stagnation point.)"""
    g2 = smoothed_grad_c.dot(smoothed_grad_c)
    n = ti.Vector.zero(float, 2)
    if g2 > 0.0:
        n = -smoothed_grad_c / ti.sqrt(g2)
    return n


@ti.data_oriented
class FreeSurface:
    """Per-particle div r, grad C and class (SURFACE, NEAR, INTERIOR) of a solver's particles."""

    def __init__(self, solver):
        self.s = solver
        n = solver.n
        self.div_r = ti.field(float, n)
        self.grad_c = ti.Vector.field(2, float, n)        # the neighbours at CLOSE_PAIR dp or more
        self.grad_c_close = ti.Vector.field(2, float, n)  # those closer (clumped partners)
        self.grad_rho = ti.Vector.field(2, float, n)      # sum_j V_j (rho_j - rho_i) grad_i W_ij
        self.surface = ti.field(ti.i32, n)
        self.normal = ti.Vector.field(2, float, n)
        vec = ti.types.vector(2, float)
        self.Acc = ti.types.struct(div=float, grad=vec, grad_close=vec, grad_rho=vec)
        self.BandAcc = ti.types.struct(count=ti.i32, grad=vec)

    @ti.func
    def _density(self, j):
        """The fluid's written density (after a step rho^{n+1}; in a step's last launch, before
        its update, still rho^n); a wall's extrapolated density (its rho stays rho0)."""
        S = self.s
        rho = S.particles.rho[j]
        if S.particles.kind[j] != FLUID:
            rho = S.dens[j]
        return rho

    @ti.func
    def _concentration_task(self, i, j, r_ij, r, acc: ti.template()):
        S = self.s
        rho_j = self._density(j)
        vol_j = S.prm.mass[None] / rho_j
        f = kernel_gradient_factor(r, S.h)
        acc.grad_rho += (vol_j * (rho_j - S.particles.rho[i]) * f) * r_ij
        w = wendland_c2(r, S.h)
        acc.div += position_divergence_term(vol_j, f, r)
        g = concentration_gradient_term(vol_j, w, wendland_c2(S.cfg.dp, S.h), f * r_ij)
        if r < CLOSE_PAIR * S.cfg.dp:
            acc.grad_close += g
        else:
            acc.grad += g

    @ti.func
    def _band_task(self, i, j, r_ij, r, acc: ti.template()):
        """A surface neighbour counts if within the support (W > 0: the lists also hand over
        candidates up to the skin beyond it), its grad C by its weight."""
        S = self.s
        if S.particles.kind[j] == FLUID:
            w = wendland_c2(r, S.h)
            acc.count += ti.select(w > 0.0 and self.div_r[j] < SURFACE_DIVERGENCE, 1, 0)
            acc.grad += (S.prm.mass[None] / S.particles.rho[j] * w) * self.grad_c[j]

    @ti.func
    def concentration(self, i):
        """div r, grad C and grad rho of particle i (one gather over its neighbours; the
        defaults of a full support for a wall)."""
        S = self.s
        zero = ti.Vector.zero(float, 2)
        acc = self.Acc(div=BULK_DIVERGENCE, grad=zero, grad_close=zero, grad_rho=zero)
        if S.particles.kind[i] == FLUID:
            acc.div = 0.0
            S.pairs.for_each_listed(i, self._concentration_task, acc)  # every term carries W or grad W
        self.div_r[i] = acc.div
        self.grad_c[i] = acc.grad
        self.grad_c_close[i] = acc.grad_close
        self.grad_rho[i] = acc.grad_rho

    @ti.func
    def band_loops(self):
        """The second gather (a top-level loop, once every particle has its div r and grad C):
        each fluid particle's class from its neighbours' div r, and its outward normal from
        their grad C."""
        S = self.s
        P = S.particles
        for i in range(S.n):
            c = INTERIOR
            n_i = ti.Vector.zero(float, 2)
            if P.kind[i] == FLUID:
                band = self.BandAcc(count=0, grad=(S.prm.mass[None] / P.rho[i] * wendland_c2(0.0, S.h))
                                    * self.grad_c[i])
                S.pairs.for_each_listed(i, self._band_task, band)
                c = surface_class(self.div_r[i], band.count)
                n_i = outward_normal(band.grad)
            self.surface[i] = c
            self.normal[i] = n_i

    @ti.func
    def detect_loops(self):
        """Both gathers, at the current positions (top-level loops, so that a kernel can fuse
        them into its launch)."""
        for i in range(self.s.n):
            self.concentration(i)
        self.band_loops()

    @ti.kernel
    def _detect(self, surface: ti.types.ndarray(ndim=1), div_r: ti.types.ndarray(ndim=1)):
        """Both gathers, and their outputs copied into the host's arrays (one kernel to compile)."""
        self.detect_loops()
        for i in range(self.s.n):
            surface[i] = self.surface[i]
            div_r[i] = self.div_r[i]

    def fields(self):
        """{free_surface (i32: 0 interior, 1 near, 2 surface), position_divergence (f64)} in the
        solver's current particle order, computed now from the current positions."""
        surface, div_r = np.empty(self.s.n, np.int32), np.empty(self.s.n, self.s.particles.host_float)
        self._detect(surface, div_r)
        return {"free_surface": surface, "position_divergence": div_r.astype(np.float64)}
