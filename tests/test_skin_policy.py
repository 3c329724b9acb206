"""The lists' skin a run takes (taichi_sph/platform/skin_policy.py) and the tool that measures it
(tools/bench/skin_choice.py): pinned, this CPU's kept record, or the default; a record it cannot
use is ignored; the solver, its compile key and the run's summary follow the choice."""
import json
import os
import subprocess
import sys
import types

import numpy as np
import pytest

from taichi_sph.engine.config import MAX_SKIN, ConfigError, SolverConfig
from taichi_sph.platform import loop_calibration, skin_policy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _keep(first_order, muscl, **extra):
    return loop_calibration.write_record({"key": skin_policy.record_key(), "measured_at": "2026-01-01",
                                          "first_order": first_order, "muscl": muscl, **extra})


def test_pinned_then_kept_then_default(tmp_path, monkeypatch):
    monkeypatch.setenv("TAICHI_SPH_LOOP_POLICY_DIR", str(tmp_path))
    assert skin_policy.choose(False, -1, MAX_SKIN) == {"skin": 0.5, "source": skin_policy.DEFAULT_SOURCE}
    assert skin_policy.choose(True, 0.25, MAX_SKIN) == {"skin": 0.25, "source": "pinned"}
    assert skin_policy.choose(True, 0.0, MAX_SKIN)["skin"] == 0.0  # 0 pins lists rebuilt every step
    path = _keep(0.3, 0.7)
    assert skin_policy.choose(False, -1, MAX_SKIN) == {"skin": 0.3, "source": "measured on this CPU 2026-01-01"}
    assert skin_policy.choose(True, -1, MAX_SKIN)["skin"] == 0.7
    assert skin_policy.choose(True, 0.5, MAX_SKIN)["skin"] == 0.5  # a pinned skin wins over the record
    assert skin_policy.choose(False, -1, MAX_SKIN, on_cpu=False) == {"skin": 0.5, "source": "gpu: the default"}
    # the cut-offs' record of the same machine is another file: neither reads the other's
    assert loop_calibration.read_record(loop_calibration.machine_key()) is None
    assert path != loop_calibration.record_path(loop_calibration.machine_key())
    # a record it cannot use is ignored, never a failing run
    key = skin_policy.record_key()
    for bad in ([], {"key": key}, {"key": key, "first_order": 0.3}, {"key": key, "first_order": "0.3", "muscl": 0.5},
                {"key": key, "first_order": -0.1, "muscl": 0.5}, {"key": key, "first_order": 0.3, "muscl": 2.5},
                {"key": key, "first_order": True, "muscl": 0.5}, {"key": key, "first_order": float("nan"), "muscl": 0.5},
                {"key": {**key, "cpu": "another CPU"}, "first_order": 0.3, "muscl": 0.7}):
        with open(path, "w") as f:
            json.dump(bad, f)
        assert skin_policy.read_record(key, MAX_SKIN) is None, bad
        assert skin_policy.choose(False, -1, MAX_SKIN)["skin"] == skin_policy.DEFAULT


def test_config_takes_minus_one_for_this_cpus_skin():
    base = dict(dp=0.1, c0=10.0, domain_lo=(0.0, 0.0), domain_hi=(1.0, 1.0))
    assert SolverConfig(**base).neighbour_skin == -1.0
    SolverConfig(**base, neighbour_skin=-1).validate()
    with pytest.raises(ConfigError, match="neighbour_skin"):
        SolverConfig(**base, neighbour_skin=-0.5).validate()


def test_the_solver_and_its_compile_key_follow_the_kept_skin(tmp_path, monkeypatch):
    """A kept skin sets the solver's lists (skin, capacity) and changes its compile key: a warm
    worker does not reuse a solver compiled for another skin."""
    from poiseuille import Poiseuille
    from taichi_sph.engine.solver import Solver
    monkeypatch.setenv("TAICHI_SPH_LOOP_POLICY_DIR", str(tmp_path))
    args = types.SimpleNamespace(dp=0.04, t_end=0.02, c0=10.0, h_factor=2.0, beta="new", eta=3.0,
                                 muscl=False, cfl=0.25, integrator="midpoint", beta_stats=False)
    cfg, x, v, rho, kind = Poiseuille().build(args)
    assert cfg.neighbour_skin == -1.0
    key_default = Solver.compile_key(cfg, kind)
    _keep(0.25, 0.5)
    key_kept = Solver.compile_key(cfg, kind)
    assert key_kept != key_default
    s = Solver(cfg, x, v, rho, kind)
    assert s.skin == pytest.approx(0.25 * cfg.dp)
    assert s.skin_policy == {"skin": 0.25, "source": "measured on this CPU 2026-01-01"}
    assert s.key == key_kept
    assert s.initialize()[0] == 0 and s.advance(args.t_end)[0] == 0
    # pinned at the kept value: the same run to the last bit (the skin is all the record changes)
    pinned = Solver(SolverConfig(**{**cfg.as_dict(), "neighbour_skin": 0.25}), x, v, rho, kind)
    assert pinned.skin_policy["source"] == "pinned"
    assert pinned.initialize()[0] == 0 and pinned.advance(args.t_end)[0] == 0
    assert (s.steps, s.list_builds) == (pinned.steps, pinned.list_builds)
    np.testing.assert_array_equal(s.particles.to_numpy()["velocity"], pinned.particles.to_numpy()["velocity"])


