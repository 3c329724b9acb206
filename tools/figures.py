#!/usr/bin/env python3
"""Figures of the study report (tools/report.py), from the rows of tools/study.py's run_matrix
and the CSV files of the run folders.

Every figure function writes ``out_dir/<name>.png`` (matplotlib, Agg) and ``out_dir/<name>.csv``
holding exactly the data plotted, and returns the PNG's path, or None when it has no data.
The pure helpers (convergence_order, convergence_orders, muscl_cost_ratios, pareto_front) hold the
numbers the report's tables and checks are built from.
"""
import csv
import glob
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

DPI = 120
BETAS = ("c0", "zhang", "new")
BETA_COLORS = {"c0": "tab:red", "zhang": "tab:blue", "new": "tab:green"}
BETA_MARKERS = {"c0": "s", "zhang": "o", "new": "^"}
ETA_COLORS = {0.1: "tab:purple", 0.3: "tab:pink", 1.0: "tab:cyan", 3.0: "tab:blue", 10.0: "tab:olive"}
ETA_MARKERS = {0.1: "v", 0.3: "<", 1.0: "D", 3.0: "o", 10.0: "P"}
STATUS_COLORS = {"completed": "tab:green", "unstable": "tab:red", "failed": "0.6"}
FINISHED = ("completed", "unstable")


# ------------------------------------------------------------------ row helpers
def groups(r):
    g = r.get("groups") or ()
    return set(g.split()) if isinstance(g, str) else set(g)


def tagged(rows, *tags):
    return [r for r in rows if groups(r) & set(tags)]


def num(x):
    """A float, or None for missing / non-numeric / non-finite values (rows may come from CSV)."""
    if x is None or x == "":
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def flag(x):
    if isinstance(x, str):
        return x.strip().lower() in ("true", "1", "yes")
    return bool(x)


def eta_of(r):
    return num(r.get("eta")) if r.get("beta") == "zhang" else None


def beta_label(beta, eta=None):
    return f"zhang η={eta:g}" if beta == "zhang" and eta is not None else beta


def config_label(r, muscl=True, dp=False):
    """'zhang η=3 MUSCL', 'new FO', optionally with the resolution."""
    s = beta_label(r.get("beta"), eta_of(r))
    if muscl:
        s += " MUSCL" if flag(r.get("muscl")) else " FO"
    if dp and num(r.get("dp")) is not None:
        s += f" dp={num(r['dp']):g}"
    return s


def beta_key(beta):
    return BETAS.index(beta) if beta in BETAS else len(BETAS)


def sort_key(r):
    return (r.get("scene") or "", -(num(r.get("dp")) or 0), beta_key(r.get("beta")), eta_of(r) or 0,
            flag(r.get("muscl")))


def color_of(beta, eta=None):
    if beta == "zhang" and eta is not None and abs(eta - 3.0) > 1e-12:
        return ETA_COLORS.get(eta, "tab:gray")
    return BETA_COLORS.get(beta, "black")


def marker_of(beta, eta=None):
    if beta == "zhang" and eta is not None and abs(eta - 3.0) > 1e-12:
        return ETA_MARKERS.get(eta, "x")
    return BETA_MARKERS.get(beta, "x")


def status_text(r):
    """'completed', 'UNSTABLE at t=0.12 s', 'FAILED'."""
    st = r.get("status") or "failed"
    if st == "unstable":
        t = num(r.get("time_reached"))
        return "UNSTABLE" + (f" at t={t:.4g} s" if t is not None else "")
    return "FAILED" if st == "failed" else st


def run_dir(root, r):
    return os.path.join(root, r.get("folder") or r.get("id") or "")


def read_csv(path):
    """Columns of a numeric CSV as float arrays, or None if missing, unreadable or empty."""
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader)
            data = [[float(v) for v in line] for line in reader if line]
    except (OSError, StopIteration, ValueError):
        return None
    if not data:
        return None
    arr = np.array(data, dtype=float)
    return {name.strip(): arr[:, i] for i, name in enumerate(header)}


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in rows:
            w.writerow([_cell(v) for v in row])


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, (float, np.floating)):
        return "" if not math.isfinite(v) else f"{float(v):.10g}"
    return v


def _save(fig, out_dir, name, header, data):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, name + ".png")
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    write_csv(os.path.join(out_dir, name + ".csv"), header, data)
    return path


def _missing_handle(label):
    return Line2D([], [], linestyle="none", marker="x", ms=3, color="0.5", label=label)


