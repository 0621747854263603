"""What a co-simulation error table says: the fitted order of each error in h, and its figure."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from ...experiments.metrics import fit_exponent
from ..plotting import pyplot, save

__all__ = ["ERROR_COLUMNS", "orders", "plot_cosim_error"]

#: the columns of the error table (cosim.experiments.reference.cosim_error)
ERROR_COLUMNS = ("position_error", "heading_error", "y_tilde_error")


def orders(errors: pd.DataFrame) -> pd.DataFrame:
    """Fitted order (exponent against h) of each error, per ordering."""
    out = []
    for ordering, grp in errors.groupby("ordering", sort=True):
        row = {"ordering": ordering, "h_min": grp["h"].min(), "h_max": grp["h"].max()}
        for c in ERROR_COLUMNS:
            row[f"{c}_order"] = (fit_exponent(grp["h"], grp[c]) if grp["h"].nunique() > 1
                                 else math.nan)
        out.append(row)
    return pd.DataFrame(out)


def plot_cosim_error(errors: pd.DataFrame, fitted: pd.DataFrame, out: str | Path) -> Path:
    """One log-log panel per error against h, per ordering, the fitted order in the legend."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(ERROR_COLUMNS), figsize=(14, 4.5))
    f = fitted.set_index("ordering")
    for ax, c in zip(axes, ERROR_COLUMNS):
        for ordering, grp in errors.groupby("ordering", sort=True):
            ax.loglog(grp["h"], grp[c], "o-", label=f"{ordering} (order {f.loc[ordering, c + '_order']:.2f})")
        ax.set_xlabel("communication step h [s]")
        ax.set_ylabel(c.replace("_", " ") + (" [rad]" if c == "heading_error" else " [m]"))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Co-simulation vs monolithic continuous-time reference (python-control nlsys, "
                 f"DOP853), phi = {errors['phi'].iloc[0]:g}")
    return save(fig, out)
