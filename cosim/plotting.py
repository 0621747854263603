"""The paper's Fig. 1 from co-simulation results (paper Sec. 4; DESIGN.md section 3).

Layout as in the paper: one column per initial error, three rows

(a) x-y path of the vehicle with the reference path and the lateral band |y_tilde| <= (y/R)_d R
    of the invariant set S,
(b) phase portrait (y_tilde, theta_tilde in degrees) with the boundary of S (eqs. (11)-(12),
    "appendix" reading, the one the FMU's ``in_S`` output uses) and the sliding manifold
    sigma = 0 (eq. (9)),
(c) y_tilde against time.
"""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Sequence

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ism_controller.invariant_set import boundary, sliding_manifold  # noqa: E402
from ism_controller.paths import named_path  # noqa: E402

__all__ = ["plot_fig1", "run_label"]


def run_label(result) -> str:
    """Column title from a result's initial error (meta y_tilde0, theta_tilde0), if known."""
    m = result.meta
    if "y_tilde0" in m and "theta_tilde0" in m:
        return (f"$\\tilde y_0 = {m['y_tilde0']:g}$, "
                f"$\\tilde\\theta_0 = {math.degrees(m['theta_tilde0']):g}^\\circ$")
    return ""


def _offset_curve(path, offset: float, n: int = 600):
    ss = np.linspace(0.0, path.length, n)
    pts = np.array([path.evaluate(s)[:3] for s in ss])
    x, y, th = pts.T
    return x - offset * np.sin(th), y + offset * np.cos(th)


def plot_fig1(results: Sequence, path, R: float, p: float, q: float, out_png,
              y_R_d: float = 1.0, labels: Sequence[str] | None = None, title: str | None = None):
    """Draw Fig. 1 for ``results`` (CosimResults, one column each) and save it to ``out_png``.

    ``path`` is an ``ism_controller.paths.Path`` or a path name.  R, p, q (and y_R_d) are the
    controller's design values, used for S and the sliding manifold.  Returns the output path.
    """
    if not results:
        raise ValueError("plot_fig1 needs at least one result")
    if isinstance(path, str):
        path = named_path(path)
    labels = list(labels) if labels is not None else [run_label(r) for r in results]
    if len(labels) != len(results):
        raise ValueError(f"{len(labels)} labels for {len(results)} results")

    n = len(results)
    fig, axes = plt.subplots(3, n, figsize=(3.6 * n, 9.6), squeeze=False)
    xs, ys = path.sample(600)
    band = y_R_d * R
    band_curves = [_offset_curve(path, +band), _offset_curve(path, -band)]
    s_y, s_th = boundary(R, p, y_R_d, reading="appendix")
    th_m = np.linspace(-math.pi / 2, math.pi / 2, 401)
    m_y = sliding_manifold(R, q, th_m)
    keep = np.abs(m_y) <= 1.2 * band  # the manifold far outside S only squeezes the axes

    for j, (res, label) in enumerate(zip(results, labels)):
        ax_a, ax_b, ax_c = axes[0, j], axes[1, j], axes[2, j]
        # (a) paths
        ax_a.plot(xs, ys, "k--", lw=1.0, label="reference")
        for k, (bx, by) in enumerate(band_curves):
            ax_a.plot(bx, by, color="0.7", lw=0.8, label="S: |ỹ| = (y/R)_d R" if k == 0 else None)
        px, py = res["plant.x"], res["plant.y"]
        ax_a.plot(px, py, "C0", lw=1.2, label="iSM (co-simulation)")
        ax_a.plot(px[:1], py[:1], "C0o", ms=4)
        ax_a.set_aspect("equal", adjustable="datalim")
        ax_a.set_xlabel("x [m]")
        ax_a.set_ylabel("y [m]")
        ax_a.set_title(label, fontsize=10)
        # (b) phase portrait
        ax_b.fill(s_y, np.degrees(s_th), color="C2", alpha=0.15, label="S")
        ax_b.plot(s_y, np.degrees(s_th), "C2", lw=1.0)
        ax_b.plot(m_y[keep], np.degrees(th_m[keep]), "k:", lw=1.0, label="σ = 0")
        yt, tht = res["controller.y_tilde"], res["controller.theta_tilde"]
        ax_b.plot(yt, np.degrees(tht), "C0", lw=1.0)
        ax_b.plot(yt[:1], np.degrees(tht[:1]), "C0o", ms=4)
        ax_b.set_xlabel("ỹ [m]")
        ax_b.set_ylabel("θ̃ [deg]")
        # (c) lateral error
        ax_c.plot(res["time"], yt, "C0", lw=1.0)
        ax_c.axhline(0.0, color="0.6", lw=0.6)
        ax_c.set_xlabel("t [s]")
        ax_c.set_ylabel("ỹ [m]")
        for ax in (ax_a, ax_b, ax_c):
            ax.grid(True, lw=0.3)
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[1, 0].legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    out = FsPath(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return out