def _poiseuille(rows):
    return [r for r in rows if r.get("scene") == "poiseuille"]


def _jets(rows):
    return [r for r in rows if r.get("scene") == "jet_impact"]


# ------------------------------------------------------------------ Figs 1 and 3: error profiles
def error_profiles(rows, root, out_dir, log=True):
    """Relative horizontal-velocity error (u - u_exact)/U_max of every fluid particle against y,
    three beta, without (paper Fig 1) and with MUSCL (Fig 3). log: |error| on a log axis."""
    runs = sorted(_poiseuille(tagged(rows, "profiles")), key=sort_key)
    if not runs:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), sharey=True)
    data, plotted = [], 0
    for ax, muscl in zip(axes, (False, True)):
        handles = []
        for r in (r for r in runs if flag(r.get("muscl")) == muscl):
            prof = read_csv(os.path.join(run_dir(root, r), "error_profile.csv"))
            label = beta_label(r["beta"], eta_of(r))
            if r.get("status") not in FINISHED or not prof or "rel_error" not in prof:
                handles.append(_missing_handle(f"{label}: {status_text(r)}, no profile"))
                continue
            y, e = prof["y"], prof["rel_error"]
            shown = np.abs(e) if log else e
            h = ax.scatter(y, shown, s=6, alpha=0.6, color=color_of(r["beta"], eta_of(r)),
                           label=f"{label} (L2={num(r.get('l2_error')) or float('nan'):.2e})"
                           + ("" if r.get("status") == "completed" else f" {status_text(r)}"))
            handles.append(h)
            plotted += 1
            panel = "MUSCL" if muscl else "first order"
            data += [(panel, r["beta"], eta_of(r), r.get("dp"), yy, ee, ss) for yy, ee, ss in zip(y, e, shown)]
        ax.set_title(("with MUSCL (paper Fig 3)" if muscl else "without MUSCL (paper Fig 1)")
                     + (f", dp = {num(runs[0]['dp']):g} m" if runs else ""))
        ax.set_xlabel("y [m]")
        if log:
            ax.set_yscale("log")
        else:
            ax.axhline(0, color="0.5", lw=0.8)
        ax.grid(True, which="both", alpha=0.3)
        if handles:
            ax.legend(handles=handles, fontsize=8, markerscale=3, loc="best")
    axes[0].set_ylabel("|u − u_exact| / U_max" if log else "(u − u_exact) / U_max")
    fig.suptitle("Poiseuille Re = 1000, relative horizontal-velocity error of every fluid particle at t_end")
    if not plotted:
        plt.close(fig)
        return None
    return _save(fig, out_dir, "error_profiles", ["panel", "beta", "eta", "dp", "y", "rel_error", "plotted_value"],
                 data)


# ------------------------------------------------------------------ Fig 2: beta statistics
def bin_beta_profile(prof, dp):
    """Per particle row (y binned by dp): y centre, min of beta_min, max of beta_max, and the mean
    of beta_mean weighted by each particle's pair count (the mean over all interactions)."""
    y = prof["y"]
    idx = np.floor(y / dp).astype(int)
    out = []
    pairs = prof.get("pairs")
    for k in np.unique(idx):
        m = idx == k
        w = pairs[m] if pairs is not None and pairs[m].sum() > 0 else np.ones(m.sum())
        out.append(((k + 0.5) * dp, float(prof["beta_min"][m].min()), float(prof["beta_max"][m].max()),
                    float(np.average(prof["beta_mean"][m], weights=w)), int(m.sum())))
    return out


