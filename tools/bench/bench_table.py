#!/usr/bin/env python3
"""Markdown table of a tools/bench/bench.py JSON file (for the README).

    python tools/bench/bench_table.py runs/bench/bench_quick.json
"""
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path
import json


def main(path):
    with open(path) as f:
        results = json.load(f)["results"]
    print("| scene | solver | dp [m] | particles | precision | MUSCL | particle-steps/s median [min–max] | "
          "pairs/s | MUSCL cost | vs baseline | field bytes/particle |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results.values():
        if r.get("errors"):
            continue
        fo = results.get(f"{r['scene']}/{r['solver']}/{r['dp']}/{r['precision']}/fo")
        ratio = fo["particle_steps_per_s"] / r["particle_steps_per_s"] if r["muscl"] and fo else None
        speedup = r.get("speedup_vs_baseline")
        print(f"| {r['scene']} | {r['solver']} | {r['dp']:g} | {r['particles']} | {r['precision']} | "
              f"{'on' if r['muscl'] else 'off'} | {r['particle_steps_per_s']:.3g} "
              f"[{r['pss_min']:.3g}–{r['pss_max']:.3g}] | {r['pairs_per_s']:.3g} | "
              f"{f'{ratio:.2f}×' if ratio else '–'} | {f'{speedup:.2f}×' if speedup else '–'} | "
              f"{r['field_bytes_per_particle']:.0f} |")


if __name__ == "__main__":
    import argparse

    from script_help import HelpFormatter
    ap = argparse.ArgumentParser(description=__doc__.strip(), formatter_class=HelpFormatter)
    ap.add_argument("json", help="a JSON file written by tools/bench/bench.py --json")
    main(ap.parse_args().json)
