"""Ctrl-C at any moment of a run (importing Taichi, compiling, in the time loop): exit 130, one
line on stderr, a summary.json that says "interrupted" and does not claim stability, and a
readable particles.h5 when the loop had started. SIGTERM the same, with exit 143.

Every child starts with the default SIGINT handling (a test runner started as a background job
hands down SIGINT ignored) in a session of its own, and is killed, pass or fail."""
import contextlib
import json
import os
import signal
import subprocess
import sys
import time

import h5py
import pytest

from conftest import ROOT
from taichi_sph.run import interrupt

LONG_JETS = ["scenes/jet_impact.py", "--dp", "0.02", "--t-end", "5", "--snapshot-every", "0.002",
             "--quiet", "--no-pictures"]


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@contextlib.contextmanager
def scene_process(argv):
    """A scene run with default SIGINT handling, killed (with its process group) at the end."""
    proc = subprocess.Popen([sys.executable, *argv], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=_default_sigint, start_new_session=True)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
        with contextlib.suppress(Exception):
            proc.communicate(timeout=30)


def _assert_interrupted_cleanly(proc, out, timeout=60, code=130, word="interrupted"):
    t0 = time.time()
    _, err = proc.communicate(timeout=timeout)
    assert time.time() - t0 < timeout
    assert proc.returncode == code, err
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and word in lines[0], err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["stable"] is not True and word in s["reason"]
    assert s["scene"] == "jet_impact" and s["time_reached"] < 5
    return s, lines[0]


def test_sigterm_during_start_up(tmp_path):
    out = tmp_path / "early"
    with scene_process(LONG_JETS + ["--out", str(out)]) as proc:
        time.sleep(0.5)
        assert proc.poll() is None, proc.stderr.read()
        proc.send_signal(signal.SIGTERM)
        s, line = _assert_interrupted_cleanly(proc, out, code=143, word="terminated")
    assert s["reason"].startswith("terminated (SIGTERM)")


@pytest.mark.parametrize("delay", [0.15, 0.5, 1.0, 1.8])
def test_ctrl_c_during_start_up(tmp_path, delay):
    """From the import of Taichi to the first steps (the exact phase depends on the machine)."""
    out = tmp_path / "early"
    (out).mkdir()
    (out / "pressure_0007.png").write_bytes(b"stale")  # an earlier run's picture goes
    (out / "notes.txt").write_text("mine")              # a user's file stays
    with scene_process(LONG_JETS + ["--out", str(out)]) as proc:
        time.sleep(delay)
        assert proc.poll() is None, proc.stderr.read()
        proc.send_signal(signal.SIGINT)
        s, line = _assert_interrupted_cleanly(proc, out)
    assert not (out / "pressure_0007.png").exists() and (out / "notes.txt").read_text() == "mine"
    assert not any(".tmp" in name for name in os.listdir(out))


@pytest.mark.parametrize("sig, code, word", [(signal.SIGINT, 130, "interrupted"),
                                             (signal.SIGTERM, 143, "terminated")])
def test_ctrl_c_and_sigterm_keep_snapshots(tmp_path, sig, code, word):
    out = tmp_path / "interrupted"
    with scene_process(LONG_JETS + ["--out", str(out)]) as proc:
        xmf = out / "particles.xmf"
        deadline = time.time() + 120
        while time.time() < deadline and proc.poll() is None:  # wait for a few snapshots
            if xmf.exists() and xmf.read_text().count("<Grid Name=\"t") >= 3:
                break
            time.sleep(0.2)
        assert proc.poll() is None, proc.stderr.read()
        proc.send_signal(sig)
        s, line = _assert_interrupted_cleanly(proc, out, code=code, word=word)
    assert "snapshots kept" in line
    with h5py.File(out / "particles.h5", "r") as f:
        snaps = sorted(f["snapshots"])
        assert len(snaps) == s["snapshots"] >= 3
        for k in snaps:
            assert f["snapshots"][k]["pressure"].shape == (s["particles"],)
    assert not any(".tmp" in name for name in os.listdir(out))