def beta_statistics(rows, root, out_dir):
    """min / max / mean beta over all interactions across the channel, zhang and new (paper Fig 2),
    without and with MUSCL, at the profiles' dp."""
    runs = sorted([r for r in _poiseuille(tagged(rows, "profiles")) if r.get("beta") in ("zhang", "new")
                   and flag(r.get("beta_stats"))], key=sort_key)
    if not runs:
        return None
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True)
    data, plotted = [], 0
    for col, muscl in enumerate((False, True)):
        for row_i, beta in enumerate(("zhang", "new")):
            ax = axes[row_i, col]
            sel = [r for r in runs if r["beta"] == beta and flag(r.get("muscl")) == muscl]
            handles = []
            for r in sel:
                prof = read_csv(os.path.join(run_dir(root, r), "beta_profile.csv"))
                if r.get("status") not in FINISHED or not prof or "beta_min" not in prof:
                    handles.append(_missing_handle(f"{config_label(r)}: {status_text(r)}, no β data"))
                    continue
                b = bin_beta_profile(prof, num(r["dp"]))
                yc, bmin, bmax, bmean = (np.array([t[i] for t in b]) for i in range(4))
                c = color_of(beta)
                ax.fill_between(yc, bmin, bmax, color=c, alpha=0.15)
                handles += ax.plot(yc, bmax, "--", color=c, lw=1.2, label="max")
                handles += ax.plot(yc, bmean, "-", color=c, lw=2.0, label="mean (pair-weighted)")
                handles += ax.plot(yc, bmin, ":", color=c, lw=1.2, label="min")
                plotted += 1
                data += [("MUSCL" if muscl else "first order", beta, eta_of(r), r["dp"], *t) for t in b]
            ax.set_title(f"β {beta_label(beta, eta_of(sel[0]) if sel else None)}, "
                         + ("with MUSCL" if muscl else "without MUSCL"))
            ax.set_ylabel("β [m/s]")
            ax.grid(True, alpha=0.3)
            if handles:
                ax.legend(handles=handles, fontsize=8, loc="best")
    for ax in axes[1]:
        ax.set_xlabel("y [m] (per particle row)")
    fig.suptitle(f"β over all interactions across the channel (paper Fig 2), dp = {num(runs[0]['dp']):g} m")
    if not plotted:
        plt.close(fig)
        return None
    return _save(fig, out_dir, "beta_statistics",
                 ["panel", "beta", "eta", "dp", "y", "beta_min", "beta_max", "beta_mean", "particles"], data)


# ------------------------------------------------------------------ Figs 4 and 5: convergence
def convergence_order(dps, errors):
    """Observed order: least-squares slope of log(error) against log(dp); nan with < 2 usable points
    (positive, finite, at least two distinct dp)."""
    pts = [(float(d), float(e)) for d, e in zip(dps, errors)
           if num(d) is not None and num(e) is not None and float(d) > 0 and float(e) > 0]
    if len({d for d, _ in pts}) < 2:
        return float("nan")
    x = np.log([d for d, _ in pts])
    y = np.log([e for _, e in pts])
    return float(np.polyfit(x, y, 1)[0])


def convergence_series(rows):
    """{(muscl, beta, eta): [rows sorted by dp]} of the Poiseuille convergence and eta rows."""
    series = {}
    for r in _poiseuille(tagged(rows, "convergence", "eta")):
        key = (flag(r.get("muscl")), r.get("beta"), eta_of(r))
        series.setdefault(key, []).append(r)
    for key in series:
        series[key].sort(key=lambda r: num(r.get("dp")) or 0)
    return dict(sorted(series.items(), key=lambda kv: (kv[0][0], beta_key(kv[0][1]), kv[0][2] or 0)))


def convergence_orders(rows):
    """Table of observed convergence orders, one entry per configuration (muscl, beta, eta)."""
    table = []
    for (muscl, beta, eta), rs in convergence_series(rows).items():
        ok = [r for r in rs if r.get("status") == "completed" and num(r.get("l2_error"))]
        dps = [num(r["dp"]) for r in ok]
        errs = [num(r["l2_error"]) for r in ok]
        table.append({"muscl": muscl, "beta": beta, "eta": eta, "label": config_label(rs[0]),
                      "order": convergence_order(dps, errs), "dps": dps, "l2": errs,
                      "points": len(ok), "runs": len(rs),
                      "missing": [f"dp={num(r['dp']):g} {status_text(r)}" for r in rs if r not in ok]})
    return table


