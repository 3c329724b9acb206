#!/usr/bin/env python3
"""The speed a user sees: a scene script run as a user runs it, in its own process, and the
particle_steps_per_second of its summary.json (all particles x steps / the seconds of the time
loop, Taichi's compilation excluded). tools/bench/bench.py and tools/bench/compare_commit.py time scenes so.

    run_scene(root, "jet_impact", ["--dp", "0.005", "--t-end", "0.012"], out)  -> summary dict
    cpu_model()                                                              -> "AMD EPYC ..."

`root` is a checkout of this project (the working tree, or an older commit's clone): its own
scenes/<scene>.py runs, with its own taichi_sph; None: the scenes of the taichi_sph installed
(taichi_sph/platform/paths.py). Flags that an older checkout's scene does not
know are left out (supported_flags), so one command line serves the whole history.
"""
import json
import os
import re
import subprocess
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path
from taichi_sph.platform.loop_calibration import cpu_model  # noqa: E402,F401 - re-exported for the bench tools


def scene_script(root, scene):
    """root's scenes/<scene>.py (root None: the installed package's)."""
    if root is None:
        from taichi_sph.platform import paths
        return paths.scene_script(scene)
    return os.path.join(root, "scenes", f"{scene}.py")


def supported_flags(root, scene, python=None):
    """The --flags that root's scenes/<scene>.py lists in its --help."""
    script = scene_script(root, scene)
    proc = subprocess.run([python or sys.executable, script, "--help"], capture_output=True, text=True, cwd=root,
                          timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"{script} --help failed: {(proc.stderr.strip().splitlines() or ['?'])[-1]}")
    return set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", proc.stdout))


def keep_supported(argv, flags):
    """argv without the options (and their values) whose flag is not in `flags`; returns
    (kept, dropped flags)."""
    kept, dropped, skip = [], [], False
    for k, a in enumerate(argv):
        if skip:
            skip = False
            continue
        if a.startswith("--"):
            name = a.split("=", 1)[0]
            if name not in flags:
                dropped.append(name)
                # its value goes with it (the next item, unless that is another option)
                skip = "=" not in a and k + 1 < len(argv) and not argv[k + 1].startswith("--")
                continue
        kept.append(a)
    return kept, dropped


def run_scene(root, scene, argv, out, python=None, timeout=3600):
    """Runs root's scenes/<scene>.py with argv (plus --out out --quiet) in a process of its own
    and returns its summary.json, with 'exit_code' added; raises RuntimeError when the run
    wrote no summary or did not complete."""
    script = scene_script(root, scene)
    cmd = [python or sys.executable, script, *argv, "--out", out, "--quiet"]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=root or os.path.dirname(script), timeout=timeout)
    path = os.path.join(out, "summary.json")
    if not os.path.exists(path):
        raise RuntimeError(f"{scene} exit {proc.returncode}, no summary: "
                           f"{(proc.stderr.strip().splitlines() or ['?'])[-1]}")
    with open(path) as f:
        summary = json.load(f)
    summary["exit_code"] = proc.returncode
    if summary.get("status", "completed") != "completed":
        raise RuntimeError(f"{scene} {summary.get('status')}: {summary.get('reason')}")
    return summary


if __name__ == "__main__":
    from script_help import module_help
    module_help(__doc__, "tools/bench/bench.py and tools/bench/compare_commit.py import it")
