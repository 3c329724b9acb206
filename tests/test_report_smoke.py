"""The report builds end to end from real (tiny) runs: the smoke matrix."""
import re

from conftest import run_script


def test_smoke_report_builds(tmp_path):
    out = tmp_path / "report"
    proc = run_script("tools/studies/report.py", "--smoke", "--out", str(out), "--workers", "2")
    assert proc.returncode == 0, proc.stderr[-2000:]
    text = (out / "report.md").read_text()
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", text)
    assert len(figures) >= 6, figures
    for fig in figures:
        assert (out / fig).exists(), fig
        assert (out / fig).with_suffix(".csv").exists(), fig
    for heading in ("Comparison with the paper", "L2", "stab", "cost"):
        assert heading.lower() in text.lower(), heading
    assert (out / "runs" / "results.csv").exists()