def convergence(rows, out_dir):
    """L2 against dp, log-log: three beta without / with MUSCL (paper Figs 4, 5) and zhang with
    eta = 0.1, 1, 3, 10 without / with MUSCL. Returns (png path or None, convergence_orders table)."""
    series = convergence_series(rows)
    orders = {(o["muscl"], o["beta"], o["eta"]): o for o in convergence_orders(rows)}
    if not series:
        return None, []
    fig, axes = plt.subplots(2, 2, figsize=(12, 9.5))
    panels = [(axes[0, 0], False, "beta", "three β, without MUSCL (paper Fig 4)"),
              (axes[0, 1], True, "beta", "three β, with MUSCL (paper Fig 5)"),
              (axes[1, 0], False, "eta", "zhang η study, without MUSCL"),
              (axes[1, 1], True, "eta", "zhang η study, with MUSCL")]
    data, plotted = [], 0
    all_dps = sorted({num(r["dp"]) for rs in series.values() for r in rs if num(r.get("dp"))})
    for ax, muscl, kind, title in panels:
        handles = []
        for (m, beta, eta), rs in series.items():
            if m != muscl:
                continue
            is_main = any("convergence" in groups(r) for r in rs)
            if kind == "beta" and not is_main:
                continue
            if kind == "eta" and beta != "zhang":
                continue
            o = orders[(m, beta, eta)]
            label = beta_label(beta, eta)
            if o["points"]:
                c, mk = color_of(beta, eta), marker_of(beta, eta)
                if kind == "eta":
                    c, mk = ETA_COLORS.get(eta, "tab:gray"), ETA_MARKERS.get(eta, "x")
                order = o["order"]
                lbl = f"{label}" + (f" (order {order:.2f})" if math.isfinite(order) else "")
                if o["missing"]:
                    lbl += f"; missing: {', '.join(o['missing'])}"
                handles += ax.loglog(o["dps"], o["l2"], marker=mk, color=c, lw=1.5, ms=7, label=lbl)
                plotted += 1
                data += [(kind, "MUSCL" if muscl else "first order", beta, eta, d, e) for d, e in
                         zip(o["dps"], o["l2"])]
            else:
                handles.append(_missing_handle(f"{label}: no completed run ({', '.join(o['missing'])})"))
        ys = [e for (m, beta, eta), o in orders.items() if m == muscl for e in o["l2"]
              if (kind == "eta" and beta == "zhang") or (kind == "beta" and
                                                         any("convergence" in groups(r) for r in series[(m, beta, eta)]))]
        if len(all_dps) >= 2 and ys:  # reference slopes from the panel's lowest error at the smallest dp
            d0, d1 = min(all_dps), max(all_dps)
            y0 = min(ys)
            for p, ls in ((1, ":"), (2, "-.")):
                handles += ax.loglog([d0, d1], [y0, y0 * (d1 / d0) ** p], ls, color="0.4", lw=1, label=f"slope {p}")
        ax.set_title(title)
        ax.set_xlabel("dp [m]")
        ax.set_ylabel("L2 of (u − u_exact)/U_max")
        ax.grid(True, which="both", alpha=0.3)
        if handles:
            ax.legend(handles=handles, fontsize=8, loc="best")
    fig.suptitle("Poiseuille Re = 1000, L2 velocity error at t_end against resolution")
    fig.tight_layout()
    if not plotted:
        plt.close(fig)
        return None, list(orders.values())
    path = _save(fig, out_dir, "convergence", ["panel", "muscl", "beta", "eta", "dp", "l2_error"], data)
    write_csv(os.path.join(out_dir, "convergence_orders.csv"),
              ["muscl", "beta", "eta", "order", "points", "runs", "dps", "l2"],
              [(o["muscl"], o["beta"], o["eta"], o["order"], o["points"], o["runs"],
                " ".join(f"{d:g}" for d in o["dps"]), " ".join(f"{e:.6g}" for e in o["l2"]))
               for o in orders.values()])
    return path, list(orders.values())


# ------------------------------------------------------------------ Figs 6 and 7: jets
def last_picture(folder):
    pics = sorted(glob.glob(os.path.join(folder, "pressure_[0-9]*.png")))
    return pics[-1] if pics else None


def final_axis_profile(folder):
    """(time, x, p_nondim) of the last snapshot in axis_pressure.csv, or None."""
    prof = read_csv(os.path.join(folder, "axis_pressure.csv"))
    if not prof or "time" not in prof:
        return None
    t = prof["time"].max()
    m = np.isclose(prof["time"], t, rtol=0, atol=1e-12)
    order = np.argsort(prof["x"][m], kind="stable")
    return float(t), prof["x"][m][order], prof["p_nondim"][m][order]


def _jet_runs(rows):
    return sorted(_jets(tagged(rows, "jets")), key=sort_key)


def jet_pressure(rows, root, out_dir):
    """Montage of the last pressure picture of the six jet runs (paper Figs 6, 7: rows beta, columns
    MUSCL off / on), saved as jet_pressure.png; and the axis pressure p/(rho0 c0 U) against x at
    the last snapshot of all six runs, jet_axis_pressure.png. Returns the montage's path (or the
    axis plot's if no picture exists)."""
    montage = jet_montage(rows, root, out_dir)
    axis = jet_axis_pressure(rows, root, out_dir)
    return montage or axis


