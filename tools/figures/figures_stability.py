#!/usr/bin/env python3
"""Figures of the stability study (tools/figures/figures.py): the stability maps (configuration x hard
case, each cell the verdict, the clumped fraction and E/E0 at the end, the worst pressure noise
and void fraction over the run), the time series of E/E0 and of the clumped fraction for a few
telling runs, the dissipation-disorder plot (energy lost against each disorder figure, one point
a configuration, its Pareto front marked) and the distributions of the disorder figures over the
clean and the hard runs, against the thresholds of the verdict (docs/stability.md).

The runs are the jet runs of the groups stab_<case> (tools/studies/study.py HARD_CASES); their figures
come from the rows (summary.json's "diagnostics") and from each run's diagnostics.csv.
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

from figures_common import (BETAS, beta_label, color_of, eta_of, flag, groups, jet_impact_runs,  # noqa: E402
                            marker_of, num, read_csv, run_dir, save_figure)
from figures_poiseuille import pareto_front  # noqa: E402

CASE_ORDER = ("paper", "mach", "offset", "long", "mach_fine")
VERDICT_COLORS = {"clean": "#7fc97f", "degraded": "#fdc086", "unstable": "#f0027f", "failed": "0.75"}
INTEGRATOR_ORDER = ("midpoint", "midpoint-split", "symplectic")


def hard_case_of(r):
    """'mach' for a run of the group stab_mach, else None."""
    for g in groups(r):
        if g.startswith("stab_"):
            return g[len("stab_"):]
    return None


def stability_runs(rows):
    return [r for r in jet_impact_runs(rows) if hard_case_of(r)]


def shifting_of(r):
    """The run's --shifting ('none' for the paper's scheme, and for rows that predate the flag)."""
    return r.get("shifting") or "none"


def paper_scheme_runs(rows):
    """The stability runs of the paper's scheme: shifting off (what the paper's claims are about)."""
    return [r for r in stability_runs(rows) if shifting_of(r) == "none"]


def integrator_of(r):
    return r.get("integrator") or "midpoint"


def configuration(r):
    """(beta, eta or None, muscl, integrator, shifting): a row of the maps."""
    return (r.get("beta"), eta_of(r), flag(r.get("muscl")), integrator_of(r), shifting_of(r))


def configuration_label(c):
    beta, eta, muscl, integrator, shifting = c
    return f"{beta_label(beta, eta)} {'MUSCL' if muscl else 'FO'} {integrator}" + \
        ("" if shifting == "none" else f" +{shifting}")


def configuration_key(c):
    """Sort key of the maps' rows: a configuration with shifting on right below the same one off."""
    beta, eta, muscl, integrator, shifting = c
    integ = INTEGRATOR_ORDER.index(integrator) if integrator in INTEGRATOR_ORDER else len(INTEGRATOR_ORDER)
    return (integ, muscl, BETAS.index(beta) if beta in BETAS else len(BETAS), eta or 0, shifting != "none", shifting)


def verdict_of(r):
    """The run's verdict; 'failed' for a run that crashed (no diagnostics)."""
    st = r.get("status") or "failed"
    if st == "unstable":
        return "unstable"
    if st != "completed":
        return "failed"
    return r.get("verdict") or "failed"


def case_order(cases):
    return sorted(cases, key=lambda c: (CASE_ORDER.index(c) if c in CASE_ORDER else len(CASE_ORDER), c))


def case_title(case, rs):
    r = rs[0]
    off = num(r.get("offset"))
    return (f"{case}: U={num(r.get('speed')) or 1:g}, c0={num(r.get('c0')) or 0:g}"
            + (f", offset {off:g}" if off else "") + f", t={num(r.get('t_end')) or 0:g} s, dp={num(r.get('dp')) or 0:g}")


def map_cells(rows):
    """{case: {configuration: row}} of the stability runs, and the sorted cases and configurations."""
    cells = {}
    for r in stability_runs(rows):
        cells.setdefault(hard_case_of(r), {})[configuration(r)] = r
    cases = case_order(cells)
    configs = sorted({c for d in cells.values() for c in d}, key=configuration_key)
    return cells, cases, configs


