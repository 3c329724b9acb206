"""What a run leaves in its folder: that run's outputs only (an earlier run's are cleared by
their known names, a user's own files stay), axis_pressure.csv appended snapshot by snapshot,
the jets' real width, no phase timings, the Poiseuille error named for what it is and pictured
with a diverging map centred on 0, fitted to the error; `make clean` keeps the results."""
import json
import os
import re
import subprocess
import sys
import types

import numpy as np
from PIL import Image

from conftest import ROOT, run_script
from taichi_sph.run import io, outputs
from taichi_sph.engine.particles import FLUID


def _jets(out, *argv):
    proc = run_script("scenes/jet_impact.py", "--dp", "0.04", "--t-end", "0.006", "--out", str(out), "--quiet", *argv)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "summary.json").read_text())


def test_a_rerun_into_the_same_folder_leaves_only_its_own_outputs(tmp_path):
    out = tmp_path / "jets"
    _jets(out, "--snapshot-every", "0.0015")
    assert (out / "pressure_0004.png").exists()
    for name in ("error.log", "diagnostics.csv", "error_profile.csv", "summary.json.tmp123"):
        (out / name).write_text("from an earlier run")
    (out / "my_notes.txt").write_text("mine")
    (out / "pressure_final.png").write_bytes(b"a user's picture, not a frame")
    s = _jets(out, "--snapshot-every", "0.003")
    frames = sorted(p for p in os.listdir(out) if re.fullmatch(r"pressure_\d{4}\.png", p))
    assert frames == ["pressure_0000.png", "pressure_0001.png", "pressure_0002.png"] and s["snapshots"] == 3
    for name in ("error.log", "error_profile.csv", "summary.json.tmp123"):
        assert not (out / name).exists(), name
    # diagnostics.csv is this run's own: one row a snapshot, nothing of the earlier file
    diag = (out / "diagnostics.csv").read_text().splitlines()
    assert len(diag) == 1 + 3 and "from an earlier run" not in diag
    assert (out / "my_notes.txt").read_text() == "mine" and (out / "pressure_final.png").exists()
    # the jets' summary: their real width (whole rows), and no phase timings (tools/bench/bench.py has them)
    assert s["jet_width"] == 17 * 0.04 and s["jet_width_nominal"] == 0.667 and "phase_seconds" not in s
    meta = Image.open(out / "pressure_0001.png").text
    assert "h = 2 dp" in meta["Title"] and meta["Axes"] == "x [m], y [m]"
    assert meta["Range"] == "-0.25 1.25" and meta["Colormap"] == "viridis"
    rows = np.loadtxt(out / "axis_pressure.csv", delimiter=",", skiprows=1)
    assert sorted(set(rows[:, 0])) == [0.0, 0.003, 0.006]  # one block a snapshot of this run


def test_known_output_patterns_only():
    names = ["summary.json", "particles.h5", "velocity_error_0012.png", "pressure.gif", "axis_pressure.csv.tmp77",
             "diagnostics.csv", "error.log"]
    kept = ["notes.txt", "pressure.png", "pressure_1.png", "result.json", "particles.h5.bak", "run.gif"]
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        for n in names + kept:
            open(os.path.join(d, n), "w").close()
        assert outputs.clear_run_outputs(d) == len(names)
        assert sorted(os.listdir(d)) == sorted(kept)


def test_axis_pressure_is_appended_not_rewritten(tmp_path):
    from jet_impact import JetImpact

    scene = JetImpact()
    args = types.SimpleNamespace(dp=0.04, speed=1.0, t_end=0.01, c0=20.0, h_factor=2.0, beta="new", eta=3.0,
                                 muscl=False, cfl=0.25, integrator="midpoint")
    cfg, x, v, rho, kind = scene.build(args)
    solver = types.SimpleNamespace(out_dir=str(tmp_path))
    data = {"kind": kind, "position": x, "pressure": np.linspace(0, 1, len(x))}
    path = tmp_path / "axis_pressure.csv"
    scene.on_snapshot(solver, data, 0.0)
    band = int(np.sum(np.abs(x[kind == FLUID][:, 1]) < 0.04))
    assert len(path.read_text().splitlines()) == 1 + band
    path.write_text("time,x,p_nondim\n")  # whatever the file holds stays: the next rows go after it
    scene.on_snapshot(solver, data, 0.005)
    lines = path.read_text().splitlines()
    assert lines[0] == "time,x,p_nondim" and len(lines) == 1 + band
    assert all(line.startswith("0.005,") for line in lines[1:])


