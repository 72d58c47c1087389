"""Figures of a stored run, laid out by its sweep.

Every function takes a :class:`kicksim.analysis.run.Run` (and ``ax=None``: draw into that axes
instead of a new figure) and returns the matplotlib ``Figure``. Figures are built with
``matplotlib.figure.Figure`` directly, so nothing here selects a backend or touches pyplot's state;
a notebook shows them, :func:`save_figure` writes them. Each figure has a title, axis labels with
units and a caption (what it shows, the n it rests on, the interval method).

- :func:`sweep_figure`: one metric per condition. The swept numeric axis on x, the paired axis
  (the strategies) as colours, the other swept axes as panels; 95% intervals as bands (numeric x)
  or bars (categories).
- :func:`forest_figure`: the paired differences b - a of paired.csv with their 95% intervals,
  filled where the p-value adjusted for multiplicity (Holm by default, over every p-value of
  paired.csv) is below 0.05.
- :func:`distribution_figure`: the empirical distribution (ECDF) of one per-trial column, e.g.
  time at the ball, per colour and panel.
- :func:`landing_figure`: kick_accuracy runs: where the ball came to rest relative to its start,
  per commanded kick, with 95% ellipses of the rest points.
- :func:`calibration_figure`: calibration runs: the kick law fit with its band, the per-time means
  and the paper's law (:func:`kicksim.calibration.plot.calibration_figure`).
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd

CAPTION_WIDTH = 110


def _new_figure(ncols: int = 1, nrows: int = 1, *, panel=(4.6, 3.4), sharey=True, sharex=False):
    from matplotlib.figure import Figure

    fig = Figure(
        figsize=(max(5.5, panel[0] * ncols), panel[1] * nrows + 0.9), dpi=110, layout="constrained"
    )
    axes = fig.subplots(nrows, ncols, squeeze=False, sharey=sharey, sharex=sharex)
    return fig, [a for row in axes for a in row]


def _caption(fig, text: str, own: bool, ax=None) -> None:
    """The caption under the figure (a figure we made), or under the axes' title (a caller's)."""
    fig.kicksim_caption = text  # the caption as text, for the HTML report's <figcaption>
    chars = int(fig.get_figwidth() * 17) if own else 70  # about 17 characters of 7.5 pt an inch
    wrapped = "\n".join(textwrap.wrap(text, min(CAPTION_WIDTH, chars)))
    if own:
        fig.supxlabel(wrapped, fontsize=7.5, ha="left", x=0.01, color="0.25")
    else:
        ax.text(0.0, -0.18, wrapped, transform=ax.transAxes, fontsize=7, va="top", color="0.25")


def _fmt_value(v, unit: str = "") -> str:
    if isinstance(v, float):
        v = f"{v:g}"
    return f"{v} {unit}".strip() if unit and unit not in ("1",) else str(v)


def _colours(n: int):
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def _layout(run):
    """(colour axis, x axis, facet axes, fixed axes) of the run's sweep."""
    varying = [a for a in run.axes if len(a.values) > 1]
    fixed = [a for a in run.axes if len(a.values) <= 1]
    colour = next((a for a in varying if a.paired), None) or next(
        (a for a in varying if not a.numeric), None
    )
    rest = [a for a in varying if a is not colour]
    numeric = [a for a in rest if a.numeric]
    # x: the numeric axis with the most values (the first of equals), e.g. the calibration's
    # interpolation times rather than its four headings
    x = max(numeric, key=lambda a: len(a.values)) if numeric else (rest[0] if rest else None)
    facets = [a for a in rest if a is not x]
    if colour is None and facets:  # only numbers swept: the second one as colours, not panels
        colour = facets.pop(0)
    return colour, x, facets, fixed


def _facet_groups(df: pd.DataFrame, facets) -> list[tuple[str, pd.DataFrame]]:
    if not facets:
        return [("", df)]
    out = []
    keys = [a.key for a in facets]
    combos: list[tuple] = [()]
    for a in facets:
        combos = [(*c, v) for c in combos for v in a.values]
    for combo in combos:
        mask = np.ones(len(df), bool)
        for k, v in zip(keys, combo, strict=True):
            mask &= (df[k] == v).to_numpy()
        label = ", ".join(
            f"{a.short} = {_fmt_value(v, a.unit)}" for a, v in zip(facets, combo, strict=True)
        )
        out.append((label, df[mask]))
    return out


