"""The report's pure helpers (tools/figures/figures.py, tools/studies/report.py) and a report built from hand-made
rows and fake run folders: no simulation runs here."""
import csv
import math
import os
import sys

import numpy as np
import pytest

TOOLS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tools")
sys.path.insert(0, TOOLS)

import figures as F  # noqa: E402
import report  # noqa: E402


# ------------------------------------------------------------------ convergence_order
def test_convergence_order_exact_power_law():
    dps = [0.04, 0.02, 0.01, 0.005]
    assert F.convergence_order(dps, [3 * d ** 2 for d in dps]) == pytest.approx(2.0, abs=1e-12)
    assert F.convergence_order(dps, [0.5 * d for d in dps]) == pytest.approx(1.0, abs=1e-12)
    assert F.convergence_order(dps, [7.0 for _ in dps]) == pytest.approx(0.0, abs=1e-12)


def test_convergence_order_noisy():
    rng = np.random.default_rng(1)
    dps = np.geomspace(0.005, 0.08, 8)
    errs = 0.2 * dps ** 1.5 * np.exp(rng.normal(0, 0.05, dps.size))
    assert F.convergence_order(dps, errs) == pytest.approx(1.5, abs=0.1)


def test_convergence_order_not_enough_points():
    assert math.isnan(F.convergence_order([0.01], [1e-3]))
    assert math.isnan(F.convergence_order([], []))
    assert math.isnan(F.convergence_order([0.01, 0.01], [1e-3, 2e-3]))  # one distinct dp
    # missing / non-positive errors are left out
    assert F.convergence_order([0.04, 0.02, 0.01], [None, 4e-4, 1e-4]) == pytest.approx(2.0)
    assert math.isnan(F.convergence_order([0.04, 0.02], [0.0, 1e-3]))


# ------------------------------------------------------------------ pareto_front
def test_pareto_front_hand_made():
    pts = [(1.0, 10.0),   # 0 fastest: front
           (2.0, 5.0),    # 1 front
           (3.0, 5.0),    # 2 dominated by 1 (slower, same error)
           (2.5, 8.0),    # 3 dominated by 1
           (4.0, 1.0),    # 4 front (most accurate)
           (5.0, 1.0),    # 5 dominated by 4
           (0.5, 20.0),   # 6 front (even faster)
           (3.0, float("nan")),  # 7 left out
           (None, 0.1)]   # 8 left out
    assert F.pareto_front(pts) == [6, 0, 1, 4]


def test_pareto_front_ties_and_empty():
    assert F.pareto_front([]) == []
    assert F.pareto_front([(1.0, 1.0)]) == [0]
    assert sorted(F.pareto_front([(1.0, 1.0), (1.0, 1.0)])) == [0, 1]  # identical: neither dominates
    assert F.pareto_front([(1.0, 2.0), (1.0, 1.0)]) == [1]


# ------------------------------------------------------------------ muscl_cost_ratios
def _cost_row(beta, muscl, compute, particles, steps, scene="poiseuille", dp=0.02, status="completed", eta=3.0):
    return {"scene": scene, "dp": dp, "beta": beta, "eta": eta, "muscl": muscl, "c0": 10.0, "speed": None,
            "t_end": 1.0, "compute_seconds": compute, "particles": particles, "steps": steps, "status": status,
            "groups": "cost"}


def test_muscl_cost_ratios_hand_made():
    rows = [_cost_row("new", False, 10.0, 1000, 100), _cost_row("new", True, 36.0, 1000, 120),
            _cost_row("c0", False, 5.0, 1000, 100), _cost_row("c0", True, None, None, None, status="failed"),
            _cost_row("zhang", False, 4.0, 500, 100, scene="jet_impact", dp=0.01),
            _cost_row("zhang", True, 10.0, 500, 100, scene="jet_impact", dp=0.01),
            _cost_row("zhang", True, 99.0, 500, 100, scene="jet_impact", dp=0.02)]  # no first-order pair
    ratios = F.muscl_cost_ratios(rows)
    by = {(o["scene"], o["beta"]): o for o in ratios}
    assert set(by) == {("poiseuille", "new"), ("jet_impact", "zhang")}
    assert by[("poiseuille", "new")]["per_step"] == pytest.approx((36.0 / 120000) / (10.0 / 100000))  # 3.0
    assert by[("poiseuille", "new")]["total"] == pytest.approx(3.6)
    assert by[("jet_impact", "zhang")]["per_step"] == pytest.approx(2.5)