def test_append_csv_writes_the_header_once(tmp_path):
    path = tmp_path / "a.csv"
    io.append_csv(str(path), ["t", "v"], [[0.0, 0.0], [1.0, 2.0]])
    io.append_csv(str(path), ["t", "v"], [[1.0], [3.0]])
    assert path.read_text().splitlines() == ["t,v", "0,1", "0,2", "1,3"]


def test_poiseuille_error_is_named_and_pictured_for_what_it_is(tmp_path):
    out = tmp_path / "p"
    proc = run_script("scenes/poiseuille.py", "--dp", "0.04", "--t-end", "0.2", "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    with open(out / "error_profile.csv") as f:
        assert f.readline().strip() == "y_m,u_m_per_s,u_exact_m_per_s,u_error_over_umax"
    err = np.loadtxt(out / "error_profile.csv", delimiter=",", skiprows=1)[:, 3]
    lo, hi = s["picture_range"]
    # centred on 0 and fitted: the largest error of the last frame within a factor 2.5 of the range
    assert lo == -hi and 0 < np.max(np.abs(err)) <= hi < 2.5 * np.max(np.abs(err)) + 1e-15
    meta = Image.open(out / "velocity_error_0002.png").text
    assert meta["Colormap"] == "coolwarm" and meta["Range"] == f"{lo:.6g} {hi:.6g}"
    assert meta["Colorbar"] == "(u - u_exact) / U_max" and "h = 2 dp" in meta["Title"]


def test_make_clean_keeps_the_results_and_make_test_shows_skip_reasons():
    with open(os.path.join(ROOT, "Makefile")) as f:
        text = f.read()
    recipes = {m.group(1): m.group(2) for m in re.finditer(r"^([\w-]+):[^\n]*\n((?:\t[^\n]*\n)*)", text, re.M)}
    assert "rm -rf" in recipes["clean"] and "runs" not in recipes["clean"]
    assert "runs" in recipes["clean-runs"]
    assert "-rs" in recipes["test"].split()


UNITS = ("_s", "_m", "_m_per_s", "_over_umax", "_over_rho0_c0_U", "_over_dp", "_over_p_ref", "_over_L", "_over_H",
         "_ratio", "_fraction", "_residual", "_experiment")  # a header names its unit, or is a count or a ratio
COUNTS = ("step", "pairs", "T")  # T: the dam break's nondimensional time t sqrt(2g/L)


def test_every_scene_csv_header_names_its_unit(tmp_path):
    """Every CSV a scene run writes, diagnostics.csv included."""
    import csv
    out = tmp_path / "p"
    r = subprocess.run([sys.executable, "scenes/poiseuille.py", "--dp", "0.04", "--t-end", "0.01", "--beta-stats",
                        "--no-pictures", "--quiet", "--out", str(out)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    j = tmp_path / "j"
    r = subprocess.run([sys.executable, "scenes/jet_impact.py", "--dp", "0.04", "--t-end", "0.002", "--no-pictures",
                        "--quiet", "--out", str(j)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    d = tmp_path / "d"
    r = subprocess.run([sys.executable, "scenes/dam_break.py", "--dp", "0.1", "--t-end", "0.02", "--no-pictures",
                        "--quiet", "--out", str(d)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for path in (out / "error_profile.csv", out / "beta_profile.csv", j / "axis_pressure.csv", out / "diagnostics.csv",
                 j / "diagnostics.csv", d / "front.csv", d / "diagnostics.csv"):
        with open(path) as f:
            header = next(csv.reader(f))
        for name in header:
            assert name in COUNTS or name.endswith(UNITS), (path.name, name)