def _grid(n: int, max_cols: int = 4) -> tuple[int, int]:
    ncols = min(n, max_cols)
    return ncols, math.ceil(n / ncols)


def _metric_label(run, metric: str) -> tuple[str, str]:
    """(y label with unit, one-line description) of a metric."""
    m = run.metrics.get(metric)
    unit = getattr(m, "unit", "") or ""
    kind = getattr(m, "kind", "mean")
    what = {
        "rate": "share of trials",
        "mean": "mean per trial",
        "count": "mean count per trial",
        "ratio": "ratio of totals",
    }.get(kind, "")
    label = f"{metric} ({unit})" if unit and unit != "1" else metric
    if kind == "rate":
        label = f"{metric} (share of trials)"
    return label, (getattr(m, "doc", "") or what)


def _range_text(values) -> str:
    vals = [
        int(v) for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))
    ]
    if not vals:
        return "0"
    lo, hi = min(vals), max(vals)
    return f"{lo}" if lo == hi else f"{lo}-{hi}"


def _fixed_text(fixed) -> str:
    return "; ".join(f"{a.key} = {_fmt_value(a.values[0], a.unit)}" for a in fixed if a.values)


def sweep_figure(run, metric: str, ax=None):
    """One metric per condition: estimate and 95% interval, laid out by the sweep."""
    from kicksim.errors import ConfigError

    summary = run.summary
    sub = summary[summary["metric"] == metric]
    if sub.empty:
        known = ", ".join(dict.fromkeys(summary["metric"])) or "(none)"
        raise ConfigError(
            f"no metric {metric!r} in this run (known: {known})", source=str(run.path)
        )
    colour, xaxis, facets, fixed = _layout(run)
    own = ax is None
    groups = _facet_groups(sub, facets)
    if own:
        ncols, nrows = _grid(len(groups))
        fig, axes = _new_figure(ncols, nrows)
    else:
        fig, axes = ax.figure, [ax] * len(groups)
    cvals = list(colour.values) if colour else [None]
    cols = _colours(len(cvals))
    ylabel, doc = _metric_label(run, metric)
    m = run.metrics.get(metric)
    styles = ["-", "--", ":", "-."]
    markers = ["o", "s", "^", "D", "v", "P"]
    span = 1.0
    if xaxis is not None and xaxis.numeric and len(xaxis.values) > 1:
        span = float(max(xaxis.values)) - float(min(xaxis.values))
    for gi, (label, g) in enumerate(groups):
        a = axes[gi]
        for ci, cv in enumerate(cvals):
            h = g if colour is None else g[g[colour.key] == cv]
            if xaxis is not None:
                order = {v: i for i, v in enumerate(xaxis.values)}
                h = h.sort_values(xaxis.key, key=lambda s, o=order: s.map(o))
            est = h["estimate"].to_numpy(float)
            lo = h["ci_low"].to_numpy(float)
            hi = h["ci_high"].to_numpy(float)
            name = "all" if cv is None else _fmt_value(cv, colour.unit)
            if not own and facets:
                name = f"{name}, {label}"
            ls = styles[(gi if not own else ci) % len(styles)]
            mk = markers[ci % len(markers)]
            if xaxis is not None and xaxis.numeric:
                # strategies dodged by 1% of the axis each, so equal values stay visible
                xs = h[xaxis.key].to_numpy(float) + (ci - (len(cvals) - 1) / 2) * 0.01 * span
                a.plot(xs, est, marker=mk, ms=4.5, color=cols[ci], ls=ls, lw=1.4, label=name)
                if len(xs) > 1:
                    a.fill_between(xs, lo, hi, color=cols[ci], alpha=0.12, lw=0)
                    a.plot(xs, lo, color=cols[ci], ls=ls, lw=0.6, alpha=0.6)
                    a.plot(xs, hi, color=cols[ci], ls=ls, lw=0.6, alpha=0.6)
                else:
                    a.errorbar(
                        xs, est, yerr=[est - lo, hi - est], color=cols[ci], capsize=3, ls="none"
                    )
            else:
                n_c = len(cvals)
                dodge = (ci - (n_c - 1) / 2) * (0.7 / max(n_c, 1))
                base = (
                    np.arange(len(h))
                    if xaxis is None
                    else np.array([xaxis.values.index(v) for v in h[xaxis.key]])
                )
                xs = base + dodge
                a.errorbar(
                    xs,
                    est,
                    yerr=[np.nan_to_num(est - lo), np.nan_to_num(hi - est)],
                    fmt=mk,
                    ms=4,
                    capsize=3,
                    color=cols[ci],
                    label=name,
                )
        if xaxis is not None and not xaxis.numeric:
            a.set_xticks(range(len(xaxis.values)))
            a.set_xticklabels([_fmt_value(v) for v in xaxis.values])
        elif xaxis is None:
            a.set_xticks([])
        elif xaxis.numeric:
            a.set_xticks([float(v) for v in xaxis.values])
        a.set_xlabel(
            xaxis.label()
            if xaxis is not None
            else "the run's one condition"
            if colour is None
            else (colour.label())
        )
        if own and facets:
            a.set_title(label, fontsize=9)
        a.grid(True, alpha=0.3)
        if getattr(m, "kind", "") == "rate":
            a.set_ylim(-0.02, 1.02)
    for a in axes[: len(groups)]:
        if a.get_subplotspec() is None or a.get_subplotspec().is_first_col() or not own:
            a.set_ylabel(ylabel)
    for a in axes[len(groups) :]:
        a.set_visible(False)
    if colour is not None or (not own and facets):
        axes[0].legend(title=colour.key if colour else None, fontsize=7.5, title_fontsize=7.5)
    methods = "; ".join(dict.fromkeys(str(v) for v in sub["method"] if isinstance(v, str) and v))
    fail = int(run.conditions["failed"].sum())
    denom = str(sub["denominator"].iloc[0])
    fixed_txt = _fixed_text(fixed)
    caption = (
        f"{metric}: {doc}. Points: the {sub['statistic'].iloc[0]} per condition; "
        f"{'bands' if xaxis is not None and xaxis.numeric else 'bars'}: 95% intervals "
        f"({methods}){'; the colours are set 1% of the x range apart so equal values stay visible' if xaxis is not None and xaxis.numeric and len(cvals) > 1 else ''}. n = {_range_text(sub['n'])} per condition ({denom}); "
        f"{int(sub['trials'].max()) if len(sub) else 0} trials per condition, {fail} failed "
        f"trials left out in all." + (f" Fixed: {fixed_txt}." if fixed_txt else "")
    )
    title = f"{run.experiment}: {metric}"
    if own:
        fig.suptitle(title, fontsize=11)
        _caption(fig, caption, True)
    else:
        ax.set_title(
            f"{title}\nn = {_range_text(sub['n'])} per condition, 95% intervals: {methods}",
            fontsize=9,
        )
    return fig


