#!/usr/bin/env python3
"""The figures of particle shifting (README, "Particle shifting"), shifting off and on side by side:

  hard   jets U = 5 m/s, c0 = 20 m/s, dp 0.01, t = 0.3 s; zhang eta 3, zhang eta 0.1, new; MUSCL off/on:
         clumped fraction (< 0.5 dp), closest pair and E/E0 at t_end (diagnostics in summary.json)
  paper  jets U = 1, c0 = 20, dp 0.01, t = 0.03; c0, zhang (eta 3), new; MUSCL off/on:
         max_pressure_nondim (t_end) and peak_pressure_nondim (over the run)
  poiseuille  beta new at dp 0.02 and 0.01, t = 1 s: L2 error

  order  temporal self-convergence, jets dp 0.04, U = 1, t = 0.01 s, CFL 0.2 / 0.1 / 0.05, every
         integrator, first order and MUSCL, shifting off and on, snapshots only at the end and every
         0.0013 s: the order log2(e1/e2) of the RMS differences of successive halvings, the smaller
         of density and velocity (in process, one solver a scheme)
  cadence  paper jets dp 0.02 to t 0.03, --snapshot-every 0.03 and 0.0013, shifting off and on:
         the RMS and max difference of the final positions [dp]
  angular  offset jets (--offset 0.5, U = 1, c0 = 20, dp 0.02, t 0.03), shifting off and on: the
         total angular momentum about the origin, sum m x cross v, at each snapshot
  surface  h |<grad C>| and the surface weight row by row on a square block, at rest and
         disordered (the figures of taichi_sph/physics/free_surface.py)

    python tools/studies/shifting_checks.py --out runs/shifting [--parts hard paper poiseuille order cadence angular surface] [--workers 2]

Each scene run is a process with --threads 1 (workers at a time); a run whose summary.json is
complete is not redone. Writes table.md and table.json in --out (the scene parts), order.json,
cadence.json, angular.json, surface.json (the others).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import types
from concurrent.futures import ThreadPoolExecutor

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path
SHIFTING = ("none", "delta-plus")
HARD_BETAS = (("zhang", 3.0), ("zhang", 0.1), ("new", 3.0), ("relative", 3.0))
PAPER_BETAS = (("c0", 3.0), ("zhang", 3.0), ("new", 3.0), ("relative", 3.0))


def runs(parts, shiftings=SHIFTING):
    out = []
    for shift in shiftings:
        for muscl in (False, True):
            if "hard" in parts:
                for beta, eta in HARD_BETAS:
                    out.append(dict(part="hard", scene="jet_impact", beta=beta, eta=eta, muscl=muscl, shifting=shift,
                                    args=["--dp", "0.01", "--t-end", "0.3", "--speed", "5", "--c0", "20",
                                          "--snapshot-every", "0.05"]))
            if "paper" in parts:
                for beta, eta in PAPER_BETAS:
                    out.append(dict(part="paper", scene="jet_impact", beta=beta, eta=eta, muscl=muscl, shifting=shift,
                                    args=["--dp", "0.01", "--t-end", "0.03"]))
        if "poiseuille" in parts:
            for dp in ("0.02", "0.01"):
                out.append(dict(part="poiseuille", scene="poiseuille", beta="new", eta=3.0, muscl=False, shifting=shift,
                                args=["--dp", dp, "--t-end", "1"]))
    return out


def name(r):
    extra = "_".join(a for a in r["args"][1::2])
    return f"{r['part']}_{r['beta']}{r['eta']:g}_{'muscl' if r['muscl'] else 'fo'}_{r['shifting']}_{extra}"


def execute(r, out_root):
    out = os.path.join(out_root, name(r))
    summary = os.path.join(out, "summary.json")
    if os.path.exists(summary):
        with open(summary) as f:
            s = json.load(f)
        if s.get("status") in ("completed", "unstable"):
            return s
    cmd = [sys.executable, os.path.join(ROOT, "scenes", f"{r['scene']}.py"), *r["args"], "--beta", r["beta"],
           "--eta", str(r["eta"]), "--shifting", r["shifting"], "--threads", "1", "--no-pictures", "--quiet",
           "--out", out] + (["--muscl"] if r["muscl"] else [])
    env = dict(os.environ, PYTHONPATH=ROOT)
    p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    if not os.path.exists(summary):
        return {"status": "failed", "reason": p.stderr.strip()[-300:]}
    with open(summary) as f:
        return json.load(f)


def row(r, s):
    d = s.get("diagnostics") or {}
    return {"part": r["part"], "beta": r["beta"], "eta": r["eta"], "muscl": r["muscl"], "shifting": r["shifting"],
            "args": " ".join(r["args"]), "status": s.get("status"), "steps": s.get("steps"),
            "wall_seconds": s.get("wall_seconds"), "clumped_fraction": d.get("clumped_fraction"),
            "min_neighbour_distance": d.get("min_neighbour_distance"), "energy_ratio": d.get("energy_ratio"),
            "verdict": d.get("verdict"), "max_pressure_nondim": s.get("max_pressure_nondim"),
            "peak_pressure_nondim": s.get("peak_pressure_nondim"), "l2_error": s.get("l2_error")}


def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def table(rows):
    lines = []
    key = lambda q: (q["part"], q["args"], q["beta"], q["eta"], q["muscl"])  # noqa: E731
    pairs = {}
    for q in rows:
        pairs.setdefault(key(q), {})[q["shifting"]] = q
    heads = {
        "hard": "| case | beta | MUSCL | clumped off | clumped on | closest pair off [dp] | closest pair on [dp] | E/E0 off | E/E0 on | verdict off / on |",
        "paper": "| case | beta | MUSCL | max p off | max p on | change | peak p off | peak p on | change |",
        "poiseuille": "| case | beta | MUSCL | L2 off | L2 on | on / off |",
    }
    for part in ("hard", "paper", "poiseuille"):
        items = [(k, v) for k, v in pairs.items() if k[0] == part and "none" in v and "delta-plus" in v]
        if not items:
            continue
        lines += ["", heads[part], "|" + "---|" * (heads[part].count("|") - 1)]
        for k, v in items:
            a, b = v["none"], v["delta-plus"]
            beta = a["beta"] + (f" eta {a['eta']:g}" if a["beta"] == "zhang" else "")
            case, mus = a["args"], "on" if a["muscl"] else "off"
            if part == "hard":
                lines.append(f"| {case} | {beta} | {mus} | {fmt(a['clumped_fraction'], '.3f')} | {fmt(b['clumped_fraction'], '.4f')} | "
                             f"{fmt(a['min_neighbour_distance'], '.3f')} | {fmt(b['min_neighbour_distance'], '.3f')} | "
                             f"{fmt(a['energy_ratio'], '.3f')} | {fmt(b['energy_ratio'], '.3f')} | {a['verdict']} / {b['verdict']} |")
            elif part == "paper":
                ch = lambda f: fmt(100 * (b[f] / a[f] - 1) if a[f] and b[f] else None, "+.2f") + " %"  # noqa: E731
                lines.append(f"| {case} | {beta} | {mus} | {fmt(a['max_pressure_nondim'], '.4f')} | {fmt(b['max_pressure_nondim'], '.4f')} | "
                             f"{ch('max_pressure_nondim')} | {fmt(a['peak_pressure_nondim'], '.4f')} | "
                             f"{fmt(b['peak_pressure_nondim'], '.4f')} | {ch('peak_pressure_nondim')} |")
            else:
                ratio = b["l2_error"] / a["l2_error"] if a["l2_error"] and b["l2_error"] else None
                lines.append(f"| {case} | {beta} | {mus} | {fmt(a['l2_error'], '.4e')} | {fmt(b['l2_error'], '.4e')} | {fmt(ratio, '.3f')} |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- temporal order (in process)
ORDER_CFLS = (0.2, 0.1, 0.05)
ORDER_T = 0.01
ORDER_CADENCE = 0.0013


def _order_run(solver, state, cfl, cfg, cadence):
    """The jets from t = 0 to ORDER_T at acoustic CFL cfl, the steps landing on every multiple of
    cadence (None: only on the end) as a scene's snapshots make them; fields in particle-id order."""
    import dataclasses
    solver.restart(dataclasses.replace(cfg, cfl=cfl), *state)
    code, msg = solver.initialize()
    assert code == 0, msg
    targets = [ORDER_T] if cadence is None else \
        [min(k * cadence, ORDER_T) for k in range(1, int(math.ceil(ORDER_T / cadence - 1e-9)) + 1)]
    for t in targets:
        code, msg = solver.advance(t)
        assert code == 0, msg
    d = solver.particles.to_numpy()
    order = np.argsort(d["id"])
    return {k: d[k][order] for k in ("velocity", "density")}


