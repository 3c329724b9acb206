"""The Poiseuille error budget (tools/studies/error_budget.py) and the claims per resolution
(report_tables.claims_by_resolution_table): the arithmetic on profiles built by hand, and the two
knobs the budget turns (--beta-scale, --viscous-regularisation) on real runs."""
import csv
import math
import os
import types

import numpy as np
import pytest

import error_budget as B
import study
import study_matrix
from report_tables import claims_by_resolution_table, crossing_dp, md_table


def _profile(f, rows=10):
    return {k: f(k) for k in range(rows)}


def test_parts_add_up_to_the_total_they_were_built_from():
    dp = 0.1  # 10 rows across H = 1; h = 2 dp: rows 0-3 and 6-9 lie within 2h of a wall
    rest = _profile(lambda k: 1e-3 if k in (0, 9) else 1e-5)
    # with beta off: the regularisation adds +2e-4, the time step -1e-4, the compressibility nothing
    beta_off = _profile(lambda k: rest[k] + 2e-4 - 1e-4)
    knobs = {"all_off": rest,
             "no_regularisation": _profile(lambda k: beta_off[k] - 2e-4),
             "cfl_half": _profile(lambda k: beta_off[k] + 1e-4),
             "c0_double": _profile(lambda k: beta_off[k])}
    beta_part = _profile(lambda k: -3e-4 * (1 - ((k + 0.5) * dp - 0.5) ** 2 * 4))
    total = {k: beta_off[k] + beta_part[k] for k in beta_off}
    parts = B.split_parts(total, beta_off, knobs, dp, 2 * dp)
    assert parts["viscous"] == pytest.approx(_profile(lambda k: 2e-4), abs=1e-15)
    assert parts["time step"] == pytest.approx(_profile(lambda k: -1e-4), abs=1e-15)
    assert parts["compressibility"] == pytest.approx(_profile(lambda k: 0.0), abs=1e-15)
    assert parts["beta"] == pytest.approx(beta_part, abs=1e-15)
    near = [k for k in range(10) if parts["walls"][k] != 0.0]
    assert near == [0, 1, 2, 3, 6, 7, 8, 9] and parts["kernel"][4] == 1e-5 and parts["kernel"][0] == 0.0
    contrib = {p: B.contribution(e, total) for p, e in parts.items()}
    assert sum(contrib.values()) == pytest.approx(B.l2(total), rel=1e-12)  # parts that add up: projections too
    # a part orthogonal to the total contributes nothing; the total itself contributes its L2
    assert B.contribution(total, total) == pytest.approx(B.l2(total), rel=1e-12)


def test_numerical_viscosity_from_the_centre_deficit():
    nu, t, dp = 2e-4, 1.0, 0.01
    rows = int(round(1.0 / dp))
    # a viscosity nu adds du/dt = -8 nu U / H^2 at the centre: e = -8 nu t / H^2 there
    part = {k: -8 * nu * t if abs((k + 0.5) * dp - 0.5) < 0.25 else 5.0 for k in range(rows)}
    assert B.numerical_viscosity(part, dp, t) == pytest.approx(nu, rel=1e-12)


def test_fitted_order():
    dps = [0.02, 0.01, 0.005]
    assert B.fitted_order(dps, [3 * d ** 2 for d in dps]) == pytest.approx(2.0, abs=1e-12)
    assert B.fitted_order(dps, [-3 * d for d in dps]) == pytest.approx(1.0, abs=1e-12)  # the sign drops out
    assert math.isnan(B.fitted_order([0.02], [1.0]))


def _write_profile(folder, dp, e):
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "error_profile.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["y_m", "u_m_per_s", "u_exact_m_per_s", "u_error_over_umax"])
        for k, v in e.items():
            for _ in range(3):  # three particles a row, as along x
                w.writerow([(k + 0.5) * dp, 0.0, 0.0, v])


