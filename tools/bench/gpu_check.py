#!/usr/bin/env python3
"""One prepared check for a CUDA machine: CPU and GPU agree on a short jet run, then the GPU
is timed on jets of about 1M particles (f32 and f64).

    python tools/bench/gpu_check.py                      # cuda; prints a table, writes runs/gpu/gpu_check.json
    python tools/bench/gpu_check.py --arch vulkan --big-dp 0.005   # the same path without a CUDA card

Each part runs the jet scene in its own process (one ti.init a process), so a failure of one
backend cannot take the others down. Exit code 1 when CPU and GPU disagree or a run fails.
"""
import argparse
import json
import os
import platform
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path
from taichi_sph.platform import paths  # noqa: E402
SCENE = paths.scene_script("jet_impact")


def run(arch, precision, dp, t_end, out, muscl=True, extra=()):
    cmd = [sys.executable, SCENE, "--arch", arch, "--precision", precision, "--dp", str(dp),
           "--t-end", str(t_end), "--beta", "new", "--out", out, "--quiet", "--no-pictures",
           "--snapshot-every", str(t_end), *extra]
    if muscl:
        cmd.append("--muscl")
    proc = subprocess.run(cmd, capture_output=True, text=True)
    summary_path = os.path.join(out, "summary.json")
    if proc.returncode != 0 or not os.path.exists(summary_path):
        raise RuntimeError(f"{arch} {precision} dp={dp}: exit {proc.returncode}: {proc.stderr.strip()[-300:]}")
    with open(summary_path) as f:
        return json.load(f)


def last_pressure(out):
    import h5py
    with h5py.File(os.path.join(out, "particles.h5"), "r") as f:
        g = f["snapshots"][sorted(f["snapshots"])[-1]]
        return g["pressure"][()]


def main():
    from script_help import HelpFormatter
    p = argparse.ArgumentParser(description=__doc__.strip(), formatter_class=HelpFormatter)
    p.add_argument("--arch", default="cuda", choices=("cuda", "vulkan", "gpu"), help="the GPU backend to check")
    p.add_argument("--check-dp", type=float, default=0.02, help="jets dp of the CPU/GPU agreement run")
    p.add_argument("--big-dp", type=float, default=0.00115, help="jets dp of the timed run (0.00115: ~1.0M particles)")
    p.add_argument("--big-t-end", type=float, default=0.002, help="physical time of the timed run [s]")
    p.add_argument("--out", default=os.path.join("runs", "gpu"), help="folder of the runs and gpu_check.json")
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    report = {"machine": platform.node(), "arch": args.arch, "agreement": [], "timing": []}
    ok = True
    for precision, tol in (("f64", 1e-6), ("f32", 2e-3)):
        outs = {a: os.path.join(args.out, f"check_{a}_{precision}") for a in ("cpu", args.arch)}
        s_cpu = run("cpu", precision, args.check_dp, 0.01, outs["cpu"])
        s_gpu = run(args.arch, precision, args.check_dp, 0.01, outs[args.arch])
        diff = float(np.max(np.abs(last_pressure(outs["cpu"]) - last_pressure(outs[args.arch])))
                     / s_cpu["pressure_reference"])
        agree = s_gpu["arch"] == args.arch and diff < tol
        ok &= agree
        report["agreement"].append({"precision": precision, "arch_ran": s_gpu["arch"], "max_dp_nondim": diff,
                                    "tolerance": tol, "agree": agree,
                                    "peak_cpu": s_cpu["peak_pressure_nondim"], "peak_gpu": s_gpu["peak_pressure_nondim"]})
        print(f"agreement {precision}: ran on {s_gpu['arch']}, max |p_cpu - p_gpu|/(rho0 c0 U) = {diff:.2e} "
              f"(tolerance {tol:g}) -> {'OK' if agree else 'DISAGREE'}")
    for precision in ("f32", "f64"):
        for muscl in (False, True):
            out = os.path.join(args.out, f"big_{precision}_{'muscl' if muscl else 'fo'}")
            try:
                s = run(args.arch, precision, args.big_dp, args.big_t_end, out, muscl=muscl)
            except RuntimeError as e:
                print(f"timing {precision} muscl={muscl}: FAILED {e}")
                ok = False
                continue
            row = {k: s[k] for k in ("arch", "precision", "muscl", "particles", "steps", "compute_seconds",
                                     "compile_seconds", "particle_steps_per_second")}
            report["timing"].append(row)
            print(f"timing {s['arch']} {precision} MUSCL {'on ' if muscl else 'off'} {s['particles']} particles: "
                  f"{s['particle_steps_per_second']:.3g} particle-steps/s ({s['steps']} steps, "
                  f"{s['compute_seconds']:.2f} s, compile {s['compile_seconds']:.1f} s)")
    with open(os.path.join(args.out, "gpu_check.json"), "w") as f:
        json.dump(report, f, indent=2)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
