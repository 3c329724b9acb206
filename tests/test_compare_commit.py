"""tools/bench/compare_commit.py and tools/bench/scene_speed.py: the flags an older scene lacks are left
out with their values, a bad revision is one line and exit 2, and one real comparison (this
tree against its own HEAD, one Poiseuille run a side) times both sides from their summaries."""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))

import compare_commit  # noqa: E402
import scene_speed  # noqa: E402


def test_keep_supported_drops_unknown_options_with_their_values():
    argv = ["--dp", "0.005", "--no-pictures", "--threads", "2", "--muscl", "--t-end=0.1", "--beta", "new"]
    kept, dropped = scene_speed.keep_supported(argv, {"--dp", "--muscl", "--beta"})
    assert kept == ["--dp", "0.005", "--muscl", "--beta", "new"]
    assert dropped == ["--no-pictures", "--threads", "--t-end"]


def test_supported_flags_reads_the_scene_help():
    flags = scene_speed.supported_flags(ROOT, "poiseuille")
    assert {"--dp", "--t-end", "--beta", "--muscl", "--threads", "--no-pictures"} <= flags
    assert "--offset" not in flags  # a jets option


def test_cpu_model_is_named():
    assert scene_speed.cpu_model().strip()


def test_bad_revision_is_one_line_and_exit_2(tmp_path):
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "bench", "compare_commit.py"), "no-such-rev-xyz",
                           "--cache", str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "error" in proc.stderr


@pytest.mark.skipif(not os.path.isdir(os.path.join(ROOT, ".git")), reason="needs the git repository")
def test_a_comparison_times_both_sides(tmp_path):
    out = tmp_path / "cmp.json"
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "bench", "compare_commit.py"), "HEAD",
                           "--case", "poiseuille", "--repeat", "1", "--threads", "1", "--cache", str(tmp_path / "c"),
                           "--json", str(out)], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "CPU:" in proc.stdout
    r = json.loads(out.read_text())["cases"]["poiseuille"]
    for side in ("here", "rev"):
        assert len(r[side]["pss"]) == 1 and r[side]["pss"][0] > 0 and not r[side]["errors"]
        assert r[side]["particles"] == 330
    assert r["ratio_best"] == pytest.approx(r["here"]["best"] / r["rev"]["best"])
    assert os.path.isdir(tmp_path / "c")  # the checkout is kept for the next comparison