def temporal_orders(integrator, muscl, shifting, cadence):
    """{velocity, density, order (the smaller)} of the jets at dp 0.04 over CFL 0.2 / 0.1 / 0.05."""
    import taichi as ti
    from jet_impact import JetImpact
    from taichi_sph.engine.solver import Solver
    args = types.SimpleNamespace(dp=0.04, speed=1.0, t_end=ORDER_T, c0=20.0, h_factor=2.0, beta="new", eta=3.0,
                                 muscl=muscl, cfl=ORDER_CFLS[0], integrator=integrator, shifting=shifting)
    cfg, x, v, rho, kind = JetImpact().build(args)
    solver = Solver(cfg, x, v, rho, kind)
    runs = [_order_run(solver, (x, v, rho, kind), c, cfg, cadence) for c in ORDER_CFLS]
    out = {}
    for f in ("velocity", "density"):
        e1 = math.sqrt(np.mean((runs[0][f] - runs[1][f]) ** 2))
        e2 = math.sqrt(np.mean((runs[1][f] - runs[2][f]) ** 2))
        out[f] = math.log2(e1 / e2)
    out["order"] = min(out["velocity"], out["density"])
    del solver
    ti.sync()
    return out


def order_part(out_root, shiftings=SHIFTING):
    import taichi as ti
    ti.init(arch=ti.cpu, default_fp=ti.f64, cpu_max_num_threads=1, random_seed=0, log_level=ti.WARN)
    rows = []
    for integrator in ("midpoint", "midpoint-split", "symplectic"):
        for muscl in (False, True):
            for shifting in shiftings:
                for cadence in (None, ORDER_CADENCE):
                    o = temporal_orders(integrator, muscl, shifting, cadence)
                    rows.append(dict(integrator=integrator, muscl=muscl, shifting=shifting, cadence=cadence, **o))
                    print(f"{integrator:10s} {'MUSCL' if muscl else 'FO   '} {shifting:10s} "
                          f"snapshots {'end' if cadence is None else cadence}: order {o['order']:.2f} "
                          f"(velocity {o['velocity']:.2f}, density {o['density']:.2f})", flush=True)
    with open(os.path.join(out_root, "order.json"), "w") as f:
        json.dump(rows, f, indent=1)
    return rows


