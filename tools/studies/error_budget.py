#!/usr/bin/env python3
"""The Poiseuille error budget (docs/studies.md, "The Poiseuille error budget"): the L2 error of
each beta configuration split into its sources, each measured by a run that removes one source
with everything else kept, never fitted to the total.

A source's part is a velocity-error profile, e_k(y) = e_run(y) - e_without_k(y) (over U_max,
averaged along x: the flow is uniform in x), so that the parts of one run are signed profiles
that add up to its error where the sources do not interact:
  beta          the dissipative part of eq. (2):    the scheme   - the scheme with --beta-scale 0
  viscous       Morris's r^2 + 0.01 h^2:            beta off     - beta off, --viscous-regularisation 1e-6
  time step     the CFL number:                     beta off     - beta off, CFL halved
  compressibility  the sound speed:                 beta off     - beta off, c0 doubled (at the same
                CFL number this halves dt as well: the time-step part, measured alone, is the bound)
  walls, kernel what is left with beta, the regularisation, dt and compressibility all removed
                (the run with all four knobs), split into the rows within the kernel support 2h of
                a wall and the interior
The contribution of a part to the total is its projection on the total error profile,
<e_k, e>/|e| (same units as L2); the contributions add up to the L2 error exactly when the parts
add up to the error profile, so their sum against the measured L2 measures what the split misses
(the sources' interactions).

The numerical viscosity of beta is read from the centre of the channel, where the flow is the
parabola u = 4 U y (H - y)/H^2 and a viscosity nu_num adds du/dt = -8 nu_num U / H^2 over the run:
nu_num = -(e_beta at the centre) H^2 / (8 t) (the mean of e_beta over |y - H/2| < H/4).

The floor removed: the walls' part comes from Adami's mirrored wall velocity, which puts the no-slip
wall where the fluid's kernel-weighted centroid seen by a wall particle is, not where the wall is
(docs/scheme.md §7), and the viscous part from Morris's regularisation, a constant relative error of
the Laplacian whatever dp. The same configurations run again with both removed, the linearly
extrapolated walls (--wall-noslip linear) and --viscous-regularisation 1e-6 (WALL_CONFIGS: c0 with
its dissipation off, zhang eta = 1, new, relative), give each beta's own order (walls_section).

The runs are study specs (group "budget"); tools/studies/report.py runs them with the rest of its
matrix and writes the budget's tables (report section "Poiseuille error budget").
"""
import csv
import math
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path

NO_VISCOUS_REGULARISATION = 1e-6  # Morris's eps in r^2 + eps h^2, small enough to remove it (1e-4 of its size)
# The configurations the budget splits, (beta, eta); eta is zhang's alone.
CONFIGS = (("c0", None), ("zhang", 0.1), ("zhang", 1.0), ("zhang", 3.0), ("new", None), ("relative", None))
# knob runs: name -> the spec's knobs, on beta = c0 with the dissipation off (beta_scale 0, any beta
# kind would do; the kind is compiled in)
KNOB_RUNS = {
    "beta_off": {},
    "no_regularisation": {"viscous_regularisation": NO_VISCOUS_REGULARISATION},
    "cfl_half": {"cfl_factor": 0.5},
    "c0_double": {"c0_factor": 2.0},
    "all_off": {"viscous_regularisation": NO_VISCOUS_REGULARISATION, "cfl_factor": 0.5, "c0_factor": 2.0},
}
PARTS = ("beta", "viscous", "time step", "compressibility", "walls", "kernel")
# the configurations run with the floor removed (linear walls, eps 1e-6): (beta, eta, beta_scale)
WALL_CONFIGS = (("c0", None, 0.0), ("zhang", 1.0, None), ("new", None, None), ("relative", None, None))
LINEAR_WALLS = "linear"
TARGET_DPS = (0.02, 0.01, 0.005)  # the resolutions the order target is stated over (the full matrix's)
POISEUILLE_CFL, POISEUILLE_C0, H = 0.25, 10.0, 1.0  # the scene's defaults (scenes/poiseuille.py)


def knob_spec(spec, dp, muscl, t_end, name):
    """The study spec of one knob run (spec: study_matrix.spec)."""
    k = KNOB_RUNS[name]
    extra = {}
    if "cfl_factor" in k:
        extra["cfl"] = POISEUILLE_CFL * k["cfl_factor"]
    if "c0_factor" in k:
        extra["c0"] = POISEUILLE_C0 * k["c0_factor"]
    if "viscous_regularisation" in k:
        extra["viscous_regularisation"] = k["viscous_regularisation"]
    return spec("poiseuille", dp, "c0", t_end=t_end, muscl=muscl, beta_scale=0.0, groups=["budget"], **extra)