def _pair_label(r, single_axis: bool, fixed: frozenset[str] | set[str] = frozenset()) -> str:
    from kicksim.experiment.summary import short_label

    def side(text):
        text = short_label(text)
        return text.partition("=")[2] if single_axis and "=" in text else text

    lab = f"{side(r['b'])} - {side(r['a'])}"
    # the shared values, less the axes with one value (those are in the caption)
    at = ", ".join(
        p for p in short_label(r.get("shared", "")).split(", ") if p.partition("=")[0] not in fixed
    )
    return f"{lab}\nat {at}" if at else lab


def forest_figure(run, metrics: list[str] | None = None, ax=None):
    """Paired differences b - a (paired.csv) with 95% intervals, one panel per metric."""
    from kicksim.errors import ConfigError

    paired = run.paired
    if paired.empty:
        raise ConfigError(
            "the run is not paired (experiment.paired = false or no paired axes): "
            "no paired differences to draw",
            source=str(run.path),
        )
    if metrics is None:
        head = [k for k, m in run.metrics.items() if getattr(m, "headline", False)]
        metrics = [k for k in head if k in set(paired["metric"])] or list(
            dict.fromkeys(paired["metric"])
        )
    own = ax is None
    if own:
        ncols, nrows = _grid(len(metrics), 4)
        n_rows_per = int((paired["metric"] == metrics[0]).sum())
        fig, axes = _new_figure(ncols, nrows, panel=(3.6, 0.32 * n_rows_per + 1.2), sharey=True)
    else:
        if len(metrics) != 1:
            raise ValueError("forest_figure with ax= draws one metric; pass metrics=[name]")
        fig, axes = ax.figure, [ax]
    fixed = [a for a in run.axes if len(a.values) <= 1]
    fixed_names = {a.short for a in fixed}
    family = int(paired["family_size"].iloc[0]) if "family_size" in paired else len(paired)
    adjust = str(paired["p_adjust"].iloc[0]) if "p_adjust" in paired else "Holm"
    labels = None
    for i, metric in enumerate(metrics):
        a = axes[i]
        g = paired[paired["metric"] == metric].reset_index(drop=True)
        y = np.arange(len(g))[::-1]
        d = g["diff_b_minus_a"].to_numpy(float)
        lo = g["ci_low"].to_numpy(float)
        hi = g["ci_high"].to_numpy(float)
        sig = g["p_adjusted"].to_numpy(float) < 0.05
        a.errorbar(
            d,
            y,
            xerr=[np.nan_to_num(d - lo), np.nan_to_num(hi - d)],
            fmt="none",
            ecolor="tab:blue",
            capsize=2,
            lw=1,
        )
        a.scatter(d[sig], y[sig], color="tab:blue", s=22, zorder=3, label="p adj < 0.05")
        a.scatter(
            d[~sig],
            y[~sig],
            facecolor="white",
            edgecolor="tab:blue",
            s=22,
            zorder=3,
            label="p adj >= 0.05",
        )
        a.axvline(0.0, color="0.3", lw=0.8)
        from matplotlib.transforms import blended_transform_factory

        tr = blended_transform_factory(a.transAxes, a.transData)
        for k in np.flatnonzero(~(np.isfinite(lo) & np.isfinite(hi))).tolist():
            a.text(
                0.98,
                y[k],
                f"no interval (n = {int(g['n_pairs'].iloc[k])})",
                transform=tr,
                ha="right",
                va="center",
                fontsize=6,
                color="0.4",
            )
        shared = g["shared"].astype(str).to_numpy() if "shared" in g else np.array([""] * len(g))
        for k in range(1, len(g)):  # a thin line between groups of pairs at other shared values
            if shared[k] != shared[k - 1]:
                a.axhline(y[k] + 0.5, color="0.6", lw=0.6, ls=":")
        unit_label, _ = _metric_label(run, metric)
        a.set_xlabel(f"b - a: {unit_label}", fontsize=8)
        a.set_title(metric, fontsize=9)
        a.grid(True, axis="x", alpha=0.3)
        labels = [_pair_label(r, len(run.paired_axes) == 1, fixed_names) for _, r in g.iterrows()]
        a.set_yticks(y)
        a.set_yticklabels(labels, fontsize=6.5)
        if not own or a.get_subplotspec().is_first_col():
            a.set_ylabel("pair b - a, at the shared values", fontsize=8)
    for a in axes[len(metrics) :]:
        a.set_visible(False)
    if own:
        handles, names = axes[0].get_legend_handles_labels()
        fig.legend(handles, names, loc="lower right", fontsize=7.5, ncol=2)
    else:
        ax.legend(fontsize=7, loc="best")
    methods = "; ".join(
        dict.fromkeys(str(v) for v in paired[paired["metric"].isin(metrics)]["method"])
    )
    pn = paired[paired["metric"].isin(metrics)]["n_pairs"]
    caption = (
        f"Paired differences b - a between conditions that share trial seeds (common random "
        f"numbers); n = {_range_text(pn)} pairs both completed per row. Bars: 95% intervals "
        f"({methods}). Filled: p adjusted for multiplicity ({adjust}, over all {family} "
        f"p-values of paired.csv) below 0.05." + (f" Fixed: {_fixed_text(fixed)}." if fixed else "")
    )
    title = f"{run.experiment}: paired differences"
    if own:
        fig.suptitle(title, fontsize=11)
        _caption(fig, caption, True)
    else:
        ax.set_title(
            f"{title}: {metrics[0]}\nn = {_range_text(pn)} pairs, 95% intervals, "
            f"{adjust}-adjusted p",
            fontsize=9,
        )
    return fig


