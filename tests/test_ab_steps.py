"""tools/bench/ab_steps.py: its parsing and ratios (numbers made up, expected figures by hand), its bad
input, and one small run that must time two solvers that really differ in the field given."""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))

import ab_steps  # noqa: E402
from taichi_sph.engine.config import ConfigError, SolverConfig  # noqa: E402


def test_overrides_cast_each_field_to_its_type():
    assert ab_steps.overrides(["neighbour_skin=0", "integrator=midpoint-split", "cell_reach=2"]) == {
        "neighbour_skin": 0.0, "integrator": "midpoint-split", "cell_reach": 2}
    assert ab_steps.overrides([]) == {}


@pytest.mark.parametrize("items", [["neighbour_skin"], ["dp=0.01"], ["cell_reach=two"], ["=1"], ["cell_reach=0"],
                                   ["cfl=0.1"],  # another dt: steps of unequal length are no comparison
                                   ["eta=1", "eta=2"]])
def test_overrides_refuse_what_they_cannot_set(items):
    with pytest.raises(ConfigError):
        ab_steps.overrides(items)


def test_ratio_summary_pairs_the_blocks():
    # A: 10, 20, 12, 30 ms; B: 5, 10, 12, 20 ms -> block ratios 2, 2, 1, 1.5 (sorted 1, 1.5, 2, 2)
    s = ab_steps.ratio_summary([10.0, 20.0, 12.0, 30.0], [5.0, 10.0, 12.0, 20.0])
    assert s["by_min"] == pytest.approx(10.0 / 5.0)
    assert s["by_median"] == pytest.approx(16.0 / 11.0)  # medians (12 + 20)/2 and (10 + 12)/2
    assert s["block_median"] == pytest.approx(1.75)
    assert s["block_quartiles"] == pytest.approx([1.5, 2.0])


def test_phase_summary_by_hand():
    # A guards in a phase of its own, B inside its rates launch: rates+guard compares 3+1 with 2, 6+2 with 4
    a = [{"binning": 1.0, "rates": 3.0, "guard": 1.0}, {"binning": 3.0, "rates": 6.0, "guard": 2.0}]
    b = [{"binning": 1.0, "rates": 2.0, "guard": 0.0}, {"binning": 1.0, "rates": 4.0, "guard": 0.0}]
    s = ab_steps.phase_summary(a, b)
    assert s["binning"] == pytest.approx({"a_ms": 2.0, "b_ms": 1.0, "by_median": 2.0})
    assert s["rates"]["by_median"] == pytest.approx(4.5 / 3.0)
    assert s["guard"]["b_ms"] == 0.0 and s["guard"]["by_median"] == float("inf")
    # a phase only one solver names counts 0 for the other
    one_sided = ab_steps.phase_summary([{"rates": 2.0, "neighbour list": 1.0}], [{"rates": 1.0}])
    assert one_sided["neighbour list"] == pytest.approx({"a_ms": 1.0, "b_ms": 0.0, "by_median": float("inf")})
    assert "binning+lists" not in one_sided  # B has none of it
    # A times its lists apart, B builds them in its binning: binning+lists compares 1+2 with 2, 2+4 with 3
    bl = ab_steps.phase_summary([{"binning": 1.0, "neighbour list": 2.0, "rates": 1.0},
                                 {"binning": 2.0, "neighbour list": 4.0, "rates": 1.0}],
                                [{"binning": 2.0, "rates": 1.0}, {"binning": 3.0, "rates": 1.0}])["binning+lists"]
    assert (bl["a_ms"], bl["b_ms"], bl["block_median"]) == pytest.approx((4.5, 2.5, 1.75))
    rg = s["rates+guard"]
    assert (rg["a_ms"], rg["b_ms"]) == pytest.approx((6.0, 3.0))  # medians of 4, 8 and of 2, 4
    assert rg["block_median"] == pytest.approx(2.0) and rg["by_min"] == pytest.approx(2.0)
    assert ab_steps.phase_deltas({"rates": 1.0}, {"rates": 1.5, "guard": 0.2}, 10) == pytest.approx(
        {"rates": 50.0, "guard": 20.0})


