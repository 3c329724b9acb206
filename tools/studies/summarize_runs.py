#!/usr/bin/env python3
"""Prints a markdown table of the summary.json files found under the given folders.

    python tools/studies/summarize_runs.py runs/table            # every */summary.json below it
"""
import glob
import json
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path

COLUMNS = {
    "poiseuille": [("dp", "{:g}"), ("beta", "{}"), ("eta", "{:g}"), ("muscl", "{}"), ("l2_error", "{:.3e}"),
                   ("linf_error", "{:.3e}"), ("particles", "{}"), ("steps", "{}"),
                   ("wall_seconds", "{:.1f}"), ("particle_steps_per_second", "{:.3g}")],
    "jet_impact": [("dp", "{:g}"), ("beta", "{}"), ("eta", "{:g}"), ("muscl", "{}"), ("max_pressure_nondim", "{:.4f}"),
                   ("peak_pressure_nondim", "{:.4f}"), ("particles", "{}"), ("steps", "{}"),
                   ("wall_seconds", "{:.1f}"), ("particle_steps_per_second", "{:.3g}")],
}
BETA_ORDER = {"c0": 0, "zhang": 1, "new": 2, "relative": 3}


def load(folders):
    rows = []
    for folder in folders:
        for path in glob.glob(os.path.join(folder, "**", "summary.json"), recursive=True):
            with open(path) as f:
                rows.append(json.load(f))
    return rows


def table(rows, scene):
    cols = COLUMNS[scene]
    rows = sorted((r for r in rows if r.get("scene") == scene),
                  key=lambda r: (-r["dp"], r["muscl"], BETA_ORDER.get(r["beta"], 9), r.get("eta", 0)))
    lines = ["| " + " | ".join(c for c, _ in cols) + " | status |", "|" + "---|" * (len(cols) + 1)]
    for r in rows:
        cells = [fmt.format(r[c]) if r.get(c) is not None else "-" for c, fmt in cols]
        lines.append("| " + " | ".join(cells) + f" | {r.get('status')} |")
    return "\n".join(lines)


if __name__ == "__main__":
    import argparse

    from script_help import HelpFormatter
    ap = argparse.ArgumentParser(description=__doc__.strip(), formatter_class=HelpFormatter)
    ap.add_argument("folders", nargs="*", default=["runs"], help="folders searched for */summary.json (default: runs)")
    rows = load(ap.parse_args().folders)
    for scene in COLUMNS:
        if any(r.get("scene") == scene for r in rows):
            print(f"\n{scene}\n")
            print(table(rows, scene))