def distribution_figure(run, column: str, ax=None, *, unit: str | None = None):
    """Empirical distribution (ECDF) of a per-trial column, per colour value and panel; the trials
    that did not fail and have a value."""
    from kicksim.errors import ConfigError

    t = run.trials
    if column not in t.columns:
        raise ConfigError(f"no column {column!r} in the trials", source=str(run.path))
    t = t[~t["failed"]]
    colour, xaxis, facets, fixed = _layout(run)
    panels = [a for a in (xaxis, *facets) if a is not None]
    own = ax is None
    groups = _facet_groups(t, panels)
    if own:
        ncols, nrows = _grid(len(groups))
        fig, axes = _new_figure(ncols, nrows, panel=(4.0, 3.0), sharex=True)
    else:
        fig, axes = ax.figure, [ax] * len(groups)
    cvals = list(colour.values) if colour else [None]
    cols = _colours(len(cvals))
    if unit is None:
        m = run.metrics.get(column)
        unit = getattr(m, "unit", "") or (
            "s" if column.endswith("_s") else "m" if column.endswith("_m") else ""
        )
    counts = []
    for gi, (label, g) in enumerate(groups):
        a = axes[gi]
        for ci, cv in enumerate(cvals):
            h = g if cv is None else g[g[colour.key] == cv]
            v = np.sort(pd.to_numeric(h[column], errors="coerce").to_numpy(float))
            v = v[np.isfinite(v)]
            counts.append(v.size)
            if not v.size:
                continue
            yv = np.arange(1, v.size + 1) / v.size
            name = "all" if cv is None else _fmt_value(cv, colour.unit)
            if not own and panels:
                name = f"{name}, {label}"
            a.step(
                np.r_[v[0], v],
                np.r_[0.0, yv],
                where="post",
                color=cols[ci],
                lw=1.4,
                ls=["-", "--", ":", "-."][ci % 4],
                label=f"{name} (n = {v.size})",
            )
        if own and panels:
            a.set_title(label, fontsize=8.5)
        a.set_xlabel(f"{column} ({unit})" if unit else column)
        a.grid(True, alpha=0.3)
        a.set_ylim(0, 1.02)
        if own:
            a.legend(fontsize=6.5, loc="lower right")
    for a in axes[: len(groups)]:
        if not own or a.get_subplotspec().is_first_col():
            a.set_ylabel("share of trials at or below")
    for a in axes[len(groups) :]:
        a.set_visible(False)
    fixed_txt = _fixed_text(fixed)
    m = run.metrics.get(column)
    doc = getattr(m, "doc", "") or column
    caption = (
        f"Empirical cumulative distribution of {column} ({doc}) over the trials that did not "
        f"fail, n = {_range_text(counts)} trials per curve (no interval: every trial is drawn)."
        + (f" Fixed: {fixed_txt}." if fixed_txt else "")
    )
    title = f"{run.experiment}: distribution of {column}"
    if own:
        fig.suptitle(title, fontsize=11)
        _caption(fig, caption, True)
    else:
        ax.legend(fontsize=6.5)
        ax.set_title(f"{title}\nn = {_range_text(counts)} trials per curve", fontsize=9)
    return fig


