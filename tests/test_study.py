"""The study runner: resume, failures recorded, results table, Dask hand-off."""
import csv
import json
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import study  # noqa: E402

GOOD = study.spec("poiseuille", 0.04, "new", t_end=0.005)
BAD = study.spec("poiseuille", 0.3, "new", t_end=0.005)  # too coarse: the scene refuses it


def test_run_ids_are_unique_in_every_matrix():
    for mode in ("smoke", "quick", "full"):
        ids = [study.run_id(s) for s in study.build_matrix(mode)]
        assert len(ids) == len(set(ids)), mode


def test_resume_and_failure_recorded(tmp_path, monkeypatch):
    root = tmp_path / "study"
    rows = study.run_matrix([GOOD, BAD], str(root), workers=2, quiet=True)
    assert [r["status"] for r in rows] == ["completed", "failed"]
    assert rows[0]["l2_error"] > 0 and rows[0]["steps"] > 0
    assert rows[1]["exit_code"] == 2 and "too coarse" in rows[1]["reason"]
    assert json.loads((root / study.run_id(BAD) / "failure.json").read_text())["status"] == "failed"
    with open(root / "results.csv") as f:
        table = list(csv.DictReader(f))
    assert [r["status"] for r in table] == ["completed", "failed"]
    assert len(json.loads((root / "results.json").read_text())) == 2

    calls = []
    monkeypatch.setattr(study, "run_one", lambda *a, **k: calls.append(a) or {})
    monkeypatch.setattr(study, "run_pool", lambda *a, **k: calls.append(a))
    again = study.run_matrix([GOOD, BAD], str(root), workers=2, quiet=True)
    assert calls == [], "a finished sweep must run nothing new"
    assert [r["status"] for r in again] == ["completed", "failed"]
    assert again[0]["l2_error"] == rows[0]["l2_error"]


def test_interrupted_run_is_redone(tmp_path):
    root = tmp_path / "study"
    folder = root / study.run_id(GOOD)
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({"status": "interrupted"}))
    assert study.finished_result(str(folder)) is None
    rows = study.run_matrix([GOOD], str(root), workers=1, quiet=True)
    assert rows[0]["status"] == "completed"


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        rows = study.run_matrix([GOOD, BAD], str(tmp_path / "dask"), dask=cluster.scheduler_address,
                                quiet=True)
    assert [r["status"] for r in rows] == ["completed", "failed"]
    assert (tmp_path / "dask" / study.run_id(GOOD) / "summary.json").exists()


def test_longest_runs_are_started_first():
    """The pool starts the longest runs first (the workers then end together); the estimate by
    hand: Poiseuille dp 0.02 to 1 s with MUSCL, 1e-5 s x 1/0.02^3 x 1.8 + 1.5 s of start-up."""
    s = study.spec("poiseuille", 0.02, "new", t_end=1.0, muscl=True)
    assert study.estimated_seconds(s) == pytest.approx(1.5 + 1e-5 * 125000 * 1.8)
    specs = study.build_matrix("quick")
    order = study.longest_first(specs, list(range(len(specs))))
    assert sorted(order) == list(range(len(specs)))
    est = [study.estimated_seconds(specs[i]) for i in order]
    assert est == sorted(est, reverse=True)
    first, last = specs[order[0]], specs[order[-1]]
    assert first["scene"] == "poiseuille" and first["dp"] == 0.01 and first["muscl"]
    assert study.estimated_seconds(last) < 2.0  # a short one: the jets to 0.03 s or a coarse channel


def test_ctrl_c_twice_is_one_line_and_exit_130(tmp_path):
    """Ctrl-C (to the whole foreground group, as a terminal sends it), then a second one while
    the runs end: exit 130, one line saying so, no traceback; the runs finished are kept."""
    import signal
    import subprocess
    import time
    out = tmp_path / "study"
    proc = subprocess.Popen([sys.executable, os.path.join(ROOT, "tools", "studies", "study.py"), "--matrix", "smoke",
                             "--out", str(out), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.time() + 180
        while time.time() < deadline and not (out / "workers.log").exists():
            time.sleep(0.1)
        time.sleep(3.0)  # the workers are running
        os.killpg(proc.pid, signal.SIGINT)
        time.sleep(0.2)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("study: interrupted"), err
