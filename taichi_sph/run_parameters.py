"""The run's physical and numerical parameters as run-time values (0-d fields) of the kernels.

A Python number that a kernel reads is folded into the compiled code, and it then enters the
key of Taichi's offline cache: every new c0, eta or dp compiled every kernel again. Read from
0-d fields instead, the numbers leave the compiled code, which then depends on the scheme
alone (beta form, MUSCL, integrator, walls, viscosity, periodicity, beta statistics, shifting,
precision, arch, and the particle count and neighbour grid, which fix the fields' shapes): a
second run of a compiled scheme with other numbers loads every kernel from the cache.

Filled once from SolverConfig by one kernel launch whose arguments are the values (a
`field[None] = value` from Python launches, and compiles, a writer kernel per field). Each
value is rounded from the host's f64 to the run's precision, as a folded constant was. The
kernels read them where the constants were; the compiler hoists the loads (and what the pure
ti.funcs derive from them, such as kernel.py's 1/h) out of the neighbour loops (tools/bench.py:
no slower than the folded constants).
"""
import taichi as ti

SCALARS = ("c0", "rho0", "eta", "h", "mass", "mu", "dp", "cfl", "density_band")
VECTORS = ("g", "v_wall")  # body force [m/s^2], wall velocity [m/s]


@ti.data_oriented
class RunParameters:
    """c0 [m/s], rho0 [kg/m^3], eta (zhang's, eq. 5), h [m], mass [kg per unit depth],
    mu = rho0 nu [Pa s], dp [m], cfl, density_band (the guard's), g and v_wall: each a 0-d
    field in the run's precision, read in kernels as `prm.c0[None]`."""

    def __init__(self, cfg):
        for name in SCALARS:
            setattr(self, name, ti.field(float, ()))
        for name in VECTORS:
            setattr(self, name, ti.Vector.field(2, float, ()))
        self._fill(float(cfg.c0), float(cfg.rho0), float(cfg.eta), float(cfg.h), float(cfg.mass),
                   float(cfg.rho0 * cfg.nu), float(cfg.dp), float(cfg.cfl), float(cfg.density_band),
                   float(cfg.body_force[0]), float(cfg.body_force[1]),
                   float(cfg.wall_velocity[0]), float(cfg.wall_velocity[1]))

    @ti.kernel
    def _fill(self, c0: float, rho0: float, eta: float, h: float, mass: float, mu: float, dp: float,
              cfl: float, density_band: float, gx: float, gy: float, wx: float, wy: float):
        self.c0[None] = c0
        self.rho0[None] = rho0
        self.eta[None] = eta
        self.h[None] = h
        self.mass[None] = mass
        self.mu[None] = mu
        self.dp[None] = dp
        self.cfl[None] = cfl
        self.density_band[None] = density_band
        self.g[None] = ti.Vector([gx, gy])
        self.v_wall[None] = ti.Vector([wx, wy])

    def values(self):
        """{name: the value the kernels read} (host copies: floats, 2-tuples for the vectors)."""
        out = {name: float(getattr(self, name)[None]) for name in SCALARS}
        out.update({name: tuple(float(c) for c in getattr(self, name)[None]) for name in VECTORS})
        return out
