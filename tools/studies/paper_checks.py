#!/usr/bin/env python3
"""Automatic checks of the paper's claims on the study's runs (tools/studies/report.py): each check is
{"claim", "verdict", "numbers"}, the verdict HOLDS, DOES NOT HOLD, or CANNOT BE CHECKED when the
matrix has no (completed) runs for it. The thresholds below turn the paper's words into numbers.
"""
import math
import os
import statistics
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path

import figures as F
from report_tables import dps_of, fe, jet_rows, l2_of, main_eta, poiseuille_index

MUCH_LARGER = 5.0      # "much larger": at least this factor
ORDER_OF_MAGNITUDE = 3.0  # "about one order of magnitude smaller": at least this factor
SIMILAR = 2.0          # "similar": within this factor
MUSCL_COST = (2.0, 4.0)  # "about 3x": the median ratio within this range
ORDER_MARGIN = 0.1     # "converges slower": observed order lower by more than this
HOLDS, FAILS, UNCHECKED = "HOLDS", "DOES NOT HOLD", "CANNOT BE CHECKED"


# ------------------------------------------------------------------ the paper's claims
def check(claim, verdict, numbers):
    return {"claim": claim, "verdict": verdict, "numbers": numbers}


def _ratio_check(claim, idx, dps, pairs, test, describe):
    """For each dp: values of `pairs` [(name, beta, muscl, eta)], test(values) -> bool."""
    parts, results, missing = [], [], []
    for dp in dps:
        vals = {name: l2_of(idx, dp, b, m, e) for name, b, m, e in pairs}
        if any(v is None for v in vals.values()):
            missing.append(f"dp={dp:g} ({', '.join(n for n, v in vals.items() if v is None)} missing or not completed)")
            continue
        ok = test(vals)
        results.append(ok)
        parts.append(f"dp={dp:g}: {describe(vals)} {'✓' if ok else '✗'}")
    if missing:
        parts.append("not comparable: " + "; ".join(missing))
    if not results:
        return check(claim, UNCHECKED, "; ".join(parts) or "no data")
    return check(claim, HOLDS if all(results) else FAILS, "; ".join(parts))