def jet_montage(rows, root, out_dir):
    """The last pressure picture of each jet run in a grid: rows beta, columns MUSCL off / on."""
    runs = _jet_runs(rows)
    if not runs:
        return None
    betas = [b for b in BETAS if any(r["beta"] == b for r in runs)] + \
        sorted({r["beta"] for r in runs if r["beta"] not in BETAS})
    cells, aspect = {}, 0.5
    for r in runs:
        # a failed run's folder may hold pictures of an earlier or partial attempt: not shown
        pic = last_picture(run_dir(root, r)) if r.get("status") in FINISHED else None
        cells.setdefault((r["beta"], flag(r.get("muscl"))), []).append((r, pic))
        if pic:
            img = mpimg.imread(pic)
            aspect = img.shape[0] / img.shape[1]
    if not any(p for v in cells.values() for _, p in v):
        return None
    fig, axes = plt.subplots(len(betas), 2, figsize=(13, len(betas) * 6.3 * aspect + 0.8), squeeze=False)
    data = []
    for i, beta in enumerate(betas):
        for j, muscl in enumerate((False, True)):
            ax = axes[i, j]
            ax.axis("off")
            entries = cells.get((beta, muscl))
            if not entries:
                ax.text(0.5, 0.5, "no run", ha="center", va="center", transform=ax.transAxes)
                continue
            r, pic = entries[0]
            t = num(r.get("time_reached"))
            title = (f"β = {beta_label(beta, eta_of(r))}, {'MUSCL' if muscl else 'first order'}, "
                     f"dp = {num(r.get('dp')) or 0:g} m" + (f", t = {t:.3g} s" if t is not None else ""))
            if r.get("status") != "completed":
                title += f" [{status_text(r)}]"
            ax.set_title(title, fontsize=10, color="black" if r.get("status") == "completed" else "tab:red")
            if pic:
                ax.imshow(mpimg.imread(pic))
            else:
                ax.text(0.5, 0.5, f"no picture ({status_text(r)})\n{(r.get('reason') or '')[:90]}", ha="center",
                        va="center", transform=ax.transAxes, fontsize=9, wrap=True)
            data.append((beta, eta_of(r), muscl, r.get("dp"), r.get("status"), t, r.get("max_pressure_nondim"),
                         os.path.relpath(pic, out_dir) if pic else ""))
    fig.suptitle("Jet impact, p/(ρ0 c0 U) at the last snapshot (paper Figs 6 and 7)", y=1.0)
    fig.tight_layout()
    return _save(fig, out_dir, "jet_pressure",
                 ["beta", "eta", "muscl", "dp", "status", "time", "max_pressure_nondim", "picture"], data)


def jet_axis_pressure(rows, root, out_dir):
    """p/(rho0 c0 U) against x along the jets' axis (|y| < dp) at the last snapshot, six runs."""
    runs = _jet_runs(rows)
    if not runs:
        return None
    fig, ax = plt.subplots(figsize=(10, 5))
    data, handles = [], []
    for r in runs:
        prof = final_axis_profile(run_dir(root, r)) if r.get("status") in FINISHED else None
        muscl = flag(r.get("muscl"))
        label = config_label(r)
        if not prof:
            handles.append(_missing_handle(f"{label}: {status_text(r)}, no axis data"))
            continue
        t, x, p = prof
        extra = "" if r.get("status") == "completed" else f" [{status_text(r)}]"
        lw = {"c0": 2.8, "zhang": 2.0, "new": 1.2}.get(r["beta"], 1.5)  # overlapping curves stay visible
        handles += ax.plot(x, p, "-" if muscl else "--", color=color_of(r["beta"], eta_of(r)),
                           lw=lw, alpha=0.9, label=f"{label}, t = {t:.3g} s{extra}")
        data += [(r["beta"], eta_of(r), muscl, r.get("dp"), t, xx, pp) for xx, pp in zip(x, p)]
    if not data:
        plt.close(fig)
        return None
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("x [m] (particles with |y| < dp)")
    ax.set_ylabel("p / (ρ0 c0 U)")
    ax.set_title("Jet impact, pressure along the axis at the last snapshot (t_end)")
    ax.grid(True, alpha=0.3)
    ax.legend(handles=handles, fontsize=8, loc="best")
    return _save(fig, out_dir, "jet_axis_pressure", ["beta", "eta", "muscl", "dp", "time", "x", "p_nondim"],
                 data)


# ------------------------------------------------------------------ stability
def case_of(r):
    g = groups(r)
    return "stability_hard" if "stability_hard" in g else "stability" if "stability" in g else \
        "jets" if "jets" in g else ""