def walls_spec(spec, dp, muscl, t_end, beta, eta, beta_scale):
    """A WALL_CONFIGS run: linear walls and no viscous regularisation."""
    return spec("poiseuille", dp, beta, t_end=t_end, muscl=muscl, eta=eta if eta is not None else 3.0,
                beta_scale=beta_scale, viscous_regularisation=NO_VISCOUS_REGULARISATION, wall_noslip=LINEAR_WALLS,
                groups=["budget"])


def budget_specs(spec, dps, t_end=1.0, muscls=(False, True)):
    """The knob runs of the budget and the WALL_CONFIGS runs at every dp (the configurations' own
    runs are the convergence and eta groups' runs of the matrix)."""
    return ([knob_spec(spec, dp, m, t_end, name) for dp in dps for m in muscls for name in KNOB_RUNS]
            + [walls_spec(spec, dp, m, t_end, *c) for dp in dps for m in muscls for c in WALL_CONFIGS])


# ------------------------------------------------------------------ profiles
def read_profile(path, dp):
    """{row index: mean u_error_over_umax of the row} of a run's error_profile.csv (row = y / dp,
    rounded), or None."""
    try:
        with open(path) as f:
            sums, counts = {}, {}
            for r in csv.DictReader(f):
                k = int(round(float(r["y_m"]) / dp - 0.5))
                sums[k] = sums.get(k, 0.0) + float(r["u_error_over_umax"])
                counts[k] = counts.get(k, 0) + 1
    except (OSError, KeyError, ValueError):
        return None
    return {k: sums[k] / counts[k] for k in sums} or None


def l2(e):
    return math.sqrt(sum(v * v for v in e.values()) / len(e))


def minus(a, b):
    return {k: a[k] - b[k] for k in a if k in b}


def split_parts(total, beta_off, knobs, dp, h):
    """{part: profile} of one configuration: total and beta_off profiles, knobs {name: profile}
    of the knob runs (KNOB_RUNS); h the smoothing length [m]."""
    rest = knobs["all_off"]
    rows = max(rest) + 1  # rows 0 .. rows-1 across the channel
    near = {k for k in rest if min(k + 0.5, rows - k - 0.5) * dp < 2.0 * h}
    return {
        "beta": minus(total, beta_off),
        "viscous": minus(beta_off, knobs["no_regularisation"]),
        "time step": minus(beta_off, knobs["cfl_half"]),
        "compressibility": minus(beta_off, knobs["c0_double"]),
        "walls": {k: (v if k in near else 0.0) for k, v in rest.items()},
        "kernel": {k: (0.0 if k in near else v) for k, v in rest.items()},
    }


def contribution(part, total):
    """The part's projection on the total error profile, <e_k, e>/|e|, in L2 units."""
    keys = [k for k in total if k in part]
    norm = math.sqrt(sum(total[k] ** 2 for k in keys) / len(keys))
    return sum(part[k] * total[k] for k in keys) / len(keys) / norm if norm > 0 else float("nan")


def numerical_viscosity(beta_part, dp, t_end):
    """nu_num [m^2/s] from the centre of the channel (module docstring)."""
    rows = max(beta_part) + 1
    centre = [v for k, v in beta_part.items() if abs((k + 0.5) * dp - H / 2) < H / 4]
    return -(sum(centre) / len(centre)) * H * H / (8.0 * t_end) if centre else float("nan")


def fitted_order(dps, values):
    """Least-squares slope of log |value| against log dp, or nan."""
    pts = [(math.log(d), math.log(abs(v))) for d, v in zip(dps, values) if v and math.isfinite(v) and v != 0]
    if len(pts) < 2:
        return float("nan")
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else float("nan")


# ------------------------------------------------------------------ from the study's rows
def _flag(v):
    """A run row's boolean, typed (results.json) or as results.csv writes it ("True"/"False")."""
    return v.strip().lower() in ("true", "1", "yes") if isinstance(v, str) else bool(v)


def _key(r):
    return (float(r["dp"]), _flag(r["muscl"]))


