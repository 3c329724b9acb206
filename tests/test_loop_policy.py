"""Small runs' loops on one thread (taichi_sph/platform/loop_policy.py): the results of the parallel loops
to round-off, for all three integrators, with walls and MUSCL. Not bit for bit: every sum over
neighbours is a gather in the list's order and every reduction a max, but LLVM contracts the
arithmetic of a loop body compiled for the thread pool and of the same body inlined in a serial
loop differently (fast_math); both are repeatable, and the policy depends only on the particle
count, the arch, the thread count and the cut-offs kept for this machine (loop_calibration.py)."""
import json
import math
import os
import types

import numpy as np
import pytest

from taichi_sph.platform import loop_calibration, loop_policy


def _run(serial, integrator, scene):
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
    cfg.cheap_serial_below = cfg.pair_serial_below = 10**9 if serial else 0  # pinned
    s = Solver(cfg, x, v, rho, kind)
    assert (s.serial_cheap, s.serial_pairs) == (serial, serial)
    assert s.loop_policy["source"] == "pinned"
    assert s.initialize()[0] == 0
    code, msg = s.advance(args.t_end)
    assert code == 0, msg
    d = s.particles.to_numpy()
    return s.steps, s.list_builds, d


@pytest.mark.parametrize("integrator,scene", [("midpoint", "jets"), ("midpoint-split", "poiseuille"),
                                              ("symplectic", "jets")])
def test_serial_loops_give_the_parallel_results(integrator, scene):
    a = _run(True, integrator, scene)
    b = _run(False, integrator, scene)
    assert a[0] == b[0] and a[1] == b[1]  # steps, list builds
    oa, ob = np.argsort(a[2]["id"]), np.argsort(b[2]["id"])
    for k in ("position", "velocity", "density", "pressure"):
        x, y = a[2][k][oa], b[2][k][ob]
        assert np.max(np.abs(x - y)) <= 1e-10 * np.max(np.abs(y)), k


def test_crossover_by_hand():
    sizes = [100, 200, 400, 800]
    # T_s/T_p = 0.5, 0.8, 1.25, 2: log-ratio -0.223 at 200, +0.223 at 400 -> the crossing halfway in log n
    serial, parallel = [1.0, 0.8, 1.25, 2.0], [2.0, 1.0, 1.0, 1.0]
    assert loop_calibration.crossover(sizes, serial, parallel) == round(math.sqrt(200 * 400))  # 283
    assert loop_calibration.crossover(sizes, [1.0] * 4, [2.0] * 4) is None   # serial faster at every size
    assert loop_calibration.crossover(sizes, [2.0] * 4, [1.0] * 4) == 100    # parallel faster at every size:
    # serial below the ladder's bottom, where the pool's fixed cost weighs more still
    # one noisy size does not move the step: 0.9 at 800 is outvoted by 400 and 1600
    noisy = loop_calibration.crossover(sizes + [1600], [1.0, 0.8, 1.25, 0.9, 2.0], [2.0, 1.0, 1.0, 1.0, 1.0])
    assert noisy == 283
    for bad in (([200, 100], [1.0, 1.0], [1.0, 1.0]), ([100], [1.0, 2.0], [1.0]), ([100], [0.0], [1.0]),
                ([100], [float("nan")], [1.0]), ([100], [1.0], [-1.0]), ([], [], [])):
        with pytest.raises(ValueError):
            loop_calibration.crossover(*bad)


def _fake_compare(speedups):
    """tools/bench/loop_cut_offs.compare with given serial speed-ups per (loops, dp)."""
    def compare(dp, loops, a):
        return int(round(0.2 / dp ** 2)), speedups[loops][dp], [0.9, 1.1]
    return compare


