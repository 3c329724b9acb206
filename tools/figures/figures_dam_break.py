#!/usr/bin/env python3
"""The dam-break figure of the study (tools/figures/figures.py): the surge front z/L against
T = t sqrt(2g/L) of every dam-break run (group dam_break, each run's front.csv), one panel for first
order and one for MUSCL (a second row with particle shifting on, when the study has such runs), one
line a β, with both experiments (scenes/data/dam_break_fronts.csv); and the row helpers the
report's dam-break table shares (tools/studies/report_dam_break.py).
"""
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from figures_common import (FINISHED, beta_key, beta_label, color_of, eta_of, flag, missing_handle,  # noqa: E402
                            num, read_csv, run_dir, save_figure, status_text, tagged)
from figures_stability import shifting_of  # noqa: E402

EXPERIMENT_MARKERS = ("o", "s", "^", "D")


def dam_break_runs(rows):
    """The rows of the dam-break study (scene dam_break, group dam_break)."""
    return [r for r in tagged(rows, "dam_break") if r.get("scene") == "dam_break"]


def dam_break_configuration(r):
    """(beta, eta or None, muscl, shifting) of a dam-break run."""
    return (r.get("beta"), eta_of(r), flag(r.get("muscl")), shifting_of(r))


def dam_break_label(c):
    """'zhang η=3 MUSCL', 'new FO +delta-plus'."""
    beta, eta, muscl, shifting = c
    return f"{beta_label(beta, eta)} {'MUSCL' if muscl else 'FO'}" + ("" if shifting == "none" else f" +{shifting}")


def dam_break_sort_key(r):
    """Shifting off before on, first order before MUSCL, then β (c0, zhang by η downwards, new), dp."""
    beta, eta, muscl, shifting = dam_break_configuration(r)
    return (shifting != "none", shifting, muscl, beta_key(beta), -(eta or 0), -(num(r.get("dp")) or 0))


def front_series(folder):
    """(T, z/L) of a run's front.csv, or None."""
    data = read_csv(os.path.join(folder, "front.csv"))
    if not data or "T" not in data or "front_over_L" not in data:
        return None
    return data["T"], data["front_over_L"]


def experiments():
    """{source: (T, Z)} of the measured fronts (scenes/dam_break.py reads them)."""
    from dam_break import experimental_fronts
    return experimental_fronts()


def dam_break_fronts(rows, root, out_dir):
    """The front z/L against T of every dam-break run: columns first order / MUSCL, rows shifting
    off / on, one line a β, both experiments on every panel; dam_break_front.png and .csv."""
    runs = sorted(dam_break_runs(rows), key=dam_break_sort_key)
    if not runs:
        return None
    shiftings = sorted({shifting_of(r) for r in runs}, key=lambda s: (s != "none", s))
    measured = experiments()
    fig, axes = plt.subplots(len(shiftings), 2, figsize=(11, 4.2 * len(shiftings)), squeeze=False, sharex=True,
                             sharey=True)
    data = [("experiment", source, None, None, None, None, t, z) for source, (ts, zs) in measured.items()
            for t, z in zip(ts, zs)]
    plotted = False
    for i, shifting in enumerate(shiftings):
        for j, muscl in enumerate((False, True)):
            ax = axes[i, j]
            handles = []
            for (source, (ts, zs)), marker in zip(measured.items(), EXPERIMENT_MARKERS):
                handles += ax.plot(ts, zs, marker, mfc="none", color="k", ms=5, label=source.replace("_", " "))
            for r in runs:
                beta, eta, m, sh = dam_break_configuration(r)
                if m != muscl or sh != shifting:
                    continue
                series = front_series(run_dir(root, r)) if r.get("status") in FINISHED else None
                label = beta_label(beta, eta) + f", dp={num(r.get('dp')) or 0:g}"
                if series is None:
                    handles.append(missing_handle(f"{label}: {status_text(r)}, no front"))
                    continue
                t, z = series
                extra = "" if r.get("status") == "completed" else f" [{status_text(r)}]"
                handles += ax.plot(t, z, "-", color=color_of(beta, eta), lw=1.6, label=label + extra)
                data += [("run", r.get("id"), beta, eta, muscl, shifting, tt, zz) for tt, zz in zip(t, z)]
                plotted = True
            ax.set_title(f"{'MUSCL' if muscl else 'first order'}, "
                         + ("no shifting" if shifting == "none" else f"shifting {shifting}"), fontsize=10)
            ax.set_xlim(0, 3.4)
            ax.grid(True, alpha=0.3)
            ax.legend(handles=handles, fontsize=7, loc="upper left")
            if i == len(shiftings) - 1:
                ax.set_xlabel("T = t √(2g/L)")
            if j == 0:
                ax.set_ylabel("surge front z / L")
    if not plotted:
        plt.close(fig)
        return None
    fig.suptitle("Dam break: the surge front against both experiments", y=1.0)
    fig.tight_layout()
    return save_figure(fig, out_dir, "dam_break_front",
                       ["kind", "source", "beta", "eta", "muscl", "shifting", "T", "front_over_L"], data)


if __name__ == "__main__":
    from script_help import module_help
    module_help(__doc__, "tools/figures/figures.py imports it")
