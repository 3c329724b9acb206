"""Kernels depend on the scheme, not on the run's numbers (taichi_sph/engine/run_parameters.py): a
second run of a compiled scheme with other numbers compiles nothing, and each solver reads its
own numbers. The memoised frontend's offline-cache keys are Taichi's own (checked here, on the
same compilation: tests/test_frontend_cache.py holds the memos' other tests)."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

# walls, viscosity, body force, periodicity, zhang's beta, MUSCL, shifting, the diagnostics:
# every kernel that reads a run parameter, in one short run
SCHEME = ("--dp", "0.04", "--t-end", "0.004", "--beta", "zhang", "--muscl", "--shifting", "delta-plus",
          "--no-pictures", "--quiet")


def _kernels(cache):
    """The compiled kernels in Taichi's offline cache folder (one .tic file each on the LLVM backends)."""
    return {f for f in os.listdir(cache) if f.endswith(".tic")} if os.path.isdir(cache) else set()


def _poiseuille(out, cache, *numbers, env=None):
    env = dict(os.environ, TI_OFFLINE_CACHE="1", TI_OFFLINE_CACHE_FILE_PATH=str(cache), **(env or {}))
    proc = subprocess.run([sys.executable, "scenes/poiseuille.py", *SCHEME, "--out", str(out), *numbers],
                          cwd=ROOT, capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def scheme_runs(tmp_path_factory):
    """Three runs of SCHEME into one fresh offline cache: the first compiles every kernel with the
    memoised frontend off (taichi_sph/platform/frontend_cache.py), the second, with the memos on,
    has the first's numbers, the third other numbers. The kernels in the cache after each run,
    and the summaries. One compilation serves both tests below."""
    tmp_path = tmp_path_factory.mktemp("compile_once")
    cache = tmp_path / "ticache"
    first = _poiseuille(tmp_path / "a", cache, "--beta", "zhang", "--c0", "10", "--eta", "3", "--cfl", "0.25",
                        env={"TAICHI_SPH_FRONTEND_CACHE": "0"})
    compiled = _kernels(cache)
    memoised = _poiseuille(tmp_path / "b", cache, "--beta", "zhang", "--c0", "10", "--eta", "3", "--cfl", "0.25")
    after_memoised = _kernels(cache)
    second = _poiseuille(tmp_path / "c", cache, "--beta", "zhang", "--c0", "12", "--eta", "1", "--cfl", "0.2")
    return {"first": first, "compiled": compiled, "memoised": memoised, "after_memoised": after_memoised,
            "second": second, "after_second": _kernels(cache)}


def test_the_memoised_frontend_leaves_the_offline_cache_keys_unchanged(scheme_runs):
    """A scheme compiled without the memos (tests/test_frontend_cache.py), then run with them:
    every kernel comes from the cache, so the memoised frontend built the very same IR."""
    r = scheme_runs
    assert len(r["compiled"]) >= 10  # Taichi honoured TI_OFFLINE_CACHE_FILE_PATH and cached the scheme
    assert r["after_memoised"] == r["compiled"]
    assert r["memoised"]["l2_error"] == r["first"]["l2_error"]  # the same run


def test_other_c0_eta_and_cfl_compile_no_new_kernel(scheme_runs):
    r = scheme_runs
    first, second = r["first"], r["second"]
    assert len(r["compiled"]) >= 10
    assert r["after_second"] - r["after_memoised"] == set()  # every kernel of the second run came from the cache
    # ... and ran with its own numbers: a shorter time step (smaller CFL, larger c0), other results
    assert (first["c0"], first["eta"], first["cfl"]) == (10.0, 3.0, 0.25)
    assert (second["c0"], second["eta"], second["cfl"]) == (12.0, 1.0, 0.2)
    assert second["steps"] > first["steps"]
    assert second["l2_error"] != first["l2_error"]


def _solver(c0, eta=3.0):
    from taichi_sph.engine.config import SolverConfig
    from taichi_sph.engine.particles import FLUID
    from taichi_sph.engine.solver import Solver
    n = 8
    x = np.stack(np.meshgrid(np.arange(n) * 0.1, np.arange(n) * 0.1), axis=-1).reshape(-1, 2) + 0.5
    rho = 1000.0 + np.linspace(0.0, 5.0, n * n)
    cfg = SolverConfig(dp=0.1, c0=c0, eta=eta, domain_lo=(0.0, 0.0), domain_hi=(2.0, 2.0), beta="zhang",
                       nu=1e-3, body_force=(0.5, -9.81), wall_velocity=(0.25, 0.0), density_band=0.2)
    return Solver(cfg, x, np.zeros_like(x), rho, np.full(n * n, FLUID))


def test_each_solver_reads_its_own_numbers():
    """Two solvers of one scheme in one process, built one after the other: each kernel launch
    reads the launching solver's numbers, not the last ones filled. A fluid at rest with a
    density gradient: the EOS is c0^2 (rho - rho0) with each solver's c0; beta (zhang) and the
    viscous term vanish, so the acceleration less g is the pressure force alone, 4 times larger
    at c0 = 20 than at c0 = 10."""
    a = _solver(10.0)
    assert a.prm.values() == {"c0": 10.0, "rho0": 1000.0, "eta": 3.0, "mass": 1000.0 * 0.1 * 0.1, "mu": 1.0,
                              "cfl": 0.25, "density_band": 0.2, "inv_c0": 1.0 / 10.0, "inv_c0_sq": 1.0 / 100.0,
                              "two_mass": 2.0 * (1000.0 * 0.1 * 0.1), "two_mass_mu": 2.0 * (1000.0 * 0.1 * 0.1),
                              "g": (0.5, -9.81), "v_wall": (0.25, 0.0)}
    b = _solver(20.0, eta=0.5)
    assert b.prm.values()["c0"] == 20.0 and b.prm.values()["eta"] == 0.5 and a.prm.values()["c0"] == 10.0
    for s in (a, b, a):  # a again, after b's kernels ran
        assert s.initialize()[0] == 0
        rho, p = s.particles.rho.to_numpy(), s.particles.p.to_numpy()
        assert p == pytest.approx(s.cfg.c0 ** 2 * (rho - 1000.0), rel=1e-12, abs=1e-9)
    acc = {id(s): s.particles.acc.to_numpy() - np.array([0.5, -9.81]) for s in (a, b)}
    assert np.max(np.abs(acc[id(a)])) > 1.0
    assert acc[id(b)] == pytest.approx(4.0 * acc[id(a)], rel=1e-9, abs=1e-9)
