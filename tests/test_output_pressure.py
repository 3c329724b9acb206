"""The pressure written out is the EOS of the density written out, p = c0^2 (rho^{n+1} - rho0),
not the mid-step p(rho^{n+1/2}) the forces used: in the snapshots, axis_pressure.csv,
max_pressure_nondim and the peak over the run (about 1 % of rho0 c0 U apart on these jets)."""
import json
import types

import h5py
import numpy as np
import pytest

from conftest import run_script
from taichi_sph.engine.config import INTEGRATORS

C0, RHO0, U = 20.0, 1000.0, 1.0
P_REF = RHO0 * C0 * U


@pytest.fixture(scope="module")
def jets(tmp_path_factory):
    out = tmp_path_factory.mktemp("jets_p")
    proc = run_script("scenes/jet_impact.py", "--dp", "0.04", "--t-end", "0.01", "--snapshot-every", "0.0025",
                      "--beta", "new", "--muscl", "--out", str(out), "--quiet", "--no-pictures")
    assert proc.returncode == 0, proc.stderr
    return out, json.loads((out / "summary.json").read_text())


def _snapshots(out):
    with h5py.File(out / "particles.h5", "r") as f:
        return [{k: g[k][()] for k in ("position", "density", "pressure", "kind")}
                for g in (f["snapshots"][name] for name in sorted(f["snapshots"]))]


def test_snapshot_pressure_is_eos_of_snapshot_density(jets):
    out, _ = jets
    snaps = _snapshots(out)
    assert len(snaps) == 5
    for s in snaps:
        fluid = s["kind"] == 0
        eos = C0 ** 2 * (s["density"][fluid] - RHO0)
        np.testing.assert_allclose(s["pressure"][fluid], eos, rtol=0, atol=1e-9 * P_REF)


def test_scene_figures_use_the_output_pressure(jets):
    out, summary = jets
    snaps = _snapshots(out)
    last = snaps[-1]
    eos_max = [np.max(C0 ** 2 * (s["density"] - RHO0)) / P_REF for s in snaps]
    assert summary["max_pressure_nondim"] == pytest.approx(eos_max[-1], rel=1e-12)
    # the peak is taken over every step's end state, so at least every snapshot's maximum
    assert summary["peak_pressure_nondim"] >= max(eos_max) - 1e-12
    t, xs, p = np.loadtxt(out / "axis_pressure.csv", delimiter=",", skiprows=1).T
    at_end = t == t.max()
    band = np.abs(last["position"][:, 1]) < 0.04  # the scene's axis band, |y| < dp
    expected = np.sort(C0 ** 2 * (last["density"][band] - RHO0) / P_REF)
    np.testing.assert_allclose(np.sort(p[at_end]), expected, rtol=0, atol=1e-9)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_solver_pressure_after_steps(integrator):
    """In the solver's fields after any step, for every integrator."""
    from jet_impact import JetImpact
    from taichi_sph.engine.solver import Solver
    args = types.SimpleNamespace(dp=0.04, speed=U, t_end=0.005, c0=C0, h_factor=2.0, beta="zhang", eta=3.0,
                                 muscl=False, cfl=0.25, integrator=integrator)
    solver = Solver(*JetImpact().build(args))
    solver.initialize()
    while solver.time < 0.005:  # steps (advance() ends with the lists at the current positions,
        solver.step(solver.time_step())  # which sets the stage states to the state)
    code, msg = solver._verdict()
    assert code == 0, msg
    d = solver.particles.to_numpy()
    rho_mid = solver.dens.to_numpy()
    assert np.max(np.abs(rho_mid - d["density"])) * C0 ** 2 > 1e-3 * P_REF  # the two densities differ
    np.testing.assert_allclose(d["pressure"], C0 ** 2 * (d["density"] - RHO0), rtol=0, atol=1e-9 * P_REF)
    assert solver.max_pressure[None] == pytest.approx(np.max(d["pressure"]), rel=1e-14)
