"""taichi_sph: Riemann-based weakly-compressible SPH on Taichi.

Importing the package never initialises Taichi: call :func:`taichi_sph.backend.init`
(or ``ti.init`` yourself) first, with the arch and precision of your choice.
"""
__version__ = "0.1.0"