# ---------------------------------------------------------------- scene processes read back
def _scene(out, scene, args):
    if not os.path.exists(os.path.join(out, "summary.json")):
        cmd = [sys.executable, os.path.join(ROOT, "scenes", f"{scene}.py"), *args, "--threads", "1", "--no-pictures",
               "--quiet", "--out", out]
        subprocess.run(cmd, cwd=ROOT, env=dict(os.environ, PYTHONPATH=ROOT), check=True)
    import h5py
    with h5py.File(os.path.join(out, "particles.h5")) as f:
        snaps = [f["snapshots"][k] for k in sorted(f["snapshots"])]
        return [(float(g.attrs["time"]), g["position"][()], g["velocity"][()], g["density"][()], g["kind"][()])
                for g in snaps]


def cadence_part(out_root, workers):
    jobs = [(sh, every) for sh in SHIFTING for every in ("0.03", "0.0013")]  # a run done is not redone

    def one(job):
        sh, every = job
        out = os.path.join(out_root, f"cadence_{sh}_every{every}")
        return _scene(out, "jet_impact", ["--dp", "0.02", "--t-end", "0.03", "--snapshot-every", every,
                                          "--shifting", sh])[-1][1]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        final = dict(zip(jobs, pool.map(one, jobs)))
    rows = {}
    for sh in SHIFTING:
        d = np.linalg.norm(final[(sh, "0.03")] - final[(sh, "0.0013")], axis=1) / 0.02
        rows[sh] = {"rms_dp": float(np.sqrt(np.mean(d ** 2))), "max_dp": float(np.max(d))}
        print(f"cadence, shifting {sh}: final positions differ by {rows[sh]['rms_dp']:.3e} dp RMS, "
              f"{rows[sh]['max_dp']:.3e} dp max", flush=True)
    rows["ratio_rms"] = rows["delta-plus"]["rms_dp"] / rows["none"]["rms_dp"]
    print(f"cadence: on / off = {rows['ratio_rms']:.2f}")
    with open(os.path.join(out_root, "cadence.json"), "w") as f:
        json.dump(rows, f, indent=1)
    return rows


def angular_part(out_root, workers):
    def one(sh):
        out = os.path.join(out_root, f"angular_{sh}")
        snaps = _scene(out, "jet_impact", ["--dp", "0.02", "--t-end", "0.03", "--snapshot-every", "0.003",
                                           "--offset", "0.5", "--shifting", sh])
        with open(os.path.join(out, "summary.json")) as f:
            mass = json.load(f).get("rho0", 1000.0) * 0.02 ** 2  # a particle's mass, rho0 dp^2
        rows = []
        for t, x, v, rho, kind in snaps:
            fl = kind == 0
            rows.append((t, float(mass * np.sum(x[fl, 0] * v[fl, 1] - x[fl, 1] * v[fl, 0]))))
        return rows
    with ThreadPoolExecutor(max_workers=workers) as pool:
        res = dict(zip(SHIFTING, pool.map(one, SHIFTING)))
    out = {}
    for sh in SHIFTING:
        l0 = res[sh][0][1]
        out[sh] = [{"t": t, "L": val, "change": (val - l0) / abs(l0)} for t, val in res[sh]]
        print(f"angular, shifting {sh}: L(0) = {l0:.6g} kg m^2/s, change at t_end {100 * out[sh][-1]['change']:+.4f} %, "
              f"largest {100 * max(abs(r['change']) for r in out[sh]):.4f} %", flush=True)
    with open(os.path.join(out_root, "angular.json"), "w") as f:
        json.dump(out, f, indent=1)
    return out


