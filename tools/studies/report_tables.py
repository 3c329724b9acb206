#!/usr/bin/env python3
"""The Markdown of the study report (tools/studies/report.py): cell formatting, lookups of the run rows
(tools/studies/study.py's run_matrix rows) that the tables and the paper checks (tools/studies/paper_checks.py)
share, and the report's tables.
"""
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path
import math

import figures as F


# ------------------------------------------------------------------ formatting
def md_table(headers, rows):
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for row in rows:
        lines.append("| " + " | ".join(str(c).replace("|", "\\|").replace("\n", " ") for c in row) + " |")
    return "\n".join(lines)


def fe(x, spec=".3e"):
    v = F.num(x)
    return "—" if v is None else format(v, spec)


def fg(x, spec=".3g"):
    return fe(x, spec)


def metric_cell(r, key, spec=".3e"):
    """The value, or the run's status when it has none (never a blank for a failed run)."""
    if r is None:
        return "—"
    v = F.num(r.get(key))
    if r.get("status") == "completed" and v is not None:
        return format(v, spec)
    if v is not None:  # unstable runs may still carry a value
        return f"{format(v, spec)} ({F.status_text(r)})"
    return F.status_text(r)



# ------------------------------------------------------------------ row lookups
def poiseuille_index(rows):
    """{(dp, beta, eta or None, muscl): row} of the Poiseuille convergence and eta rows."""
    idx = {}
    for r in F.tagged(rows, "convergence", "eta"):
        if r.get("scene") == "poiseuille":
            idx[(F.num(r.get("dp")), r.get("beta"), F.eta_of(r), F.flag(r.get("muscl")))] = r
    return idx


def main_eta(idx):
    """The eta of the zhang convergence runs (3 by default)."""
    etas = sorted({k[2] for k, r in idx.items() if k[1] == "zhang" and "convergence" in F.groups(r)})
    return etas[0] if etas else 3.0


def l2_of(idx, dp, beta, muscl, eta=None, key="l2_error"):
    r = idx.get((dp, beta, eta if beta == "zhang" else None, muscl))
    if r is None or r.get("status") != "completed":
        return None
    return F.num(r.get(key))


def dps_of(idx):
    return sorted({k[0] for k in idx if k[0] is not None}, reverse=True)


def jet_rows(rows):
    return [r for r in rows if r.get("scene") == "jet_impact" and ("jets" in F.groups(r) or F.hard_case_of(r))]


# ------------------------------------------------------------------ tables
def l2_table(idx, key="l2_error"):
    e3 = main_eta(idx)
    cols = [(m, b) for m in (False, True) for b in F.BETAS]
    head = ["dp [m]"] + [f"{F.beta_label(b, e3 if b == 'zhang' else None)} {'MUSCL' if m else 'FO'}" for m, b in cols]
    body = []
    for dp in dps_of(idx):
        cells = [f"{dp:g}"]
        for m, b in cols:
            cells.append(metric_cell(idx.get((dp, b, e3 if b == "zhang" else None, m)), key))
        body.append(cells)
    return md_table(head, body)


def orders_table(orders):
    body = []
    for o in orders:
        body.append([o["label"], f"{o['order']:.2f}" if math.isfinite(o["order"]) else "—",
                     f"{o['points']} of {o['runs']}", ", ".join(f"{d:g}" for d in o["dps"]) or "—",
                     "; ".join(o["missing"]) or "—"])
    return md_table(["configuration", "observed order (slope of log L2 vs log dp)", "completed runs",
                     "dp used", "not used"], body)


COEFFICIENT_FREE = ("new", "relative")  # the betas with no eta, beside zhang's etas in the eta table


def eta_table(idx):
    """L2 of zhang at each eta, and of the coefficient-free betas beside them, per dp."""
    etas = sorted({k[2] for k in idx if k[1] == "zhang" and k[2] is not None})
    cols = [(m, "zhang", e) for m in (False, True) for e in etas]
    cols += [(m, b, None) for m in (False, True) for b in COEFFICIENT_FREE
             if any(k[1] == b and k[3] == m for k in idx)] if etas else []
    head = ["dp [m]"] + [(f"η={e:g}" if b == "zhang" else b) + f" {'MUSCL' if m else 'FO'}" for m, b, e in cols]
    body = [[f"{dp:g}"] + [metric_cell(idx.get((dp, b, e, m)), "l2_error") for m, b, e in cols]
            for dp in dps_of(idx)]
    return md_table(head, body), etas


def jets_table(rows):
    runs = sorted(F.tagged([r for r in rows if r.get("scene") == "jet_impact"], "jets"), key=F.sort_key)
    body = [[F.config_label(r), fg(r.get("dp")), F.status_text(r), fg(r.get("time_reached"), ".4g"),
             metric_cell(r, "max_pressure_nondim", ".4f"), metric_cell(r, "peak_pressure_nondim", ".4f"),
             fg(r.get("peak_time"), ".4g")] for r in runs]
    return md_table(["configuration", "dp [m]", "status", "time reached [s]", "max p/(ρ0 c0 U) at t_end",
                     "peak p/(ρ0 c0 U) over the run", "peak time [s]"], body)


def stability_map_table(rows):
    """The stability maps as a table: one row a configuration, one column a hard case, each cell
    the verdict, the clumped fraction and E/E0 at t_end (and degraded_at / the failure time)."""
    cells, cases, configs = F.map_cells(rows)
    if not cases:
        return "_no stability runs_"
    body = []
    for c in configs:
        line = [F.configuration_label(c)]
        for case in cases:
            r = cells[case].get(c)
            if r is None:
                line.append("—")
                continue
            v = F.verdict_of(r)
            at = F.num(r.get("degraded_at"))
            extra = f" from {at:.3g} s" if v == "degraded" and at is not None else ""
            line.append(f"**{v}**{extra}: {F.cell_text(r)}" if v not in ("unstable", "failed") else
                        f"**{v}**: {F.cell_text(r)}")
        body.append(line)
    head = ["configuration"] + [F.case_title(case, list(cells[case].values())) for case in cases]
    return md_table(head, body)