def test_a_restart_and_a_period_report_the_skin_the_lists_take(tmp_path, monkeypatch):
    """A warm restart names its own run's source (pinned 0.5 and this CPU's 0.5 share a compile
    key); a periodic scene's skin is at most half the period less the support, and says so."""
    from taichi_sph.engine.solver import Solver
    from taichi_sph.physics.kernel import SUPPORT_FACTOR
    monkeypatch.setenv("TAICHI_SPH_LOOP_POLICY_DIR", str(tmp_path))
    n = 10
    x = np.stack([np.arange(n) * 0.1 + 0.05, np.full(n, 0.5)], axis=1)
    state = (x, np.zeros((n, 2)), np.full(n, 1000.0), np.zeros(n, np.int32))
    base = dict(dp=0.1, c0=10.0, domain_lo=(0.0, 0.0), domain_hi=(1.0, 1.0))
    s = Solver(SolverConfig(**base, neighbour_skin=0.5), *state)
    assert s.skin_policy == {"skin": 0.5, "source": "pinned"}
    s.restart(SolverConfig(**base), *state)
    assert s.skin_policy == {"skin": 0.5, "source": skin_policy.DEFAULT_SOURCE}
    # period 1 m, support 0.4 m: at most 0.1 m = 1 dp; a kept 1.5 dp is cut to it
    _keep(1.5, 1.5)
    periodic = SolverConfig(**base, periodic_x=True)
    skin, choice = Solver.lists_skin(periodic)
    assert SUPPORT_FACTOR * periodic.h == pytest.approx(0.4)
    assert skin == pytest.approx(0.1) and choice["skin"] == pytest.approx(1.0)
    assert choice["source"] == "measured on this CPU 2026-01-01; at most half the period less the support"
    assert Solver.lists_skin(SolverConfig(**base))[0] == pytest.approx(0.15)  # not periodic: as kept


def _rows(*skins):
    """(skin, [(median, lower quartile) a round, ...]) -> the rows measure() makes."""
    return [{"skin": s, "rounds": [{"speedup": m, "quartiles": [lo, m + 0.05]} for m, lo in rounds]}
            for s, rounds in skins]


def test_the_tool_keeps_the_reference_unless_a_skin_is_clearly_faster_in_every_round():
    import skin_choice
    # eq. K1 by hand: 0.3 faster by its median but not by its lower quartile; 0.4 clearly faster
    assert skin_choice.choose(0.5, _rows((0.3, [(1.06, 0.98)]), (0.4, [(1.03, 1.01)]), (0.7, [(0.92, 0.85)]))) == 0.4
    assert skin_choice.choose(0.5, _rows((0.3, [(1.06, 1.02)]), (0.4, [(1.03, 1.01)]))) == 0.3  # both clear: the faster
    assert skin_choice.choose(0.5, _rows((0.3, [(1.04, 0.99)]), (0.7, [(0.9, 0.8)]))) == 0.5  # none clear
    assert skin_choice.choose(0.5, []) == 0.5
    # two rounds: clear in one round only is not clear (the EPYC's 0.3 dp: 1.06, then 1.01)
    assert skin_choice.choose(0.5, _rows((0.3, [(1.062, 1.027), (1.009, 0.932)]))) == 0.5
    # clear in both: ranked by the slower round (0.3: 1.03; 0.4: 1.02, though its best round is 1.10)
    assert skin_choice.choose(0.5, _rows((0.3, [(1.05, 1.01), (1.03, 1.01)]),
                                         (0.4, [(1.10, 1.05), (1.02, 1.005)]))) == 0.3


def test_the_tool_measures_and_keeps_its_record(tmp_path, monkeypatch):
    import skin_choice
    monkeypatch.setenv("TAICHI_SPH_LOOP_POLICY_DIR", str(tmp_path))
    speed = {("first_order", 0.3): (1.05, [1.02, 1.08]), ("first_order", 0.7): (0.93, [0.9, 0.97]),
             ("muscl", 0.3): (0.97, [0.94, 1.0]), ("muscl", 0.7): (1.01, [0.98, 1.04])}
    monkeypatch.setattr(skin_choice, "compare", lambda scheme, skin, a: (*speed[scheme, skin], 25, 40))
    r = skin_choice.measure(types.SimpleNamespace(schemes=["first_order", "muscl"], skins=[0.3, 0.7], reference=0.5,
                                                  rounds=2), say=lambda *_: None)
    assert (r["first_order"], r["muscl"]) == (0.3, 0.5)
    assert [row["skin"] for row in r["muscl_ladder"]] == [0.3, 0.7]
    assert len(r["muscl_ladder"][0]["rounds"]) == 2 and r["muscl_ladder"][0]["rounds"][0]["list_builds"] == 40


def test_the_tool_refuses_bad_input(capsys):
    import skin_choice
    for bad in (["--threads", "0"], ["--skins", "0"], ["--skins", "3"], ["--dp", "-1"], ["--blocks", "0"],
                ["--rounds", "0"]):
        assert skin_choice.main(bad) == 2, bad
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: ")


def test_a_small_measurement_end_to_end(tmp_path):
    """The tool on Poiseuille dp 0.04 (330 particles), one skin, first order: it runs ab_steps, prints
    the ladder and keeps a record that the policy reads."""
    env = {**os.environ, "TAICHI_SPH_LOOP_POLICY_DIR": str(tmp_path)}
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "bench", "skin_choice.py"), "--scene", "poiseuille",
                        "--dp", "0.04", "--threads", "1", "--skins", "0.3", "--schemes", "first_order",
                        "--rounds", "1", "--blocks", "2", "--block-steps", "2", "--write"], capture_output=True, text=True, cwd=ROOT, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "first_order, round 1: skin 0.3 dp over 0.5 dp" in r.stdout and "kept in" in r.stdout
    (path,) = tmp_path.iterdir()
    record = json.loads(path.read_text())
    assert record["muscl"] == 0.5  # not measured: the reference
    assert record["first_order"] in (0.3, 0.5) and len(record["first_order_ladder"]) == 1
    assert record["key"]["record"] == "neighbour_skin" and record["key"]["threads"] == 1