def test_an_older_solver_gets_this_cpus_skin_not_minus_one():
    cfg = SolverConfig(dp=0.1, c0=10.0, domain_lo=(0.0, 0.0), domain_hi=(1.0, 1.0))
    assert cfg.neighbour_skin == -1.0
    kept, lacking = ab_steps.fields_for_revision(cfg, {"dp", "c0", "neighbour_skin"}, 0.5)
    assert kept == {"dp": 0.1, "c0": 10.0, "neighbour_skin": 0.5} and "domain_lo" in lacking
    cfg.neighbour_skin = 0.25  # a pinned skin goes as it is
    assert ab_steps.fields_for_revision(cfg, {"neighbour_skin"}, 0.5)[0] == {"neighbour_skin": 0.25}


def test_bad_input_is_one_line_and_exit_2(capsys):
    assert ab_steps.main(["--a", "skin=0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert ab_steps.main(["--blocks", "0"]) == 2
    assert ab_steps.main(["--dp", "nan"]) == 2
    assert ab_steps.main(["--dp", "5"]) == 2  # no particle fits
    assert ab_steps.main(["--a", "neighbour_skin=0", "--a", "neighbour_skin=1"]) == 2  # both kept, so refused
    # a value the solver's own validation refuses, caught before Taichi starts
    assert ab_steps.main(["--scene", "poiseuille", "--dp", "0.04", "--a", "integrator=euler"]) == 2


def test_a_small_run_times_both_solvers_as_configured(tmp_path):
    out = tmp_path / "ab.json"
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "bench", "ab_steps.py"), "--scene", "poiseuille",
                        "--dp", "0.04", "--threads", "1", "--a", "neighbour_skin=0", "--blocks", "2",
                        "--block-steps", "3", "--warmup", "1", "--phases", "--json", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    a, b = d["A"], d["B"]
    assert a["config"]["neighbour_skin"] == 0.0 and b["config"]["neighbour_skin"] == -1.0  # this CPU's: 0.5 here
    assert a["particles"] == b["particles"] == 330
    assert a["steps"] == b["steps"] == 1 + 2 * 3 and len(a["ms_per_step"]) == len(b["ms_per_step"]) == 2
    # skin 0 rebuilds at initialize() and every step; the skin's lists last several of these steps
    assert a["list_builds"] == 1 + a["steps"]
    assert 1 <= b["list_builds"] < a["list_builds"]
    assert b["time"] == pytest.approx(a["time"], rel=1e-9)  # the same flow, side by side
    assert "speed-up over A" in r.stdout
    # --phases: the walls and the pair loop timed apart, and together they are most of the step
    ph = d["phases"]
    assert ph["walls"]["a_ms"] > 0.0 and ph["rates"]["b_ms"] > 0.0
    assert 0.3 * min(a["ms_per_step"]) < ph["rates+guard"]["a_ms"] + ph["walls"]["a_ms"] + ph["binning"]["a_ms"] \
        <= 1.05 * max(a["ms_per_step"])
    assert "rates+guard" in r.stdout


def test_a_rev_times_an_earlier_commits_own_solver(tmp_path):
    """--a-rev: A is HEAD's code imported under another package name; both run the same steps."""
    out = tmp_path / "ab.json"
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "bench", "ab_steps.py"), "--scene", "poiseuille",
                        "--dp", "0.04", "--threads", "1", "--blocks", "2", "--block-steps", "2", "--warmup", "1",
                        "--a-rev", "HEAD", "--cache", str(tmp_path / "c"), "--phases", "--json", str(out)],
                       capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "A [HEAD]" in r.stdout
    j = json.loads(out.read_text())
    assert j["A"]["steps"] == j["B"]["steps"] == 1 + 2 * 2
    assert j["A"]["time"] == pytest.approx(j["B"]["time"], rel=1e-12)  # the same flow, the same steps
    assert j["B"]["skin_policy"]["skin"] == 0.5  # -1 resolved (no record reaches the suite)
    assert j["phases"]["binning+lists"]["a_ms"] > 0.0 and j["phases"]["rates+guard"]["b_ms"] > 0.0


def test_a_bad_revision_is_one_line_and_exit_2(tmp_path, capsys):
    assert ab_steps.main(["--scene", "poiseuille", "--dp", "0.04", "--a-rev", "no-such-rev-xyz",
                          "--cache", str(tmp_path)]) == 2
    assert "error" in capsys.readouterr().err
