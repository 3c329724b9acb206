"""The run's physical and numerical parameters as run-time values (0-d fields) of the kernels.

A Python number that a kernel reads is folded into the compiled code and enters the key of
Taichi's offline cache: every new c0 or eta compiled the kernels again. Read from 0-d fields,
the numbers leave the compiled code, which then depends on the scheme (beta form, MUSCL,
integrator, walls, viscosity, periodicity, beta statistics, shifting, precision, arch) and on
the geometry (the particle count and the neighbour grid, which fix the fields' shapes): a
second run of a compiled scheme and geometry with other numbers loads every kernel from the
cache (tests/test_compile_once.py).

h and dp stay compile-time (Solver.h, cfg.dp): they set the neighbour grid (its support 2h,
cell width and counts) and the particle count, which are compiled in anyway, so a run-time h
would bring no cache hit; and it would cost two divisions a pair, because fast_math lets LLVM
reassociate r * (0.5 / h) and the kernel's factor -35/(4 pi h^4) into divisions inside the pair
loop (measured: the jets' rates kernel 10-14 % slower). The mass rho0 dp^2 is run-time, with
rho0.

Filled once from SolverConfig by one kernel launch whose arguments are the values (a
`field[None] = value` from Python launches, and compiles, a writer kernel per field). Each
value is rounded from the host's f64 to the run's precision, as a folded constant was. Results
move in the last bits only: under fast_math (Taichi's default) the compiler reassociates a
loaded value otherwise than a constant (the README's figures move from their 13th significant
digit on); without it they are bitwise the folded constants' but for beta new, whose Ma^2 is
a product by 1/c0^2 now, as fast_math made of the constant.
"""
import taichi as ti

SCALARS = ("c0", "rho0", "eta", "mass", "mu", "cfl", "density_band", "inv_c0", "inv_c0_sq", "two_mass",
           "two_mass_mu")
VECTORS = ("g", "v_wall")
# the SolverConfig fields these values come from (and the time step, on the host): two configs
# that differ in these alone run the same compiled kernels (Solver.compile_key)
CONFIG_FIELDS = ("c0", "rho0", "eta", "nu", "cfl", "density_band", "body_force", "wall_velocity", "fixed_dt")


@ti.data_oriented
class RunParameters:
    """c0 [m/s], rho0 [kg/m^3], eta (zhang's, eq. 5), mass = rho0 dp^2 [kg per unit depth],
    mu = rho0 nu [Pa s], cfl, density_band (the guard's), g (body force [m/s^2]) and v_wall
    (wall velocity [m/s]): each a 0-d field in the run's precision, read as `prm.c0[None]`.
    Derived on the host (f64, as the compiler folded them from constants), for the pair loops:
    inv_c0 = 1/c0 and inv_c0_sq = 1/c0^2 (a division by a run-time value stays a division a
    pair: fast_math has no reciprocal licence), two_mass = 2 mass (the factor 2 of eqs. 3, 4)
    and two_mass_mu = 2 mass mu (Morris): a product of run-time values is not hoisted once
    reassociated with the pair's terms, and in f32 it would round otherwise than the constant."""

    def __init__(self, cfg):
        for name in SCALARS:
            setattr(self, name, ti.field(float, ()))
        for name in VECTORS:
            setattr(self, name, ti.Vector.field(2, float, ()))
        self.fill(cfg)

    def fill(self, cfg):
        """The values of `cfg`, in one launch (a solver restarted for another run refills them)."""
        c0 = float(cfg.c0)
        self._fill(c0, float(cfg.rho0), float(cfg.eta), float(cfg.mass), float(cfg.rho0 * cfg.nu),
                   float(cfg.cfl), float(cfg.density_band), float(cfg.body_force[0]), float(cfg.body_force[1]),
                   float(cfg.wall_velocity[0]), float(cfg.wall_velocity[1]), 1.0 / c0, 1.0 / (c0 * c0),
                   2.0 * float(cfg.mass), 2.0 * float(cfg.mass) * float(cfg.rho0 * cfg.nu))

    @ti.kernel
    def _fill(self, c0: float, rho0: float, eta: float, mass: float, mu: float, cfl: float,
              density_band: float, gx: float, gy: float, wx: float, wy: float, inv_c0: float, inv_c0_sq: float,
              two_mass: float, two_mass_mu: float):
        self.c0[None] = c0
        self.rho0[None] = rho0
        self.eta[None] = eta
        self.mass[None] = mass
        self.mu[None] = mu
        self.cfl[None] = cfl
        self.density_band[None] = density_band
        self.g[None] = ti.Vector([gx, gy])
        self.v_wall[None] = ti.Vector([wx, wy])
        self.inv_c0[None] = inv_c0
        self.inv_c0_sq[None] = inv_c0_sq
        self.two_mass[None] = two_mass
        self.two_mass_mu[None] = two_mass_mu

    def values(self):
        """{name: the value the kernels read} (host copies: floats, 2-tuples for the vectors)."""
        out = {name: float(getattr(self, name)[None]) for name in SCALARS}
        out.update({name: tuple(float(c) for c in getattr(self, name)[None]) for name in VECTORS})
        return out