def paper_checks(rows, root):
    idx = poiseuille_index(rows)
    dps = dps_of(idx)
    e3 = main_eta(idx)
    out = []

    def l2s(vals):
        return ", ".join(f"{k} {v:.2e}" for k, v in vals.items())

    out.append(_ratio_check(
        f"β = c0 error much larger (≥ {MUCH_LARGER:g}×) than zhang and new at every dp, without MUSCL",
        idx, dps, [("c0", "c0", False, None), ("zhang", "zhang", False, e3), ("new", "new", False, None)],
        lambda v: v["c0"] >= MUCH_LARGER * v["zhang"] and v["c0"] >= MUCH_LARGER * v["new"],
        lambda v: f"c0/zhang = {v['c0'] / v['zhang']:.3g}, c0/new = {v['c0'] / v['new']:.3g}"))
    out.append(_ratio_check(
        "new more accurate than zhang without MUSCL (lower L2 at every dp)",
        idx, dps, [("zhang", "zhang", False, e3), ("new", "new", False, None)],
        lambda v: v["new"] < v["zhang"],
        lambda v: f"{l2s(v)}, zhang/new = {v['zhang'] / v['new']:.3g}"))
    # Fig 1: max error of new about an order of magnitude below zhang's at the profiles' dp
    prof_dps = sorted({F.num(r.get("dp")) for r in F.tagged(rows, "profiles") if r.get("scene") == "poiseuille"})
    pdp = prof_dps[0] if prof_dps else None
    zl, nl = (l2_of(idx, pdp, b, False, e3, "linf_error") for b in ("zhang", "new"))
    claim = (f"new's maximum error about one order of magnitude below zhang's without MUSCL "
             f"(Linf ratio ≥ {ORDER_OF_MAGNITUDE:g}) at the profiles' dp")
    if zl is None or nl is None:
        out.append(check(claim, UNCHECKED, f"dp={pdp}: zhang Linf {fe(zl)}, new Linf {fe(nl)}"))
    else:
        out.append(check(claim, HOLDS if zl >= ORDER_OF_MAGNITUDE * nl else FAILS,
                         f"dp={pdp:g}: zhang Linf {zl:.3e}, new Linf {nl:.3e}, ratio {zl / nl:.3g}"))
    # Fig 4: c0 has a very low rate of convergence
    orders = {(o["muscl"], o["beta"], o["eta"]): o for o in F.convergence_orders(rows)}
    oc = orders.get((False, "c0", None), {}).get("order", float("nan"))
    oz = orders.get((False, "zhang", e3), {}).get("order", float("nan"))
    on = orders.get((False, "new", None), {}).get("order", float("nan"))
    claim = f"β = c0 converges slowest without MUSCL (lowest observed order, by more than {ORDER_MARGIN:g})"
    nums = f"orders: c0 {oc:.2f}, zhang {oz:.2f}, new {on:.2f}"
    if any(math.isnan(o) for o in (oc, oz, on)):
        out.append(check(claim, UNCHECKED, nums + " (needs ≥ 2 completed dp each)"))
    else:
        out.append(check(claim, HOLDS if oc < min(oz, on) - ORDER_MARGIN else FAILS, nums))
    out.append(_ratio_check(
        "MUSCL reduces β = c0's error (lower L2 with MUSCL at every dp)",
        idx, dps, [("FO", "c0", False, None), ("MUSCL", "c0", True, None)],
        lambda v: v["MUSCL"] < v["FO"], lambda v: f"{l2s(v)}, FO/MUSCL = {v['FO'] / v['MUSCL']:.3g}"))
    for beta in ("zhang", "new"):
        eta = e3 if beta == "zhang" else None
        out.append(_ratio_check(
            f"MUSCL improves the accuracy of {F.beta_label(beta, eta)} too (paper, Fig 3; lower L2 at every dp)",
            idx, dps, [("FO", beta, False, eta), ("MUSCL", beta, True, eta)],
            lambda v: v["MUSCL"] < v["FO"], lambda v: f"{l2s(v)}, FO/MUSCL = {v['FO'] / v['MUSCL']:.3g}"))
    out.append(_ratio_check(
        "with MUSCL, zhang and new still more accurate than β = c0 (at every dp)",
        idx, dps, [("c0", "c0", True, None), ("zhang", "zhang", True, e3), ("new", "new", True, None)],
        lambda v: v["zhang"] < v["c0"] and v["new"] < v["c0"],
        lambda v: f"c0/zhang = {v['c0'] / v['zhang']:.3g}, c0/new = {v['c0'] / v['new']:.3g}"))
    out.append(_ratio_check(
        f"with MUSCL, new and zhang are similar (L2 within {SIMILAR:g}× at every dp)",
        idx, dps, [("zhang", "zhang", True, e3), ("new", "new", True, None)],
        lambda v: max(v["zhang"] / v["new"], v["new"] / v["zhang"]) <= SIMILAR,
        lambda v: f"{l2s(v)}, zhang/new = {v['zhang'] / v['new']:.3g}"))
    # eta study
    for muscl in (False, True):
        etas = sorted({k[2] for k in idx if k[1] == "zhang" and k[3] == muscl and k[2] is not None})
        claim = ("zhang η = 0.1 gives the lowest L2 of the η study at every dp, "
                 + ("with MUSCL (not a claim of the paper, for comparison)" if muscl else "without MUSCL (paper, Fig 4)"))
        if 0.1 not in etas or len(etas) < 2:
            out.append(check(claim, UNCHECKED, f"η values run: {', '.join(f'{e:g}' for e in etas) or 'none'}"))
            continue
        out.append(_ratio_check(
            claim, idx, dps, [(f"η={e:g}", "zhang", muscl, e) for e in etas],
            lambda v: min(v, key=v.get) == "η=0.1",
            lambda v: f"lowest {min(v, key=v.get)} ({', '.join(f'{k} {x:.2e}' for k, x in v.items())})"))
    out.append(beta_range_check(rows, root))
    out += jet_checks(rows)
    out.append(cost_check(rows))
    return out