def case_label(case, rs):
    if not rs:
        return case
    r = rs[0]
    speed = num(r.get("speed")) or 1.0
    c0 = num(r.get("c0"))
    return f"{case}: U = {speed:g} m/s" + (f", c0 = {c0:g} m/s" if c0 else "") + \
        f", dp = {num(r.get('dp')) or 0:g} m, t_end = {num(r.get('t_end')) or 0:g} s"


def stability(rows, out_dir):
    """Time reached by every configuration of the stability studies (stability, stability_hard):
    horizontal bars coloured by status, an X at the failure time, t_end dashed."""
    cases = [(c, sorted([r for r in _jets(rows) if case_of(r) == c], key=sort_key))
             for c in ("stability", "stability_hard")]
    cases = [(c, rs) for c, rs in cases if rs]
    if not cases:
        return None
    n = max(len(rs) for _, rs in cases)
    fig, axes = plt.subplots(1, len(cases), figsize=(6.5 * len(cases), 1.2 + 0.38 * n), squeeze=False)
    data = []
    for ax, (case, rs) in zip(axes[0], cases):
        labels = [config_label(r) for r in rs]
        ypos = np.arange(len(rs))[::-1]
        t_end = max(num(r.get("t_end")) or 0 for r in rs)
        for y, r in zip(ypos, rs):
            st = r.get("status") or "failed"
            t = num(r.get("time_reached"))
            width = t if t is not None else 0.0
            ax.barh(y, width, color=STATUS_COLORS.get(st, "0.6"), height=0.6,
                    hatch="//" if st == "failed" else None)
            if st == "unstable" and t is not None:
                ax.plot([t], [y], "X", color="black", ms=9)
            if st != "completed":
                ax.text(width + 0.01 * t_end, y, status_text(r), va="center", fontsize=7)
            data.append((case, config_label(r), r.get("beta"), eta_of(r), flag(r.get("muscl")), r.get("speed"),
                         r.get("c0"), r.get("dp"), st, r.get("stable"), t, r.get("t_end"), r.get("reason") or ""))
        ax.axvline(t_end, color="0.3", ls="--", lw=1)
        ax.set_yticks(ypos)
        ax.set_yticklabels(labels, fontsize=9)
        ax.set_xlim(0, t_end * 1.45)
        ax.set_xlabel("physical time reached [s]")
        ax.set_title(case_label(case, rs), fontsize=10)
        ax.grid(True, axis="x", alpha=0.3)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, label=s) for s, c in STATUS_COLORS.items()]
    handles.append(Line2D([], [], marker="X", color="black", ls="none", label="failure time"))
    handles.append(Line2D([], [], color="0.3", ls="--", label="t_end"))
    axes[0, -1].legend(handles=handles, fontsize=8, loc="lower right")
    fig.suptitle("Jet impact stability (zhang over η, and new)")
    fig.tight_layout()
    return _save(fig, out_dir, "stability", ["case", "configuration", "beta", "eta", "muscl", "speed", "c0", "dp",
                                             "status", "stable", "time_reached", "t_end", "reason"], data)


# ------------------------------------------------------------------ cost
def cost_per_particle_step(r):
    """compute seconds per particle-step, or None."""
    cs, n, steps = num(r.get("compute_seconds")), num(r.get("particles")), num(r.get("steps"))
    if cs and n and steps:
        return cs / (n * steps)
    pss = num(r.get("particle_steps_per_second"))
    return 1.0 / pss if pss else None


def muscl_cost_ratios(rows):
    """MUSCL / first-order cost of each (scene, dp, beta, eta, c0, speed) present both ways:
    ratio of compute seconds per particle-step (per_step) and of total compute seconds (total).
    Runs that failed have no cost and give no ratio; unstable runs (stopped early) still do."""
    pairs = {}
    for r in rows:
        if r.get("status") not in FINISHED or cost_per_particle_step(r) is None:
            continue
        key = (r.get("scene"), num(r.get("dp")), r.get("beta"), eta_of(r), num(r.get("c0")), num(r.get("speed")),
               num(r.get("t_end")))
        pairs.setdefault(key, {})[flag(r.get("muscl"))] = r
    out = []
    for key, d in pairs.items():
        if True not in d or False not in d:
            continue
        fo, mu = d[False], d[True]
        tot_fo, tot_mu = num(fo.get("compute_seconds")), num(mu.get("compute_seconds"))
        out.append({"scene": key[0], "dp": key[1], "beta": key[2], "eta": key[3],
                    "per_step": cost_per_particle_step(mu) / cost_per_particle_step(fo),
                    "total": tot_mu / tot_fo if tot_mu and tot_fo else None,
                    "steps_fo": num(fo.get("steps")), "steps_muscl": num(mu.get("steps")),
                    "statuses": (fo.get("status"), mu.get("status"))})
    out.sort(key=lambda o: (o["scene"] or "", -(o["dp"] or 0), beta_key(o["beta"]), o["eta"] or 0))
    return out