def cell_text(r, sep=" · "):
    """'12.0% · 0.810 · noise 0.021 · void 0.05%' (clumped fraction and E/E0 at the end, the
    largest pressure noise and void fraction over the run), or the status."""
    v = verdict_of(r)
    if v == "failed":
        return "failed"
    cf, er = num(r.get("clumped_fraction")), num(r.get("energy_ratio"))
    text = f"{100 * cf:.1f}% · {er:.3f}" if cf is not None and er is not None else "—"
    noise, void = num(r.get("pressure_noise_max")), num(r.get("void_fraction_max"))
    if noise is not None and void is not None:
        text += f"{sep}noise {noise:.3f} · void {100 * void:.2f}%"
    if v == "unstable":
        t = num(r.get("time_reached"))
        text = "unstable" + (f" t={t:.3g}" if t is not None else "")
    return text


def stability_map(rows, out_dir):
    """Configurations (rows) x hard cases (columns): each cell coloured by the verdict, with the
    clumped fraction and E/E0 at the end."""
    cells, cases, configs = map_cells(rows)
    if not cases:
        return None
    fig, ax = plt.subplots(figsize=(2.3 + 2.4 * len(cases), 0.9 + 0.42 * len(configs)))
    data = []
    for j, case in enumerate(cases):
        for i, c in enumerate(configs):
            r = cells[case].get(c)
            y = len(configs) - 1 - i
            if r is None:
                ax.add_patch(plt.Rectangle((j, y), 1, 1, color="white", ec="0.85"))
                continue
            v = verdict_of(r)
            ax.add_patch(plt.Rectangle((j, y), 1, 1, color=VERDICT_COLORS.get(v, "0.75"), ec="white"))
            ax.text(j + 0.5, y + 0.5, cell_text(r, "\n"), ha="center", va="center", fontsize=6.5)
            data.append((case, configuration_label(c), c[0], c[1], c[2], c[3], c[4], r.get("dp"), r.get("speed"),
                         r.get("c0"), r.get("offset"), r.get("t_end"), r.get("status"), v, r.get("degraded_at"),
                         r.get("clumped_fraction"), r.get("clumped_fraction_max"), r.get("energy_ratio"),
                         r.get("void_fraction_max"), r.get("pressure_noise_max"), r.get("min_neighbour_distance_min"),
                         r.get("time_reached")))
    ax.set_xlim(0, len(cases))
    ax.set_ylim(0, len(configs))
    ax.set_xticks(np.arange(len(cases)) + 0.5)
    ax.set_xticklabels([case_title(c, list(cells[c].values())).replace(": ", ":\n", 1).replace(", t=", "\nt=")
                        for c in cases], fontsize=7)
    ax.xaxis.tick_top()
    ax.set_yticks(np.arange(len(configs)) + 0.5)
    ax.set_yticklabels([configuration_label(c) for c in configs][::-1], fontsize=7)
    ax.tick_params(length=0)
    handles = [plt.Rectangle((0, 0), 1, 1, color=col, label=v) for v, col in VERDICT_COLORS.items()]
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("Stability maps: verdict; clumped fraction · E/E0 at t_end; largest pressure noise · void "
                 "fraction over the run", fontsize=9, pad=42)
    return save_figure(fig, out_dir, "stability_map",
                       ["case", "configuration", "beta", "eta", "muscl", "integrator", "shifting", "dp", "speed", "c0", "offset",
                        "t_end", "status", "verdict", "degraded_at", "clumped_fraction", "clumped_fraction_max",
                        "energy_ratio", "void_fraction_max", "pressure_noise_max", "min_neighbour_distance_min",
                        "time_reached"], data)


