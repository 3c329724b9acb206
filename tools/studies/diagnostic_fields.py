#!/usr/bin/env python3
"""The diagnostics' noise and void figures on hand-made fields (docs/stability.md quotes this):

    python tools/studies/diagnostic_fields.py

Noise: a 20 x 20 lattice (dp 0.01, h = 2 dp, free surface all round), p_ref = 20 kPa, fields
linear, quadratic, a 3-dp ramp, tanh fronts, a checkerboard and white noise; each read three
ways: the Shepard average the diagnostics used before (V_j W_ij weights), a weighted linear
least-squares fit, and the weighted quadratic fit they use now (diagnostics.fit_residual), all
leaving i out. Brute force in numpy (400 particles), independent of the Taichi kernel, which
tests/test_diagnostics.py checks against the same numbers.
Void: circular holes of radius R cut from a 60 x 60 lattice, voids.enclosed_area against the
removed particles' own area n dp^2.
"""
import argparse
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/
from tool_paths import ROOT  # noqa: E402,F401 - the checkout, the scenes, every tools/ group on sys.path

import numpy as np

from taichi_sph.run import voids  # noqa: E402
from taichi_sph.run.helptext import HelpFormatter  # noqa: E402

DP, C0, RHO0 = 0.01, 20.0, 1000.0
P_REF = RHO0 * C0


def lattice(n):
    g = (np.arange(n) + 0.5) * DP
    gx, gy = np.meshgrid(g, g)
    return np.column_stack([gx.ravel(), gy.ravel()])


def residuals(x, p):
    """{definition: p_i - estimate_i} for the three estimates of p at r_i from i's neighbours."""
    h = 2 * DP
    d = (x[None, :, :] - x[:, None, :]) / h  # (r_j - r_i)/h
    q = np.linalg.norm(d, axis=2)
    w = np.where(q < 2, (1 - q / 2) ** 4 * (2 * q + 1), 0.0)
    np.fill_diagonal(w, 0.0)
    vol = 1.0 / (RHO0 + p / C0 ** 2)
    out = {"shepard": p - (w * vol) @ p / (w @ vol)}
    for name, order in (("linear fit", 1), ("quadratic fit", 2)):
        est = np.empty(len(p))
        for i in range(len(p)):
            m = w[i] > 0
            di, wi = d[i, m], w[i, m]
            cols = [np.ones(m.sum()), di[:, 0], di[:, 1]]
            if order == 2:
                cols += [di[:, 0] ** 2, di[:, 0] * di[:, 1], di[:, 1] ** 2]
            a = np.column_stack(cols)
            c = np.linalg.lstsq(a * np.sqrt(wi)[:, None], np.sqrt(wi) * (p[m] - p[i]), rcond=None)[0]
            est[i] = p[i] + c[0]
        out[name] = p - est
    return out


def noise_table():
    x = lattice(20)
    L = 20 * DP
    ij = np.round(x / DP - 0.5)
    fields = {"linear, 0.71 p_ref across": 0.5 * P_REF * (x[:, 0] + 0.5 * x[:, 1]) / L,
              "quadratic p_ref (x/L)^2": P_REF * (x[:, 0] / L) ** 2,
              "ramp 0 -> p_ref over 3 dp": P_REF * np.clip((x[:, 0] - 0.1) / (3 * DP) + 0.5, 0, 1)}
    for w in (1, 2, 3, 4, 6):
        fields[f"tanh front, width {w} dp"] = 0.5 * P_REF * (1 + np.tanh((x[:, 0] - 0.1) / (w * DP)))
    fields["checkerboard +-0.01 p_ref"] = 0.01 * P_REF * (-1.0) ** (ij[:, 0] + ij[:, 1])
    fields["white noise, sigma 0.01 p_ref"] = 0.01 * P_REF * np.random.default_rng(0).standard_normal(len(x))
    print("| field | Shepard (before) | linear fit | quadratic fit (now) |")
    print("|---|---|---|---|")
    for name, p in fields.items():
        r = residuals(x, p)
        cells = [f"{np.sqrt(np.mean(v ** 2)) / P_REF:.2g} (max {np.max(np.abs(v)) / P_REF:.2g})" for v in r.values()]
        print(f"| {name} | " + " | ".join(cells) + " |")


def void_table():
    x = lattice(60)
    centre = np.array([30.3, 30.1]) * DP
    print("\n| hole radius [dp] | particles removed | enclosed area [dp^2] | ratio |")
    print("|---|---|---|---|")
    for radius in (3, 5, 8, 10, 15):
        keep = np.linalg.norm(x - centre, axis=1) >= radius * DP
        n = int(np.count_nonzero(~keep))
        area = voids.enclosed_area(x[keep], DP) / DP ** 2
        print(f"| {radius} | {n} | {area:.2f} | {area / n:.3f} |")


def main(argv=None):
    argparse.ArgumentParser(description=__doc__.strip(), formatter_class=HelpFormatter).parse_args(argv)
    noise_table()
    void_table()
    return 0


if __name__ == "__main__":
    sys.exit(main())