def stability_counts(rows):
    """{case: {verdict: count}} of the stability maps."""
    cells, cases, _ = F.map_cells(rows)
    return {case: {v: sum(1 for r in cells[case].values() if F.verdict_of(r) == v)
                   for v in ("clean", "degraded", "unstable", "failed")} for case in cases}


def cost_table(rows):
    runs = sorted(F.tagged(rows, "cost"), key=F.sort_key)
    ratios = {(o["scene"], o["dp"], o["beta"], o["eta"]): o for o in F.muscl_cost_ratios(runs)}
    body = []
    for r in runs:
        o = ratios.get((r.get("scene"), F.num(r.get("dp")), r.get("beta"), F.eta_of(r)))
        ratio = f"{o['per_step']:.2f}× (total {fg(o['total'], '.2f')}×)" if o and F.flag(r.get("muscl")) else "—"
        body.append([r.get("scene"), fg(r.get("dp")), F.config_label(r), F.status_text(r), r.get("particles") or "—",
                     r.get("steps") or "—", fg(r.get("wall_seconds"), ".1f"), fg(r.get("compile_seconds"), ".1f"),
                     fg(r.get("compute_seconds"), ".2f"), fg(r.get("particle_steps_per_second")), ratio])
    return md_table(["scene", "dp [m]", "configuration", "status", "particles", "steps", "wall [s]",
                     "compile [s]", "compute [s]", "particle-steps/s", "MUSCL / FO cost per particle-step"], body)


def pareto_table(rows):
    pts = F.speed_error_points(rows)
    front = F.pareto_front([(t, e) for _, t, e in pts])
    body = [[F.config_label(pts[i][0]), fg(pts[i][0].get("dp")), f"{pts[i][1]:.3g}", f"{pts[i][2]:.3e}"]
            for i in front]
    return md_table(["configuration", "dp [m]", "compute s per physical s", "L2"], body), len(pts)


def all_runs_table(rows):
    body = []
    for r in rows:
        if r.get("scene") == "poiseuille":
            metric = metric_cell(r, "l2_error")
        elif r.get("scene") == "dam_break":
            metric = metric_cell(r, "front_deviation_max", ".2%")
        else:
            metric = metric_cell(r, "max_pressure_nondim", ".4f")
        body.append([r.get("id"), r.get("groups") if isinstance(r.get("groups"), str) else " ".join(r.get("groups") or ()),
                     r.get("status") or "failed", metric, fg(r.get("time_reached"), ".4g"), r.get("steps") or "—",
                     fg(r.get("wall_seconds"), ".1f"), r.get("reason") or "—"])
    return md_table(["run", "groups", "status", "L2 (Poiseuille) / max p at t_end (jets) / largest front deviation "
                     "(dam break)", "time reached [s]",
                     "steps", "wall [s]", "reason"], body)


if __name__ == "__main__":
    from script_help import module_help
    module_help(__doc__, "tools/studies/report.py imports it")


# ------------------------------------------------------------------ the paper's claims, per resolution
# (a, b): "a's error is below b's"; a beta name with zhang's eta as (beta, eta)
RESOLUTION_CLAIMS = ((("new", None), ("zhang", 3.0)), (("new", None), ("zhang", 1.0)),
                     (("relative", None), ("new", None)), (("relative", None), ("zhang", 1.0)))


def crossing_dp(dps, ratios):
    """The dp where the ratio b/a crosses 1 between two neighbouring resolutions (log-linear in
    both), or None; dps in decreasing order."""
    out = []
    for (d0, r0), (d1, r1) in zip(zip(dps, ratios), zip(dps[1:], ratios[1:])):
        if r0 and r1 and (r0 - 1) * (r1 - 1) < 0:
            t = math.log(r0) / (math.log(r0) - math.log(r1))
            out.append(math.exp(math.log(d0) + t * (math.log(d1) - math.log(d0))))
    return out


def claims_by_resolution_table(idx):
    """Each comparison a row: per dp the ratio (b's error / a's), the dps where a < b holds, and
    where the curves cross."""
    body = []
    dps = dps_of(idx)
    for (a, ea), (b, eb) in RESOLUTION_CLAIMS:
        for muscl in (False, True):
            for key, name in (("l2_error", "L2"), ("linf_error", "L∞")):
                pts = [(dp, l2_of(idx, dp, a, muscl, ea, key), l2_of(idx, dp, b, muscl, eb, key)) for dp in dps]
                pts = [(dp, va, vb) for dp, va, vb in pts if va and vb]
                if not pts:
                    continue
                ratios = [vb / va for _, va, vb in pts]
                holds = [f"{dp:g}" for (dp, _, _), r in zip(pts, ratios) if r > 1]
                cross = crossing_dp([p[0] for p in pts], ratios)
                body.append([f"{F.beta_label(a, ea)} below {F.beta_label(b, eb)}", name, "MUSCL" if muscl else "FO",
                             ", ".join(f"{p[0]:g}: {r:.2f}" for p, r in zip(pts, ratios)),
                             ", ".join(holds) or "none", ", ".join(f"{c:.3g}" for c in cross) or "—"])
    if not body:
        return "_no Poiseuille runs to compare_"
    return md_table(["claim", "error", "scheme", "per dp: second's error / first's", "holds at dp [m]",
                     "curves cross at dp [m]"], body)
