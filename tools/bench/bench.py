#!/usr/bin/env python3
"""Speed benchmark of taichi_sph, optionally against the straightforward baseline.

Jets and Poiseuille, f32/f64, MUSCL off/on; --baseline runs tools/bench/baseline_solver.py on the
same jets side by side and prints the speed-up (package / baseline particle-steps/s).

    python tools/bench/bench.py --quick --baseline               # ~10k and ~53k jets, f64, 3 repeats
    python tools/bench/bench.py --small --recompile              # ~3k/~10k jets, Poiseuille 330/1160, f64
    python tools/bench/bench.py --baseline --json runs/bench/full.json
    python tools/bench/bench.py --quick --compare runs/bench/old.json
    python tools/bench/bench.py --scenes jets --sizes 0.01 --precision f64 --integrator midpoint midpoint-split symplectic

Every measurement is a FRESH process (`bench.py --worker '<json>'`, one ti.init each); a
repeat is another such process, run after every other configuration has had its turn, and
the table shows the median and the min-max over the repeats. In each process:
  compile     first initialize() + first step (Taichi's offline cache, if warm, shortens it);
  neighbours  counted once right after initialize() (package: solver.grid.count_neighbours);
  warm-up     a few untimed steps, then (jets, --t-start) untimed steps to a later flow state;
  timed       jets: advance() to --t-end (at most --max-steps steps); Poiseuille: --steps
              steps through advance(); ti.sync() at both ends. particle-steps/s = n*steps/s;
  pairs/s     neighbours of the fluid particles x pair-loop passes a step x steps / s. Package passes are counted, not assumed:
              the calls a step of solver._phase(name) in the phase window, names in PAIR_PHASES
              (one pass over the fluid's neighbours each; "walls": one over the walls'); the
              baseline: 2 evaluations x (1 fused loop + 1 gradient loop with MUSCL);
  phases      package only: a separate window of --phase-steps steps with solver.timed = True
              (each phase synchronised), in % of their sum; output: seconds to write one
              snapshot through io.SnapshotWriter;
  memory      ru_maxrss of the process; bytes/particle of the Taichi fields found in
              vars(solver), vars(solver.particles), vars(solver.grid),
              vars(solver.pairs) (the neighbour lists);
  list builds solver.list_builds (neighbour-list rebuilds), if the solver has it (else None):
              the total at the end and the count within the timed window.
The scene run a user makes, beside it (package configurations without --skin; --no-scene-runs
leaves it out): in each repeat, after the worker, the scene script itself in a process of its
own (tools/bench/scene_speed.py), jets from t = 0 to --t-end, Poiseuille to SCENE_POISEUILLE_T_END,
no pictures, with the configuration's dp, beta, MUSCL, precision, arch, threads, integrator and
shifting; "scene run" is the median of its summary.json particle_steps_per_second (the time
loop with its snapshots and guard, compilation excluded).
A configuration that fails is not run again in later repeats (one error line each).

Derived figures:
  ms/step     per configuration: the median over the repeats of (timed seconds / timed steps);
  fixed cost  per group of configurations that differ only in dp (same scene, solver, precision,
              MUSCL, integrator, shifting, skin): the ordinary least-squares line through the
              points (particles n, median seconds per step s) of the group's timed sizes,
              s = a + b n, minimising sum (a + b n_i - s_i)^2. a [ms] is the fixed cost of a step,
              b [ns/particle] the cost per particle (n counts every particle, walls included).
              With two sizes it is the line through both; with one, '-'. Noise, and a step cost
              that is not linear in n (the small runs' start, cache effects at 1M), move a: read
              it together with the sizes it was fitted on;
  recompile   --recompile: after the repeats, ONE more process per configuration with another c0
              (the scene's c0 x (1.05 + 0.001 i) + (seconds of the day) x 1e-7, i the
              configuration's index: a value no earlier run has used); its compile seconds as
              above, and the c0 it used. c0 is a run-time value of the kernels
              (taichi_sph/engine/run_parameters.py), so this is what a second run of a scheme compiled
              before costs with other numbers: the offline cache's loads, not a compile.
--skin S sets SolverConfig.neighbour_skin = S (in dp) in the worker (a configuration fails if
SolverConfig has no such field); the key gets /skin-S only when it is set, so that JSON files
without it still --compare.
"""
import argparse
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import types

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path