def cost(rows, out_dir):
    """Wall time and particle-steps/s of every 'cost' configuration, and the MUSCL / first-order
    cost ratio per particle-step."""
    runs = sorted(tagged(rows, "cost"), key=sort_key)
    if not runs:
        return None
    ratios = muscl_cost_ratios(runs)
    n = len(runs)
    fig, axes = plt.subplots(1, 3, figsize=(17, 1.5 + 0.3 * n),
                             gridspec_kw={"width_ratios": [1.2, 1.2, 1]})
    labels = [f"{'P' if r.get('scene') == 'poiseuille' else 'J'} dp={num(r.get('dp')) or 0:g} {config_label(r)}"
              for r in runs]
    ypos = np.arange(n)[::-1]
    data = []
    for ax, key, title in ((axes[0], "wall_seconds", "wall time [s] (incl. compile)"),
                           (axes[1], "particle_steps_per_second", "particle-steps / s (compute)")):
        vals = [num(r.get(key)) for r in runs]
        good = [v for v in vals if v]
        logx = bool(good) and max(good) / min(good) > 20  # log only when the values span > 20x
        lo = (min(good) / 3 if good else 0.1) if logx else 0.0
        for y, r, lab, v in zip(ypos, runs, labels, vals):
            st = r.get("status") or "failed"
            color = color_of(r.get("beta"), eta_of(r))
            muscl = flag(r.get("muscl"))
            if v:
                ax.hlines(y, lo, v, color=color, lw=1, alpha=0.5)
                ax.scatter([v], [y], marker=marker_of(r.get("beta"), eta_of(r)), s=50, color=color if muscl else "white",
                           edgecolors=color, linewidths=1.5, zorder=3)
            text = f" {v:.3g}" if v else ""
            if st != "completed" or not v:
                text += " " + status_text(r)
            ax.annotate(text, (v or lo, y), textcoords="offset points", xytext=(6, 0), va="center", fontsize=7)
            data.append((key, lab, r.get("scene"), r.get("dp"), r.get("beta"), eta_of(r), muscl, st, v))
        ax.set_yticks(ypos)
        ax.set_yticklabels(labels if ax is axes[0] else [], fontsize=8)
        ax.set_ylim(-0.7, n - 0.3)
        ax.set_title(title + (", log scale" if logx else ""), fontsize=10)
        if logx:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())
        else:
            ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))
        if good:
            ax.set_xlim(lo, max(good) * (4 if logx else 1.3))
        ax.grid(True, axis="x", which="both", alpha=0.3)
    ax = axes[2]
    if ratios:
        rl = [f"{'P' if o['scene'] == 'poiseuille' else 'J'} dp={o['dp']:g} {beta_label(o['beta'], o['eta'])}"
              for o in ratios]
        yr = np.arange(len(ratios))[::-1]
        ax.barh(yr, [o["per_step"] for o in ratios], height=0.7,
                color=[color_of(o["beta"], o["eta"]) for o in ratios])
        for y, o in zip(yr, ratios):
            ax.text(o["per_step"], y, f" {o['per_step']:.2f}", va="center", fontsize=8)
            data.append(("muscl_ratio_per_step", rl[len(ratios) - 1 - y], o["scene"], o["dp"], o["beta"], o["eta"],
                         None, "/".join(o["statuses"]), o["per_step"]))
        ax.axvline(3.0, color="0.3", ls="--", lw=1, label="paper: ≈ 3×")
        ax.axvline(1.0, color="0.6", ls=":", lw=1)
        ax.set_yticks(yr)
        ax.set_yticklabels(rl, fontsize=8)
        ax.set_xlim(0, max(3.5, max(o["per_step"] for o in ratios) * 1.2))
        ax.legend(fontsize=8, loc="lower right")
    else:
        ax.text(0.5, 0.5, "no first-order / MUSCL pair", ha="center", va="center", transform=ax.transAxes)
    ax.set_title("MUSCL / first-order cost per particle-step", fontsize=10)
    ax.grid(True, axis="x", alpha=0.3)
    handles = [Line2D([], [], marker="o", ls="none", color="0.3", label="MUSCL (filled)"),
               Line2D([], [], marker="o", ls="none", color="0.3", markerfacecolor="white", label="first order (hollow)")]
    axes[1].legend(handles=handles, fontsize=8, loc="lower right")
    fig.suptitle("Cost of every configuration (P = Poiseuille, J = jets)")
    fig.tight_layout()
    return _save(fig, out_dir, "cost", ["panel", "configuration", "scene", "dp", "beta", "eta", "muscl", "status",
                                        "value"], data)


