"""Small runs' loops on one thread (taichi_sph/platform/loop_policy.py): the results of the parallel loops
to round-off, for all three integrators, with walls and MUSCL. Not bit for bit: every sum over
neighbours is a gather in the list's order and every reduction a max, but LLVM contracts the
arithmetic of a loop body compiled for the thread pool and of the same body inlined in a serial
loop differently (fast_math); both are repeatable, and the policy depends only on the particle
count and the arch."""
import types

import numpy as np
import pytest

from taichi_sph.platform import loop_policy


def _run(monkeypatch, serial, integrator, scene):
    monkeypatch.setattr(loop_policy, "CHEAP_SERIAL_BELOW", 10**9 if serial else 0)
    monkeypatch.setattr(loop_policy, "PAIR_SERIAL_BELOW", 10**9 if serial else 0)
    from taichi_sph.engine.solver import Solver
    if scene == "jets":
        from jet_impact import JetImpact
        args = types.SimpleNamespace(dp=0.04, speed=1.0, t_end=0.01, c0=20.0, h_factor=2.0, beta="new", eta=3.0,
                                     muscl=True, cfl=0.25, integrator=integrator)
        cfg, x, v, rho, kind = JetImpact().build(args)
    else:
        from poiseuille import Poiseuille
        args = types.SimpleNamespace(dp=0.04, t_end=0.05, c0=10.0, h_factor=2.0, beta="zhang", eta=3.0,
                                     muscl=True, cfl=0.25, integrator=integrator, beta_stats=False)
        cfg, x, v, rho, kind = Poiseuille().build(args)
    s = Solver(cfg, x, v, rho, kind)
    assert (s.serial_cheap, s.serial_pairs) == (serial, serial)
    assert s.initialize()[0] == 0
    code, msg = s.advance(args.t_end)
    assert code == 0, msg
    d = s.particles.to_numpy()
    return s.steps, s.list_builds, d


@pytest.mark.parametrize("integrator,scene", [("midpoint", "jets"), ("midpoint-split", "poiseuille"),
                                              ("symplectic", "jets")])
def test_serial_loops_give_the_parallel_results(monkeypatch, integrator, scene):
    a = _run(monkeypatch, True, integrator, scene)
    b = _run(monkeypatch, False, integrator, scene)
    assert a[0] == b[0] and a[1] == b[1]  # steps, list builds
    oa, ob = np.argsort(a[2]["id"]), np.argsort(b[2]["id"])
    for k in ("position", "velocity", "density", "pressure"):
        x, y = a[2][k][oa], b[2][k][ob]
        assert np.max(np.abs(x - y)) <= 1e-10 * np.max(np.abs(y)), k


def test_policy_serialises_only_small_runs_on_a_cpu():
    assert loop_policy.cheap_loops_serial(330) and loop_policy.pair_loops_serial(330)
    assert not loop_policy.pair_loops_serial(53_200) and not loop_policy.cheap_loops_serial(53_200)