JET_SIZES = (0.0115, 0.005, 0.0025, 0.00115)  # 10092, 53200, 213600, 1009200 particles
QUICK_JET_SIZES = (0.0115, 0.005)
SMALL_JET_SIZES = (0.021, 0.0115)              # 3072, 10092 particles
POISEUILLE_SIZES = (0.01, 0.005)               # 4320, 16640 particles (with walls)
SMALL_POISEUILLE_SIZES = (0.04, 0.02)          # 330, 1160 particles (with walls)
SCENE_POISEUILLE_T_END = 0.05  # [s] of the Poiseuille scene runs (about 110 steps at dp 0.01)
SCENE_C0 = {"jets": 20.0, "poiseuille": 10.0}  # the c0 of every timed run (--recompile: another)
PAIR_PHASES = ("gradients", "momentum", "continuity", "rates")  # each call: one pass over the fluid's pairs
SHORT = {"binning": "bin", "walls": "wall", "gradients": "grad", "momentum": "mom", "continuity": "cont"}
MARK = "BENCH_JSON "
KEY = ("scene", "solver", "dp", "precision", "muscl")


# ============================================================== worker (one process)
def field_bytes(f):
    import numpy as np
    from taichi.lang import matrix, struct, util
    if isinstance(f, struct.StructField):
        return sum(field_bytes(g) for g in f.field_dict.values())
    per = np.dtype(util.to_numpy_type(f.dtype)).itemsize * (f.n * f.m if isinstance(f, matrix.MatrixField) else 1)
    return per * int(np.prod(f.shape))


def taichi_field_bytes(*objects):
    from taichi.lang.field import Field
    seen, total = set(), 0
    stack = [vars(o) for o in objects if o is not None]
    while stack:
        for value in list(stack.pop().values()):
            items = value.values() if isinstance(value, dict) else value if isinstance(value, (list, tuple)) else [value]
            for f in items:
                if isinstance(f, Field) and id(f) not in seen:
                    seen.add(id(f))
                    total += field_bytes(f)
    return total


def build(c):
    if c["scene"] == "jets":
        from jet_impact import JetImpact
        scene = JetImpact()
    else:
        from poiseuille import Poiseuille
        scene = Poiseuille()
    c0 = c.get("c0") or SCENE_C0[c["scene"]]
    args = types.SimpleNamespace(dp=c["dp"], speed=1.0, t_end=c["t_end"], c0=c0, h_factor=2.0, beta=c["beta"],
                                 eta=3.0, muscl=c["muscl"], cfl=0.25, beta_stats=False)
    if c.get("integrator"):
        args.integrator = c["integrator"]
    args.shifting = c.get("shifting") or "none"
    return scene.build(args)


def check_skin_supported(c, config_class):
    """A --skin configuration on a taichi_sph whose SolverConfig has no neighbour_skin (an older
    tree timed side by side) fails in one line, before Taichi starts."""
    import dataclasses
    from taichi_sph.engine.config import ConfigError
    if c.get("skin") is not None and "neighbour_skin" not in {f.name for f in dataclasses.fields(config_class)}:
        raise ConfigError(f"--skin {c['skin']:g}: this taichi_sph's SolverConfig has no field neighbour_skin")