# ------------------------------------------------------------------ speed against error
def pareto_front(points):
    """Indices of the non-dominated points of [(time, error), ...], lower is better in both, in
    increasing time. A point is dominated when another is no worse in both and better in one;
    points with a missing or non-finite coordinate are left out."""
    pts = [(i, float(t), float(e)) for i, (t, e) in enumerate(points) if num(t) is not None and num(e) is not None]
    front = []
    for i, t, e in pts:
        dominated = any(t2 <= t and e2 <= e and (t2 < t or e2 < e) for j, t2, e2 in pts if j != i)
        if not dominated:
            front.append((t, e, i))
    return [i for _, _, i in sorted(front)]


def speed_error_points(rows):
    """[(row, seconds of compute per 1 s of physical time, L2)] of the completed speed_error runs."""
    pts = []
    for r in _poiseuille(tagged(rows, "speed_error")):
        cs, t_end, l2 = num(r.get("compute_seconds")), num(r.get("t_end")), num(r.get("l2_error"))
        if r.get("status") == "completed" and cs and t_end and l2:
            pts.append((r, cs / t_end * 1.0, l2))
    return pts


def speed_vs_error(rows, out_dir):
    """L2 against the compute time to simulate 1 s of physical time, log-log, every configuration;
    the Pareto front marked."""
    runs = _poiseuille(tagged(rows, "speed_error"))
    pts = speed_error_points(rows)
    if not pts:
        return None
    front = set(pareto_front([(t, e) for _, t, e in pts]))
    fig, ax = plt.subplots(figsize=(11, 6.5))
    configs = {}
    for i, (r, t, e) in enumerate(pts):
        configs.setdefault((beta_key(r["beta"]), eta_of(r) or 0, flag(r.get("muscl")), r["beta"]), []).append((r, t, e, i))
    data = []
    for (_, eta, muscl, beta), items in sorted(configs.items()):
        items.sort(key=lambda it: num(it[0]["dp"]))
        eta = eta if beta == "zhang" else None
        c, mk = color_of(beta, eta), marker_of(beta, eta)
        ax.plot([it[1] for it in items], [it[2] for it in items], "-" if muscl else "--", color=c, lw=0.8, alpha=0.6)
        ax.scatter([it[1] for it in items], [it[2] for it in items], marker=mk, s=55, color=c if muscl else "white",
                   edgecolors=c, linewidths=1.5, label=f"{beta_label(beta, eta)} {'MUSCL' if muscl else 'FO'}",
                   zorder=3)
        for r, t, e, i in items:
            ax.annotate(f"{num(r['dp']):g}", (t, e), textcoords="offset points", xytext=(5, 3), fontsize=7,
                        color="0.25")
            data.append((config_label(r), beta, eta, muscl, r["dp"], t, e, i in front))
    fr = sorted((pts[i][1], pts[i][2]) for i in front)
    ax.step([p[0] for p in fr], [p[1] for p in fr], where="post", color="black", lw=1.2, zorder=2)
    ax.scatter([p[0] for p in fr], [p[1] for p in fr], s=180, facecolors="none", edgecolors="black", lw=1.2,
               zorder=4, label="Pareto front")
    missing = [r for r in runs if r.get("status") != "completed"]
    if missing:
        ax.plot([], [], "x", color="0.5", label=f"{len(missing)} run(s) not completed, not shown")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("compute time to simulate 1 s of physical time [s]")
    ax.set_ylabel("L2 of (u − u_exact)/U_max")
    ax.set_title("Poiseuille: speed against error (labels: dp [m]; filled = MUSCL, hollow = first order)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return _save(fig, out_dir, "speed_vs_error", ["configuration", "beta", "eta", "muscl", "dp",
                                                  "seconds_per_physical_second", "l2_error", "pareto"], data)
