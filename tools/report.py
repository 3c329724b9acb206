#!/usr/bin/env python3
"""Runs the study matrix (tools/study.py) and writes OUT/report.md with its figures and tables.

Every figure of the paper's study and beyond (tools/figures.py), tables built from the run
results, and automatic checks of the paper's claims.

    python tools/report.py --quick --out runs/report          # minutes on 2 cores
    python tools/report.py --full --out runs/report_full --workers 2 --threads 1
    python tools/report.py --quick --out D --dask tcp://host:8786

The runs go to D/runs/<run_id>/ (resumable: finished runs are not redone), the figures (PNG and
the CSV of the plotted data) and report.md to D. The exit code is 0 once the report is written,
whatever the runs did: unstable and failed runs are results and are reported as such.
"""
import argparse
import datetime
import glob
import json
import math
import os
import platform
import shlex
import statistics
import sys
import time

TOOLS = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(TOOLS)
for _p in (ROOT, TOOLS):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import figures as F  # noqa: E402

MUCH_LARGER = 5.0      # "much larger": at least this factor
ORDER_OF_MAGNITUDE = 3.0  # "about one order of magnitude smaller": at least this factor
SIMILAR = 2.0          # "similar": within this factor
MUSCL_COST = (2.0, 4.0)  # "about 3x": the median ratio within this range
ORDER_MARGIN = 0.1     # "converges slower": observed order lower by more than this
HOLDS, FAILS, UNCHECKED = "HOLDS", "DOES NOT HOLD", "CANNOT BE CHECKED"


