#!/usr/bin/env python3
"""Figures of the jet-impact studies (tools/figures/figures.py): the montage of the last pressure picture
of each jet run and the pressure along the axis (paper Figs 6, 7), and the case (the stability maps are in figures_stability.py).
"""
import glob
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from figures_common import (BETAS, FINISHED, beta_label, color_of, config_label, eta_of, flag,  # noqa: E402
                            groups, jet_impact_runs, missing_handle, num, read_csv, run_dir, save_figure,
                            sort_key, status_text, tagged)


# ------------------------------------------------------------------ Figs 6 and 7: jets
def last_picture(folder):
    pics = sorted(glob.glob(os.path.join(folder, "pressure_[0-9]*.png")))
    return pics[-1] if pics else None


def final_axis_profile(folder):
    """(time [s], x [m], p/(rho0 c0 U)) of the last snapshot in axis_pressure.csv, or None."""
    prof = read_csv(os.path.join(folder, "axis_pressure.csv"))
    if not prof or "time_s" not in prof:
        return None
    t = prof["time_s"].max()
    m = np.isclose(prof["time_s"], t, rtol=0, atol=1e-12)
    order = np.argsort(prof["x_m"][m], kind="stable")
    return float(t), prof["x_m"][m][order], prof["p_over_rho0_c0_U"][m][order]


def _jet_runs(rows):
    return sorted(jet_impact_runs(tagged(rows, "jets")), key=sort_key)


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
    return save_figure(fig, out_dir, "jet_pressure",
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
            handles.append(missing_handle(f"{label}: {status_text(r)}, no axis data"))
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
    return save_figure(fig, out_dir, "jet_axis_pressure", ["beta", "eta", "muscl", "dp", "time", "x", "p_nondim"],
                 data)


# ------------------------------------------------------------------ cases
def case_of(r):
    """The study a jet run belongs to: its hard case (stab_<case>, tools/studies/study.py) or 'jets'."""
    for g in sorted(groups(r)):
        if g.startswith("stab_"):
            return g[len("stab_"):]
    return "jets" if "jets" in groups(r) else ""


if __name__ == "__main__":
    from script_help import module_help
    module_help(__doc__, "tools/figures/figures.py imports it")
