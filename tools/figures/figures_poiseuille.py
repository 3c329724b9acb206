#!/usr/bin/env python3
"""Figures of the Poiseuille studies (tools/figures/figures.py): velocity-error profiles (paper Figs 1, 3),
β statistics across the channel (Fig 2), convergence and observed orders (Figs 4, 5), and speed
against error with its Pareto front.

convergence_order, convergence_orders, pareto_front and speed_error_points hold the numbers the
report's tables and checks are built from.
"""
import math
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from figures_common import (ETA_COLORS, ETA_MARKERS, FINISHED, beta_key, beta_label, color_of,  # noqa: E402
                            config_label, eta_of, flag, groups, marker_of, missing_handle, num, poiseuille_runs,
                            read_csv, run_dir, save_figure, sort_key, status_text, tagged, write_csv)


# ------------------------------------------------------------------ Figs 1 and 3: error profiles
def error_profiles(rows, root, out_dir, log=True):
    """Horizontal-velocity error over U_max, (u - u_exact)/U_max, of every fluid particle against y,
    every beta, without (paper Fig 1) and with MUSCL (Fig 3). log: |error| on a log axis."""
    runs = sorted(poiseuille_runs(tagged(rows, "profiles")), key=sort_key)
    if not runs:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), sharey=True)
    data, plotted = [], 0
    for ax, muscl in zip(axes, (False, True)):
        handles = []
        for r in (r for r in runs if flag(r.get("muscl")) == muscl):
            prof = read_csv(os.path.join(run_dir(root, r), "error_profile.csv"))
            label = beta_label(r["beta"], eta_of(r))
            # u_error_over_umax; runs of older versions called it rel_error
            column = next((c for c in ("u_error_over_umax", "rel_error") if prof and c in prof), None)
            if r.get("status") not in FINISHED or column is None:
                handles.append(missing_handle(f"{label}: {status_text(r)}, no profile"))
                continue
            y, e = prof["y_m"], prof[column]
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
    fig.suptitle("Poiseuille Re = 1000, horizontal-velocity error over U_max, (u − u_exact)/U_max, "
                 "of every fluid particle at t_end")
    if not plotted:
        plt.close(fig)
        return None
    return save_figure(fig, out_dir, "error_profiles", ["panel", "beta", "eta", "dp", "y", "u_error_over_umax", "plotted_value"],
                 data)


# ------------------------------------------------------------------ Fig 2: beta statistics
def bin_beta_profile(prof, dp):
    """Per particle row (y binned by dp): y centre, min of beta_min, max of beta_max, and the mean
    of beta_mean weighted by each particle's pair count (the mean over all interactions)."""
    y = prof["y_m"]
    idx = np.floor(y / dp).astype(int)
    out = []
    pairs = prof.get("pairs")
    for k in np.unique(idx):
        m = idx == k
        w = pairs[m] if pairs is not None and pairs[m].sum() > 0 else np.ones(m.sum())
        out.append(((k + 0.5) * dp, float(prof["beta_min_m_per_s"][m].min()), float(prof["beta_max_m_per_s"][m].max()),
                    float(np.average(prof["beta_mean_m_per_s"][m], weights=w)), int(m.sum())))
    return out


def beta_statistics(rows, root, out_dir):
    """min / max / mean beta over all interactions across the channel, zhang and new (paper Fig 2),
    without and with MUSCL, at the profiles' dp."""
    runs = sorted([r for r in poiseuille_runs(tagged(rows, "profiles")) if r.get("beta") in ("zhang", "new")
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
                if r.get("status") not in FINISHED or not prof or "beta_min_m_per_s" not in prof:
                    handles.append(missing_handle(f"{config_label(r)}: {status_text(r)}, no β data"))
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
    return save_figure(fig, out_dir, "beta_statistics",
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
    for r in poiseuille_runs(tagged(rows, "convergence", "eta")):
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
    """L2 against dp, log-log: every beta without / with MUSCL (paper Figs 4, 5) and zhang with
    eta = 0.1, 1, 3, 10 without / with MUSCL. Returns (png path or None, convergence_orders table)."""
    series = convergence_series(rows)
    orders = {(o["muscl"], o["beta"], o["eta"]): o for o in convergence_orders(rows)}
    if not series:
        return None, []
    fig, axes = plt.subplots(2, 2, figsize=(12, 9.5))
    panels = [(axes[0, 0], False, "beta", "every β, without MUSCL (paper Fig 4)"),
              (axes[0, 1], True, "beta", "every β, with MUSCL (paper Fig 5)"),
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
                handles.append(missing_handle(f"{label}: no completed run ({', '.join(o['missing'])})"))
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
    path = save_figure(fig, out_dir, "convergence", ["panel", "muscl", "beta", "eta", "dp", "l2_error"], data)
    write_csv(os.path.join(out_dir, "convergence_orders.csv"),
              ["muscl", "beta", "eta", "order", "points", "runs", "dps", "l2"],
              [(o["muscl"], o["beta"], o["eta"], o["order"], o["points"], o["runs"],
                " ".join(f"{d:g}" for d in o["dps"]), " ".join(f"{e:.6g}" for e in o["l2"]))
               for o in orders.values()])
    return path, list(orders.values())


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
    for r in poiseuille_runs(tagged(rows, "speed_error")):
        cs, t_end, l2 = num(r.get("compute_seconds")), num(r.get("t_end")), num(r.get("l2_error"))
        if r.get("status") == "completed" and cs and t_end and l2:
            pts.append((r, cs / t_end * 1.0, l2))
    return pts


def speed_vs_error(rows, out_dir):
    """L2 against the compute time to simulate 1 s of physical time, log-log, every configuration;
    the Pareto front marked."""
    runs = poiseuille_runs(tagged(rows, "speed_error"))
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
    return save_figure(fig, out_dir, "speed_vs_error", ["configuration", "beta", "eta", "muscl", "dp",
                                                  "seconds_per_physical_second", "l2_error", "pareto"], data)


if __name__ == "__main__":
    from script_help import module_help
    module_help(__doc__, "tools/figures/figures.py imports it")
