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
from taichi_sph.engine.config import ConfigError  # noqa: E402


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
                        "--block-steps", "3", "--warmup", "1", "--json", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    a, b = d["A"], d["B"]
    assert a["config"]["neighbour_skin"] == 0.0 and b["config"]["neighbour_skin"] == 0.5
    assert a["particles"] == b["particles"] == 330
    assert a["steps"] == b["steps"] == 1 + 2 * 3 and len(a["ms_per_step"]) == len(b["ms_per_step"]) == 2
    # skin 0 rebuilds at initialize() and every step; the skin's lists last several of these steps
    assert a["list_builds"] == 1 + a["steps"]
    assert 1 <= b["list_builds"] < a["list_builds"]
    assert b["time"] == pytest.approx(a["time"], rel=1e-9)  # the same flow, side by side
    assert "speed-up over A" in r.stdout


def test_a_rev_times_an_earlier_commits_own_solver(tmp_path):
    """--a-rev: A is HEAD's code imported under another package name; both run the same steps."""
    out = tmp_path / "ab.json"
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "bench", "ab_steps.py"), "--scene", "poiseuille",
                        "--dp", "0.04", "--threads", "1", "--blocks", "2", "--block-steps", "2", "--warmup", "1",
                        "--a-rev", "HEAD", "--cache", str(tmp_path / "c"), "--json", str(out)],
                       capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "A [HEAD]" in r.stdout
    j = json.loads(out.read_text())
    assert j["A"]["steps"] == j["B"]["steps"] == 1 + 2 * 2
    assert j["A"]["time"] == pytest.approx(j["B"]["time"], rel=1e-12)  # the same flow, the same steps


def test_a_bad_revision_is_one_line_and_exit_2(tmp_path, capsys):
    assert ab_steps.main(["--scene", "poiseuille", "--dp", "0.04", "--a-rev", "no-such-rev-xyz",
                          "--cache", str(tmp_path)]) == 2
    assert "error" in capsys.readouterr().err
