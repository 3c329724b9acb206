"""The report builds end to end from real (tiny) runs: the smoke matrix."""
import csv
import json
import re

import pytest

from conftest import run_script


def test_smoke_report_builds(tmp_path):
    out = tmp_path / "report"
    proc = run_script("tools/studies/report.py", "--smoke", "--out", str(out), "--workers", "2")
    assert proc.returncode == 0, proc.stderr[-2000:]
    text = (out / "report.md").read_text()
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", text)
    assert len(figures) >= 7, figures
    for fig in figures:
        assert (out / fig).exists(), fig
        assert (out / fig).with_suffix(".csv").exists(), fig
    for heading in ("Comparison with the paper", "L2", "stab", "cost", "Dam break"):
        assert heading.lower() in text.lower(), heading
    assert (out / "runs" / "results.csv").exists()
    check_dam_break_rows(out, text)


def check_dam_break_rows(out, text):
    """Each dam-break line of the report holds its own run's numbers (its summary.json), the
    front figure its own front.csv, and the configuration picked is one that ran."""
    rows = [r for r in json.loads((out / "runs" / "results.json").read_text()) if r["scene"] == "dam_break"]
    assert len(rows) == 2 and all(r["status"] == "completed" for r in rows), rows
    table = text.split("| configuration | dp [m] | verdict | largest front deviation")[1].split("\n\n")[0]
    lines = {cells[0]: cells for cells in ([c.strip() for c in ln.strip("|").split("|")]
                                           for ln in table.splitlines()[2:])}
    assert len(lines) == len(rows)
    with open(out / "dam_break_front.csv") as f:
        plotted = list(csv.DictReader(f))
    for r in rows:
        summary = json.loads((out / "runs" / r["folder"] / "summary.json").read_text())
        cells = lines[f"{r['beta']} FO"]
        assert cells[3].startswith(f"{100 * summary['front_deviation_max']:.1f} (T="), cells
        assert cells[4] == f"{100 * summary['front_deviation_mean']:+.1f}"
        assert cells[6] == f"{summary['diagnostics']['energy_ratio']:.3f}"
        assert cells[8] == f"{summary['particle_steps_per_second']:.3g}"
        z = [float(d["front_over_L"]) for d in plotted if d["source"] == r["id"]]
        assert len(z) == summary["snapshots"] and z[-1] == pytest.approx(summary["front_over_L"], rel=1e-9)
    pick = re.search(r"\*\*For a free-surface flow with gravity, pick β = (\S+),", text)
    assert pick and pick.group(1) in {r["beta"] for r in rows}