# ------------------------------------------------------------------ machine / run metadata
def machine_info():
    info = {"node": platform.node(), "processor": platform.processor(), "cores": os.cpu_count(),
            "memory_gib": None, "platform": platform.platform(), "python": platform.python_version()}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    info["processor"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    info["memory_gib"] = int(line.split()[1]) / 1024 ** 2
                    break
    except (OSError, ValueError, IndexError):
        pass
    return info


def _loadavg():
    """The 1/5/15-minute load averages as text (timings are only comparable on an idle machine)."""
    try:
        return "/".join(f"{x:.2f}" for x in os.getloadavg())
    except (OSError, AttributeError):
        return None


def taichi_version(root=None):
    """The Taichi version the runs recorded (summary.json), else the installed one."""
    if root:
        for path in sorted(glob.glob(os.path.join(root, "*", "summary.json")))[:20]:
            try:
                with open(path) as f:
                    v = json.load(f).get("taichi_version")
            except (OSError, ValueError):
                continue
            if v:
                return str(v)
    try:
        from importlib.metadata import version
        return version("taichi")
    except Exception:  # noqa: BLE001 - not installed / no metadata
        return "unknown"


# ------------------------------------------------------------------ formatting
def md_table(headers, rows):
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for row in rows:
        lines.append("| " + " | ".join(str(c).replace("|", "\\|").replace("\n", " ") for c in row) + " |")
    return "\n".join(lines)


def fe(x, spec=".3e"):
    v = F.num(x)
    return "—" if v is None else format(v, spec)


def fg(x, spec=".3g"):
    return fe(x, spec)


def metric_cell(r, key, spec=".3e"):
    """The value, or the run's status when it has none (never a blank for a failed run)."""
    if r is None:
        return "—"
    v = F.num(r.get(key))
    if r.get("status") == "completed" and v is not None:
        return format(v, spec)
    if v is not None:  # unstable runs may still carry a value
        return f"{format(v, spec)} ({F.status_text(r)})"
    return F.status_text(r)


def image(path, out_dir, alt):
    if not path:
        return f"_{alt}: no data for this figure (no run of this study completed)._"
    return f"![{alt}]({os.path.relpath(path, out_dir)})"


# ------------------------------------------------------------------ row lookups
def poiseuille_index(rows):
    """{(dp, beta, eta or None, muscl): row} of the Poiseuille convergence and eta rows."""
    idx = {}
    for r in F.tagged(rows, "convergence", "eta"):
        if r.get("scene") == "poiseuille":
            idx[(F.num(r.get("dp")), r.get("beta"), F.eta_of(r), F.flag(r.get("muscl")))] = r
    return idx


def main_eta(idx):
    """The eta of the zhang convergence runs (3 by default)."""
    etas = sorted({k[2] for k, r in idx.items() if k[1] == "zhang" and "convergence" in F.groups(r)})
    return etas[0] if etas else 3.0


def l2_of(idx, dp, beta, muscl, eta=None, key="l2_error"):
    r = idx.get((dp, beta, eta if beta == "zhang" else None, muscl))
    if r is None or r.get("status") != "completed":
        return None
    return F.num(r.get(key))


def dps_of(idx):
    return sorted({k[0] for k in idx if k[0] is not None}, reverse=True)


def jet_rows(rows):
    return [r for r in rows if r.get("scene") == "jet_impact" and F.groups(r) & {"jets", "stability",
                                                                                  "stability_hard"}]


# ------------------------------------------------------------------ the paper's claims
def check(claim, verdict, numbers):
    return {"claim": claim, "verdict": verdict, "numbers": numbers}


def _ratio_check(claim, idx, dps, pairs, test, describe):
    """For each dp: values of `pairs` [(name, beta, muscl, eta)], test(values) -> bool."""
    parts, results, missing = [], [], []
    for dp in dps:
        vals = {name: l2_of(idx, dp, b, m, e) for name, b, m, e in pairs}
        if any(v is None for v in vals.values()):
            missing.append(f"dp={dp:g} ({', '.join(n for n, v in vals.items() if v is None)} missing or not completed)")
            continue
        ok = test(vals)
        results.append(ok)
        parts.append(f"dp={dp:g}: {describe(vals)} {'✓' if ok else '✗'}")
    if missing:
        parts.append("not comparable: " + "; ".join(missing))
    if not results:
        return check(claim, UNCHECKED, "; ".join(parts) or "no data")
    return check(claim, HOLDS if all(results) else FAILS, "; ".join(parts))


def paper_checks(rows, root):
    idx = poiseuille_index(rows)
    dps = dps_of(idx)
    e3 = main_eta(idx)
    out = []

    def l2s(vals):
        return ", ".join(f"{k} {v:.2e}" for k, v in vals.items())

    out.append(_ratio_check(
        f"β = c0 error much larger (≥ {MUCH_LARGER:g}×) than zhang and new at every dp, without MUSCL",
        idx, dps, [("c0", "c0", False, None), ("zhang", "zhang", False, e3), ("new", "new", False, None)],
        lambda v: v["c0"] >= MUCH_LARGER * v["zhang"] and v["c0"] >= MUCH_LARGER * v["new"],
        lambda v: f"c0/zhang = {v['c0'] / v['zhang']:.3g}, c0/new = {v['c0'] / v['new']:.3g}"))
    out.append(_ratio_check(
        "new more accurate than zhang without MUSCL (lower L2 at every dp)",
        idx, dps, [("zhang", "zhang", False, e3), ("new", "new", False, None)],
        lambda v: v["new"] < v["zhang"],
        lambda v: f"{l2s(v)}, zhang/new = {v['zhang'] / v['new']:.3g}"))
    # Fig 1: max error of new about an order of magnitude below zhang's at the profiles' dp
    prof_dps = sorted({F.num(r.get("dp")) for r in F.tagged(rows, "profiles") if r.get("scene") == "poiseuille"})
    pdp = prof_dps[0] if prof_dps else None
    zl, nl = (l2_of(idx, pdp, b, False, e3, "linf_error") for b in ("zhang", "new"))
    claim = (f"new's maximum error about one order of magnitude below zhang's without MUSCL "
             f"(Linf ratio ≥ {ORDER_OF_MAGNITUDE:g}) at the profiles' dp")
    if zl is None or nl is None:
        out.append(check(claim, UNCHECKED, f"dp={pdp}: zhang Linf {fe(zl)}, new Linf {fe(nl)}"))
    else:
        out.append(check(claim, HOLDS if zl >= ORDER_OF_MAGNITUDE * nl else FAILS,
                         f"dp={pdp:g}: zhang Linf {zl:.3e}, new Linf {nl:.3e}, ratio {zl / nl:.3g}"))
    # Fig 4: c0 has a very low rate of convergence
    orders = {(o["muscl"], o["beta"], o["eta"]): o for o in F.convergence_orders(rows)}
    oc = orders.get((False, "c0", None), {}).get("order", float("nan"))
    oz = orders.get((False, "zhang", e3), {}).get("order", float("nan"))
    on = orders.get((False, "new", None), {}).get("order", float("nan"))
    claim = f"β = c0 converges slowest without MUSCL (lowest observed order, by more than {ORDER_MARGIN:g})"
    nums = f"orders: c0 {oc:.2f}, zhang {oz:.2f}, new {on:.2f}"
    if any(math.isnan(o) for o in (oc, oz, on)):
        out.append(check(claim, UNCHECKED, nums + " (needs ≥ 2 completed dp each)"))
    else:
        out.append(check(claim, HOLDS if oc < min(oz, on) - ORDER_MARGIN else FAILS, nums))
    out.append(_ratio_check(
        "MUSCL reduces β = c0's error (lower L2 with MUSCL at every dp)",
        idx, dps, [("FO", "c0", False, None), ("MUSCL", "c0", True, None)],
        lambda v: v["MUSCL"] < v["FO"], lambda v: f"{l2s(v)}, FO/MUSCL = {v['FO'] / v['MUSCL']:.3g}"))
    for beta in ("zhang", "new"):
        eta = e3 if beta == "zhang" else None
        out.append(_ratio_check(
            f"MUSCL improves the accuracy of {F.beta_label(beta, eta)} too (paper, Fig 3; lower L2 at every dp)",
            idx, dps, [("FO", beta, False, eta), ("MUSCL", beta, True, eta)],
            lambda v: v["MUSCL"] < v["FO"], lambda v: f"{l2s(v)}, FO/MUSCL = {v['FO'] / v['MUSCL']:.3g}"))
    out.append(_ratio_check(
        "with MUSCL, zhang and new still more accurate than β = c0 (at every dp)",
        idx, dps, [("c0", "c0", True, None), ("zhang", "zhang", True, e3), ("new", "new", True, None)],
        lambda v: v["zhang"] < v["c0"] and v["new"] < v["c0"],
        lambda v: f"c0/zhang = {v['c0'] / v['zhang']:.3g}, c0/new = {v['c0'] / v['new']:.3g}"))
    out.append(_ratio_check(
        f"with MUSCL, new and zhang are similar (L2 within {SIMILAR:g}× at every dp)",
        idx, dps, [("zhang", "zhang", True, e3), ("new", "new", True, None)],
        lambda v: max(v["zhang"] / v["new"], v["new"] / v["zhang"]) <= SIMILAR,
        lambda v: f"{l2s(v)}, zhang/new = {v['zhang'] / v['new']:.3g}"))
    # eta study
    for muscl in (False, True):
        etas = sorted({k[2] for k in idx if k[1] == "zhang" and k[3] == muscl and k[2] is not None})
        claim = ("zhang η = 0.1 gives the lowest L2 of the η study at every dp, "
                 + ("with MUSCL (not a claim of the paper, for comparison)" if muscl else "without MUSCL (paper, Fig 4)"))
        if 0.1 not in etas or len(etas) < 2:
            out.append(check(claim, UNCHECKED, f"η values run: {', '.join(f'{e:g}' for e in etas) or 'none'}"))
            continue
        out.append(_ratio_check(
            claim, idx, dps, [(f"η={e:g}", "zhang", muscl, e) for e in etas],
            lambda v: min(v, key=v.get) == "η=0.1",
            lambda v: f"lowest {min(v, key=v.get)} ({', '.join(f'{k} {x:.2e}' for k, x in v.items())})"))
    out.append(beta_range_check(rows, root))
    out += jet_checks(rows)
    out.append(cost_check(rows))
    return out


def beta_range_check(rows, root):
    """Fig 2: zhang's beta varies over a much broader range than new's (mean over the channel of
    max - min per particle row) at the profiles' dp without MUSCL; the MUSCL runs are shown too."""
    claim = ("β_zhang varies over a broader range than β_new across the channel without MUSCL (paper, Fig 2; "
             "mean of max − min per particle row, at the profiles' dp)")
    spans = {}
    for r in F.tagged(rows, "profiles"):
        if r.get("scene") != "poiseuille" or r.get("beta") not in ("zhang", "new"):
            continue
        prof = F.read_csv(os.path.join(F.run_dir(root, r), "beta_profile.csv"))
        if r.get("status") != "completed" or not prof or "beta_min" not in prof:
            continue
        b = F.bin_beta_profile(prof, F.num(r["dp"]))
        spans[(F.flag(r.get("muscl")), r["beta"])] = (sum(t[2] - t[1] for t in b) / len(b), max(t[2] for t in b))
    parts, results = [], []
    for muscl in (False, True):  # the paper's Fig 2 is first order: only that decides the verdict
        name = "with MUSCL (for comparison, not the paper's figure)" if muscl else "without MUSCL"
        z, n = spans.get((muscl, "zhang")), spans.get((muscl, "new"))
        if z is None or n is None:
            have = [b for b in ("zhang", "new") if (muscl, b) in spans]
            parts.append(f"{name}: not comparable (β statistics only for {', '.join(have) or 'none'})")
            continue
        if not muscl:
            results.append(z[0] > n[0])
        parts.append(f"{name}: mean span zhang {z[0]:.3g} m/s (max β {z[1]:.3g}), new {n[0]:.3g} m/s "
                     f"(max β {n[1]:.3g}) {'✓' if z[0] > n[0] else '✗'}")
    if not results:
        return check(claim, UNCHECKED, "; ".join(parts))
    return check(claim, HOLDS if all(results) else FAILS, "; ".join(parts))


def _run_list(rs):
    return ", ".join(f"{F.config_label(r)} [{F.case_of(r)}] {F.status_text(r)}" for r in rs) or "none"


def jet_checks(rows):
    jets = jet_rows(rows)
    out = []
    low = [r for r in jets if r.get("beta") == "zhang" and (F.eta_of(r) or 0) < 1]
    claim = "zhang with η < 1 does not guarantee stability on the jets (at least one η < 1 jet run goes unstable)"
    if not low:
        out.append(check(claim, UNCHECKED, "no zhang run with η < 1 on the jets"))
    else:
        bad = [r for r in low if r.get("status") == "unstable"]
        hi = [r for r in jets if r.get("beta") == "zhang" and (F.eta_of(r) or 0) >= 1]
        hi_bad = [r for r in hi if r.get("status") == "unstable"]
        out.append(check(claim, HOLDS if bad else FAILS,
                         f"{len(bad)} of {len(low)} η < 1 runs unstable ({_run_list(low)}); "
                         f"for comparison {len(hi_bad)} of {len(hi)} zhang η ≥ 1 jet runs unstable"))
    new = [r for r in jets if r.get("beta") == "new"]
    claim = "β = new is stable on all jet cases"
    if not new:
        out.append(check(claim, UNCHECKED, "no new run on the jets"))
    else:
        unstable = [r for r in new if r.get("status") == "unstable"]
        failed = [r for r in new if r.get("status") == "failed"]
        done = [r for r in new if r.get("status") == "completed"]
        verdict = FAILS if unstable else (UNCHECKED if failed else HOLDS)  # a crashed run proves nothing
        txt = f"{len(done)} of {len(new)} completed, {len(unstable)} unstable, {len(failed)} failed (crashed, undetermined)"
        if unstable or failed:
            txt += ": " + _run_list(unstable + failed)
        out.append(check(claim, verdict, txt))
    # conclusion: MUSCL enhances stability -> no configuration unstable with MUSCL but stable without
    pairs = {}
    for r in jets:
        if r.get("status") in F.FINISHED:
            key = (F.case_of(r), r.get("beta"), F.eta_of(r), F.num(r.get("dp")), F.num(r.get("speed")),
                   F.num(r.get("c0")))
            pairs.setdefault(key, {})[F.flag(r.get("muscl"))] = r
    both = [d for d in pairs.values() if True in d and False in d]
    claim = "MUSCL does not make the jets less stable (no configuration unstable with MUSCL but stable without; paper's conclusion: MUSCL enhances stability)"
    if not both:
        out.append(check(claim, UNCHECKED, "no first-order / MUSCL pair of finished jet runs"))
    else:
        worse = [d[True] for d in both if d[True]["status"] == "unstable" and d[False]["status"] == "completed"]
        better = [d[False] for d in both if d[False]["status"] == "unstable" and d[True]["status"] == "completed"]
        n_fo = sum(d[False]["status"] == "unstable" for d in both)
        n_mu = sum(d[True]["status"] == "unstable" for d in both)
        txt = (f"{len(both)} pairs: unstable first order {n_fo}, with MUSCL {n_mu}; MUSCL stabilises "
               f"{len(better)}" + (f" ({_run_list(better)})" if better else "")
               + f", destabilises {len(worse)}" + (f" ({_run_list(worse)})" if worse else ""))
        out.append(check(claim, FAILS if worse else HOLDS, txt))
    # Figs 6/7: c0 extremely dissipative on the jets; proxy: the lowest peak pressure of the impact
    main = [r for r in F.tagged(jets, "jets") if not F.flag(r.get("muscl"))]
    peaks = {r["beta"]: F.num(r.get("peak_pressure_nondim")) for r in main if r.get("status") == "completed"}
    claim = "β = c0 is the most dissipative on the jets without MUSCL (proxy: lowest peak p/(ρ0 c0 U) over the run)"
    if not {"c0", "zhang", "new"} <= {k for k, v in peaks.items() if v is not None}:
        out.append(check(claim, UNCHECKED, f"completed first-order jet runs: {', '.join(peaks) or 'none'}"))
    else:
        out.append(check(claim, HOLDS if peaks["c0"] < min(peaks["zhang"], peaks["new"]) else FAILS,
                         ", ".join(f"{k} {v:.3f}" for k, v in peaks.items())))
    return out


def cost_check(rows):
    ratios = F.muscl_cost_ratios(F.tagged(rows, "cost"))
    claim = f"MUSCL costs about 3× the first-order scheme (median ratio per particle-step within {MUSCL_COST[0]:g}–{MUSCL_COST[1]:g}×)"
    if not ratios:
        return check(claim, UNCHECKED, "no first-order / MUSCL pair of completed cost runs")
    per = [o["per_step"] for o in ratios]
    med = statistics.median(per)
    by_scene = {}
    for o in ratios:
        by_scene.setdefault(o["scene"], []).append(o["per_step"])
    tot = [o["total"] for o in ratios if o["total"]]
    txt = (f"measured per particle-step: median {med:.2f}×, range {min(per):.2f}–{max(per):.2f}× over {len(per)} pairs ("
           + ", ".join(f"{s}: median {statistics.median(v):.2f}×" for s, v in by_scene.items()) + ")"
           + (f"; total compute time ratio median {statistics.median(tot):.2f}×" if tot else ""))
    return check(claim, HOLDS if MUSCL_COST[0] <= med <= MUSCL_COST[1] else FAILS, txt)


# ------------------------------------------------------------------ tables
def l2_table(idx, key="l2_error"):
    e3 = main_eta(idx)
    cols = [(m, b) for m in (False, True) for b in F.BETAS]
    head = ["dp [m]"] + [f"{F.beta_label(b, e3 if b == 'zhang' else None)} {'MUSCL' if m else 'FO'}" for m, b in cols]
    body = []
    for dp in dps_of(idx):
        cells = [f"{dp:g}"]
        for m, b in cols:
            cells.append(metric_cell(idx.get((dp, b, e3 if b == "zhang" else None, m)), key))
        body.append(cells)
    return md_table(head, body)


def orders_table(orders):
    body = []
    for o in orders:
        body.append([o["label"], f"{o['order']:.2f}" if math.isfinite(o["order"]) else "—",
                     f"{o['points']} of {o['runs']}", ", ".join(f"{d:g}" for d in o["dps"]) or "—",
                     "; ".join(o["missing"]) or "—"])
    return md_table(["configuration", "observed order (slope of log L2 vs log dp)", "completed runs",
                     "dp used", "not used"], body)


def eta_table(idx):
    etas = sorted({k[2] for k in idx if k[1] == "zhang" and k[2] is not None})
    cols = [(m, e) for m in (False, True) for e in etas]
    head = ["dp [m]"] + [f"η={e:g} {'MUSCL' if m else 'FO'}" for m, e in cols]
    body = [[f"{dp:g}"] + [metric_cell(idx.get((dp, "zhang", e, m)), "l2_error") for m, e in cols]
            for dp in dps_of(idx)]
    return md_table(head, body), etas


def jets_table(rows):
    runs = sorted(F.tagged([r for r in rows if r.get("scene") == "jet_impact"], "jets"), key=F.sort_key)
    body = [[F.config_label(r), fg(r.get("dp")), F.status_text(r), fg(r.get("time_reached"), ".4g"),
             metric_cell(r, "max_pressure_nondim", ".4f"), metric_cell(r, "peak_pressure_nondim", ".4f"),
             fg(r.get("peak_time"), ".4g")] for r in runs]
    return md_table(["configuration", "dp [m]", "status", "time reached [s]", "max p/(ρ0 c0 U) at t_end",
                     "peak p/(ρ0 c0 U) over the run", "peak time [s]"], body)


def stability_table(rows):
    runs = [r for r in rows if r.get("scene") == "jet_impact" and F.case_of(r) in ("stability", "stability_hard")]
    runs.sort(key=lambda r: (F.case_of(r), F.sort_key(r)))
    body = []
    for r in runs:
        st = r.get("status")
        stable = "yes" if st == "completed" else "NO" if st == "unstable" else "FAILED (undetermined)"
        t = F.num(r.get("time_reached"))
        when = "—" if t is None else (f"{t:.4g} s (t_end)" if st == "completed" else f"failed at {t:.4g} s")
        body.append([F.config_label(r), F.case_of(r), f"U={F.num(r.get('speed')) or 1:g}, c0={fg(r.get('c0'))}",
                     fg(r.get("dp")), stable, when, r.get("reason") or "—"])
    return md_table(["configuration", "case", "jets", "dp [m]", "stable", "time reached / failure time",
                     "reason"], body)


def cost_table(rows):
    runs = sorted(F.tagged(rows, "cost"), key=F.sort_key)
    ratios = {(o["scene"], o["dp"], o["beta"], o["eta"]): o for o in F.muscl_cost_ratios(runs)}
    body = []
    for r in runs:
        o = ratios.get((r.get("scene"), F.num(r.get("dp")), r.get("beta"), F.eta_of(r)))
        ratio = f"{o['per_step']:.2f}× (total {fg(o['total'], '.2f')}×)" if o and F.flag(r.get("muscl")) else "—"
        body.append([r.get("scene"), fg(r.get("dp")), F.config_label(r), F.status_text(r), r.get("particles") or "—",
                     r.get("steps") or "—", fg(r.get("wall_seconds"), ".1f"), fg(r.get("compile_seconds"), ".1f"),
                     fg(r.get("compute_seconds"), ".2f"), fg(r.get("particle_steps_per_second")), ratio])
    return md_table(["scene", "dp [m]", "configuration", "status", "particles", "steps", "wall [s]",
                     "compile [s]", "compute [s]", "particle-steps/s", "MUSCL / FO cost per particle-step"], body)


def pareto_table(rows):
    pts = F.speed_error_points(rows)
    front = F.pareto_front([(t, e) for _, t, e in pts])
    body = [[F.config_label(pts[i][0]), fg(pts[i][0].get("dp")), f"{pts[i][1]:.3g}", f"{pts[i][2]:.3e}"]
            for i in front]
    return md_table(["configuration", "dp [m]", "compute s per physical s", "L2"], body), len(pts)


def all_runs_table(rows):
    body = []
    for r in rows:
        metric = (metric_cell(r, "l2_error") if r.get("scene") == "poiseuille"
                  else metric_cell(r, "max_pressure_nondim", ".4f"))
        body.append([r.get("id"), r.get("groups") if isinstance(r.get("groups"), str) else " ".join(r.get("groups") or ()),
                     r.get("status") or "failed", metric, fg(r.get("time_reached"), ".4g"), r.get("steps") or "—",
                     fg(r.get("wall_seconds"), ".1f"), r.get("reason") or "—"])
    return md_table(["run", "groups", "status", "L2 (Poiseuille) / max p at t_end (jets)", "time reached [s]",
                     "steps", "wall [s]", "reason"], body)


# ------------------------------------------------------------------ the report
def write_report(rows, root, out_dir, meta=None):
    """Makes every figure into out_dir and writes out_dir/report.md from `rows` (run_matrix's rows,
    run folders under `root`). `meta`: mode, command, machine, study_seconds, date, ... (all
    optional). Returns (report path, list of paper checks)."""
    meta = dict(meta or {})
    os.makedirs(out_dir, exist_ok=True)
    t0 = time.perf_counter()
    figs = {
        "error_profiles": F.error_profiles(rows, root, out_dir),
        "beta_statistics": F.beta_statistics(rows, root, out_dir),
    }
    figs["convergence"], orders = F.convergence(rows, out_dir)
    figs["jet_pressure"] = F.jet_montage(rows, root, out_dir)
    figs["jet_axis_pressure"] = F.jet_axis_pressure(rows, root, out_dir)
    figs["stability"] = F.stability(rows, out_dir)
    figs["cost"] = F.cost(rows, out_dir)
    figs["speed_vs_error"] = F.speed_vs_error(rows, out_dir)
    checks = paper_checks(rows, root)
    fig_seconds = time.perf_counter() - t0

    machine = meta.get("machine") or machine_info()
    precisions = sorted({str(r["precision"]) for r in rows if r.get("precision")})
    archs = sorted({str(r["arch"]) for r in rows if r.get("arch")})
    threads = sorted({str(r["threads"]) for r in rows if r.get("threads")})
    status = {s: sum(1 for r in rows if (r.get("status") or "failed") == s) for s in ("completed", "unstable", "failed")}
    failed = [r for r in rows if (r.get("status") or "failed") == "failed"]
    unstable = [r for r in rows if r.get("status") == "unstable"]
    mem = f", {machine['memory_gib']:.1f} GiB memory" if machine.get("memory_gib") else ""
    study_s = F.num(meta.get("study_seconds"))
    run_s = sum(F.num(r.get("wall_seconds")) or 0 for r in rows)
    idx = poiseuille_index(rows)

    L = []
    L.append(f"# β-velocity Riemann SPH study — {meta.get('mode', '?')} matrix")
    L.append("")
    L.append("Generated by `tools/report.py`: every number and figure below comes from the runs listed at the end; "
             "nothing is typed in by hand. Each figure's plotted data is in the CSV file of the same name.")
    L.append("")
    L.append(md_table(["", ""], [
        ["machine", f"{machine.get('node') or '?'} — {machine.get('processor') or '?'}, "
                    f"{machine.get('cores') or '?'} cores{mem}"],
        ["platform", f"{machine.get('platform', '?')}, Python {machine.get('python', '?')}"],
        ["precision / arch", f"{', '.join(precisions) or 'unknown'} / {', '.join(archs) or 'unknown'}"
                             + (f" ({', '.join(threads)} Taichi thread(s) per run)" if threads else "")],
        ["Taichi", meta.get("taichi_version") or taichi_version(root)],
        ["date", meta.get("date") or datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M:%S %Z")],
        ["command", f"`{meta.get('command', '(write_report called directly)')}`"],
        ["workers", meta.get("workers_text", "—")],
        ["load average (1/5/15 min)", meta.get("load_text") or "—"],
        ["study time", (f"{study_s:.1f} s wall for the matrix" if study_s is not None else "—")
         + (f" ({meta['already_done']} of {len(rows)} runs were already done and reused)" if meta.get("already_done") else "")
         + f"; the runs' own wall times add up to {run_s:.1f} s; figures and checks {fig_seconds:.1f} s"],
        ["runs", f"{len(rows)}: {status['completed']} completed, {status['unstable']} unstable, {status['failed']} failed "
                 f"(folders under `{os.path.relpath(root, out_dir)}/`)"],
    ]))
    L.append("")

    L.append("## Runs that failed")
    L.append("")
    if failed:
        L.append("These runs crashed or timed out (no result); they stay in every table below as FAILED.")
        L.append("")
        L.append(md_table(["run", "exit code", "reason"],
                          [[r.get("id"), r.get("exit_code"), r.get("reason") or "—"] for r in failed]))
    else:
        L.append("None.")
    L.append("")
    L.append(f"Runs that went unstable (a result, see the stability section): "
             + (", ".join(f"`{r.get('id')}` ({F.status_text(r)})" for r in unstable) or "none") + ".")
    L.append("")

    L.append("## Comparison with the paper")
    L.append("")
    L.append(f"Automatic checks of the paper's claims on these runs. Thresholds: \"much larger\" ≥ {MUCH_LARGER:g}×, "
             f"\"about an order of magnitude\" ≥ {ORDER_OF_MAGNITUDE:g}×, \"similar\" within {SIMILAR:g}×, "
             f"\"about 3×\" {MUSCL_COST[0]:g}–{MUSCL_COST[1]:g}×. CANNOT BE CHECKED means the matrix has no "
             "(completed) runs for it.")
    L.append("")
    L.append(md_table(["#", "claim", "verdict", "numbers"],
                      [[i + 1, c["claim"], f"**{c['verdict']}**", c["numbers"]] for i, c in enumerate(checks)]))
    L.append("")

    L.append("## Poiseuille flow: velocity-error profiles (paper Figs 1 and 3)")
    L.append("")
    L.append(image(figs["error_profiles"], out_dir, "velocity error profiles"))
    L.append("")
    L.append("## β across the channel (paper Fig 2)")
    L.append("")
    L.append(image(figs["beta_statistics"], out_dir, "beta statistics"))
    L.append("")
    L.append("## Convergence (paper Figs 4 and 5)")
    L.append("")
    L.append(image(figs["convergence"], out_dir, "convergence"))
    L.append("")
    L.append(f"L2 of (u − u_exact)/U_max at t_end (zhang with η = {main_eta(idx):g}):")
    L.append("")
    L.append(l2_table(idx) if idx else "_no Poiseuille runs_")
    L.append("")
    L.append("Linf of (u − u_exact)/U_max at t_end:")
    L.append("")
    L.append(l2_table(idx, "linf_error") if idx else "_no Poiseuille runs_")
    L.append("")
    L.append("Observed orders of convergence:")
    L.append("")
    L.append(orders_table(orders) if orders else "_no convergence runs_")
    L.append("")
    L.append("## η sensitivity of zhang")
    L.append("")
    et, etas = eta_table(idx)
    L.append(f"L2 at t_end, η = {', '.join(f'{e:g}' for e in etas)}:" if etas else "_no zhang runs_")
    L.append("")
    if etas:
        L.append(et)
        L.append("")
    L.append("## Jet impact: pressure at t_end (paper Figs 6 and 7)")
    L.append("")
    L.append(image(figs["jet_pressure"], out_dir, "jet pressure"))
    L.append("")
    L.append(image(figs["jet_axis_pressure"], out_dir, "axis pressure"))
    L.append("")
    L.append(jets_table(rows))
    L.append("")
    L.append("## Stability of the jets")
    L.append("")
    L.append(image(figs["stability"], out_dir, "stability"))
    L.append("")
    L.append(stability_table(rows))
    L.append("")
    L.append("## Cost")
    L.append("")
    L.append(image(figs["cost"], out_dir, "cost"))
    L.append("")
    L.append("MUSCL / FO cost: ratio of compute seconds per particle-step of the MUSCL run to its first-order pair "
             "(same scene, dp, β); 'total' is the ratio of the compute times (the step counts can differ).")
    L.append("")
    L.append(cost_table(rows))
    L.append("")
    L.append("## Speed against error (Poiseuille)")
    L.append("")
    L.append(image(figs["speed_vs_error"], out_dir, "speed vs error"))
    L.append("")
    pt, npts = pareto_table(rows)
    L.append(f"Pareto front (no other configuration is both faster and more accurate), of {npts} completed runs; "
             "time = compute seconds / t_end:")
    L.append("")
    L.append(pt)
    L.append("")
    L.append("## All runs")
    L.append("")
    L.append(all_runs_table(rows))
    L.append("")
    path = os.path.join(out_dir, "report.md")
    with open(path, "w") as f:
        f.write("\n".join(L))
    return path, checks


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    mode = p.add_mutually_exclusive_group(required=True)
    mode.add_argument("--quick", dest="mode", action="store_const", const="quick", help="coarse matrix (minutes)")
    mode.add_argument("--full", dest="mode", action="store_const", const="full", help="the paper's resolutions")
    mode.add_argument("--smoke", dest="mode", action="store_const", const="smoke", help="a handful of tiny runs")
    p.add_argument("--out", required=True, help="report folder (runs go to OUT/runs)")
    p.add_argument("--workers", type=int, default=None, help="parallel runs (default: cores / threads)")
    p.add_argument("--threads", type=int, default=1, help="Taichi CPU threads of each run")
    p.add_argument("--dask", default=None, help="address of a Dask scheduler to hand the runs to")
    p.add_argument("--timeout", type=float, default=None, help="seconds one run may take")
    p.add_argument("--retry-failed", action="store_true", help="rerun runs recorded as failed")
    args = p.parse_args(argv)

    import study  # noqa: E402 - only the command line runs simulations
    specs = study.build_matrix(args.mode)
    root = os.path.join(args.out, "runs")
    already = sum(1 for s in specs if study.finished_result(os.path.join(root, study.run_id(s)), args.retry_failed))
    date = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M:%S %Z")
    load0 = _loadavg()
    t0 = time.perf_counter()
    rows = study.run_matrix(specs, root, workers=args.workers, threads=args.threads, retry_failed=args.retry_failed,
                            dask=args.dask, timeout=args.timeout)
    study_seconds = time.perf_counter() - t0
    load1 = _loadavg()
    workers = (f"Dask scheduler {args.dask}" if args.dask else
               f"{args.workers or study.default_workers(args.threads)} local worker(s)") + f" × {args.threads} thread(s)"
    meta = {"mode": args.mode, "date": date, "study_seconds": study_seconds, "already_done": already,
            "command": shlex.join([sys.executable] + sys.argv) + f"  (in {os.getcwd()})",
            "workers_text": workers, "machine": machine_info(), "taichi_version": taichi_version(root),
            "load_text": f"{load0} before the study, {load1} after" if load0 and load1 else None}
    path, checks = write_report(rows, root, args.out, meta)
    n_failed = sum(1 for r in rows if (r.get("status") or "failed") == "failed")
    n_unstable = sum(1 for r in rows if r.get("status") == "unstable")
    print(f"report: {path} ({len(rows)} runs: {n_unstable} unstable, {n_failed} failed; study {study_seconds:.1f} s)")
    for c in checks:
        print(f"  {c['verdict']:<17} {c['claim']} — {c['numbers']}")
    for r in rows:
        if (r.get("status") or "failed") == "failed":
            print(f"  failed run: {r.get('id')}: {r.get('reason')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
