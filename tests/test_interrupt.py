"""Ctrl-C during a run: exit 130, a summary that says so, and a readable particles.h5."""
import json
import os
import signal
import subprocess
import sys
import time

import h5py

from conftest import ROOT


def test_ctrl_c_keeps_snapshots(tmp_path):
    out = tmp_path / "interrupted"
    proc = subprocess.Popen([sys.executable, "scenes/jet_impact.py", "--dp", "0.02", "--t-end", "5",
                             "--snapshot-every", "0.002", "--out", str(out), "--quiet", "--no-pictures"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    xmf = out / "particles.xmf"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:  # wait for a few snapshots
        if xmf.exists() and xmf.read_text().count("<Grid Name=\"t") >= 3:
            break
        time.sleep(0.2)
    assert proc.poll() is None, proc.stderr.read()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["time_reached"] < 5
    with h5py.File(out / "particles.h5", "r") as f:
        snaps = sorted(f["snapshots"])
        assert len(snaps) == s["snapshots"] >= 3
        for k in snaps:
            assert f["snapshots"][k]["pressure"].shape == (s["particles"],)
    assert not any(name.endswith(".tmp" + str(proc.pid)) for name in os.listdir(out))