def telling_runs(rows, case=None):
    """A few runs that tell the story, of one case (the strongest impact present): midpoint, c0 FO,
    the lowest and highest zhang eta FO, new FO and new MUSCL."""
    cells, cases, _ = map_cells(rows)
    if not cases:
        return None, []
    if case is None:
        case = next((c for c in ("mach", "offset", "paper", "long") if c in cells), cases[0])
    runs = cells.get(case, {})
    etas = sorted({c[1] for c in runs if c[0] == "zhang" and c[3] == "midpoint" and not c[2] and c[4] == "none"})
    want = [("c0", None, False)] + [("zhang", e, False) for e in (etas[:1] + etas[-1:] if etas else [])] + \
        [("new", None, False), ("new", None, True)]
    picked = []
    for beta, eta, muscl in dict.fromkeys(want):
        for shifting in sorted({c[4] for c in runs}, key=lambda v: v != "none"):  # off, then on
            r = runs.get((beta, eta, muscl, "midpoint", shifting))
            if r is not None:
                picked.append(r)
    return case, picked


def stability_series(rows, root, out_dir, thresholds=None):
    """E/E0 and the clumped fraction against time for the telling runs (diagnostics.csv)."""
    case, runs = telling_runs(rows)
    if not runs:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    data = []
    for r in runs:
        d = read_csv(os.path.join(run_dir(root, r), "diagnostics.csv"))
        if not d or "energy_ratio" not in d:
            continue
        c = configuration(r)
        style = dict(color=color_of(c[0], c[1]), ls="-" if c[2] else "--", marker=marker_of(c[0], c[1]), ms=3,
                     mfc="none" if c[4] != "none" else color_of(c[0], c[1]), lw=2.2 if c[4] != "none" else 1.2,
                     label=f"{configuration_label(c)} ({verdict_of(r)})")
        time = d["time_s"] if "time_s" in d else d["time"]  # the header of runs written before units
        axes[0].plot(time, d["energy_ratio"], **style)
        axes[1].plot(time, 100 * d["clumped_fraction"], **style)
        data += [(case, configuration_label(c), t, e, f) for t, e, f in
                 zip(time, d["energy_ratio"], d["clumped_fraction"])]
    if not data:
        plt.close(fig)
        return None
    if thresholds and "clumped_fraction" in thresholds:
        axes[1].axhline(100 * thresholds["clumped_fraction"], color="0.3", ls=":", lw=1, label="degraded above")
    axes[0].set_ylabel("E / E0")
    axes[1].set_ylabel("clumped fraction [%] (nearest neighbour < 0.5 dp)")
    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
    axes[1].legend(fontsize=7)
    fig.suptitle(f"Energy and disorder over time, {case_title(case, runs)}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out_dir, "stability_series", ["case", "configuration", "time", "energy_ratio",
                                                         "clumped_fraction"], data)


# the disorder figures of the dissipation-disorder plot and of the distributions: (row key, axis
# label, scale to the axis' unit); the verdict's thresholds are those of diagnostics.THRESHOLDS
DISORDER_FIGURES = (("clumped_fraction", "clumped fraction at t_end [%]", 100.0),
                    ("pressure_noise_max", "largest pressure noise over the run", 1.0),
                    ("void_fraction_max", "largest void fraction over the run [%]", 100.0))


def dissipation_disorder_points(rows, case, figure="clumped_fraction"):
    """[(row, disorder figure, 1 - E/E0 at t_end)] of the completed runs of a case; the figure is
    a key of DISORDER_FIGURES (default: the clumped fraction at t_end)."""
    cells, _, _ = map_cells(rows)
    pts = []
    for c, r in sorted(cells.get(case, {}).items(), key=lambda kv: configuration_key(kv[0])):
        x, er = num(r.get(figure)), num(r.get("energy_ratio"))
        if r.get("status") == "completed" and x is not None and er is not None:
            pts.append((r, x, 1.0 - er))
    return pts