CHI2_2DOF_95 = 5.991464547107979  # 95% quantile of chi-square with 2 degrees of freedom


def _ellipse(ax, x, y, colour) -> None:
    from matplotlib.patches import Ellipse

    if x.size < 3:
        return
    cov = np.cov(np.vstack([x, y]))
    if not np.all(np.isfinite(cov)):
        return
    w, v = np.linalg.eigh(cov)
    w = np.clip(w, 0.0, None)
    angle = math.degrees(math.atan2(v[1, 1], v[0, 1]))
    r = math.sqrt(CHI2_2DOF_95)
    ax.add_patch(
        Ellipse(
            (x.mean(), y.mean()),
            2 * r * math.sqrt(w[1]),
            2 * r * math.sqrt(w[0]),
            angle=angle,
            fill=False,
            color=colour,
            lw=1.2,
        )
    )


def landing_figure(run, ax=None):
    """kick_accuracy: ball rest points (relative to the ball's start, robot frame) per commanded
    kick, with the commanded targets and 95% ellipses of the rest points; panels by perception
    noise (or the sweep's other axes)."""
    from kicksim.errors import ConfigError

    t = run.trials
    need = ("rest_dx_m", "rest_dy_m", "commanded_distance_m", "commanded_angle_deg")
    missing = [c for c in need if c not in t.columns]
    if missing:
        raise ConfigError(
            f"no column(s) {', '.join(missing)} in the trials: landing points need a "
            "kick_accuracy run",
            source=str(run.path),
        )
    t = t[~t["failed"]]
    kick_axes = {"kick.distance_m", "kick.angle_deg"}
    panels = [a for a in run.axes if len(a.values) > 1 and a.key not in kick_axes]
    own = ax is None
    groups = _facet_groups(t, panels)
    if own:
        ncols, nrows = _grid(len(groups), 3)
        fig, axes = _new_figure(ncols, nrows, panel=(4.4, 4.2), sharex=True)
    else:
        fig, axes = ax.figure, [ax] * len(groups)
    targets = t[["commanded_distance_m", "commanded_angle_deg"]].drop_duplicates()
    tcol = {
        tuple(r): c
        for r, c in zip(targets.itertuples(index=False), _colours(len(targets)), strict=True)
    }
    counts = []
    for gi, (label, g) in enumerate(groups):
        a = axes[gi]
        for key, h in g.groupby(["commanded_distance_m", "commanded_angle_deg"], sort=True):
            c = tcol[tuple(key)]
            x = h["rest_dx_m"].to_numpy(float)
            y = h["rest_dy_m"].to_numpy(float)
            ok = np.isfinite(x) & np.isfinite(y)
            counts.append(int(ok.sum()))
            a.scatter(x[ok], y[ok], s=10, color=c, alpha=0.8)
            d, ang = float(key[0]), math.radians(float(key[1]))
            a.plot(
                [d * math.cos(ang)],
                [d * math.sin(ang)],
                marker="+",
                ms=10,
                mew=1.5,
                color=c,
                ls="none",
                label=f"{d:g} m at {float(key[1]):+g} deg" if gi == 0 else None,
            )
            _ellipse(a, x[ok], y[ok], c)
        a.plot([0], [0], marker="o", color="black", ms=5)
        a.set_aspect("equal", adjustable="datalim")
        a.set_xlabel("forward from the ball's start (m)")
        if own and panels:
            a.set_title(label, fontsize=9)
        a.grid(True, alpha=0.3)
    for a in axes[: len(groups)]:
        if not own or a.get_subplotspec().is_first_col():
            a.set_ylabel("left of the ball's start (m)")
    for a in axes[len(groups) :]:
        a.set_visible(False)
    axes[0].legend(title="commanded", fontsize=7, title_fontsize=7, loc="best")
    caption = (
        f"Where each kick's ball came to rest (dots), the commanded landing point (+, colour = "
        f"commanded distance and angle) and 95% ellipses of the rest points (normal theory, "
        f"chi-square 2 dof; drawn from 3 kicks up). n = {_range_text(counts)} kicks per "
        f"commanded kick; the ball starts at the black dot."
    )
    title = f"{run.experiment}: kick landing points"
    if own:
        fig.suptitle(title, fontsize=11)
        _caption(fig, caption, True)
    else:
        ax.set_title(
            f"{title}\nn = {_range_text(counts)} kicks per command, 95% ellipses", fontsize=9
        )
    return fig