def worker(c):
    import numpy as np
    from taichi_sph.engine.config import SolverConfig
    check_skin_supported(c, SolverConfig)
    from taichi_sph.platform import backend
    extra = {"cpu_max_num_threads": c["threads"]} if c.get("threads") else {}
    arch = backend.init(c["arch"], c["precision"], quiet=True, **extra)
    import taichi as ti
    cfg, x, v, rho, kind = build(c)
    if c.get("skin") is not None:
        cfg.neighbour_skin = float(c["skin"])
    base = c["solver"] == "baseline"
    if base:
        from baseline_solver import BaselineSolver as Solver
    else:
        from taichi_sph.engine.solver import Solver
    s = Solver(cfg, x, v, rho, kind)
    r = {"arch": arch, "particles": s.n, "offline_cache": bool(ti.lang.impl.current_cfg().offline_cache),
         "integrator": "predictor-corrector" if base else getattr(cfg, "integrator", "verlet"), "c0": cfg.c0}

    def advance(t):
        out = s.advance(t)
        if not base and out[0] != 0:
            raise RuntimeError(f"unstable: {out[1]}")

    t0 = time.perf_counter()
    s.initialize()
    ti.sync()
    compile_s = time.perf_counter() - t0
    if base:
        counts, is_wall = s.count_neighbours(), np.zeros(s.n, dtype=bool)
    else:
        cnt = ti.field(ti.i32, s.n)
        s.grid.count_neighbours(cnt)
        counts, is_wall = cnt.to_numpy(), s.particles.kind.to_numpy() != 0
    wall_sum, counts = int(counts[is_wall].sum()), counts[~is_wall]
    r["mean_neighbours"] = float(counts.mean())
    r["loop_policy"] = getattr(s, "loop_policy", None)  # which loops ran serially (platform/loop_policy.py)
    t0 = time.perf_counter()
    advance(s.time + s.time_step())  # the first step compiles what initialize() did not
    ti.sync()
    r["compile_seconds"] = compile_s + time.perf_counter() - t0
    if c.get("compile_only"):  # --recompile: the compile is all it measures
        return r
    for _ in range(c["warmup"]):
        advance(s.time + s.time_step())
    if c["scene"] == "jets" and c.get("t_start", 0.0) > s.time:  # untimed, to a later flow state
        advance(c["t_start"])
    ti.sync()
    steps0, builds0 = s.steps, getattr(s, "list_builds", None)
    t0 = time.perf_counter()
    if c["scene"] == "jets":
        advance(min(c["t_end"], s.time + c["max_steps"] * s.time_step()))
    else:
        advance(s.time + c["poiseuille_steps"] * s.time_step())
    ti.sync()
    sec = time.perf_counter() - t0
    steps, builds = s.steps - steps0, getattr(s, "list_builds", None)
    r.update(steps=steps, seconds=sec, time_reached=s.time, particle_steps_per_s=s.n * steps / sec,
             list_builds=builds, list_builds_timed=None if builds is None else builds - builds0)
    if c["scene"] == "jets":  # sanity: the same flow in both solvers (p from the density)
        rho_end = s.particles_numpy()["density"] if base else s.particles.rho.to_numpy()
        r["max_pressure_nondim"] = float(np.max(cfg.c0 ** 2 * (rho_end - cfg.rho0)) / (cfg.rho0 * cfg.c0))
    passes, wall_passes = 2 * (1 + c["muscl"]), 0.0
    if not base:
        s.timed = True  # a timed step and zero-length steps with and without a rebuild first (state
        advance(s.time + s.time_step())  # unchanged): the phase window times warm kernels only
        if hasattr(s, "list_builds"):
            s._advance_one(0.0, rebuild=True)
            s._advance_one(0.0, rebuild=False)
        s.timed = False
        for k in s.phase_seconds:
            s.phase_seconds[k] = 0.0
        calls, phase = {}, getattr(s, "_phase", None)
        if phase is not None:
            def counting(name, fn):
                calls[name] = calls.get(name, 0) + 1
                return phase(name, fn)
            s._phase = counting
        s.timed = True
        k0 = s.steps
        advance(s.time + c["phase_steps"] * s.time_step())
        s.timed = False
        s.__dict__.pop("_phase", None)
        nk = max(1, s.steps - k0)
        r["phase_seconds_per_step"] = {k: t / nk for k, t in s.phase_seconds.items()}
        r["phase_calls_per_step"] = {k: n / nk for k, n in calls.items()}
        if not calls:  # no _phase to count: one pass for each pair phase that took time
            calls = {k: nk for k, t in s.phase_seconds.items() if t > 0}
        passes = sum(calls.get(k, 0) for k in PAIR_PHASES) / nk
        wall_passes = calls.get("walls", 0) / nk
        from taichi_sph.run import io
        with tempfile.TemporaryDirectory() as tmp:
            writer = io.SnapshotWriter(tmp)
            t0 = time.perf_counter()
            writer.write(s.time, s.steps, s.particles.to_numpy())
            r["output_seconds_per_snapshot"] = time.perf_counter() - t0
        fb = taichi_field_bytes(s, s.particles, s.grid, getattr(s, "pairs", None))
    else:
        fb = taichi_field_bytes(s)
    pairs_per_step = int(counts.sum()) * passes + wall_sum * wall_passes
    r.update(pair_passes=passes, pairs_per_step=pairs_per_step, pairs_per_s=pairs_per_step * steps / sec)
    r["field_bytes_per_particle"] = fb / s.n
    r["rss_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return r


# ============================================================== driver
def machine():
    from scene_speed import cpu_model
    model = cpu_model()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"platform": platform.platform(), "cpu": model or platform.processor(), "cores": cores,
            "python": platform.python_version(), "load_average": list(os.getloadavg())}