def _disorder_panel(ax, pts, scale, front):
    """One panel's points: filled with shifting off (black edge with MUSCL), hollow with it on
    (thick edge with MUSCL), faded when not midpoint, large and labelled on the Pareto front."""
    for k, (r, x, lost) in enumerate(pts):
        c = configuration(r)
        alpha = 1.0 if c[3] == "midpoint" else 0.55
        if c[4] == "none":
            ax.scatter([scale * x], [lost], color=color_of(c[0], c[1]), marker=marker_of(c[0], c[1]),
                       s=60 if k in front else 25, edgecolors="black" if c[2] else "none", alpha=alpha)
        else:
            ax.scatter([scale * x], [lost], facecolors="none", edgecolors=color_of(c[0], c[1]),
                       marker=marker_of(c[0], c[1]), s=60 if k in front else 30, linewidths=2.0 if c[2] else 1.0,
                       alpha=alpha)
        if k in front:
            ax.annotate(configuration_label(c), (scale * x, lost), fontsize=6, xytext=(3, 3), textcoords="offset points")
    fr = sorted((pts[k][1], pts[k][2]) for k in front)
    ax.plot([scale * a for a, _ in fr], [b for _, b in fr], "k-", lw=1, alpha=0.6)


def dissipation_disorder(rows, out_dir, thresholds=None):
    """Energy lost (1 - E/E0 at t_end) against each disorder figure (DISORDER_FIGURES: one row of
    panels each), one column a hard case, one point a configuration, the Pareto front (no
    configuration both less dissipative and less disordered) joined by a line; the verdict's
    threshold of the figure (`thresholds`, diagnostics.THRESHOLDS) dotted."""
    _, cases, _ = map_cells(rows)
    cases = [c for c in cases if dissipation_disorder_points(rows, c)]
    if not cases:
        return None
    fig, axes = plt.subplots(len(DISORDER_FIGURES), len(cases), figsize=(5.0 * len(cases), 4.0 * len(DISORDER_FIGURES)),
                             squeeze=False)
    by_run = {}
    for row_axes, (key, label, scale) in zip(axes, DISORDER_FIGURES):
        limit = (thresholds or {}).get(key.replace("_max", ""))
        for ax, case in zip(row_axes, cases):
            pts = dissipation_disorder_points(rows, case, key)
            front = set(pareto_front([(x, lost) for _, x, lost in pts]))
            _disorder_panel(ax, pts, scale, front)
            for k, (r, x, lost) in enumerate(pts):
                entry = by_run.setdefault((case, configuration(r)), {"energy_lost": lost})
                entry[key], entry[f"pareto_{key}"] = x, k in front
            if limit is not None:
                ax.axvline(scale * limit, color="0.3", ls=":", lw=1)
            ax.set_xlabel(label + (" (dotted: degraded above)" if limit is not None else ""), fontsize=8)
            ax.set_ylabel("energy lost, 1 − E/E0 at t_end")
            seen = {}
            for r, _, _ in pts:
                c = configuration(r)
                seen.setdefault(beta_label(c[0], c[1]), (c[0], c[1]))
            ax.legend(handles=[Line2D([], [], ls="none", marker=marker_of(b, e), color=color_of(b, e), label=lab)
                               for lab, (b, e) in seen.items()], fontsize=6, loc="best")
            ax.set_title(case_title(case, [p[0] for p in pts]), fontsize=8)
            ax.grid(True, alpha=0.3)
    fig.suptitle("Dissipation against disorder (black edge: MUSCL; hollow: particle shifting on, thick edge with "
                 "MUSCL; faded: not midpoint; large and labelled: Pareto front)", fontsize=9)
    fig.tight_layout()
    data = []
    for (case, c), e in sorted(by_run.items(), key=lambda kv: (cases.index(kv[0][0]), configuration_key(kv[0][1]))):
        data.append((case, configuration_label(c), c[0], c[1], c[2], c[3], c[4], e.get("clumped_fraction"),
                     e.get("pressure_noise_max"), e.get("void_fraction_max"), e["energy_lost"],
                     e.get("pareto_clumped_fraction"), e.get("pareto_pressure_noise_max"),
                     e.get("pareto_void_fraction_max")))
    return save_figure(fig, out_dir, "dissipation_disorder", ["case", "configuration", "beta", "eta", "muscl",
                                                             "integrator", "shifting", "clumped_fraction",
                                                             "pressure_noise_max", "void_fraction_max", "energy_lost",
                                                             "pareto", "pareto_noise", "pareto_void"], data)


