"""taichi_sph: Riemann-based weakly-compressible SPH on Taichi.

Importing the package never initialises Taichi: call :func:`taichi_sph.backend.init`
(or ``ti.init`` yourself) first, with the arch and precision of your choice.
"""
import contextlib as _contextlib
import io as _io
import os as _os

# Kernel launches must not pay for Taichi's print-buffer wrapper, which it switches on
# whenever sys.stdout is not the raw console (pytest, redirection, the banner guard below).
_os.environ.setdefault("TI_ENABLE_PYBUF", "0")
# Taichi prints a banner on import; runs record its version in summary.json instead.
with _contextlib.redirect_stdout(_io.StringIO()):
    import taichi as _taichi  # noqa: F401

__version__ = "0.1.0"