def run_worker(c, timeout):
    try:
        proc = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", json.dumps(c)],
                              capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout} s"}
    for line in proc.stdout.splitlines():
        if line.startswith(MARK):
            return json.loads(line[len(MARK):])
    return {"error": f"exit {proc.returncode}: {(proc.stderr.strip().splitlines() or ['?'])[-1]}"}


def scene_argv(c):
    """The scene script's command line of a package configuration (None: no scene run, a --skin
    configuration, which the scenes do not expose)."""
    if c["solver"] != "package" or c.get("skin") is not None:
        return None
    t_end = c["t_end"] if c["scene"] == "jets" else SCENE_POISEUILLE_T_END
    argv = ["--dp", f"{c['dp']:g}", "--t-end", f"{t_end:g}", "--beta", c["beta"], "--precision", c["precision"],
            "--arch", c["arch"], "--shifting", c.get("shifting") or "none", "--no-pictures",
            "--snapshot-every", f"{t_end:g}"]
    if c["scene"] == "jets":
        argv += ["--c0", f"{SCENE_C0['jets']:g}"]
    if c.get("integrator"):
        argv += ["--integrator", c["integrator"]]
    if c.get("threads"):
        argv += ["--threads", str(c["threads"])]
    return argv + (["--muscl"] if c["muscl"] else [])


def run_scene_once(c, tmp):
    """particle_steps_per_second of one scene run of configuration c, or {'error': ...}."""
    from scene_speed import run_scene
    argv = scene_argv(c)
    scene = "jet_impact" if c["scene"] == "jets" else "poiseuille"
    try:
        s = run_scene(None, scene, argv, os.path.join(tmp, key(c).replace("/", "_")))
    except (RuntimeError, subprocess.TimeoutExpired) as e:
        return {"error": str(e)}
    return {"pss": s["particle_steps_per_second"]}


def configs(a):
    jets = a.sizes or (QUICK_JET_SIZES if a.quick else SMALL_JET_SIZES if a.small else JET_SIZES)
    pois = a.poiseuille_sizes if a.poiseuille_sizes is not None else (
        SMALL_POISEUILLE_SIZES if a.small else POISEUILLE_SIZES)
    out, seen = [], set()
    for integrator in a.integrator or [None]:  # integrators and skins side by side, repeats interleaved
        for skin in a.skin or [None]:
            for c in _configs(a, jets, pois, integrator, skin):
                if key(c) not in seen:  # the baseline has no integrator or skin to vary: once
                    seen.add(key(c))
                    out.append(c)
    return out


def _configs(a, jets, pois, integrator, skin):
    common = {"beta": a.beta, "integrator": integrator, "arch": a.arch, "threads": a.threads, "warmup": a.warmup,
              "phase_steps": a.phase_steps, "max_steps": a.max_steps, "poiseuille_steps": a.steps}
    out = []
    for prec in a.precision:
        for m in a.muscl:
            for dp in jets if "jets" in a.scenes else ():
                for solver in ("package", "baseline") if a.baseline else ("package",):
                    for shift in a.shifting if solver == "package" else ("none",):
                        out.append(dict(common, scene="jets", solver=solver, dp=dp, precision=prec, shifting=shift,
                                        muscl=m == "on", t_start=a.t_start, t_end=a.t_end,
                                        skin=skin if solver == "package" else None))
            for dp in pois if "poiseuille" in a.scenes else ():
                for shift in a.shifting:
                    out.append(dict(common, scene="poiseuille", solver="package", dp=dp, precision=prec,
                                    shifting=shift, muscl=m == "on", t_end=1.0, skin=skin))
    return out


def key(r):
    k = "/".join(str(r[k]) if k != "muscl" else ("muscl" if r[k] else "fo") for k in KEY)
    # the default integrator, shifting and skin keep the keys of earlier JSON files (--compare)
    if r.get("integrator") not in (None, "midpoint") and r.get("solver") != "baseline":
        k = f"{k}/{r['integrator']}"
    if r.get("shifting", "none") not in (None, "none"):
        k = f"{k}/shift-{r['shifting']}"
    return k if r.get("skin") is None else f"{k}/skin-{r['skin']:g}"


def group_key(r):
    """key(r) without the dp: the configurations a fixed-cost line is fitted over."""
    parts = key(r).split("/")
    return "/".join(parts[:2] + parts[3:])