def beta_range_check(rows, root):
    """Fig 2: zhang's beta varies over a much broader range than new's (mean over the channel of
    max - min per particle row) at the profiles' dp without MUSCL; the MUSCL runs are shown too."""
    claim = ("β_zhang varies over a broader range than β_new across the channel without MUSCL (paper, Fig 2; "
             "mean of max − min per particle row, at the profiles' dp)")
    spans = {}
    for r in F.tagged(rows, "profiles"):
        if r.get("scene") != "poiseuille" or r.get("beta") not in ("zhang", "new"):
            continue
        prof = F.read_csv(os.path.join(F.run_dir(root, r), "beta_profile.csv"))
        if r.get("status") != "completed" or not prof or "beta_min_m_per_s" not in prof:
            continue
        b = F.bin_beta_profile(prof, F.num(r["dp"]))
        spans[(F.flag(r.get("muscl")), r["beta"])] = (sum(t[2] - t[1] for t in b) / len(b), max(t[2] for t in b))
    parts, results = [], []
    for muscl in (False, True):  # the paper's Fig 2 is first order: only that decides the verdict
        name = "with MUSCL (for comparison, not the paper's figure)" if muscl else "without MUSCL"
        z, n = spans.get((muscl, "zhang")), spans.get((muscl, "new"))
        if z is None or n is None:
            have = [b for b in ("zhang", "new") if (muscl, b) in spans]
            parts.append(f"{name}: not comparable (β statistics only for {', '.join(have) or 'none'})")
            continue
        if not muscl:
            results.append(z[0] > n[0])
        parts.append(f"{name}: mean span zhang {z[0]:.3g} m/s (max β {z[1]:.3g}), new {n[0]:.3g} m/s "
                     f"(max β {n[1]:.3g}) {'✓' if z[0] > n[0] else '✗'}")
    if not results:
        return check(claim, UNCHECKED, "; ".join(parts))
    return check(claim, HOLDS if all(results) else FAILS, "; ".join(parts))


def _run_list(rs):
    return ", ".join(f"{F.config_label(r)} [{F.case_of(r)}] {F.status_text(r)}" for r in rs) or "none"


STRONG_CASES = ("mach", "mach_fine")  # U/c0 = 0.25: the strongest impacts of the maps
VERDICT_RANK = {"clean": 0, "degraded": 1, "unstable": 2}


def _verdict_counts(rs):
    counts = {}
    for r in rs:
        v = F.verdict_of(r)
        counts[v] = counts.get(v, 0) + 1
    return ", ".join(f"{counts[v]} {v}" for v in ("clean", "degraded", "unstable", "failed") if v in counts) or "none"


def _median(values):
    vals = [v for v in values if v is not None]
    return statistics.median(vals) if vals else None