def test_budget_table_reads_the_runs_of_the_matrix(tmp_path):
    dp, root = 0.1, str(tmp_path)
    profiles = {"beta_off": _profile(lambda k: 3e-4), "no_regularisation": _profile(lambda k: 1e-4),
                "cfl_half": _profile(lambda k: 3e-4), "c0_double": _profile(lambda k: 3e-4),
                "all_off": _profile(lambda k: 1e-4)}
    rows = []
    for name in B.KNOB_RUNS:
        s = B.knob_spec(study_matrix.spec, dp, False, 1.0, name)
        folder = study.run_id(s)
        _write_profile(os.path.join(root, folder), dp, profiles[name])
        rows.append(dict({k: s.get(k) for k in study.RUN_KEYS}, groups="budget", folder=folder, status="completed",
                         c0=s["c0"] or 10.0))
    base = study_matrix.spec("poiseuille", dp, "new", t_end=1.0, groups=["convergence"])
    _write_profile(os.path.join(root, "base"), dp, _profile(lambda k: 1e-4))
    rows.append(dict({k: base.get(k) for k in study.RUN_KEYS}, groups="convergence", folder="base", status="completed",
                     c0=10.0, l2_error=1e-4))
    (b,) = B.budget_table(rows, root)
    assert (b["beta"], b["eta"], b["muscl"], b["dp"]) == ("new", None, False, dp)
    assert b["contribution"]["beta"] == pytest.approx(-2e-4, rel=1e-9)
    assert b["contribution"]["viscous"] == pytest.approx(2e-4, rel=1e-9)
    assert b["sum"] == pytest.approx(1e-4, rel=1e-9)
    assert b["nu_num"] == pytest.approx(2e-4 / 8, rel=1e-9)
    text = "\n".join(B.budget_section(rows, root, md_table))
    assert "| new | 0.1 | 1.00e-04 | -2.00e-04 | 2.00e-04 |" in text


def test_knob_runs_pass_their_flags_to_the_scene():
    s = B.knob_spec(study_matrix.spec, 0.02, True, 1.0, "all_off")
    cmd = study.command(s, "out", 1)
    assert cmd[cmd.index("--beta-scale") + 1] == "0.0"
    assert float(cmd[cmd.index("--viscous-regularisation") + 1]) == B.NO_VISCOUS_REGULARISATION
    assert float(cmd[cmd.index("--cfl") + 1]) == 0.125 and float(cmd[cmd.index("--c0") + 1]) == 20.0
    assert "--muscl" in cmd and study.run_id(s).endswith("_cfl0.125_bs0_veps1e-06_t1")
    assert len({study.run_id(B.knob_spec(study_matrix.spec, 0.02, True, 1.0, n)) for n in B.KNOB_RUNS}) == 5


def test_linear_wall_runs_pass_their_flags_and_stay_out_of_the_budget(tmp_path):
    specs = B.budget_specs(study_matrix.spec, (0.02,), muscls=(False,))
    walls = [s for s in specs if s.get("wall_noslip") == "linear"]
    assert len(walls) == len(B.WALL_CONFIGS) == 4 and len(specs) == len(B.KNOB_RUNS) + 4
    rel = next(s for s in walls if s["beta"] == "relative")
    cmd = study.command(rel, "out", 1)
    assert cmd[cmd.index("--wall-noslip") + 1] == "linear"
    assert float(cmd[cmd.index("--viscous-regularisation") + 1]) == B.NO_VISCOUS_REGULARISATION
    assert "--beta-scale" not in cmd and study.run_id(rel) == "poiseuille_dp0.02_relative_fo_veps1e-06_walls-linear_t1"
    c0_off = next(s for s in walls if s["beta"] == "c0")
    assert c0_off["beta_scale"] == 0.0 and len({study.run_id(s) for s in specs}) == len(specs)
    # a linear-wall run with eps 1e-6 and beta off is not the budget's no_regularisation knob run
    root = str(tmp_path)
    _write_profile(os.path.join(root, "w"), 0.02, _profile(lambda k: 5.0))
    row = dict({k: c0_off.get(k) for k in study.RUN_KEYS}, groups="budget", folder="w", status="completed", c0=10.0)
    assert B.budget_table([row], root) == []


def _wall_row(beta, dp, l2, eta=3.0, beta_scale=None, muscl=False, walls="linear"):
    return {"scene": "poiseuille", "status": "completed", "wall_noslip": walls, "beta": beta, "eta": eta,
            "beta_scale": beta_scale, "dp": dp, "muscl": muscl, "l2_error": l2}