def fit_line(points):
    """Least squares s = a + b n through the points (n, s): (a, b), or None for fewer than two n."""
    if len({n for n, _ in points}) < 2:
        return None
    n_mean = sum(n for n, _ in points) / len(points)
    s_mean = sum(s for _, s in points) / len(points)
    b = sum((n - n_mean) * (s - s_mean) for n, s in points) / sum((n - n_mean) ** 2 for n, _ in points)
    return s_mean - b * n_mean, b


def fixed_costs(results):
    """Per group_key: the sizes timed and the line seconds-per-step = a + b particles (docstring)."""
    groups = {}
    for res in results.values():
        if "ms_per_step" in res:
            groups.setdefault(group_key(res), []).append(res)
    out = {}
    for g, rs in groups.items():
        rs = sorted(rs, key=lambda r: r["particles"])
        line = fit_line([(r["particles"], r["ms_per_step"] * 1e-3) for r in rs])
        out[g] = {"dp": [r["dp"] for r in rs], "particles": [r["particles"] for r in rs],
                  "fixed_ms": None if line is None else line[0] * 1e3,
                  "ns_per_particle": None if line is None else line[1] * 1e9}
    return out


def summarize(runs):
    groups = {}
    for r in runs:
        groups.setdefault(key(r), []).append(r)
    results = {}
    for k, rs in groups.items():
        ok = [r for r in rs if "error" not in r]
        res = {f: rs[0][f] for f in KEY}
        res["integrator"] = rs[0].get("integrator")
        res["shifting"] = rs[0].get("shifting") or "none"
        res["skin"] = rs[0].get("skin")
        res["repeats"], res["errors"] = len(ok), [r["error"] for r in rs if "error" in r]
        if ok:
            pss = [r["particle_steps_per_s"] for r in ok]
            res.update(particle_steps_per_s=statistics.median(pss), pss_min=min(pss), pss_max=max(pss))
            res["ms_per_step"] = statistics.median(1e3 * r["seconds"] / r["steps"] for r in ok)
            for f in ("particles", "steps", "mean_neighbours", "pair_passes", "integrator", "c0", "list_builds",
                      "loop_policy"):
                res[f] = ok[0].get(f)
            for f in ("pairs_per_s", "compile_seconds", "rss_bytes", "field_bytes_per_particle",
                      "output_seconds_per_snapshot", "max_pressure_nondim"):
                if f in ok[0]:
                    res[f] = statistics.median(r[f] for r in ok)
            timed = [r["list_builds_timed"] / r["steps"] for r in ok if r.get("list_builds_timed") is not None]
            res["list_builds_per_step"] = statistics.median(timed) if timed else None
            if "phase_seconds_per_step" in ok[0]:
                res["phase_seconds_per_step"] = {p: statistics.median(r["phase_seconds_per_step"].get(p, 0.0)
                                                                      for r in ok) for p in ok[0]["phase_seconds_per_step"]}
        results[k] = res
    for k, res in results.items():  # MUSCL cost ratio and speed-up over the baseline
        other = results.get(k.replace("/muscl", "/fo", 1)) if res["muscl"] else None
        if other and "particle_steps_per_s" in other and "particle_steps_per_s" in res:
            res["muscl_cost_ratio"] = other["particle_steps_per_s"] / res["particle_steps_per_s"]
        b = results.get(k.replace("/package/", "/baseline/")) if res["solver"] == "package" else None
        if b and "particle_steps_per_s" in b and "particle_steps_per_s" in res:
            res["speedup_vs_baseline"] = res["particle_steps_per_s"] / b["particle_steps_per_s"]
        off = results.get(key(dict(res, shifting="none"))) if res["shifting"] != "none" else None
        if off and "particle_steps_per_s" in off and "particle_steps_per_s" in res:  # step cost, shifting on / off
            res["shifting_cost_ratio"] = off["particle_steps_per_s"] / res["particle_steps_per_s"]
    return results


def recompile_c0(scene, index, stamp):
    """--recompile's c0: another value for each configuration and each second of the day (docstring)."""
    return round(SCENE_C0[scene] * (1.05 + 0.001 * index) + stamp * 1e-7, 9)


def fmt(x):
    return "-" if x is None else f"{x:.3g}" if abs(x) < 1e3 else f"{x:.3e}".replace("e+0", "e").replace("e+", "e")