def test_the_tool_reads_the_cut_offs_off_its_ladder_and_keeps_them(tmp_path, monkeypatch):
    import types
    import loop_cut_offs
    monkeypatch.setenv("TAICHI_SPH_LOOP_POLICY_DIR", str(tmp_path))
    # pairs: serial 1.2x faster at 500 particles, 1.05x at 2000, parallel 1.1x at 8000 (0.909);
    # per-particle loops: serial faster up to 8000 particles, parallel from 9877 on
    pair = {0.02: 1.2, 0.01: 1.05, 0.005: 1 / 1.1}
    cheap = {0.01: 1.1, 0.005: 1.02, 0.0045: 0.98, 0.00316: 0.8}
    monkeypatch.setattr(loop_cut_offs, "compare", _fake_compare({"pair": pair, "cheap": cheap}))
    a = types.SimpleNamespace(pair_dps=list(pair), cheap_dps=list(cheap))
    r = loop_cut_offs.measure(a, say=lambda *_: None)
    sizes = [500, 2000, 8000]
    assert r["pair_serial_below"] == loop_calibration.crossover(sizes, [1.0] * 3, [1.2, 1.05, 1 / 1.1])
    assert 2000 < r["pair_serial_below"] < 8000
    assert 8000 < r["cheap_serial_below"] < 9877  # between 0.2/0.005^2 and 0.2/0.0045^2 particles
    assert r["pair_bound"] is None and r["cheap_bound"] is None
    # serial faster at every size: a bound above the ladder, not a crossing
    serial_everywhere = _fake_compare({"pair": {0.02: 1.3, 0.01: 1.1}, "cheap": {0.02: 1.2, 0.01: 1.05}})
    monkeypatch.setattr(loop_cut_offs, "compare", serial_everywhere)
    top = loop_cut_offs.measure(types.SimpleNamespace(pair_dps=[0.02, 0.01], cheap_dps=[0.02, 0.01]), say=lambda *_: None)
    assert (top["pair_serial_below"], top["pair_bound"]) == (2001, "at least")
    key = {"cpu": "test CPU", "threads": 2}
    path = loop_calibration.write_record({"key": key, **r})
    assert path.startswith(str(tmp_path)) and loop_calibration.read_record(key)["pair_serial_below"] == r["pair_serial_below"]
    assert loop_calibration.read_record({"cpu": "another CPU", "threads": 2}) is None
    assert sorted(p.name for p in tmp_path.iterdir()) == [os.path.basename(path)]  # no temporary left
    # a record it cannot use is ignored, never a failing run
    for bad in ([], "x", {"key": key}, {"key": key, "cheap_serial_below": "a", "pair_serial_below": 5},
                {"key": key, "cheap_serial_below": -5, "pair_serial_below": 5},
                {"key": key, "cheap_serial_below": None, "pair_serial_below": 5},
                {"key": key, "cheap_serial_below": True, "pair_serial_below": 5}):
        with open(path, "w") as f:
            json.dump(bad, f)
        assert loop_calibration.read_record(key) is None, bad


def test_a_kept_record_decides_and_one_thread_is_serial(tmp_path, monkeypatch):
    monkeypatch.setenv("TAICHI_SPH_LOOP_POLICY_DIR", str(tmp_path))
    monkeypatch.setattr(loop_calibration, "effective_threads", lambda: 2)
    assert loop_policy.cut_offs()[:2] == loop_policy.DEFAULT  # nothing kept: the EPYC's counts
    loop_calibration.write_record({"key": loop_calibration.machine_key(), "measured_at": "2026-01-01",
                                   "cheap_serial_below": 123, "pair_serial_below": 45})
    assert loop_policy.cut_offs() == (123, 45, "measured on this CPU 2026-01-01")
    assert loop_policy.cheap_loops_serial(122) and not loop_policy.cheap_loops_serial(123)
    c = loop_policy.choose(100)
    assert (c["serial_cheap"], c["serial_pairs"], c["cheap_serial_below"], c["pair_serial_below"]) == (True, False, 123, 45)
    monkeypatch.setattr(loop_calibration, "effective_threads", lambda: 1)
    assert loop_policy.cut_offs() == (None, None, "one thread: always serial")
    assert loop_policy.cheap_loops_serial(10**7) and loop_policy.pair_loops_serial(10**7)


def test_the_tool_refuses_bad_input(capsys):
    import loop_cut_offs
    assert loop_cut_offs.main(["--threads", "0"]) == 2
    assert loop_cut_offs.main(["--pair-dps", "0.01"]) == 2  # one size is no ladder
    assert "error:" in capsys.readouterr().err


def test_pinned_counts_decide(monkeypatch):
    monkeypatch.setattr(loop_policy, "cut_offs", lambda: (100, 10, "measured"))
    assert loop_policy.choose(50) == {"serial_cheap": True, "serial_pairs": False, "cheap_serial_below": 100,
                                      "pair_serial_below": 10, "source": "measured"}
    c = loop_policy.choose(50, cheap_pinned=0, pair_pinned=1000)
    assert (c["serial_cheap"], c["serial_pairs"], c["source"]) == (False, True, "pinned")