def calibration_figure(run, ax=None):
    """calibration: t = a ln(d) + b fitted to the run's kicks that moved the ball and stayed on
    the carpet, with its 95% band, the per-time mean distances and the paper's law. A run that
    sweeps legs or headings gets one panel per leg and heading with the law as ``kicksim
    calibrate`` fits and stores it (:func:`kicksim.calibration.plot.node_calibration_figure`: on
    per-time means, slowed kicks at the fastest time); when a node cannot be fitted that way,
    each panel gets a least-squares fit of its kicks; a run of one leg and heading, one panel."""
    from kicksim.calibration.fit import fit_kick_law
    from kicksim.calibration.plot import calibration_figure as draw
    from kicksim.errors import ConfigError

    t = run.trials
    for c in ("interpolation_time_s", "distance_m", "moved"):
        if c not in t.columns:
            raise ConfigError(
                f"no column {c!r} in the trials: the fit figure needs a calibration run",
                source=str(run.path),
            )
    ok = t[~t["failed"]]
    moved = ok["moved"].fillna(False).astype(bool)
    edge = (
        ok["at_carpet_edge"].fillna(False).astype(bool) if "at_carpet_edge" in ok else moved & False
    )
    used = ok[moved & ~edge]
    node_axes = [
        a
        for a in run.axes
        if a.key in ("kick.leg", "kick.heading_outside_deg") and len(a.values) > 1
    ]
    surface = run.config.get("kick", {}).get("surface", "")
    if ax is None and node_axes and {"leg", "cmd_heading_deg"} <= set(used.columns):
        # the laws as `kicksim calibrate` fits and stores them, per leg and heading
        from kicksim.calibration.fit import fit_nodes
        from kicksim.calibration.plot import node_calibration_figure

        try:
            nodes = fit_nodes(used)
        except ValueError:  # a node without the times its law needs: fitted panel by panel
            nodes = []
        if nodes:
            return node_calibration_figure(
                nodes,
                used,
                title=f"{run.experiment}: kick laws on {surface}",
                n_excluded=int((~moved).sum()),
            )
    groups = _facet_groups(used, node_axes)
    fits, problems = [], []
    for label, g in groups:
        try:
            fits.append(
                (
                    label,
                    g,
                    fit_kick_law(
                        g["interpolation_time_s"].to_numpy(float), g["distance_m"].to_numpy(float)
                    ),
                )
            )
        except ValueError as e:
            problems.append(f"{label or 'all kicks'}: {e}")
    if not fits:
        raise ConfigError(
            "cannot fit the kick law on this run's kicks: " + "; ".join(problems),
            source=str(run.path),
        )
    if ax is not None or len(fits) == 1:
        label, g, fit = fits[0]
        if ax is None:
            return draw(
                fit,
                g["interpolation_time_s"],
                g["distance_m"],
                title=f"{run.experiment}: kick law on {surface}" + (f", {label}" if label else ""),
                n_excluded=int((~moved).sum()),
            )
        return draw(
            fit,
            g["interpolation_time_s"],
            g["distance_m"],
            ax=ax,
            title=label or f"kick law on {surface}",
            n_excluded=int((~moved).sum()),
        )
    ncols, nrows = _grid(len(fits), 4)
    fig, axes = _new_figure(ncols, nrows, panel=(3.8, 3.2), sharey=True, sharex=True)
    for i, (label, g, fit) in enumerate(fits):
        draw(
            fit, g["interpolation_time_s"], g["distance_m"], ax=axes[i], legend=i == 0, title=label
        )
        axes[i].title.set_fontsize(8.5)
        axes[i].xaxis.label.set_fontsize(7.5)
        if i % ncols:
            axes[i].set_ylabel("")
        if i < len(fits) - ncols:
            axes[i].set_xlabel("")
    for a in axes[len(fits) :]:
        a.set_visible(False)
    per = [int(g.shape[0]) for _, g, _ in fits]
    caption = (
        f"Kick law t = a ln(d) + b fitted per leg and heading to the kicks that moved the ball "
        f"and stayed on the carpet (n = {_range_text(per)} kicks per panel; "
        f"{int((~moved).sum())} did not move the ball). Band: 95% confidence interval of the "
        f"fitted mean time; diamonds: mean distance per time with its 95% Student t interval; "
        f"dashed: the paper's law."
        + (" Not fitted: " + "; ".join(problems) + "." if problems else "")
    )
    fig.suptitle(f"{run.experiment}: kick law on {surface}", fontsize=11)
    _caption(fig, caption, True)
    return fig


def save_figure(fig, path: str | Path, formats=("png",)) -> list[Path]:
    """Write ``fig`` as ``path`` with each suffix in ``formats`` (atomically); returns the files."""
    from kicksim.experiment.store import atomic_path

    path = Path(path)
    out = []
    for fmt in formats:
        p = path.with_suffix(f".{fmt}")
        with atomic_path(p, sync=False) as tmp:
            fig.savefig(tmp, format=fmt, dpi=110)
        out.append(p)
    return out