def test_muscl_cost_ratios_from_particle_steps_per_second():
    a = {"scene": "jet_impact", "dp": 0.01, "beta": "new", "muscl": False, "status": "unstable",
         "particle_steps_per_second": 3e5}
    b = dict(a, muscl=True, particle_steps_per_second=1e5, status="completed")
    (o,) = F.muscl_cost_ratios([a, b])
    assert o["per_step"] == pytest.approx(3.0)


# ------------------------------------------------------------------ report from fake runs
def _write_csv(path, header, rows):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def _poiseuille_row(root, dp, beta, muscl, l2, eta=3.0, groups="convergence cost speed_error profiles",
                    status="completed"):
    rid = f"poiseuille_dp{dp:g}_{beta}{'_eta%g' % eta if beta == 'zhang' else ''}_{'muscl' if muscl else 'fo'}_t1"
    r = {"id": rid, "folder": rid, "groups": groups, "scene": "poiseuille", "dp": dp, "t_end": 1.0, "beta": beta,
         "eta": eta, "muscl": muscl, "c0": 10.0, "speed": None, "cfl": None, "pictures": False,
         "beta_stats": beta != "c0", "status": status, "stable": status == "completed" or None,
         "reason": None if status == "completed" else "poiseuille.py: error: boom", "exit_code": 0 if status ==
         "completed" else 1, "l2_error": l2 if status == "completed" else None,
         "linf_error": 2 * l2 if status == "completed" else None, "time_reached": 1.0 if status == "completed" else None,
         "particles": 100, "fluid_particles": 80, "steps": 50, "wall_seconds": 3.0 * (1 + muscl),
         "compile_seconds": 1.0, "compute_seconds": 2.0 * (1 + 2 * muscl) / dp * 0.01,
         "particle_steps_per_second": 2500.0, "arch": "cpu", "precision": "f64"}
    if status == "completed" and "profiles" in groups:
        ys = (np.arange(5) + 0.5) * 0.2
        _write_csv(os.path.join(root, rid, "error_profile.csv"), ["y_m", "u_m_per_s", "u_exact_m_per_s", "u_error_over_umax"],
                   [(y, 1 - y, 1 - y + l2, l2 * (1 + y)) for y in ys for _ in range(2)])
        if beta != "c0":
            _write_csv(os.path.join(root, rid, "beta_profile.csv"), ["y_m", "beta_min_m_per_s", "beta_max_m_per_s", "beta_mean_m_per_s", "pairs"],
                       [(y, 0.0, 0.5 * y if beta == "zhang" else 0.05, 0.1 * y, 20) for y in ys for _ in range(2)])
    return r


