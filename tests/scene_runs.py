"""In-process runs of the two scenes for the golden-value tests (one compilation a run, no
subprocess): the scene builds the particles, the Solver advances them, the scene's own
summarize() gives the figure of merit, exactly as scenes/*.py do."""
import os
import sys
import tempfile
import types

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scenes"))

_CACHE = {}


def reused_solver(cache, cfg, x, v, rho, kind):
    """A solver for this run: cache's solver of its compile key restarted (no compilation), else a
    new one kept in cache (tests that run many short cases of a few schemes)."""
    from taichi_sph.engine.solver import Solver
    key = Solver.compile_key(cfg.validate(), kind)
    if key in cache:
        cache[key].restart(cfg, x, v, rho, kind)
    else:
        cache[key] = Solver(cfg, x, v, rho, kind)
    return cache[key]


def _run(scene, t_end, args):
    from taichi_sph.engine.solver import Solver
    cfg, x, v, rho, kind = scene.build(args)
    solver = Solver(cfg, x, v, rho, kind)
    solver.out_dir = tempfile.mkdtemp(prefix=f"{scene.name}_")  # the scene's CSV outputs
    code, msg = solver.initialize()
    assert code == 0, msg
    code, msg = solver.advance(t_end)
    assert code == 0, msg
    return scene.summarize(solver, solver.particles.to_numpy())


def poiseuille(beta, dp, muscl, t_end, eta=3.0):
    """summary figures of scenes/poiseuille.py --beta BETA --dp DP [--muscl] --t-end T --eta ETA."""
    key = ("poiseuille", beta, dp, muscl, t_end, eta)
    if key not in _CACHE:
        from poiseuille import Poiseuille
        args = types.SimpleNamespace(dp=dp, c0=10.0, h_factor=2.0, beta=beta, eta=eta, muscl=muscl,
                                     cfl=0.25, beta_stats=False, integrator="midpoint")
        _CACHE[key] = _run(Poiseuille(), t_end, args)
    return _CACHE[key]


def jets(beta, dp, muscl, t_end, eta=3.0, speed=1.0):
    """summary figures of scenes/jet_impact.py --beta BETA --dp DP [--muscl] --t-end T --eta ETA --speed U."""
    key = ("jets", beta, dp, muscl, t_end, eta, speed)
    if key not in _CACHE:
        from jet_impact import JetImpact
        args = types.SimpleNamespace(dp=dp, speed=speed, t_end=t_end, c0=20.0, h_factor=2.0, beta=beta, eta=eta,
                                     muscl=muscl, cfl=0.25, integrator="midpoint")
        _CACHE[key] = _run(JetImpact(), t_end, args)
    return _CACHE[key]