def run_class(r):
    """The class of a run in the distributions of the disorder figures: 'clean: paper jets' (the
    jets of the paper's figures, group jets), 'clean: Poiseuille', '<case>' for the stability maps'
    runs with shifting off, '<case> +<shifting>' with it on; None for the others."""
    case = hard_case_of(r)
    if case:
        return case + ("" if shifting_of(r) == "none" else f" +{shifting_of(r)}")
    if groups(r) and set(groups(r)) <= {"budget", "frame"}:  # the knob and frame studies' runs: not the schemes as run
        return None
    if r.get("scene") == "poiseuille":
        return "clean: Poiseuille"
    if r.get("scene") == "jet_impact" and "jets" in groups(r):
        return "clean: paper jets"
    return None


def disorder_distributions(rows, out_dir, thresholds=None):
    """The largest pressure noise, void fraction and clumped fraction over each completed run,
    one panel a figure, one line of points a class of runs (run_class), on a log axis (0 drawn
    at its left edge), the verdict's threshold dotted: where the thresholds fall between the
    clean runs and the disordered ones."""
    runs = [(run_class(r), r) for r in rows if r.get("status") == "completed" and run_class(r)]
    runs = [(k, r) for k, r in runs if num(r.get("pressure_noise_max")) is not None]
    if not runs:
        return None
    classes = sorted({k for k, _ in runs}, key=lambda k: (not k.startswith("clean"), "+" in k, k))
    figures = (("pressure_noise", "largest pressure noise over the run"),
               ("void_fraction", "largest void fraction over the run"),
               ("clumped_fraction", "largest clumped fraction over the run"))
    fig, axes = plt.subplots(1, len(figures), figsize=(5.0 * len(figures), 0.9 + 0.45 * len(classes)), sharey=True)
    data = []
    for ax, (key, label) in zip(axes, figures):
        vals = [num(r.get(f"{key}_max")) for _, r in runs]
        positive = [v for v in vals if v]
        floor = min(positive + [(thresholds or {}).get(key, 1.0)]) / 10 if positive else 1e-6
        for (k, r), v in zip(runs, vals):
            if v is None:
                continue
            y = len(classes) - 1 - classes.index(k)
            c = configuration(r) if hard_case_of(r) else (r.get("beta"), eta_of(r), flag(r.get("muscl")), None, None)
            ax.scatter([max(v, floor)], [y], color=color_of(c[0], c[1]), marker=marker_of(c[0], c[1]), s=28,
                       edgecolors="black" if c[2] else "none", alpha=0.8)
            if key == "pressure_noise":
                data.append((k, r.get("id"), r.get("pressure_noise_max"), r.get("void_fraction_max"),
                             r.get("clumped_fraction_max"), r.get("verdict")))
        if thresholds and key in thresholds:
            ax.axvline(thresholds[key], color="0.3", ls=":", lw=1.2)
        ax.set_xscale("log")
        ax.set_xlabel(label + " (0 at the left edge)", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0].set_yticks(range(len(classes)))
    axes[0].set_yticklabels(classes[::-1], fontsize=7)
    fig.suptitle("The disorder figures over clean and hard runs (dotted: the verdict's threshold; black edge: "
                 "MUSCL)", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, out_dir, "disorder_distributions", ["class", "run", "pressure_noise_max",
                                                               "void_fraction_max", "clumped_fraction_max",
                                                               "verdict"], data)


if __name__ == "__main__":
    from script_help import module_help
    module_help(__doc__, "tools/figures/figures.py imports it")