def stability_checks(rows):
    """The paper's two stability claims on the stability maps, each in the paper's sense (the run
    blows up: verdict unstable) and in the sense of the diagnostics (verdict degraded), and beta =
    c0's dissipation."""
    runs = [r for r in F.paper_scheme_runs(rows) if r.get("status") in F.FINISHED]  # shifting off
    out = []
    zhang = [r for r in runs if r.get("beta") == "zhang" and F.eta_of(r) is not None]
    low = [r for r in zhang if F.eta_of(r) < 1]
    high = [r for r in zhang if F.eta_of(r) >= 1]
    claim = "zhang with η < 1 is not safe on impacts, in the paper's sense: at least one η < 1 run of the maps goes unstable"
    if not low:
        out.append(check(claim, UNCHECKED, "no finished zhang run with η < 1 in the stability maps"))
    else:
        bad = [r for r in low if r.get("status") == "unstable"]
        out.append(check(claim, HOLDS if bad else FAILS,
                         f"η < 1: {_verdict_counts(low)} of {len(low)}; η ≥ 1: {_verdict_counts(high)} of {len(high)}"
                         + (f"; unstable: {_run_list(bad)}" if bad else "")))
    # the same claim read with the diagnostics: eta < 1 ends more clumped than eta >= 1, same case and scheme
    groups = {}
    for r in zhang:
        if r.get("status") != "completed":
            continue
        key = (F.hard_case_of(r), F.flag(r.get("muscl")), F.integrator_of(r))
        groups.setdefault(key, ([], []))[0 if F.eta_of(r) < 1 else 1].append(F.num(r.get("clumped_fraction")))
    pairs = [(k, _median(lo), _median(hi)) for k, (lo, hi) in groups.items() if _median(lo) is not None
             and _median(hi) is not None]
    claim = ("zhang with η < 1 is not safe on impacts, read with the diagnostics: it ends more clumped than η ≥ 1 "
             "(median clumped fraction at t_end, same case, MUSCL setting and integrator) in most comparisons")
    if not pairs:
        out.append(check(claim, UNCHECKED, "no case with completed zhang runs on both sides of η = 1"))
    else:
        worse = [p for p in pairs if p[1] > p[2]]
        txt = f"η < 1 more clumped in {len(worse)} of {len(pairs)}: " + "; ".join(
            f"{k[0]} {'MUSCL' if k[1] else 'FO'} {k[2]}: {100 * a:.1f}% vs {100 * b:.1f}%" for k, a, b in sorted(pairs))
        out.append(check(claim, HOLDS if 2 * len(worse) > len(pairs) else FAILS, txt))
    strong = [r for r in runs if F.hard_case_of(r) in STRONG_CASES]
    new = [r for r in strong if r.get("beta") == "new"]
    others = [r for r in strong if r.get("beta") != "new"]
    claim = "β = new stays stable on strong impacts (U/c0 = 0.25), in the paper's sense: no run unstable"
    if not new:
        out.append(check(claim, UNCHECKED, "no finished new run on the U/c0 = 0.25 cases"))
    else:
        unstable = [r for r in new if r.get("status") == "unstable"]
        out.append(check(claim, FAILS if unstable else HOLDS,
                         f"new: {_verdict_counts(new)} of {len(new)}; the other β: {_verdict_counts(others)} of {len(others)}"))
        claim = "β = new stays clean on strong impacts (U/c0 = 0.25): no run degraded (diagnostics' thresholds)"
        degraded = [r for r in new if F.verdict_of(r) != "clean"]
        med_new = _median(F.num(r.get("clumped_fraction")) for r in new if r.get("status") == "completed")
        med_oth = _median(F.num(r.get("clumped_fraction")) for r in others if r.get("status") == "completed")
        out.append(check(claim, FAILS if degraded else HOLDS,
                         f"{len(degraded)} of {len(new)} new runs not clean; median clumped fraction at t_end: new "
                         + (f"{100 * med_new:.1f}%" if med_new is not None else "—") + ", the other β "
                         + (f"{100 * med_oth:.1f}%" if med_oth is not None else "—")))
    # beta = c0 the most dissipative: lowest E/E0 of the betas at t_end, same case / MUSCL / integrator
    by = {}
    for r in runs:
        if r.get("status") == "completed" and F.num(r.get("energy_ratio")) is not None:
            key = (F.hard_case_of(r), F.flag(r.get("muscl")), F.integrator_of(r))
            by.setdefault(key, []).append(r)
    comps = [(k, rs) for k, rs in by.items() if any(r.get("beta") == "c0" for r in rs) and len(rs) > 1]
    claim = "β = c0 is the most dissipative on the stability maps (lowest E/E0 at t_end of the β, same case and scheme)"
    if not comps:
        out.append(check(claim, UNCHECKED, "no case with a completed c0 run and another β"))
    else:
        ok = []
        parts = []
        for k, rs in sorted(comps):
            c0 = min(F.num(r["energy_ratio"]) for r in rs if r.get("beta") == "c0")
            rest = min(F.num(r["energy_ratio"]) for r in rs if r.get("beta") != "c0")
            ok.append(c0 < rest)
            parts.append(f"{k[0]} {'MUSCL' if k[1] else 'FO'} {k[2]}: c0 {c0:.3f}, others ≥ {rest:.3f}")
        out.append(check(claim, HOLDS if all(ok) else FAILS, f"{sum(ok)} of {len(ok)}: " + "; ".join(parts)))
    return out