def test_an_interrupt_that_taichi_swallows_still_stops_the_loop():
    """Taichi has bare `except:` clauses (kernel decoration): the handler's note survives them."""
    ctx = interrupt.RunInterrupts("test").install()
    try:
        ctx.loop()
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:  # swallowed, as Taichi's `except: pass` would
            pass
        with pytest.raises(KeyboardInterrupt):
            ctx.check()
        signal.raise_signal(signal.SIGINT)  # a second Ctrl-C while the loop ends: noted, nothing raised
        ctx.finish()
        signal.raise_signal(signal.SIGINT)  # while the summary is written: noted, nothing raised
    finally:
        ctx.restore()
    assert signal.getsignal(signal.SIGINT) is not ctx._handler


def test_an_ignored_sigint_stays_ignored():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        ctx = interrupt.RunInterrupts("test").install()
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        ctx.restore()
    finally:
        signal.signal(signal.SIGINT, previous)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_a_deferred_block_comes_after_it(sig):
    """A snapshot (HDF5 group and its entry, a picture) is written whole: the signal waits."""
    from taichi_sph.run import io
    seen = []
    previous = signal.signal(sig, lambda s, f: seen.append(("handler", s)))
    try:
        with io.interrupts_deferred():
            signal.raise_signal(sig)
            seen.append("block ends")
        assert seen == ["block ends", ("handler", sig)]
    finally:
        signal.signal(sig, previous)


def test_ctrl_c_with_pictures_is_answered_at_once_and_keeps_them(tmp_path):
    """Ctrl-C after 15 pictures: no GIF is assembled first (the run ends within a second of the
    signal), the pictures written stay, and the summary says the GIF was not written."""
    out = tmp_path / "pictures"
    argv = [a for a in LONG_JETS if a != "--no-pictures"] + ["--out", str(out)]
    with scene_process(argv) as proc:
        deadline = time.time() + 180
        while time.time() < deadline and proc.poll() is None:
            if len([n for n in os.listdir(out) if n.endswith(".png")] if out.exists() else []) >= 16:
                break
            time.sleep(0.05)
        assert proc.poll() is None, proc.stderr.read()
        t0 = time.time()
        proc.send_signal(signal.SIGINT)
        s, _ = _assert_interrupted_cleanly(proc, out)
        answered = time.time() - t0
    assert answered < 1.0, answered
    pngs = sorted(n for n in os.listdir(out) if n.endswith(".png"))
    assert len(pngs) >= 16 and s["gif"] is None and not (out / "pressure.gif").exists()
    assert not any(".tmp" in name for name in os.listdir(out))


@pytest.mark.parametrize("when", ["start-up", "loop"])
def test_an_interrupted_rerun_leaves_the_completed_run_whole(tmp_path, when):
    """A completed run, then a rerun into its folder interrupted (while Taichi loads, or after a
    snapshot): the completed run's files are there byte for byte, the interrupted run's beside
    them in interrupted_run/, and nothing set aside is left over."""
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "scenes/jet_impact.py", "--dp", "0.04", "--t-end", "0.004", "--quiet",
                           "--no-pictures", "--out", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    before = {n: (out / n).read_bytes() for n in os.listdir(out)}
    with scene_process(LONG_JETS + ["--out", str(out)]) as proc:
        if when == "loop":
            deadline = time.time() + 120
            while time.time() < deadline and not (out / "interrupted_run").exists():
                if (out / ".previous_run").exists() and (out / "particles.xmf").exists() \
                        and (out / "particles.xmf").read_text().count("<Grid Name=\"t") >= 2:
                    break
                time.sleep(0.1)
        else:
            time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    after = {n: (out / n).read_bytes() for n in os.listdir(out) if (out / n).is_file()}
    assert after == before  # the completed run, whole
    assert sorted(n for n in os.listdir(out) if not (out / n).is_file()) == ["interrupted_run"]
    s = json.loads((out / "interrupted_run" / "summary.json").read_text())
    assert s["status"] == "interrupted"