def test_walls_section_orders_and_claims():
    dps = (0.02, 0.01, 0.005)
    rows = [_wall_row("relative", d, 1e-4 * (d / 0.02) ** 2) for d in dps]          # second order exactly
    rows += [_wall_row("new", d, 5e-4 * (d / 0.02)) for d in dps]                   # first order
    rows += [_wall_row("zhang", d, 1e-3 * (d / 0.02) ** 2, eta=1.0) for d in dps]
    rows += [_wall_row("c0", d, 9e-5 * (d / 0.02) ** 1.5, beta_scale=0.0) for d in dps]
    rows += [_wall_row("relative", 0.01, 1.0, walls=None), _wall_row("zhang", 0.01, 1.0, eta=3.0)]  # not WALL_CONFIGS
    table = B.walls_table(rows)
    assert set(table) == {("relative", False), ("new", False), ("zhang η=1", False), ("c0 (β off)", False)}
    assert [d for d, _ in table[("relative", False)]] == [0.02, 0.01, 0.005]
    c = B.walls_claims(table)
    assert c["order"] == pytest.approx(2.0) and c["coarse_dp"] == 0.02 and c["fine_dp"] == 0.005
    assert c["vs_new_coarse"] == pytest.approx(0.2) and c["vs_zhang1_fine"] == pytest.approx(0.1)
    text = "\n".join(B.walls_section(rows, md_table))
    assert "| c0 (β off) | 0.02, 0.01, 0.005 | 9.00e-05, 3.18e-05, 1.13e-05 | 1.50 |" in text
    assert "relative, first order: order 2.00 (target ≥ 1.8: holds); L2 / new's at dp 0.02: 0.20" in text
    assert B.walls_section([], md_table) == [] and B.walls_claims({}) is None


def test_claims_by_resolution():
    assert crossing_dp([0.04, 0.02, 0.01], [4.0, 2.0, 0.5]) == [pytest.approx(math.exp(
        math.log(0.02) + 0.5 * (math.log(0.01) - math.log(0.02))))]
    row = lambda dp, beta, eta, l2: {"scene": "poiseuille", "dp": dp, "beta": beta, "eta": eta, "muscl": False,  # noqa: E731
                                     "status": "completed", "l2_error": l2, "linf_error": l2, "groups": "convergence"}
    rows = [row(0.02, "new", None, 1e-3), row(0.01, "new", None, 5e-4),
            row(0.02, "zhang", 3.0, 4e-3), row(0.01, "zhang", 3.0, 2.5e-4)]
    from report_tables import poiseuille_index
    text = claims_by_resolution_table(poiseuille_index(rows))
    line = next(ln for ln in text.splitlines() if ln.startswith("| new below zhang η=3 | L2 | FO"))
    assert "0.02: 4.00, 0.01: 0.50" in line and "| 0.02 |" in line
    assert line.rstrip(" |").endswith(f"{math.exp(math.log(0.02) + (math.log(4) / math.log(8)) * math.log(0.5)):.3g}")


# ------------------------------------------------------------------ the knobs on real runs
_SOLVERS = {}  # compile key -> solver: runs of one key restart it (bitwise a new solver's run)


def _jets_final(beta, eta, beta_scale):
    from jet_impact import JetImpact
    from scene_runs import reused_solver
    args = types.SimpleNamespace(dp=0.04, speed=1.0, t_end=0.008, c0=20.0, h_factor=2.0, beta=beta, eta=eta,
                                 muscl=False, cfl=0.25, beta_stats=False, integrator="midpoint")
    cfg, x, v, rho, kind = JetImpact().build(args)
    cfg.fixed_dt, cfg.beta_scale = 4e-4, beta_scale
    s = reused_solver(_SOLVERS, cfg, x, v, rho, kind)
    s.initialize()
    for _ in range(20):
        s.step(s.time_step())
    d = s.particles.to_numpy()
    return d["position"][np.argsort(d["id"])]


def test_beta_scale_scales_the_dissipation():
    """beta_scale 0 on c0 is the run with no dissipation, zhang at eta = 0 (to round-off: the
    compiler contracts P*'s sum differently without the beta term; zhang eta 3 moves the particles
    by 3e-2 dp); zhang eta 1 scaled by 2 is zhang eta 2, to the bit, where no pair reaches the cap
    (2 (U_l - U_r) < c0 on the paper's jets)."""
    assert np.abs(_jets_final("c0", 3.0, 0.0) - _jets_final("zhang", 0.0, 1.0)).max() < 1e-12 * 0.04
    # relative's beta (eq. R1) acts in the pair loop: without it the particles end elsewhere (at the
    # Poiseuille golden's tolerance it is close to no dissipation at all)
    assert np.abs(_jets_final("relative", 3.0, 1.0) - _jets_final("relative", 3.0, 0.0)).max() > 1e-8 * 0.04
    assert np.array_equal(_jets_final("zhang", 1.0, 2.0), _jets_final("zhang", 2.0, 1.0))
    assert not np.array_equal(_jets_final("zhang", 1.0, 1.0), _jets_final("zhang", 2.0, 1.0))