def _jet_row(root, beta, muscl, groups="jets cost", eta=3.0, status="completed", t_end=0.03, speed=None):
    rid = f"jet_{beta}_eta{eta:g}_{'muscl' if muscl else 'fo'}_{groups.split()[0]}"
    t = t_end if status == "completed" else (0.011 if status == "unstable" else None)
    r = {"id": rid, "folder": rid, "groups": groups, "scene": "jet_impact", "dp": 0.04, "t_end": t_end, "beta": beta,
         "eta": eta, "muscl": muscl, "c0": 20.0, "speed": speed, "status": status,
         "stable": {"completed": True, "unstable": False}.get(status),
         "reason": {"unstable": "density ratio 1.5 at particle 3", "failed": "jet_impact.py: error: crash"}.get(status),
         "exit_code": {"completed": 0, "unstable": 3}.get(status, 1),
         "max_pressure_nondim": 0.3 + 0.1 * muscl if status != "failed" else None,
         "peak_pressure_nondim": {"c0": 0.8, "zhang": 1.0, "new": 1.1}[beta] if status != "failed" else None,
         "peak_time": 0.002, "time_reached": t, "particles": 400, "steps": 30, "wall_seconds": 2.0,
         "compile_seconds": 1.0, "compute_seconds": 0.5 * (1 + 2 * muscl), "particle_steps_per_second": 1e5,
         "arch": "cpu", "precision": "f64"}
    if status != "failed" and "jets" in groups:
        d = os.path.join(root, rid)
        x = np.linspace(-1, 1, 9)
        _write_csv(os.path.join(d, "axis_pressure.csv"), ["time_s", "x_m", "p_over_rho0_c0_U"],
                   [(0.0, xx, 0.0) for xx in x] + [(t, xx, 0.5 * (1 - xx * xx)) for xx in x])
        import matplotlib.image as mpimg
        mpimg.imsave(os.path.join(d, "pressure_0000.png"), np.zeros((10, 20)))
        mpimg.imsave(os.path.join(d, "pressure_0001.png"), np.outer(np.linspace(0, 1, 10), np.ones(20)))
    return r


def _stab_row(root, case, beta, muscl, verdict, clumped, energy, eta=3.0, integrator="midpoint", speed=5.0):
    """A run of the stability maps (group stab_<case>) with its diagnostics and diagnostics.csv."""
    status = {"unstable": "unstable", "failed": "failed"}.get(verdict, "completed")
    rid = f"stab_{case}_{beta}_eta{eta:g}_{'muscl' if muscl else 'fo'}_{integrator}"
    r = _jet_row(root, beta, muscl, groups=f"stab_{case}", eta=eta, status=status, t_end=0.3, speed=speed)
    r.update(id=rid, folder=rid, integrator=integrator)
    if status == "failed":
        return r
    r.update(verdict=verdict, degraded_at=0.1 if verdict == "degraded" else None, clumped_fraction=clumped,
             clumped_fraction_max=clumped, energy_ratio=energy, void_fraction_max=0.0, pressure_noise_max=0.01)
    t = np.linspace(0.0, r["time_reached"], 4)
    _write_csv(os.path.join(root, rid, "diagnostics.csv"), ["time_s", "step", "energy_ratio", "clumped_fraction"],
               [(tt, k, 1 - (1 - energy) * tt / t[-1], clumped * tt / t[-1]) for k, tt in enumerate(t)])
    return r


