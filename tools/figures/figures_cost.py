#!/usr/bin/env python3
"""The cost figure of both scenes (tools/figures/figures.py): wall time and particle-steps/s of every
'cost' configuration, and the MUSCL / first-order cost ratio per particle-step (muscl_cost_ratios,
which the report's cost table and check use too).
"""
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from figures_common import (FINISHED, beta_key, beta_label, color_of, config_label, eta_of, flag,  # noqa: E402
                            marker_of, num, save_figure, sort_key, status_text, tagged)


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
    return save_figure(fig, out_dir, "cost", ["panel", "configuration", "scene", "dp", "beta", "eta", "muscl", "status",
                                        "value"], data)


if __name__ == "__main__":
    from script_help import module_help
    module_help(__doc__, "tools/figures/figures.py imports it")