def _poiseuille_centre_excess(viscous_regularisation, dp=0.04, t_end=1.0):
    """The mean error (u - u_exact)/U_max over |y - H/2| < H/4 of a Poiseuille run with no beta
    dissipation (--beta-scale 0)."""
    import tempfile
    from poiseuille import Poiseuille
    from taichi_sph.engine.solver import Solver
    args = types.SimpleNamespace(dp=dp, c0=10.0, h_factor=2.0, beta="c0", eta=3.0, muscl=False, cfl=0.25,
                                 beta_stats=False, integrator="midpoint")
    scene = Poiseuille()
    cfg, x, v, rho, kind = scene.build(args)
    cfg.beta_scale, cfg.viscous_regularisation = 0.0, viscous_regularisation
    s = Solver(cfg.validate(), x, v, rho, kind)
    s.out_dir = tempfile.mkdtemp(prefix="budget_")
    assert s.initialize()[0] == 0 and s.advance(t_end)[0] == 0
    scene.summarize(s, s.particles.to_numpy())
    e = B.read_profile(os.path.join(s.out_dir, "error_profile.csv"), dp)
    centre = [v for k, v in e.items() if abs((k + 0.5) * dp - 0.5) < 0.25]
    return sum(centre) / len(centre)


def test_the_viscous_regularisation_weakens_the_laplacian():
    """Morris's r^2 + 0.01 h^2 makes the discrete Laplacian of the parabola about 1.5 % weak, at
    any dp (h = 2 dp): the centre of the channel, where nothing else acts within t = 1 s, speeds up
    by 8 nu t (0.015)/H^2 = 1.2e-4 U_max (measured 1.16e-4 to 1.21e-4 from dp 0.04 to 0.005);
    with 1e-6 h^2 it stays within 1e-5."""
    assert _poiseuille_centre_excess(0.01) == pytest.approx(1.21e-4, rel=0.1)
    assert abs(_poiseuille_centre_excess(1e-6)) < 1e-5


# ------------------------------------------------------------------ the frame study's table
def test_frame_table_compares_each_moving_run_with_its_run_at_rest():
    import frame_study
    specs = [s for s in frame_study.frame_specs(study_matrix.spec) if s["beta"] in ("c0", "new")]
    assert {tuple(s["frame_velocity"] or ()) for s in specs if s["scene"] == "jet_impact"} == \
        {(), (0.5, 0.0), (0.0, 0.5), (2.0, 0.0)}
    cmd = study.command(next(s for s in specs if s["frame_velocity"] == [0.0, 0.5]), "out", 1)
    assert cmd[cmd.index("--frame-velocity") + 1:cmd.index("--frame-velocity") + 3] == ["0.0", "0.5"]
    assert float(cmd[cmd.index("--dt") + 1]) == 4e-4
    rows, states = [], {}
    for s in specs:
        folder = study.run_id(s)
        moved = 0.0 if s["beta"] == "c0" or s["frame_velocity"] is None else 1e-3 * s["frame_velocity"][0] + 1e-4
        states[folder] = (np.array([[0.0, 0.0], [1.0, moved * s["dp"]]]), np.array([[0.0, 0.0], [0.0, moved]]))
        rows.append(dict({k: s.get(k) for k in study.RUN_KEYS}, groups="frame", folder=folder, status="completed",
                         l2_error=1e-3 * (1 + moved)))
    table = frame_study.frame_table(rows, "/nowhere", state=lambda path: states[os.path.basename(path)])
    assert len(table) == 2 * (3 + 2)  # c0 and new, three frames of the jets and two of the channel
    by = {(t["scene"], t["beta"], t["w"]): t for t in table}
    assert by["jet_impact", "c0", (2.0, 0.0)]["dx_max"] == 0.0
    assert by["jet_impact", "new", (2.0, 0.0)]["dx_max"] == pytest.approx(2.1e-3)
    assert by["jet_impact", "new", (0.0, 0.5)]["dx_rms"] == pytest.approx(1e-4 / math.sqrt(2))
    assert by["poiseuille", "new", (0.5, 0.0)]["l2_ratio"] == pytest.approx(1 + 6e-4)
    text = "\n".join(frame_study.frame_section(rows, "/nowhere", md_table,
                                               state=lambda path: states[os.path.basename(path)]))
    assert "| jet_impact | new | FO | (2, 0) | 2.10e-03 |" in text