def print_table(m, results, fixed=None):
    print(f"machine: {m['platform']}, CPU {m['cpu']}, {m['cores']} cores, load average at start "
          f"{m['load_average'][0]:.2f}")
    print("particle-steps/s: the timed window of the kernels in the worker; scene run: the median of the scene "
          "script's own summary.json, as a user runs it")
    policies = {json.dumps({k: p[k] for k in ("cheap_serial_below", "pair_serial_below", "source")})
                for p in (r.get("loop_policy") for r in results.values()) if p}
    for p in sorted(policies):
        p = json.loads(p)
        print(f"CPU loops on one thread below {p['cheap_serial_below']} particles (per-particle loops), "
              f"{p['pair_serial_below']} (pair loops): {p['source']} (None: always)")
    head = (f"{'scene':10} {'solver':12} {'dp':>7} {'particles':>9} {'prec':4} {'MUSCL':5} {'steps':>5} "
            f"{'particle-steps/s median [min-max]':34} {'scene run':>9} {'ms/step':>7} {'pairs/s':>8} {'MUSCLx':>6} {'speedup':>7} "
            f"{'compile':>7} {'B/part':>6} {'RSS MB':>6} {'passes':>6}  phases %")
    print(head)
    print("-" * len(head))
    for k, res in results.items():
        if "particle_steps_per_s" not in res:
            print(f"{k}  FAILED: {res['errors'][0] if res['errors'] else '?'}")
            continue
        rng = f"{fmt(res['particle_steps_per_s'])} [{fmt(res['pss_min'])}-{fmt(res['pss_max'])}] n={res['repeats']}"
        ph = ""
        if "phase_seconds_per_step" in res:
            ps = res["phase_seconds_per_step"]
            tot = sum(ps.values()) or 1.0
            ph = " ".join(f"{SHORT.get(p, p)} {100 * t / tot:.0f}" for p, t in ps.items() if t > 0)
            ph += f"; snapshot {res['output_seconds_per_snapshot']:.3g} s"
        solver = res["solver"] if res["solver"] == "baseline" else {"midpoint-split": "mid-split", "symplectic": "symplec."}.get(
            res.get("integrator"), res["solver"])
        if res.get("shifting", "none") != "none":
            solver = f"{solver}+shift"
        if res.get("skin") is not None:
            solver = f"{solver}+s{res['skin']:g}"
        print(f"{res['scene']:10} {solver:12} {res['dp']:>7g} {res['particles']:>9} {res['precision']:4} "
              f"{'on' if res['muscl'] else 'off':5} {res['steps']:>5} {rng:34} {fmt(res.get('scene_run_pss')):>9} "
              f"{res['ms_per_step']:>7.3g} "
              f"{fmt(res['pairs_per_s']):>8} "
              f"{fmt(res.get('muscl_cost_ratio')):>6} {fmt(res.get('speedup_vs_baseline')):>7} "
              f"{res['compile_seconds']:>7.2f} {res['field_bytes_per_particle']:>6.0f} "
              f"{res['rss_bytes'] / 2 ** 20:>6.0f} {res['pair_passes']:>6.3g}  {ph}")
    s = results.get("jets/package/0.005/f64/fo", {}).get("speedup_vs_baseline")
    if s:
        print(f"key target, jets dp=0.005 f64 first order: package/baseline = {s:.2f}x "
              f"({'meets' if s >= 2.5 else 'MISSES'} the 2.5x target)")
    for k, res in results.items():
        if res.get("shifting_cost_ratio"):
            print(f"step cost with shifting {res['shifting']} / without, {key(dict(res, shifting='none'))}: "
                  f"{res['shifting_cost_ratio']:.3f}")
    for solver in ("package", "baseline"):
        ratio = results.get(f"jets/{solver}/0.005/f64/muscl", {}).get("muscl_cost_ratio")
        if ratio:
            print(f"MUSCL / first-order cost, jets dp=0.005 f64, {solver}: {ratio:.2f}")
    if fixed:
        print("\nfixed cost of a step: least squares  seconds/step = a + b * particles  over each group's sizes")
        w = max(len("group (dp varies)"), *map(len, fixed))
        head = f"{'group (dp varies)':{w}} {'a: fixed ms':>11} {'b: ns/particle':>14}  particles fitted"
        print(head)
        print("-" * len(head))
        for g, f in fixed.items():
            a, b = f["fixed_ms"], f["ns_per_particle"]
            print(f"{g:{w}} {'-' if a is None else f'{a:.3g}':>11} {'-' if b is None else f'{b:.3g}':>14}  "
                  f"{' '.join(map(str, f['particles']))}")
    extra = [(k, r) for k, r in results.items() if "recompile_seconds" in r or "recompile_error" in r
             or r.get("list_builds") is not None]
    if extra:
        print("\ncompile (first initialize() + first step, median of the repeats) and --recompile (one process, another c0)")
        w = max(len("configuration"), *(len(k) for k, _ in extra))
        head = f"{'configuration':{w}} {'compile s':>9} {'recompile s':>11} {'c0 -> recompile c0':>20} {'list builds/step':>16}"
        print(head)
        print("-" * len(head))
        for k, r in extra:
            rec = r.get("recompile_seconds")
            c0s = f"{fmt(r.get('c0'))} -> {r['recompile_c0']:.9g}" if "recompile_c0" in r else "-"
            print(f"{k:{w}} {fmt(r.get('compile_seconds')):>9} {'-' if rec is None else f'{rec:.2f}':>11} {c0s:>20} "
                  f"{fmt(r.get('list_builds_per_step')):>16}"
                  + (f"  recompile FAILED: {r['recompile_error']}" if "recompile_error" in r else ""))