def budget_table(rows, root):
    """One dict per (configuration, MUSCL, dp) whose runs all completed: L2, each part's L2 and
    contribution, their sum, nu_num."""
    done = [r for r in rows if r.get("scene") == "poiseuille" and r.get("status") == "completed"
            and r.get("wall_noslip") in (None, "", "mirror")]  # the scheme's walls (walls_table: the linear ones)
    knob_rows = {}
    for r in done:
        if "budget" in (r.get("groups") or "").split():
            for name, k in KNOB_RUNS.items():
                want_c0 = POISEUILLE_C0 * k.get("c0_factor", 1.0)
                want_cfl = POISEUILLE_CFL * k.get("cfl_factor", 1.0)
                want_eps = k.get("viscous_regularisation")
                if (math.isclose(float(r.get("c0") or POISEUILLE_C0), want_c0)
                        and math.isclose(float(r.get("cfl") or POISEUILLE_CFL), want_cfl)
                        and (r.get("viscous_regularisation") is None) == (want_eps is None)):
                    knob_rows[_key(r) + (name,)] = r
    out = []
    for r in done:
        if (r.get("beta_scale") is not None or r.get("cfl") is not None or r.get("viscous_regularisation") is not None
                or r.get("dt") is not None or r.get("frame_velocity") is not None
                or r.get("c0") not in (None, POISEUILLE_C0, str(POISEUILLE_C0))):
            continue
        eta = float(r["eta"]) if r["beta"] == "zhang" else None
        if (r["beta"], eta) not in CONFIGS or not all(_key(r) + (n,) in knob_rows for n in KNOB_RUNS):
            continue
        dp, t_end = float(r["dp"]), float(r["t_end"])
        prof = lambda row: read_profile(os.path.join(root, row["folder"], "error_profile.csv"), dp)  # noqa: E731
        total = prof(r)
        knobs = {n: prof(knob_rows[_key(r) + (n,)]) for n in KNOB_RUNS}
        if total is None or any(v is None for v in knobs.values()):
            continue
        parts = split_parts(total, knobs["beta_off"], knobs, dp, 2.0 * dp)
        contrib = {p: contribution(e, total) for p, e in parts.items()}
        out.append({"beta": r["beta"], "eta": eta, "muscl": _flag(r["muscl"]), "dp": dp, "l2": l2(total),
                    "l2_reported": float(r["l2_error"]) if r.get("l2_error") is not None else None,
                    "parts_l2": {p: l2(e) for p, e in parts.items()}, "contribution": contrib,
                    "sum": sum(contrib.values()), "nu_num": numerical_viscosity(parts["beta"], dp, t_end)})
    out.sort(key=lambda b: (b["muscl"], CONFIGS.index((b["beta"], b["eta"])), -b["dp"]))
    return out


def config_name(b):
    return b["beta"] + (f" η={b['eta']:g}" if b["eta"] is not None else "") + (" MUSCL" if b["muscl"] else "")


def _g(v, fmt="{:.2e}"):
    return "—" if v is None or not math.isfinite(v) else fmt.format(v)


def budget_section(rows, root, md_table):
    """The report's lines for the budget (md_table(header, body) renders a table)."""
    table = budget_table(rows, root)
    L = ["## Poiseuille error budget", ""]
    if not table:
        return L + ["_no budget runs (the matrix's group \"budget\")_", ""]
    L.append("The L2 error of (u − u_exact)/U_max at t_end split into its sources, each measured by a run that removes "
             "that source alone (tools/studies/error_budget.py says how). Each part's column is its contribution, the "
             "projection of its error profile on the total's (signed; in L2 units); *sum* is their sum and *sum/L2* how "
             "much of the measured L2 they account for. *walls* and *kernel* are the error left when the dissipation, "
             "the viscous regularisation, the time step and the compressibility are all removed, within 2h of a wall "
             "and in the interior.")
    L.append("")
    L.append(md_table(["configuration", "dp [m]", "L2", *PARTS, "sum", "sum/L2"],
                      [[config_name(b), f"{b['dp']:g}", _g(b["l2"])] + [_g(b["contribution"][p]) for p in PARTS]
                       + [_g(b["sum"]), _g(b["sum"] / b["l2"], "{:.2f}")] for b in table]))
    L.append("")
    groups = {}
    for b in table:
        groups.setdefault(config_name(b), []).append(b)
    L.append("Observed orders (least-squares slope of log L2 against log dp) of the total and of each part's own L2, "
             "and the numerical viscosity of β read from the channel's centre, ν_num = −e_β(centre) H²/(8 t), "
             "with its order in dp:")
    L.append("")
    body = []
    for name, bs in groups.items():
        dps = [b["dp"] for b in bs]
        body.append([name, ", ".join(f"{d:g}" for d in dps), _g(fitted_order(dps, [b["l2"] for b in bs]), "{:.2f}")]
                    + [_g(fitted_order(dps, [b["parts_l2"][p] for b in bs]), "{:.2f}") for p in PARTS]
                    + [", ".join(_g(b["nu_num"]) for b in bs),
                       _g(fitted_order(dps, [b["nu_num"] for b in bs]), "{:.2f}")])
    L.append(md_table(["configuration", "dp [m]", "L2 order", *(f"{p} order" for p in PARTS),
                       "ν_num [m²/s]", "ν_num order"], body))
    L.append("")
    return L


