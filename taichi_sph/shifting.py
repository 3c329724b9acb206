"""Particle shifting (--shifting delta-plus): a position change after each step that keeps the
particles evenly spread where the tensile instability and the stretching of the flow would
clump them.

The shifting law of delta+-SPH (Sun, Colagrossi, Marrone, Antuono & Zhang 2017, "The delta
plus-SPH model: simple procedures for a further improvement of the SPH scheme", CMAME 315:25-49,
their eq. for delta r), on the concentration gradient of Lind et al. (2012, J. Comput. Phys.
231:1499-1523) with its anti-clustering term:

    delta r_i = -CFL Ma (2h)^2 grad C_i,   Ma = max|v| / c0                       (shift_of)
    grad C_i = sum_j V_j [1 + R (W_ij/W(dp))^n] grad_i W_ij, R = 0.2, n = 4       (free_surface.py)

Ma from the guard's max |v| over the fluid at the start of the step; the length of delta r
capped at MAX_SHIFT dp a step (DualSPHysics' recommended maximum). A fluid at rest (Ma = 0)
is never moved; a regular lattice has grad C = 0 in its bulk.

Free surface: detected by the divergence of position (Lind et al. 2012; DualSPHysics' ShiftTFS
1.5 in 2D, free_surface.py). On the surface and within a support of it (SURFACE, NEAR) the
outward normal part of the shift is removed, delta r - max(delta r.n, 0) n, n the outward normal
(free_surface.outward_normal, the kernel average of grad C): no particle is shifted out across the surface, nor pushed
outwards by the kernel's truncation there (where grad C points into the fluid). Sun et al. and
Lind et al. remove the inward part too, (I - n n) delta r; kept here, it lets a pair stacked
across a thin sheet (every particle of a sheet a few dp thick is NEAR) move apart. The
correction applies to the part of grad C from the neighbours CLOSE_PAIR = 0.75 dp away or more,
which holds the truncation; the part from closer ones (a clumped partner: none on a lattice) is
kept whole, so that a clumped pair at the surface is pushed apart along the normal too (its two
pushes are equal and opposite: no net drift). Corrected first, then capped: a surface
particle's large outward truncation push no longer shrinks what is left of its shift.
Measured at U = 5, c0 = 20, zhang eta 0.1, t = 0.3: with the correction on the whole grad C,
1.8 % clumped at the end, 153 of the 242 clumped particles on the surface, a pair 0.008 dp apart.

Transported fields: the density is corrected to first order, rho_i += delta r . grad rho_i,
grad rho_i = sum_j V_j (rho_j - rho_i) grad_i W_ij (Lind et al.'s Taylor correction, for rho
alone; the output pressure follows it). Without it the jets with MUSCL went unstable at
t = 0.087 s (U = 5, c0 = 20, every beta: density 1.5 rho0 at the stagnation point), where the
shift is a steady flux through the flow that the continuity equation does not see. The
velocity is not corrected: a Taylor correction v + delta r . grad v would change the total
momentum by sum m delta r . grad v, which does not vanish, while uncorrected the shift leaves
the momentum exactly as it was (tests/test_shifting.py). The mass is per particle and stays.

Why this law: DualSPHysics' (Lind et al.'s grad C with D = 2 h |v_i| dt, the particle's own
speed) was tried first and is not enough here: jets U = 5, c0 = 20, beta new, t = 0.3 ended with
2.5 % of the particles clumped (< 0.5 dp) and a pair 0.087 dp apart, the closest pairs near the
jets' centre, where the fluid stagnates (|v| 0.1-0.5 m/s) and that coefficient vanishes. The
delta+ coefficient scales with the flow's Mach number instead, the same everywhere. The
transport velocity of Adami et al. (2013, SPHinXsys, PySPH) changes the momentum equation
itself, which the paper's scheme must not see.

In a step (integrators.py, particle_kernels.py) the shift is fused into the step's last launch:
right after the last pair loop it runs the detection (FreeSurface.detect_loops) over the stage's
lists at the stage's positions x^h, and the final update applies `apply` after the drift to
x^{n+1}: no launch, list pass or guard pass of its own (before, a launch after the step made the
lists current at x^{n+1} first). Cost: the two gathers, about 1.3 times the first-order rates
loop (tools/bench.py --shifting none delta-plus). `shift()` is the operator alone, on the
current state (detection at the current positions).
"""
import taichi as ti

from .free_surface import INTERIOR, FreeSurface
from .particles import FLUID

MAX_SHIFT = 0.1     # [dp] longest shift a step


@ti.func
def shift_of(grad_c, mach, cfl, h):
    """delta r = -CFL Ma (2h)^2 grad C."""
    return -(cfl * mach * 4.0 * h * h) * grad_c


@ti.func
def capped(d, dp):
    """d with its length capped at MAX_SHIFT dp."""
    length = d.norm()
    cap = MAX_SHIFT * dp
    out = d
    if length > cap:
        out = d * (cap / length)
    return out


@ti.func
def without_outward_part(d, n):
    """d less its component along the outward unit normal n where that is positive:
    d - max(d.n, 0) n. Nothing is shifted out across the surface (n = 0: d unchanged)."""
    dn = d.dot(n)
    out = d
    if dn > 0.0:
        out = d - dn * n
    return out


@ti.data_oriented
class Shifting:
    """The post-step shift of a solver's fluid particles (Solver hooks it after each step)."""

    name = "delta-plus"

    def __init__(self, solver, surface: FreeSurface):
        self.s = solver
        self.surface = surface

    def shift(self, speed2=None):
        """The shift alone, on the current state (detection at the current positions; the lists
        must hold them): the operator a step applies, for relaxing a particle set or testing.
        speed2: the max |v|^2 over the fluid that sets the Mach number (default: the guard's
        last, Solver.check)."""
        self._shift(self.s._v_max2 if speed2 is None else speed2)

    @ti.func
    def mach(self, speed2):
        """Ma = max|v| / c0 from the max |v|^2 at the start of the step."""
        return ti.sqrt(speed2) * self.s.prm.inv_c0[None]

    @ti.func
    def apply(self, i, mach):
        """Fluid particle i shifted from its own detection fields only (no particle reads
        another's new x), its density corrected to the new position."""
        S = self.s
        P = S.particles
        F = self.surface
        R = S.prm
        d = shift_of(F.grad_c[i], mach, R.cfl[None], S.h)
        if F.surface[i] != INTERIOR:
            d = without_outward_part(d, F.normal[i])
        d = capped(d + shift_of(F.grad_c_close[i], mach, R.cfl[None], S.h), S.cfg.dp)
        P.x[i] = S._drifted(P.x[i], d, 1.0)
        P.rho[i] += d.dot(F.grad_rho[i])  # the density at the new position (Taylor)

    @ti.kernel
    def _shift(self, speed2: float):
        """Detection (two gathers with the current positions), then the shift, which also guards
        the shifted state."""
        S = self.s
        P = S.particles
        self.surface.detect_loops()
        mach = self.mach(speed2)
        S._reset_reductions()
        for i in range(S.n):
            if P.kind[i] == FLUID:
                self.apply(i, mach)
                S._finish_particle(i)
        S._pack_reductions()