def surface_part(out_root):
    """h |<grad C>| and lambda by depth, on a 30 x 30 block at dp 0.01 (h = 2 dp), lattice and disordered."""
    import taichi as ti
    ti.init(arch=ti.cpu, default_fp=ti.f64, cpu_max_num_threads=1, random_seed=0, log_level=ti.WARN)
    from taichi_sph.engine.config import SolverConfig
    from taichi_sph.engine.particles import FLUID
    from taichi_sph.engine.solver import Solver
    n, dp = 30, 0.01
    gx, gy = np.meshgrid((np.arange(n) + 0.5) * dp, (np.arange(n) + 0.5) * dp)
    x0 = np.column_stack([gx.ravel(), gy.ravel()])
    ix, iy = [a.ravel() for a in np.meshgrid(np.arange(n), np.arange(n))]
    depth = np.minimum(np.minimum(ix, n - 1 - ix), np.minimum(iy, n - 1 - iy))
    far = np.minimum(ix, n - 1 - ix) >= 8
    rows = {}
    for noise in (0.0, 0.1, 0.25):
        x = x0 + np.random.default_rng(1).uniform(-noise, noise, x0.shape) * dp
        cfg = SolverConfig(dp=dp, c0=20.0, rho0=1000.0, domain_lo=(-0.3, -0.3), domain_hi=(0.6, 0.6), shifting="delta-plus")
        s = Solver(cfg, x, np.zeros_like(x), np.full(len(x), 1000.0), np.full(len(x), FLUID))
        s._start_stage(0.0, True)
        s.free_surface.fields()
        order = np.argsort(s.particles.pid.to_numpy())
        g, lam = s.free_surface.gradient_h.to_numpy()[order], s.free_surface.weight.to_numpy()[order]
        per = []
        for k in range(6):
            sel = far & (np.minimum(iy, n - 1 - iy) == k)
            per.append({"depth": k, "mean": float(g[sel].mean()), "min": float(g[sel].min()), "max": float(g[sel].max()),
                        "weight_min": float(lam[sel].min()), "weight_max": float(lam[sel].max())})
        bulk = depth >= 9
        rows[str(noise)] = {"rows": per, "bulk_mean": float(g[bulk].mean()), "bulk_max": float(g[bulk].max()),
                            "bulk_weight_max": float(lam[bulk].max())}
        print(f"disorder +-{noise} dp: " + ", ".join(f"depth {r['depth']} {r['mean']:.4f} [{r['min']:.4f}, {r['max']:.4f}]"
                                                    f" lambda {r['weight_min']:.2f}-{r['weight_max']:.2f}" for r in per)
              + f"; bulk mean {rows[str(noise)]['bulk_mean']:.4f} max {rows[str(noise)]['bulk_max']:.4f}"
              f" lambda max {rows[str(noise)]['bulk_weight_max']:.2f}", flush=True)
    with open(os.path.join(out_root, "surface.json"), "w") as f:
        json.dump(rows, f, indent=1)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join("runs", "shifting"))
    ap.add_argument("--parts", nargs="+", choices=("hard", "paper", "poiseuille", "order", "cadence", "angular", "surface"),
                    default=["hard", "paper", "poiseuille"])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--shifting", nargs="+", choices=SHIFTING, default=list(SHIFTING), help="run only these (the table pairs what exists)")
    ap.add_argument("--betas", nargs="+", default=None, metavar="BETA",
                    help="the scene parts with these betas only (default: all of HARD_BETAS, PAPER_BETAS)")
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    sys.path.insert(0, ROOT)
    sys.path.insert(0, os.path.join(ROOT, "scenes"))
    if "order" in a.parts:
        order_part(a.out, a.shifting)
    if "surface" in a.parts:
        surface_part(a.out)
    if "cadence" in a.parts:
        cadence_part(a.out, a.workers)
    if "angular" in a.parts:
        angular_part(a.out, a.workers)
    todo = [r for r in runs(a.parts, a.shifting) if a.betas is None or r["beta"] in a.betas]
    if not todo:
        return 0
    with ThreadPoolExecutor(max_workers=a.workers) as pool:
        summaries = list(pool.map(lambda r: execute(r, a.out), todo))
    rows = [row(r, s) for r, s in zip(todo, summaries)]
    with open(os.path.join(a.out, "table.json"), "w") as f:
        json.dump(rows, f, indent=1)
    text = table(rows)
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
