"""The sampled loop's guarantee (docs/sampled-loop.md) against adversaries on a grid: three
vehicles, lines, arcs at R_low, arcs near R_gamma and alternating arcs, Gauss-Seidel and
Jacobi, h from 1e-4 s to 2 h_max, the sign law (Theorem S_h, B_h) and a boundary layer
(K_h, L_h).  Writes a Markdown table: exits from S (and K) below h_max (the target is 0), the
worst measured/claimed band below h_max, the smallest h at which a run leaves S (or K), and
h_max over that measured limit (the target is >= 1/4).

    python examples/sampled_adversary_report.py --out results/sampled_adversary

Runs use cosim.experiments.sampled_adversary (the transverse dynamics, vectorised); the
FMU slice is tests/cosim/test_sampled_adversary.py.  A run from S's boundary lasts 300 steps
or 3 s, whichever is shorter (an exit happens at the first passes of the boundary); a band
run (h >= 1 ms) lasts min(10 s, 1000 h) and is measured over its last 40 %.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from cosim.experiments.sampled_adversary import alternating_arcs, arc, line, run_adversary
from ism_controller.boundary_layer import R_gamma, phi_within_conditions
from ism_controller.design import DesignParameters, R_low, suggest_design
from ism_controller.sampled_loop import h_max, layer_invariance_age, sampled_guarantee

#: band runs at smaller steps would need more steps than this report affords; the tests
#: check the band at small h
BAND_H_MIN = 1e-3

ADVERSARIES = ("exit", "sigma", "y", "corner:+1,-1", "corner:-1,+1", "corner:+1,+1",
               "corner:-1,-1")


def vehicles() -> dict[str, DesignParameters]:
    return {"paper (R = v = 0.8)": DesignParameters(),
            "R = 0.5, v = 1.0, d = (0.15, 0.05)": suggest_design(0.5, 1.0, 0.15, 0.05).design,
            "R = 1.2, v = 0.6, d = (0.05, 0.2)": suggest_design(1.2, 0.6, 0.05, 0.2).design}


def paths(d: DesignParameters, phi: float) -> list:
    r_low = R_low(d.R, d.p, d.y_R_d) * 1.0001
    r_gam = max(R_gamma(d, phi) * 1.05, r_low)
    return [line(), arc(r_low), arc(r_gam), alternating_arcs(max(r_gam, 2 * d.R))]


def boundary_starts(d):
    u = np.linspace(-0.95, 0.95, 7) * d.y_R_d
    th = -np.arccos(1 - (1 - d.p) * (d.y_R_d + u) / 2) * 0.995
    return np.concatenate([u * d.R, -u * d.R]), np.concatenate([th, -th])


def K_starts(d, phi):
    Y0 = d.R * phi / (1 - d.q)
    y = np.linspace(-Y0, Y0, 5)
    m = -(1 - d.q) * y / d.R - phi
    th = np.sign(m) * np.arccos(1 - np.abs(m))
    return np.concatenate([y, -y]), np.concatenate([th, -th])


def lanes(y0, th0):
    n = len(ADVERSARIES)
    return np.repeat(y0, n), np.repeat(th0, n), list(ADVERSARIES) * len(y0)


def row(name, d, path, ordering, phi, n_h):
    hm = h_max(d, path.radii, ordering, phi)
    if not hm > 0:
        return None
    grid = np.unique(np.concatenate([np.geomspace(1e-4, 2 * hm, n_h), [0.95 * hm]])) \
        if 2 * hm > 1e-4 else np.array([0.5 * hm, 0.95 * hm, 2 * hm])
    exits_below, worst_ratio, limit = 0, 0.0, math.inf
    # K is claimed only within (A1)-(A2); elsewhere the layer's claim is S alone
    k_claimed = phi > 0 and not math.isnan(layer_invariance_age(d, phi, path.radii))
    starts = K_starts(d, phi) if k_claimed else boundary_starts(d)
    for h in grid:
        y0, th0, adv = lanes(*starts)
        r = run_adversary(d, path, h, ordering, y0, th0, adv, phi=phi,
                          t_end=min(3.0, 300 * h), substeps=4)
        left = r.max_exit.max() > 0 or (k_claimed and r.K_exit.max() > 1e-7)
        if left:
            limit = min(limit, h)
            if h < hm:
                exits_below += 1
        if h < hm and h >= BAND_H_MIN:
            b = sampled_guarantee(d, path.radii, h, ordering, phi).band
            if b.proved:
                y1, t1, a1 = lanes(np.array([0.5 * b.y_tilde_max if phi else 0.02]),
                                   np.array([0.0]))
                rb = run_adversary(d, path, h, ordering, y1, t1, a1, phi=phi,
                                   t_end=min(10.0, 1000 * h), late=0.6)
                ratio = max(rb.y_tilde_max.max() / b.y_tilde_max,
                            rb.y_tilde_min.min() / b.y_tilde_min)
                worst_ratio = max(worst_ratio, float(ratio))
    return {"vehicle": name, "path": path.name, "ordering": ordering, "phi": phi,
            "set": "K" if k_claimed else "S", "h_max": hm,
            "n_h": len(grid), "exits_below": exits_below, "worst_band_ratio": worst_ratio,
            "measured_limit": limit,
            "ratio": hm / limit if math.isfinite(limit) else math.nan}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/sampled_adversary",
                    help="the directory of the Markdown report report.md (default: %(default)s)")
    ap.add_argument("--force", action="store_true", help="overwrite an existing report")
    ap.add_argument("--n-h", type=int, default=5, help="grid points in h (default: %(default)s)")
    args = ap.parse_args(argv)
    out = Path(args.out) / "report.md"
    if out.exists() and not args.force:
        print(f"{out} exists; pass --force to overwrite it", file=sys.stderr)
        return 2
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, d in vehicles().items():
        for law_phi in (0.0, 0.5 * phi_within_conditions(d, [math.inf])):
            for path in paths(d, law_phi):
                for ordering in ("gauss-seidel", "jacobi"):
                    r = row(name, d, path, ordering, law_phi, args.n_h)
                    if r is None:
                        continue
                    rows.append(r)
                    print(f"{name} | {path.name} | {ordering} | phi = {law_phi:.3g}: h_max = "
                          f"{r['h_max']:.4g} s, exits below {r['exits_below']}, worst band "
                          f"{r['worst_band_ratio']:.3f}, limit {r['measured_limit']:.4g} s "
                          f"({r['set']})",
                          flush=True)
    lines = ["# The sampled loop against adversaries", "",
             "| vehicle | path | ordering | phi | set | h_max [s] | h values | exits below h_max | "
             "worst measured/claimed band | smallest h leaving the set [s] | h_max / that |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lim = f"{r['measured_limit']:.4g}" if math.isfinite(r["measured_limit"]) else "none in grid"
        rat = f"{r['ratio']:.2f}" if math.isfinite(r["ratio"]) else "< 0.5 (none left)"
        lines.append(f"| {r['vehicle']} | {r['path']} | {r['ordering']} | {r['phi']:.3g} | {r['set']} | "
                     f"{r['h_max']:.4g} | {r['n_h']} | {r['exits_below']} | "
                     f"{r['worst_band_ratio']:.3f} | {lim} | {rat} |")
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