def walls_table(rows):
    """{(config name, muscl): [(dp, L2), ...] by dp} of the completed WALL_CONFIGS runs."""
    out = {}
    for r in rows:
        if (r.get("scene") != "poiseuille" or r.get("status") != "completed" or r.get("wall_noslip") != LINEAR_WALLS
                or r.get("l2_error") in (None, "")):
            continue
        eta = float(r["eta"]) if r["beta"] == "zhang" else None
        scale = float(r["beta_scale"]) if r.get("beta_scale") not in (None, "") else None
        if (r["beta"], eta, scale) not in WALL_CONFIGS:
            continue
        name = r["beta"] + (f" η={eta:g}" if eta is not None else "") + (" (β off)" if scale == 0.0 else "")
        out.setdefault((name, _flag(r["muscl"])), []).append((float(r["dp"]), float(r["l2_error"])))
    return {k: sorted(v, reverse=True) for k, v in out.items()}


def walls_claims(table, muscl=False):
    """The order target of a coefficient-free beta with the floor removed, for `relative`: its
    least-squares order, and its L2 against new's at the coarsest dp and zhang eta = 1's at the
    finest (None where a run is missing)."""
    rel, new, zh = (dict(table.get((n, muscl), [])) for n in ("relative", "new", "zhang η=1"))
    if len(rel) < 2:
        return None
    dps = sorted(rel, reverse=True)
    coarse, fine = dps[0], dps[-1]
    return {"order": fitted_order(dps, [rel[d] for d in dps]), "dps": dps, "coarse_dp": coarse, "fine_dp": fine,
            "vs_new_coarse": rel[coarse] / new[coarse] if coarse in new else None,
            "vs_zhang1_fine": rel[fine] / zh[fine] if fine in zh else None}


def walls_section(rows, md_table):
    """The report's lines for the runs with the floor removed."""
    table = walls_table(rows)
    if not table:
        return []
    L = ["### With the floor removed: linear walls, no regularisation", "",
         "The same β configurations with the no-slip walls extrapolated linearly through the wall "
         "(`--wall-noslip linear`, docs/scheme.md §7) and `--viscous-regularisation 1e-6`; L2 of (u − u_exact)/U_max "
         "at t_end and the least-squares order over the dp listed:", ""]
    body = []
    for (name, muscl), pts in sorted(table.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        dps = [d for d, _ in pts]
        body.append([name + (" MUSCL" if muscl else ""), ", ".join(f"{d:g}" for d in dps),
                     ", ".join(_g(v) for _, v in pts), _g(fitted_order(dps, [v for _, v in pts]), "{:.2f}")])
    L += [md_table(["configuration", "dp [m]", "L2", "order"], body), ""]
    for muscl in (False, True):
        c = walls_claims(table, muscl)
        if c is None:
            continue
        what = "MUSCL" if muscl else "first order"
        verdict = ("holds" if c["order"] >= 1.8 else "missed") if c["dps"] == list(TARGET_DPS) else \
            "judged over dp 0.02, 0.01, 0.005: --full"
        L.append(f"- relative, {what}: order {_g(c['order'], '{:.2f}')} (target ≥ 1.8: "
                 f"{verdict}); L2 / new's at dp {c['coarse_dp']:g}: "
                 f"{_g(c['vs_new_coarse'], '{:.2f}')}; L2 / zhang η=1's at dp {c['fine_dp']:g}: "
                 f"{_g(c['vs_zhang1_fine'], '{:.2f}')} (≤ 1: no higher)")
    L.append("")
    return L


if __name__ == "__main__":
    from script_help import module_help
    module_help(__doc__, "tools/studies/report.py runs the budget with its matrix")