@pytest.fixture(scope="module")
def fake_study(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("fake_study")
    root = str(tmp_path / "runs")
    rows = []
    l2 = {"c0": 0.3, "zhang": 0.01, "new": 0.002}
    for dp in (0.04, 0.02):
        for muscl in (False, True):
            for beta in ("c0", "zhang", "new"):
                status = "failed" if (dp, beta, muscl) == (0.02, "c0", True) else "completed"
                groups = "convergence cost speed_error" + (" profiles" if dp == 0.02 else "")
                rows.append(_poiseuille_row(root, dp, beta, muscl, l2[beta] * (dp / 0.04) ** 2 / (2 if muscl else 1),
                                            groups=groups, status=status))
            for eta in (0.1, 1.0):
                rows.append(_poiseuille_row(root, dp, "zhang", muscl, 0.01 * eta * dp, eta=eta,
                                            groups="eta speed_error"))
    for muscl in (False, True):
        for beta in ("c0", "zhang", "new"):
            rows.append(_jet_row(root, beta, muscl))
    rows.append(_stab_row(root, "mach", "zhang", False, "unstable", 0.3, 0.7, eta=0.1))
    rows.append(_stab_row(root, "mach", "zhang", False, "degraded", 0.2, 0.8, eta=1.0))
    rows.append(_stab_row(root, "mach", "zhang", True, "degraded", 0.3, 0.82, eta=1.0))
    rows.append(_stab_row(root, "mach", "new", False, "clean", 0.01, 0.85))
    rows.append(_stab_row(root, "mach", "new", False, "failed", None, None, integrator="midpoint-split"))
    rows.append(_stab_row(root, "paper", "c0", False, "clean", 0.0, 0.4, speed=1.0))
    rows.append(_stab_row(root, "paper", "new", False, "degraded", 0.1, 0.8, speed=1.0))
    out = str(tmp_path / "report")
    meta = {"mode": "smoke", "command": "python tools/studies/report.py --smoke --out X", "study_seconds": 12.5,
            "date": "2030-01-01 00:00:00 UTC", "taichi_version": "1.7.4"}
    dpi, F.DPI = F.DPI, 40  # small pictures: the test is about content, not looks
    try:
        path, checks = report.write_report(rows, root, out, meta)
    finally:
        F.DPI = dpi
    return rows, root, out, path, checks


def test_write_report_from_fake_rows(fake_study):
    rows, root, out, path, checks = fake_study
    assert os.path.exists(path)
    md = open(path).read()
    for name in ("error_profiles", "beta_statistics", "convergence", "jet_pressure", "jet_axis_pressure",
                 "stability_map", "stability_series", "dissipation_disorder", "cost", "speed_vs_error"):
        assert f"]({name}.png)" in md, name
        assert os.path.exists(os.path.join(out, name + ".png")), name
        assert os.path.exists(os.path.join(out, name + ".csv")), name
    for title in ("## Runs that failed", "## Comparison with the paper", "Observed orders of convergence",
                  "## η sensitivity of zhang", "## Stability of the jets", "## Cost", "## Speed against error",
                  "## All runs", "python tools/studies/report.py --smoke --out X", "12.5 s", "f64", "1.7.4"):
        assert title in md, title
    # failed runs are listed and stay in the tables as FAILED
    assert "poiseuille_dp0.02_c0_muscl_t1" in md.split("## Comparison with the paper")[0]
    assert "FAILED" in md and "UNSTABLE at t=0.011 s" in md
    # the L2 table holds the numbers of the rows
    assert "| 0.04 | 3.000e-01 | 1.000e-02 | 2.000e-03 |" in md
    verdicts = {c["claim"]: c["verdict"] for c in checks}
    assert all(v in (report.HOLDS, report.FAILS, report.UNCHECKED) for v in verdicts.values())
    by_start = {k.split(" (")[0]: v for k, v in verdicts.items()}
    assert by_start["new more accurate than zhang without MUSCL"] == report.HOLDS
    def verdict(start):
        return verdicts[next(k for k in verdicts if k.startswith(start))]
    assert verdict("zhang with η < 1 is not safe on impacts, in the paper's sense") == report.HOLDS  # one unstable
    assert verdict("zhang with η < 1 is not safe on impacts, read with") == report.UNCHECKED  # the η < 1 run blew up
    # the failed (crashed) verlet run proves nothing; the completed one is clean
    assert verdict("β = new stays stable on strong impacts") == report.HOLDS
    assert verdict("β = new stays clean on strong impacts") == report.HOLDS
    assert verdict("β = c0 is the most dissipative on the stability maps") == report.HOLDS  # 0.4 against 0.8
    assert verdict("MUSCL does not make the jets less stable") == report.HOLDS  # zhang η=1: degraded both ways
    assert "**degraded** from 0.1 s: 20.0% · 0.800" in md and "**unstable**: unstable t=0.011" in md
    assert verdicts[next(k for k in verdicts if k.startswith("β = c0 converges slowest"))] == report.FAILS  # all 2.0
    # similar within 2x does not hold: zhang/new = 5 with MUSCL
    assert verdicts[next(k for k in verdicts if k.startswith("with MUSCL, new and zhang"))] == report.FAILS
    # eta=0.1 lowest (the fake eta runs are far below eta=3)
    assert verdicts[next(k for k in verdicts if k.startswith("zhang η = 0.1") and "without" in k)] == report.HOLDS
    for c in checks:
        assert f"**{c['verdict']}**" in md
    # orders: fake data is exactly second order
    orders = {o["label"]: o["order"] for o in F.convergence_orders(rows)}
    assert orders["new FO"] == pytest.approx(2.0)
    assert math.isnan(orders["c0 MUSCL"])  # its dp=0.02 run failed


def test_csv_beside_figure_holds_plotted_data(fake_study):
    rows, root, out, _, _ = fake_study
    with open(os.path.join(out, "convergence.csv")) as f:
        data = list(csv.DictReader(f))
    new_fo = [float(d["l2_error"]) for d in data if d["panel"] == "beta" and d["beta"] == "new" and d["muscl"] ==
              "first order"]
    assert sorted(new_fo) == pytest.approx([0.002 / 4, 0.002])


def test_csv_of_montage_and_stability(fake_study):
    rows, root, out, _, _ = fake_study
    with open(os.path.join(out, "jet_pressure.csv")) as f:
        pics = list(csv.DictReader(f))
    assert len(pics) == 6 and all(p["picture"].endswith("pressure_0001.png") for p in pics)  # the last picture
    with open(os.path.join(out, "stability_map.csv")) as f:
        stab = {(d["case"], d["configuration"]): d for d in csv.DictReader(f)}
    assert stab[("mach", "zhang η=0.1 FO midpoint")]["verdict"] == "unstable"
    assert float(stab[("mach", "zhang η=0.1 FO midpoint")]["time_reached_s"]) == pytest.approx(0.011)
    assert stab[("mach", "new FO midpoint-split")]["verdict"] == "failed"
    assert float(stab[("mach", "zhang η=1 FO midpoint")]["clumped_fraction"]) == pytest.approx(0.2)
    assert stab[("paper", "c0 FO midpoint")]["verdict"] == "clean"
    with open(os.path.join(out, "dissipation_disorder.csv")) as f:
        pts = {(d["case"], d["configuration"]): d for d in csv.DictReader(f)}
    # mach: new FO (1%, 0.15 lost) beats zhang η=1 FO (20%, 0.2) on both; zhang η=1 MUSCL too
    assert pts[("mach", "new FO midpoint")]["pareto"] == "True"
    assert pts[("mach", "zhang η=1 FO midpoint")]["pareto"] == "False"
    assert float(pts[("paper", "c0 FO midpoint")]["energy_lost"]) == pytest.approx(0.6)
    with open(os.path.join(out, "stability_series.csv")) as f:
        series = list(csv.DictReader(f))
    assert {d["configuration"] for d in series} == {"zhang η=0.1 FO midpoint", "zhang η=1 FO midpoint",
                                                     "new FO midpoint"}


def test_figures_without_data_return_none(tmp_path):
    out = str(tmp_path)
    assert F.error_profiles([], out, out) is None
    assert F.beta_statistics([], out, out) is None
    assert F.convergence([], out) == (None, [])
    assert F.jet_pressure([], out, out) is None
    assert F.stability_map([], out) is None
    assert F.stability_series([], out, out) is None
    assert F.dissipation_disorder([], out) is None
    assert F.cost([], out) is None
    assert F.speed_vs_error([], out) is None
    path, checks = report.write_report([], out, os.path.join(out, "r"), {"mode": "smoke"})
    md = open(path).read()
    assert "no data for this figure" in md
    assert all(c["verdict"] == report.UNCHECKED for c in checks)


def test_figure_csv_headers_name_their_units(fake_study):
    """Every column of a figure's CSV that has a unit says it (UNIT_NAMES), none by its bare name."""
    from figures_common import UNIT_NAMES
    rows, root, out, _, _ = fake_study
    seen = set()
    for name in os.listdir(out):
        if name.endswith(".csv"):
            with open(os.path.join(out, name)) as f:
                header = next(csv.reader(f))
            assert not set(header) & set(UNIT_NAMES), (name, set(header) & set(UNIT_NAMES))
            seen |= set(header)
    assert {"dp_m", "y_m", "time_s"} <= seen