def compare(results, path):
    with open(path) as f:
        old = json.load(f)["results"]
    print(f"\nnew/old particle-steps/s (medians) against {path}:")
    common = [k for k, res in results.items() if "particle_steps_per_s" in res and old.get(k, {}).get("particle_steps_per_s")]
    for k in common:
        print(f"  {k:36} {results[k]['particle_steps_per_s'] / old[k]['particle_steps_per_s']:6.2f}")
    if not common:
        print("  no configuration in common")


def main(argv=None):
    from script_help import HelpFormatter
    ap = argparse.ArgumentParser(description=__doc__.strip(), formatter_class=HelpFormatter)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    preset = ap.add_mutually_exclusive_group()
    preset.add_argument("--quick", action="store_true", help="jets ~10k and ~53k, f64, MUSCL off/on, 3 repeats")
    preset.add_argument("--small", action="store_true",
                        help="jets ~3k and ~10k, Poiseuille 330 and 1160 particles (dp 0.04 0.02), f64, "
                             "MUSCL off/on, 3 repeats")
    ap.add_argument("--repeat", type=int, help="processes per configuration (default: 3)")
    ap.add_argument("--precision", nargs="+", choices=("f32", "f64"), help="precisions to time (default: f32 f64; --quick, --small: f64)")
    ap.add_argument("--muscl", nargs="+", choices=("off", "on"), default=["off", "on"],
                    help="first order, MUSCL or both")
    ap.add_argument("--sizes", nargs="+", type=float, help=f"jet dp values (default: {' '.join(map(str, JET_SIZES))}; --quick: "
                    f"{' '.join(map(str, QUICK_JET_SIZES))}; --small: {' '.join(map(str, SMALL_JET_SIZES))})")
    ap.add_argument("--poiseuille-sizes", nargs="*", type=float, help=f"Poiseuille dp values (default: {' '.join(map(str, POISEUILLE_SIZES))}; "
                    f"--small: {' '.join(map(str, SMALL_POISEUILLE_SIZES))})")
    ap.add_argument("--scenes", nargs="+", choices=("jets", "poiseuille"), default=["jets", "poiseuille"],
                    help="scenes to time")
    ap.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "vulkan", "gpu"), help="Taichi backend")
    ap.add_argument("--threads", type=int, help="cpu_max_num_threads (default: Taichi's)")
    ap.add_argument("--beta", default="new", choices=("c0", "zhang", "new", "relative"), help="beta velocity")
    ap.add_argument("--integrator", nargs="+", choices=("midpoint", "midpoint-split", "symplectic"),
                    help="integrators to time side by side (default: midpoint)")
    ap.add_argument("--shifting", nargs="+", default=["none"],
                    help="shifting forms to time side by side, e.g. none delta-plus (default: none)")
    ap.add_argument("--skin", nargs="+", type=float,
                    help="SolverConfig.neighbour_skin values [dp] to time side by side (default: not set, "
                         "the config's own)")
    ap.add_argument("--recompile", action="store_true",
                    help="after the repeats, one more process per configuration with another c0: its compile time")
    ap.add_argument("--baseline", action="store_true", help="also run tools/bench/baseline_solver.py on the jets")
    ap.add_argument("--t-start", type=float, default=0.0,
                    help="jets: advance untimed to this time first (the first ~0.01 s after the start are noisy)")
    ap.add_argument("--t-end", type=float, default=0.006,
                    help="jets: physical end time [s] (it also sizes the scene's region, as in a run)")
    ap.add_argument("--max-steps", type=int, default=300, help="jets: at most this many timed steps")
    ap.add_argument("--steps", type=int, default=40, help="Poiseuille: timed steps")
    ap.add_argument("--warmup", type=int, default=3, help="untimed steps after the first")
    ap.add_argument("--phase-steps", type=int, default=10, help="steps of the separate phase-timing window")
    ap.add_argument("--timeout", type=float, default=3600, help="seconds per worker process")
    ap.add_argument("--json", default=os.path.join("runs", "bench", "bench.json"), help="where the results go")
    ap.add_argument("--compare", help="an earlier --json output: print new/old per configuration")
    ap.add_argument("--no-scene-runs", action="store_true", help="time the kernels only, not the scene runs beside them")
    a = ap.parse_args(argv)
    if a.t_start and a.t_end <= a.t_start:
        ap.error(f"--t-end ({a.t_end}) must be after --t-start ({a.t_start})")
    if a.skin and not all(x >= 0 for x in a.skin):  # also refuses nan
        ap.error(f"--skin must be non-negative, got {' '.join(map(str, a.skin))}")
    if a.worker:
        c = json.loads(a.worker)
        try:
            r = worker(c)
        except Exception as e:  # one line back to the driver
            r = {"error": f"{type(e).__name__}: {e}"}
        print(MARK + json.dumps(dict(c, **r)), flush=True)
        return 0
    a.repeat = a.repeat or 3
    a.precision = a.precision or (["f64"] if a.quick or a.small else ["f32", "f64"])
    m = machine()
    todo = configs(a)
    runs, failed, t0 = [], set(), time.perf_counter()
    scene_runs = {}
    scene_tmp = tempfile.mkdtemp(prefix="bench_scene_runs.")
    for rep in range(a.repeat):  # repeats outermost: a slow spell of the machine hits all alike
        for i, c in enumerate(todo):
            if key(c) in failed:  # failed once: its error is known, its time not worth spending again
                continue
            print(f"[{time.perf_counter() - t0:7.1f} s] repeat {rep + 1}/{a.repeat} {i + 1}/{len(todo)}: "
                  f"{key(c)}", file=sys.stderr, flush=True)
            r = run_worker(c, a.timeout)
            runs.append(dict(c, **r))
            if "error" in r:
                failed.add(key(c))
                print(f"    error: {r['error']}", file=sys.stderr)
            elif not a.no_scene_runs and scene_argv(c) is not None:
                sr = run_scene_once(c, scene_tmp)
                scene_runs.setdefault(key(c), []).append(sr)
                if "error" in sr:
                    print(f"    scene run error: {sr['error']}", file=sys.stderr)
    shutil.rmtree(scene_tmp, ignore_errors=True)
    results = summarize(runs)
    for k, srs in scene_runs.items():
        pss = [r["pss"] for r in srs if "pss" in r]
        if pss and k in results:
            results[k].update(scene_run_pss=statistics.median(pss), scene_run_pss_max=max(pss), scene_runs=len(pss))
    recompiles = []
    if a.recompile:
        stamp = int(time.time()) % 86400
        for i, c in enumerate(todo):
            if key(c) in failed:
                continue
            rc = dict(c, c0=recompile_c0(c["scene"], i, stamp), compile_only=True)
            print(f"[{time.perf_counter() - t0:7.1f} s] recompile {i + 1}/{len(todo)}: {key(c)} with c0 = "
                  f"{rc['c0']:.9g}", file=sys.stderr, flush=True)
            r = run_worker(rc, a.timeout)
            recompiles.append(dict(rc, **r))
            res = results[key(c)]
            res["recompile_c0"] = rc["c0"]
            if "error" in r:
                res["recompile_error"] = r["error"]
                print(f"    error: {r['error']}", file=sys.stderr)
            else:
                res["recompile_seconds"] = r["compile_seconds"]
    fixed = fixed_costs(results)
    print_table(m, results, fixed)
    if a.json:
        os.makedirs(os.path.dirname(os.path.abspath(a.json)), exist_ok=True)
        with open(a.json, "w") as f:
            json.dump({"machine": m, "argv": sys.argv[1:], "wall_seconds": time.perf_counter() - t0,
                       "results": results, "fixed_cost": fixed, "runs": runs, "recompile_runs": recompiles},
                      f, indent=1)
        print(f"written {a.json}")
    if a.compare:
        compare(results, a.compare)
    return 1 if any(r.get("errors") for r in results.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
