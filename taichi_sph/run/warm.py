"""Warm runs: one process runs run after run, Python and Taichi started once, and keeps the last
run's solver, so that a run of the same scheme and geometry (Solver.compile_key: the same config
but for the beta form, c0, rho0, eta, nu, CFL, body force, wall velocity, density band) starts at once on that
solver restarted, with no kernel to compile or load. A study's workers run so
(tools/studies/study_workers.py, which hands a worker the runs of the scheme it has); so may a notebook:

    from taichi_sph.run import warm
    from taichi_sph.run import simulation
    warm.enable()
    for c0 in (10, 12, 15):
        simulation.run(Poiseuille(), ["--c0", str(c0), "--out", f"runs/c0_{c0}", "--quiet"])

Off (the default, every scene script), simulation.run initialises Taichi and builds its solver
as before. A restarted solver runs bitwise the run a new one would (tests/test_warm_runs.py).

Only one solver is kept: a run of another key initialises Taichi afresh first. A solver built
beside another one's fields lands in a later tree of Taichi's fields, and the offline cache keys
a kernel by its fields' tree: each of its kernels was compiled again (Poiseuille dp 0.04, the
sixth scheme in one process: 3.1 s against 0.9 s from the cache after a fresh ti.init).
"""
from ..platform import backend

_session = None


class WarmSession:
    def __init__(self):
        self.kept = None       # the last run's solver
        self._built = False    # a solver's fields exist in this ti.init (kept or discarded)
        self._backend = None   # (arch, precision, threads) of the current ti.init
        self._quiet = True
        self.arch = None       # the arch that runs (backend.init's answer)
        self.restarts = 0      # runs that found their solver compiled

    def init(self, arch, precision, quiet=False, threads=None):
        """Taichi initialised for (arch, precision, threads), once: a later run asking for the same
        keeps the runtime and the kept solver. Returns the arch that runs."""
        wanted = (arch, precision, threads)
        if wanted != self._backend:
            self._init(wanted, quiet)
        self._quiet = quiet  # for a re-initialisation this run's solver may need
        return self.arch

    def _init(self, wanted, quiet):
        arch, precision, threads = wanted
        self.kept, self._built = None, False  # ti.init drops every field and kernel
        extra = {"cpu_max_num_threads": threads} if threads else {}
        self.arch = backend.init(arch, precision, quiet=quiet, **extra)
        self._backend, self._quiet = wanted, quiet

    def solver(self, cfg, x, v, rho, kind, normal=None, distance=None):
        """A solver for this run: the kept one restarted if it has this run's compile key, else a
        new one in a freshly initialised Taichi."""
        from ..engine.solver import Solver  # after ti.init
        if self.kept is not None and self.kept.key == Solver.compile_key(cfg, kind):
            self.kept.restart(cfg, x, v, rho, kind, normal, distance)
            self.restarts += 1
            return self.kept
        if self._built:
            self._init(self._backend, self._quiet)
        self._built = True  # before: a constructor that fails midway leaves fields too
        self.kept = Solver(cfg, x, v, rho, kind, normal, distance)
        return self.kept

    def discard(self, solver):
        """Forgets a solver whose run ended in an error or an interrupt (not trusted again)."""
        if self.kept is solver:
            self.kept = None


def enable():
    """Warm runs from now on in this process; returns the session."""
    global _session
    if _session is None:
        _session = WarmSession()
    return _session


def disable():
    global _session
    _session = None


def current():
    """The session, or None when runs are not warm."""
    return _session