def jet_checks(rows):
    jets = jet_rows(rows)
    out = stability_checks(rows)
    # conclusion: MUSCL enhances stability -> no configuration worse (by verdict) with MUSCL than without
    pairs = {}
    for r in jets:
        if r.get("status") in F.FINISHED and F.hard_case_of(r) and F.shifting_of(r) == "none":
            key = (F.hard_case_of(r), r.get("beta"), F.eta_of(r), F.integrator_of(r))
            pairs.setdefault(key, {})[F.flag(r.get("muscl"))] = r
    both = [d for d in pairs.values() if True in d and False in d]
    claim = ("MUSCL does not make the jets less stable (no configuration of the maps with a worse verdict with MUSCL "
             "than without; paper's conclusion: MUSCL enhances stability)")
    if not both:
        out.append(check(claim, UNCHECKED, "no first-order / MUSCL pair of finished stability runs"))
    else:
        worse, better = [], []
        for d in both:
            fo, mu = VERDICT_RANK.get(F.verdict_of(d[False]), 1), VERDICT_RANK.get(F.verdict_of(d[True]), 1)
            if mu != fo:
                (worse if mu > fo else better).append(d[True])
        txt = (f"{len(both)} pairs: MUSCL better verdict in {len(better)}, worse in {len(worse)}"
               + (f" ({_run_list(worse)})" if worse else ""))
        out.append(check(claim, FAILS if worse else HOLDS, txt))
    # Figs 6/7: c0 extremely dissipative on the jets; proxy: the lowest peak pressure of the impact
    main = [r for r in F.tagged(jets, "jets") if not F.flag(r.get("muscl"))]
    peaks = {r["beta"]: F.num(r.get("peak_pressure_nondim")) for r in main if r.get("status") == "completed"}
    claim = "β = c0 is the most dissipative on the jets without MUSCL (proxy: lowest peak p/(ρ0 c0 U) over the run)"
    if not {"c0", "zhang", "new"} <= {k for k, v in peaks.items() if v is not None}:
        out.append(check(claim, UNCHECKED, f"completed first-order jet runs: {', '.join(peaks) or 'none'}"))
    else:
        out.append(check(claim, HOLDS if peaks["c0"] < min(peaks["zhang"], peaks["new"]) else FAILS,
                         ", ".join(f"{k} {v:.3f}" for k, v in peaks.items())))
    return out


def cost_check(rows):
    ratios = F.muscl_cost_ratios(F.tagged(rows, "cost"))
    claim = f"MUSCL costs about 3× the first-order scheme (median ratio per particle-step within {MUSCL_COST[0]:g}–{MUSCL_COST[1]:g}×)"
    if not ratios:
        return check(claim, UNCHECKED, "no first-order / MUSCL pair of completed cost runs")
    per = [o["per_step"] for o in ratios]
    med = statistics.median(per)
    by_scene = {}
    for o in ratios:
        by_scene.setdefault(o["scene"], []).append(o["per_step"])
    tot = [o["total"] for o in ratios if o["total"]]
    txt = (f"measured per particle-step: median {med:.2f}×, range {min(per):.2f}–{max(per):.2f}× over {len(per)} pairs ("
           + ", ".join(f"{s}: median {statistics.median(v):.2f}×" for s, v in by_scene.items()) + ")"
           + (f"; total compute time ratio median {statistics.median(tot):.2f}×" if tot else ""))
    return check(claim, HOLDS if MUSCL_COST[0] <= med <= MUSCL_COST[1] else FAILS, txt)


if __name__ == "__main__":
    from script_help import module_help
    module_help(__doc__, "tools/studies/report.py imports it")
