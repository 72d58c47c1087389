"""Calibration plot: measured points, the fit with its confidence band, and the paper's law.

Reads a fit and its data only; writes a PNG (atomically). Uses matplotlib's Agg backend.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from kicksim.calibration.fit import PAPER_A, PAPER_B, CalibrationFit, mean_band


def plot_calibration(
    fit: CalibrationFit, interpolation_time_s, distance_m, path: str | Path, *,
    title: str = "", n_excluded: int = 0,
) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(interpolation_time_s, dtype=float)
    d = np.asarray(distance_m, dtype=float)
    lo_d = min(0.3, float(d.min()) * 0.9)
    hi_d = max(4.5, float(d.max()) * 1.1)
    grid = np.geomspace(lo_d, hi_d, 200)
    band_lo, band_hi = mean_band(fit, grid)

    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
    ax.fill_between(grid, band_lo, band_hi, color="tab:blue", alpha=0.2,
                    label=f"{fit.confidence:.0%} interval of the fitted mean")
    ax.plot(grid, fit.a * np.log(grid * 1000) + fit.b, color="tab:blue",
            label=f"fit: t = {fit.a:.3f} ln d + {fit.b:.3f}  (R² {fit.r2:.3f}, n {fit.n})")
    ax.plot(grid, PAPER_A * np.log(grid * 1000) + PAPER_B, color="tab:red", ls="--",
            label=f"paper: t = {PAPER_A} ln d + {PAPER_B}")
    ax.scatter(d, t, s=18, color="black", zorder=3, label="kicks")
    ax.set_xscale("log")
    ax.set_xlabel("achieved distance d (m, log scale; the law uses d in mm)")
    ax.set_ylabel("interpolation time t (s)")
    ax.axhspan(0.05, 0.5, color="grey", alpha=0.06, lw=0)
    ax.set_ylim(0.0, 0.6)
    ax.set_xticks([0.3, 0.5, 1, 2, 3, 4])
    ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    if n_excluded:
        ax.text(0.02, 0.03, f"{n_excluded} kick(s) did not move the ball (left out)",
                transform=ax.transAxes, fontsize=8)
    ax.set_title(title or "Kick law calibration")
    ax.legend(fontsize=7.5, loc="upper right")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path
