"""Calibration plot: measured points, the fit with its confidence band, and the paper's law.

Reads a fit and its data only; writes a PNG (atomically). Uses matplotlib's Agg backend.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from kicksim.calibration.fit import (
    PAPER_A,
    PAPER_B,
    CalibrationFit,
    NodeFit,
    fitted_times,
    mean_band,
    node_keys,
)


def _readable_like_any_output(path) -> None:
    """mkstemp creates 0600; give the file the mode the umask gives any new file."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)


def _save_figure(fig, path) -> Path:
    """Write the figure as a PNG through a temporary file renamed over ``path``, then close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp)
        _readable_like_any_output(tmp)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def calibration_figure(
    fit: CalibrationFit,
    interpolation_time_s,
    distance_m,
    *,
    ax=None,
    title: str = "",
    n_excluded: int = 0,
    legend: bool = True,
    fit_on_means: bool = False,
):
    """The kicks (t against achieved d), the mean achieved distance per commanded time with its
    95% t interval, the fitted law with the confidence band of its mean, and the paper's law.
    ``fit_on_means``: the fit was made on the per-time means of these kicks
    (:func:`kicksim.calibration.fit.fit_on_time_means`: ``fit.n`` counts the times, not the
    kicks). Draws into ``ax`` (or a new Figure, with a caption) and returns the Figure; selects
    no backend."""
    import matplotlib.ticker
    from matplotlib.figure import Figure

    from kicksim.core.stats import mean_interval

    t = np.asarray(interpolation_time_s, dtype=float)
    d = np.asarray(distance_m, dtype=float)
    lo_d = min(0.3, float(d.min()) * 0.9)
    hi_d = max(4.5, float(d.max()) * 1.1)
    grid = np.geomspace(lo_d, hi_d, 200)
    band_lo, band_hi = mean_band(fit, grid)
    fit_n = f"{fit.n} means" if fit_on_means else f"{fit.n}"

    own = ax is None
    if own:
        fig = Figure(figsize=(6.6, 4.9), dpi=120, layout="constrained")
        ax = fig.subplots()
    else:
        fig = ax.figure
    ax.fill_between(
        grid,
        band_lo,
        band_hi,
        color="tab:blue",
        alpha=0.2,
        label=f"{fit.confidence:.0%} interval of the law",
    )
    ax.plot(
        grid,
        fit.a * np.log(grid * 1000) + fit.b,
        color="tab:blue",
        label=f"fit: t = {fit.a:.3f} ln d + {fit.b:.3f}  (R² {fit.r2:.3f}, n {fit_n})",
    )
    ax.plot(
        grid,
        PAPER_A * np.log(grid * 1000) + PAPER_B,
        color="tab:red",
        ls="--",
        label=f"paper: t = {PAPER_A} ln d + {PAPER_B}",
    )
    ax.scatter(d, t, s=14, color="black", alpha=0.6, zorder=3, label="kicks")
    times = np.unique(t)
    per_time = []
    for tv in times:
        e = mean_interval(d[t == tv])
        per_time.append(int((t == tv).sum()))
        if np.isfinite(e.estimate):
            lo = e.estimate - e.low if np.isfinite(e.low) else 0.0
            hi = e.high - e.estimate if np.isfinite(e.high) else 0.0
            ax.errorbar(
                [e.estimate],
                [tv],
                xerr=[[max(lo, 0.0)], [max(hi, 0.0)]],
                fmt="D",
                ms=4,
                color="tab:orange",
                capsize=2,
                zorder=4,
                label="mean distance per time (95% t)" if tv == times[0] else None,
            )
    ax.set_xscale("log")
    ax.set_xlabel("achieved distance d (m, log scale; the law uses d in mm)")
    ax.set_ylabel("interpolation time t (s)")
    ax.axhspan(0.05, 0.5, color="grey", alpha=0.06, lw=0)
    ax.set_ylim(0.0, 0.6)
    ax.set_xticks([0.3, 0.5, 1, 2, 3, 4])
    ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    if n_excluded:
        ax.text(
            0.02,
            0.03,
            f"{n_excluded} kick(s) did not move the ball (left out)",
            transform=ax.transAxes,
            fontsize=8,
        )
    ax.set_title(title or "Kick law calibration")
    if legend:
        ax.legend(fontsize=7, loc="upper right")
    else:  # the panel's own law, which a shared legend cannot give
        ax.text(
            0.97,
            0.97,
            f"fit: t = {fit.a:.3f} ln d + {fit.b:.3f}\nR² {fit.r2:.3f}, n {fit_n}",
            transform=ax.transAxes,
            fontsize=7,
            ha="right",
            va="top",
            bbox={"fc": "white", "ec": "0.7", "alpha": 0.8},
        )
    ax.grid(True, which="both", alpha=0.3)
    if own:
        k = (
            f"{min(per_time)}"
            if min(per_time) == max(per_time)
            else f"{min(per_time)}-{max(per_time)}"
        )
        caption = (
            f"{len(d)} kicks that moved the ball at {len(times)} interpolation times "
            f"({k} per time). Band: {fit.confidence:.0%} confidence interval of the law's "
            f"time ({_fit_method(fit_on_means, fit.command_range_m)}); diamonds: mean distance per time "
            f"with its 95% Student t interval."
        )
        fig.kicksim_caption = caption  # type: ignore[attr-defined]  # read by the report
        import textwrap

        fig.supxlabel(
            "\n".join(textwrap.wrap(caption, 100)), fontsize=7, ha="left", x=0.01, color="0.25"
        )
    return fig


def _node_fit_method(nodes: list[NodeFit]) -> str:
    return _fit_method(True, nodes[0].fit.command_range_m if nodes else None)


def _fit_method(fit_on_means: bool, command_range_m=None) -> str:
    if command_range_m is not None:
        lo, hi = command_range_m
        return (
            f"least mean relative error of the commands {lo:g}-{hi:g} m read off the per-time "
            "means, percentile bootstrap band; kicks the joints slowed count at the fastest time"
        )
    return (
        "least squares of the per-time mean ln d on t; kicks the joints slowed count at the "
        "fastest time"
        if fit_on_means
        else "least squares of t on ln d"
    )


def node_times(node: NodeFit, kicks) -> tuple[np.ndarray, np.ndarray]:
    """(time, distance) of a node's kicks as its law was fitted to them: the swing time each kick
    really took (:func:`kicksim.calibration.fit.effective_times`), counted at the node's fastest
    time when shorter. ``kicks``: the kicks the fit used (columns of
    :func:`kicksim.calibration.fit.fit_nodes`)."""
    legs, h_out = node_keys(kicks)
    sel = (legs == node.leg) & (h_out == node.heading_outside_deg)
    t = fitted_times(kicks, node.t_fastest_s)[sel]
    return t, kicks["distance_m"].to_numpy(float)[sel]


def node_calibration_figure(nodes: list[NodeFit], kicks, *, title: str = "", n_excluded: int = 0):
    """One panel per leg (rows) and heading node (columns): the node's kicks at the times its law
    was fitted to (:func:`node_times`), their per-time means, the node's law with the
    confidence band of its mean, its fastest time and reach (dotted), and the paper's law.
    Returns the Figure; selects no backend."""
    import textwrap

    from matplotlib.figure import Figure

    legs = [leg for leg in ("left", "right") if any(n.leg == leg for n in nodes)]
    ncols = max(sum(n.leg == leg for n in nodes) for leg in legs)
    fig = Figure(figsize=(3.5 * ncols, 3.1 * len(legs) + 0.9), dpi=110, layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(legs), ncols, sharex=True, sharey=True, squeeze=False))
    counts = []
    for r, leg in enumerate(legs):
        row = sorted((n for n in nodes if n.leg == leg), key=lambda n: n.heading_outside_deg)
        for c in range(ncols):
            ax = axes[r, c]
            if c >= len(row):
                ax.set_visible(False)
                continue
            n = row[c]
            t, d = node_times(n, kicks)
            counts.append(len(d))
            calibration_figure(
                n.fit,
                t,
                d,
                ax=ax,
                legend=False,
                fit_on_means=True,
                title=f"{leg} leg, {n.heading_outside_deg:+g}° to its outside",
            )
            reach = float(n.fit.distance_for(n.t_fastest_s))
            ax.axhline(n.t_fastest_s, color="0.35", ls=":", lw=1)
            ax.text(
                0.03,
                n.t_fastest_s - 0.012,
                f"fastest {n.t_fastest_s:.3f} s, reach {reach:.2f} m",
                transform=ax.get_yaxis_transform(),
                fontsize=6.5,
                va="top",
                color="0.3",
            )
            ax.title.set_fontsize(8.5)
            ax.xaxis.label.set_fontsize(7)
            ax.yaxis.label.set_fontsize(7.5)
            if c:
                ax.set_ylabel("")
            if r < len(legs) - 1:
                ax.set_xlabel("")
    fig.suptitle(title or "Kick laws per leg and heading", fontsize=11)
    per = f"{min(counts)}" if min(counts) == max(counts) else f"{min(counts)}-{max(counts)}"
    caption = (
        f"{per} kicks per panel that moved the ball"
        + (f" ({n_excluded} did not, left out)" if n_excluded else "")
        + f"; each panel's law t = a ln(d) + b as stored in the calibration file, fitted by "
        f"{_node_fit_method(nodes)}. Band: 95% interval of the law's time; diamonds: "
        f"mean distance per time with its 95% Student t interval; dashed: the paper's law; "
        f"dotted: the node's fastest swing, whose distance is the law's reach (longer commands "
        f"get the fastest kick)."
    )
    fig.kicksim_caption = caption  # type: ignore[attr-defined]  # read by the report
    fig.supxlabel("\n".join(textwrap.wrap(caption, 40 * ncols)), fontsize=7, ha="left", x=0.01)
    return fig


def plot_node_calibration(
    nodes: list[NodeFit], kicks, path: str | Path, *, title: str = "", n_excluded: int = 0
) -> Path:
    """:func:`node_calibration_figure` written as a PNG (atomically)."""
    return _save_figure(
        node_calibration_figure(nodes, kicks, title=title, n_excluded=n_excluded), path
    )


def plot_calibration(
    fit: CalibrationFit,
    interpolation_time_s,
    distance_m,
    path: str | Path,
    *,
    title: str = "",
    n_excluded: int = 0,
    fit_on_means: bool = False,
) -> Path:
    """:func:`calibration_figure` written as a PNG (atomically)."""
    fig = calibration_figure(
        fit,
        interpolation_time_s,
        distance_m,
        title=title,
        n_excluded=n_excluded,
        fit_on_means=fit_on_means,
    )
    return _save_figure(fig, path)


def plot_envelope(kicks, envelope, path: str | Path, *, title: str = "") -> Path:
    """The ball-placement envelope as measured: per leg (rows) and heading node (columns), each
    grid kick's ball offset coloured by whether it passed (contact, moved, no fall, heading within
    tolerance), and the published rectangle. Writes a PNG atomically."""
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from kicksim.calibration.envelope_measure import passes

    k = kicks.copy()
    k["passed"] = passes(k, float(envelope.meta.get("heading_tol_deg", 5.0)))
    legs = ["left", "right"]

    def outward(leg: str) -> Callable[[float], float]:  # headings from inside to outside
        sign = 1.0 if leg == "left" else -1.0
        return lambda h: h * sign

    per_leg = {
        leg: sorted(
            k.loc[k["leg"].astype(str) == leg, "cmd_heading_deg"].unique(), key=outward(leg)
        )
        for leg in legs
    }
    ncol = max(1, max(len(v) for v in per_leg.values()))
    fig, axes = plt.subplots(
        2, ncol, figsize=(3.0 * ncol, 6.2), dpi=110, sharex=True, sharey=True, squeeze=False
    )
    for r, leg in enumerate(legs):
        for c, h in enumerate(per_leg[leg]):
            ax = axes[r][c]
            g = k[(k["leg"].astype(str) == leg) & (k["cmd_heading_deg"] == h)]
            ok = g["passed"].to_numpy(bool)
            ax.scatter(
                100 * g["ball_dx_m"][ok],
                100 * g["ball_dy_m"][ok],
                s=22,
                color="tab:green",
                marker="o",
                label="good kick",
            )
            ax.scatter(
                100 * g["ball_dx_m"][~ok],
                100 * g["ball_dy_m"][~ok],
                s=26,
                color="tab:red",
                marker="x",
                label="miss or off > tolerance",
            )
            x0, x1, y0, y1 = envelope.bounds(leg, math.radians(h))
            if not math.isnan(x0):
                ax.add_patch(
                    matplotlib.patches.Rectangle(
                        (100 * x0, 100 * y0),
                        100 * (x1 - x0),
                        100 * (y1 - y0),
                        fill=False,
                        lw=1.5,
                        color="tab:blue",
                        label="envelope",
                    )
                )
            ax.plot([0], [0], marker="+", color="black", ms=10, label="nominal spot")
            h_out = h * (1 if leg == "left" else -1) + 0.0
            ax.set_title(
                f"{leg} leg, {h_out:+.0f}° to its outside\n{int(ok.sum())}/{len(g)} good",
                fontsize=8.5,
            )
            ax.grid(True, alpha=0.3)
            if r == 1:
                ax.set_xlabel("ball offset forward dx (cm)")
            if c == 0:
                ax.set_ylabel("ball offset left dy (cm)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
    n = len(k)
    fig.suptitle(title or "Ball-placement envelope", fontsize=10)
    fig.text(
        0.5,
        0.055,
        f"{n} physics kicks, one per offset (no perception noise: deterministic); "
        f"criterion: {envelope.meta.get('criterion', '')}",
        ha="center",
        fontsize=7.5,
    )
    fig.tight_layout(rect=(0, 0.08, 1, 0.97))
    return _save_figure(fig, path)
