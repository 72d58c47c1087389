"""Fit of the paper's kick law ``t = a ln(d) + b`` (Section II, eq. 1; t in s, d in mm).

The interpolation time is what the experimenter sets; the achieved distance is the noisy outcome
(repeats at one time scatter in distance, not in time). So the regression is the classical
calibration one: ordinary least squares of ``ln d`` on ``t`` (:func:`scipy.stats.linregress`),
``ln d = alpha + beta t``, inverted to the law's form ``a = 1 / beta``, ``b = -alpha / beta``.
Regressing ``t`` on ``ln d`` instead would put the distance noise in the regressor and shrink
``|a|`` towards zero (errors-in-variables attenuation), biasing every commanded distance.

Intervals: ``a``'s is exact, the image of beta's Student-t interval under ``1 / beta``; ``b``'s is
the delta-method standard error with the Student-t quantile (``n - 2`` degrees of freedom). The
standard errors of a and b are delta-method ones. R² is that of the straight line (the same either
way round).

The paper's constants: ``a = -0.215``, ``b = 1.824``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

PAPER_A = -0.215
PAPER_B = 1.824
"""The paper's fit on its lab carpet (t in s, d in mm)."""

MIN_POINTS = 3
"""Fewest (time, distance) pairs a fit accepts: two parameters plus one degree of freedom."""


@dataclass(frozen=True)
class CalibrationFit:
    """The fitted law and its statistics.

    ``a`` (s per unit ln mm) and ``b`` (s); ``se_a``/``se_b`` standard errors; ``ci_a``/``ci_b``
    two-sided intervals at ``confidence``; ``r2`` of the line; ``residual_sd_s`` the residual
    standard deviation expressed in time (s) and ``residual_sd_ln_d`` in ln distance (what the fit
    minimises); ``residuals_s`` observed minus law time, in input order; ``n`` pairs used.
    """

    a: float
    b: float
    se_a: float
    se_b: float
    ci_a: tuple[float, float]
    ci_b: tuple[float, float]
    r2: float
    n: int
    residual_sd_s: float
    confidence: float = 0.95
    residuals_s: tuple[float, ...] = field(default=(), repr=False)
    residual_sd_ln_d: float = float("nan")
    mean_t_s: float = float("nan")
    sxx_t: float = float("nan")
    bootstrap_ab: tuple[tuple[float, float], ...] = field(default=(), repr=False)
    """(a, b) of each bootstrap refit, for a law fitted to the commands (:func:`fit_to_commands`):
    its intervals and band come from them; empty for a least-squares fit."""
    command_range_m: tuple[float, float] | None = None
    """The commands a law fitted to the commands was fitted over; None for least squares."""

    @property
    def method(self) -> str:
        if self.command_range_m is None:
            return "OLS of ln(d_mm) on t, inverted (a = 1/slope, b = -intercept/slope)"
        lo, hi = self.command_range_m
        return (
            f"fitted to the commands: least mean |ln(achieved / commanded)| over {lo:g}-{hi:g} m "
            "(evenly in ln d), achieved read off the per-time means; percentile bootstrap "
            "intervals (kicks resampled within each time)"
        )

    def time_for(self, distance_m):
        """Interpolation time (s) the fit gives for a distance (m); not clamped."""
        return self.a * np.log(np.asarray(distance_m, dtype=float) * 1000.0) + self.b

    def distance_for(self, interpolation_time_s):
        """The inverse: the distance (m) the fit predicts for an interpolation time (s)."""
        return np.exp((np.asarray(interpolation_time_s, dtype=float) - self.b) / self.a) / 1000.0

    def summary(self) -> dict:
        """The fit as plain JSON-able numbers (no residuals)."""
        d = asdict(self)
        d.pop("residuals_s")
        d.pop("bootstrap_ab")
        d["method"] = self.method
        d["ci_a"] = list(self.ci_a)
        d["ci_b"] = list(self.ci_b)
        return d


def fit_kick_law(interpolation_time_s, distance_m, *, confidence: float = 0.95) -> CalibrationFit:
    """Fit ``t = a ln(1000 d) + b`` to paired times (s) and achieved distances (m).

    Raises ValueError on fewer than :data:`MIN_POINTS` pairs, non-positive distances, fewer than
    two distinct times, or no detectable dependence of distance on time (the slope's interval
    contains 0, so ``a = 1 / beta`` has no finite interval).
    """
    from scipy import stats

    t = np.asarray(interpolation_time_s, dtype=float).ravel()
    d = np.asarray(distance_m, dtype=float).ravel()
    if t.shape != d.shape:
        raise ValueError(f"{t.size} times but {d.size} distances")
    if t.size < MIN_POINTS:
        raise ValueError(f"need at least {MIN_POINTS} (time, distance) pairs to fit, got {t.size}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(d))):
        raise ValueError("times and distances must be finite")
    if np.any(d <= 0):
        raise ValueError("distances must be positive (ln d is undefined otherwise)")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if np.ptp(t) == 0:
        raise ValueError("all interpolation times are equal: the law cannot be determined")
    y = np.log(d * 1000.0)
    if np.ptp(y) == 0:
        raise ValueError("all distances are equal: the distance does not depend on the time")
    res = stats.linregress(t, y)
    n = int(t.size)
    dof = n - 2
    beta, alpha = float(res.slope), float(res.intercept)
    se_beta, se_alpha = float(res.stderr), float(res.intercept_stderr)
    resid_y = y - (alpha + beta * t)
    exact = dof > 0 and float(resid_y @ resid_y) <= 1e-24 * max(1.0, float(y @ y))
    q = float(stats.t.ppf(0.5 + confidence / 2.0, dof)) if dof > 0 else float("inf")
    if beta == 0 or (not exact and abs(beta) <= q * se_beta):
        raise ValueError(
            f"no detectable dependence of distance on interpolation time (slope of ln d on t "
            f"{beta:.3g} ± {se_beta:.2g}); check the data"
        )
    a = 1.0 / beta
    b = -alpha / beta
    # covariance of (alpha, beta) from OLS: Cov = -mean(t) Var(beta)
    cov_ab = -float(t.mean()) * se_beta**2
    se_a = se_beta / beta**2
    var_b = se_alpha**2 / beta**2 + alpha**2 * se_beta**2 / beta**4 - 2 * alpha * cov_ab / beta**3
    se_b = float(np.sqrt(max(var_b, 0.0)))
    lo_beta, hi_beta = beta - q * se_beta, beta + q * se_beta
    ci_a = tuple(sorted((1.0 / lo_beta, 1.0 / hi_beta))) if not exact else (a, a)
    resid_t = t - (a * y + b)
    sd = float(np.sqrt(float(resid_t @ resid_t) / dof)) if dof > 0 else float("nan")
    return CalibrationFit(
        a=a,
        b=b,
        se_a=float(se_a),
        se_b=se_b,
        ci_a=(float(ci_a[0]), float(ci_a[1])),
        ci_b=(b - q * se_b, b + q * se_b),
        r2=float(res.rvalue**2),
        n=n,
        residual_sd_s=sd,
        confidence=float(confidence),
        residuals_s=tuple(float(r) for r in resid_t),
        residual_sd_ln_d=float(np.sqrt(float(resid_y @ resid_y) / dof))
        if dof > 0
        else float("nan"),
        mean_t_s=float(t.mean()),
        sxx_t=float(((t - t.mean()) ** 2).sum()),
    )


def mean_band(fit: CalibrationFit, distance_m) -> tuple[np.ndarray, np.ndarray]:
    """Confidence band (for plots) of the time whose mean ln distance is ``ln(1000 d)``.

    For each time t the fitted mean ``ln d`` has a Student-t interval; mapped through the law it
    gives a band of distances around the line, returned as the times bracketing each distance:
    at distance d, ``t(d) ± q s sqrt(1/n + (t(d) - mean t)^2 / Sxx) * |a|``.
    """
    from scipy import stats

    x = np.log(np.asarray(distance_m, dtype=float) * 1000.0)
    t0 = fit.a * x + fit.b
    if fit.bootstrap_ab:  # a law fitted to the commands: percentiles of the refits' times
        ab = np.asarray(fit.bootstrap_ab, dtype=float)
        ts = ab[:, :1] * x[None, :] + ab[:, 1:]
        tail = 50.0 * (1.0 - fit.confidence)
        lo, hi = np.percentile(ts, [tail, 100.0 - tail], axis=0)
        return lo, hi
    q = float(stats.t.ppf(0.5 + fit.confidence / 2.0, fit.n - 2))
    half_ln = q * fit.residual_sd_ln_d * np.sqrt(1.0 / fit.n + (t0 - fit.mean_t_s) ** 2 / fit.sxx_t)
    half = np.abs(fit.a) * half_ln
    return t0 - half, t0 + half


# --- per leg and heading ------------------------------------------------------------------------
@dataclass(frozen=True)
class NodeFit:
    """The law of one leg at one heading, fitted on per-time means.

    Kicks at the same interpolation time share that time's deviation from the law (the
    physics' response is not exactly log-linear). ``regression`` is ordinary least squares of
    the per-time mean ``ln d`` on ``t`` (its intervals use the scatter of those means, with
    ``n_times - 2`` degrees of freedom), and ``lack_of_fit_F``/``_p`` test the log-linear form
    against the replicates (pure error: kicks at one time). ``fit`` is the law the engine uses:
    fitted to the commands (:func:`fit_to_commands`, ``command_range_m``), or the regression
    when the node was fitted without a command range. ``command_error`` and
    ``regression_command_error``: :func:`command_error` of each (NaN without a range). Times
    shorter than ``t_fastest_s`` give the kick at ``t_fastest_s`` and are counted there."""

    leg: str
    heading_outside_deg: float
    t_fastest_s: float
    fit: CalibrationFit
    n_kicks: int
    n_times: int
    lack_of_fit_F: float
    lack_of_fit_p: float
    pure_error_sd_ln_d: float
    regression: CalibrationFit | None = None
    command_error: float = float("nan")
    regression_command_error: float = float("nan")

    def document(self) -> dict:
        f = self.fit
        reg = self.regression or f
        return {
            "leg": self.leg,
            "heading_outside_deg": float(self.heading_outside_deg),
            "method": f.method,
            "a": f.a,
            "b": f.b,
            "t_fastest_s": float(self.t_fastest_s),
            "reach_m": float(f.distance_for(self.t_fastest_s)),
            "se_a": f.se_a,
            "se_b": f.se_b,
            "ci_a": list(f.ci_a),
            "ci_b": list(f.ci_b),
            "confidence": f.confidence,
            "r2_of_means": f.r2,
            "n_times": self.n_times,
            "n_kicks": self.n_kicks,
            "lack_of_fit_F": _finite_or_none(self.lack_of_fit_F),
            "lack_of_fit_p": _finite_or_none(self.lack_of_fit_p),
            "pure_error_sd_ln_d": _finite_or_none(self.pure_error_sd_ln_d),
            "residual_sd_of_means_ln_d": _finite_or_none(f.residual_sd_ln_d),
            "command_range_m": list(f.command_range_m) if f.command_range_m else None,
            "command_mean_abs_ln_error": _finite_or_none(self.command_error),
            "ols_a": reg.a,
            "ols_b": reg.b,
            "ols_command_mean_abs_ln_error": _finite_or_none(self.regression_command_error),
        }


def _finite_or_none(x):
    x = float(x)
    return x if np.isfinite(x) else None


def fit_on_time_means(
    interpolation_time_s, distance_m, *, t_fastest_s: float = 0.05, confidence: float = 0.95
):
    """(CalibrationFit on the per-time means of ln d, n_times, lack-of-fit F, p, pure-error sd).

    ``distance_m`` > 0. Raises ValueError when fewer than three distinct times remain."""
    from scipy import stats

    t = np.maximum(np.asarray(interpolation_time_s, float).ravel(), t_fastest_s)
    d = np.asarray(distance_m, float).ravel()
    if np.any(d <= 0) or not np.all(np.isfinite(d)):
        raise ValueError("distances must be positive and finite")
    y = np.log(d * 1000.0)
    keys = np.round(t, 9)
    times = np.unique(keys)
    if times.size < MIN_POINTS:
        raise ValueError(
            f"need at least {MIN_POINTS} distinct interpolation times at or above "
            f"the fastest ({t_fastest_s:.3f} s), got {times.size}"
        )
    means = np.array([y[keys == k].mean() for k in times])
    counts = np.array([(keys == k).sum() for k in times])
    fit = fit_kick_law(times, np.exp(means) / 1000.0, confidence=confidence)
    # lack of fit against the straight line through all kicks
    res = stats.linregress(keys, y)
    line = res.intercept + res.slope * times
    ss_lof = float((counts * (means - line) ** 2).sum())
    ss_pe = float(sum(((y[keys == k] - m) ** 2).sum() for k, m in zip(times, means, strict=True)))
    df_lof, df_pe = times.size - 2, y.size - times.size
    if df_lof > 0 and df_pe > 0 and ss_pe > 0:
        F = (ss_lof / df_lof) / (ss_pe / df_pe)
        p = float(stats.f.sf(F, df_lof, df_pe))
    else:
        F = p = float("nan")
    pe_sd = float(np.sqrt(ss_pe / df_pe)) if df_pe > 0 else float("nan")
    return fit, int(times.size), float(F), p, pe_sd


COMMAND_RANGE_M = (0.5, 3.5)
"""The distances a forward kick is commanded (the paper's 0.5-3.5 m): its law is fitted to them
(:func:`fit_to_commands`)."""

COMMAND_POINTS = 61
"""Commands the fit to the commands averages over, spaced evenly in ln distance over the range."""

LAW_BOOTSTRAP_RESAMPLES = 200
"""Bootstrap refits behind the intervals of a law fitted to the commands."""


def _response(interpolation_time_s, distance_m, t_fastest_s: float):
    """(times, per-time mean ln d_mm, per-time ln d_mm arrays) of kicks, the times shorter than
    ``t_fastest_s`` counted there (as :func:`fit_on_time_means` counts them)."""
    t = np.maximum(np.asarray(interpolation_time_s, float).ravel(), t_fastest_s)
    d = np.asarray(distance_m, float).ravel()
    if t.shape != d.shape:
        raise ValueError(f"{t.size} times but {d.size} distances")
    if np.any(d <= 0) or not np.all(np.isfinite(d)) or not np.all(np.isfinite(t)):
        raise ValueError("times and distances must be finite and distances positive")
    y = np.log(d * 1000.0)
    keys = np.round(t, 9)
    times = np.unique(keys)
    groups = [y[keys == k] for k in times]
    return times, np.array([g.mean() for g in groups]), groups


def _command_targets(command_range_m) -> np.ndarray:
    lo, hi = (float(v) for v in command_range_m)
    if not 0 < lo < hi:
        raise ValueError(f"command range must be 0 < lo < hi, got {command_range_m}")
    return np.log(np.geomspace(lo, hi, COMMAND_POINTS) * 1000.0)


def command_error(a: float, b: float, times, mean_ln_d, command_range_m=COMMAND_RANGE_M) -> float:
    """The mean |ln(achieved / commanded)| of a law ``t = a ln d + b`` over commands spread
    evenly in ln distance over ``command_range_m``, the achieved distance read off the measured
    response (per-time means of ln d, linear between the swept times, the engine's clamping to
    the swept range at its ends). For small errors it is the mean relative distance error."""
    x = _command_targets(command_range_m)
    return _mean_abs_ln_error(a, b, np.asarray(times, float), np.asarray(mean_ln_d, float), x)


def _mean_abs_ln_error(a: float, b: float, times, means, x) -> float:
    """:func:`command_error` at the command targets ``x`` (ln mm)."""
    tc = np.clip(a * x + b, times[0], times[-1])
    return float(np.mean(np.abs(np.interp(tc, times, means) - x)))


def _minimise_command_error(times, means, x, start, restarts: int = 1) -> tuple[float, float]:
    from scipy.optimize import minimize

    def loss(p):
        return _mean_abs_ln_error(p[0], p[1], times, means, x)

    best = np.asarray(start, float)
    for _ in range(1 + restarts):  # restarted: the loss is piecewise linear, a simplex can stall
        r = minimize(
            loss,
            best,
            method="Nelder-Mead",
            options={"xatol": 1e-7, "fatol": 1e-10, "maxiter": 4000},
        )
        best = r.x
    return float(best[0]), float(best[1])


def fit_to_commands(
    interpolation_time_s,
    distance_m,
    *,
    t_fastest_s: float = 0.05,
    command_range_m=COMMAND_RANGE_M,
    confidence: float = 0.95,
    resamples: int = LAW_BOOTSTRAP_RESAMPLES,
    seed: int = 0,
    start: CalibrationFit | None = None,
) -> CalibrationFit:
    """The law ``t = a ln(d_mm) + b`` whose commands land nearest: (a, b) minimising
    :func:`command_error` over ``command_range_m`` on the kicks' measured response, started from
    the least-squares fit of the per-time means (:func:`fit_on_time_means`).

    Why not least squares: the physics' response is not log-linear (distance grows about with the
    square of the swing's speed, and the speed with 1/t), so the straight line through all swept
    times errs in an S over the range, and where it errs is set by which times were swept, not by
    where the kicks are commanded. This fit puts the unavoidable error where it costs the
    commands least (in the mean relative error; the median of the verification follows it).

    Intervals: percentile bootstrap (``resamples`` refits, kicks resampled within each time, the
    times kept; generator seeded by ``seed``); ``se_a``/``se_b`` the refits' standard
    deviations; ``r2``, the residuals and their standard deviations are those of the per-time
    means about this law. ``start``: the least-squares fit of the same kicks when the caller has
    it (else it is made here). Raises ValueError as :func:`fit_on_time_means` does, or when the
    fitted law does not shorten the kick with the time (``a >= 0``)."""
    times, means, groups = _response(interpolation_time_s, distance_m, t_fastest_s)
    ols = (
        start
        or fit_on_time_means(
            interpolation_time_s, distance_m, t_fastest_s=t_fastest_s, confidence=confidence
        )[0]
    )
    x = _command_targets(command_range_m)
    a, b = _minimise_command_error(times, means, x, (ols.a, ols.b))
    if not (np.isfinite(a) and np.isfinite(b)) or a >= 0:
        raise ValueError(
            f"the law fitted to the commands does not shorten the kick with the time "
            f"(a = {a:.3g}); check the data"
        )
    rng = np.random.default_rng(seed)
    draws = [rng.integers(0, g.size, size=(resamples, g.size)) for g in groups]
    boot_means = np.stack([g[i].mean(axis=1) for g, i in zip(groups, draws, strict=True)], axis=1)
    boot = np.array([_minimise_command_error(times, m, x, (a, b), 0) for m in boot_means])
    tail = 50.0 * (1.0 - confidence)
    ci_a = tuple(float(v) for v in np.percentile(boot[:, 0], [tail, 100.0 - tail]))
    ci_b = tuple(float(v) for v in np.percentile(boot[:, 1], [tail, 100.0 - tail]))
    n = int(times.size)
    dof = n - 2
    resid_y = means - (times - b) / a
    resid_t = times - (a * means + b)
    ss_tot = float(((means - means.mean()) ** 2).sum())
    return CalibrationFit(
        a=a,
        b=b,
        se_a=float(boot[:, 0].std(ddof=1)),
        se_b=float(boot[:, 1].std(ddof=1)),
        ci_a=(ci_a[0], ci_a[1]),
        ci_b=(ci_b[0], ci_b[1]),
        r2=1.0 - float(resid_y @ resid_y) / ss_tot if ss_tot > 0 else float("nan"),
        n=n,
        residual_sd_s=float(np.sqrt(float(resid_t @ resid_t) / dof)) if dof > 0 else math.nan,
        confidence=float(confidence),
        residuals_s=tuple(float(r) for r in resid_t),
        residual_sd_ln_d=float(np.sqrt(float(resid_y @ resid_y) / dof)) if dof > 0 else math.nan,
        mean_t_s=float(times.mean()),
        sxx_t=float(((times - times.mean()) ** 2).sum()),
        bootstrap_ab=tuple((float(p), float(q)) for p, q in boot),
        command_range_m=(float(np.exp(x[0])) / 1000.0, float(np.exp(x[-1])) / 1000.0),
    )


PLATEAU_FRACTION = 0.95
"""A time belongs to the fastest kick's plateau while its mean distance is at least this share
of the mean at the shortest time swept."""


def plateau_end_s(interpolation_time_s, distance_m) -> float:
    """The longest swept time whose mean distance is still on the fastest kick's plateau (at
    least :data:`PLATEAU_FRACTION` of the mean at the shortest time, and every shorter time too):
    where the joints' limits, not the interpolation time, set the kick. The swing's motion time
    (``kick_motion_s``) misses the plateau of kicks whose ankle roll is clipped (30 deg outside),
    which the physics shows."""
    t = np.round(np.asarray(interpolation_time_s, float), 9)
    d = np.asarray(distance_m, float)
    times = np.unique(t)
    if times.size == 0:
        return 0.05
    means = np.array([d[t == k].mean() for k in times])
    end = times[0]
    for k, m in zip(times, means, strict=True):
        if m < PLATEAU_FRACTION * means[0]:
            break
        end = k
    return float(end)


def effective_times(kicks) -> np.ndarray:
    """The time each kick's swing really took: its interpolation time, or, for a kick the
    joints slowed (``kick_motion_s`` longer than its time), the median swing time of the slowed
    kicks of its leg and heading: all of them are the fastest kick (their swing times differ by
    a few milliseconds with the Check Ball estimate)."""
    t = kicks["interpolation_time_s"].to_numpy(float).copy()
    if "kick_motion_s" not in kicks:
        return t
    m = kicks["kick_motion_s"].to_numpy(float)
    slowed = np.isfinite(m) & (m > t + 1e-6)
    if "leg" in kicks and "cmd_heading_deg" in kicks:
        groups = (
            kicks["leg"].astype(str) + "|" + kicks["cmd_heading_deg"].round(6).astype(str)
        ).to_numpy()
    else:
        groups = np.zeros(len(t), dtype=object)
    for g in set(groups[slowed]):
        sel = slowed & (groups == g)
        t[sel] = round(float(np.median(m[sel])), 4)
    return t


def fitted_times(kicks, t_fastest_s: float) -> np.ndarray:
    """The times a law is fitted at (what :func:`fit_on_time_means` does to the times it is
    given): each kick's :func:`effective_times`, those shorter than ``t_fastest_s`` counted there."""
    return np.maximum(effective_times(kicks), t_fastest_s)


def node_keys(kicks) -> tuple[np.ndarray, np.ndarray]:
    """Each kick's node: (leg, commanded heading to the leg's outside in degrees, rounded to
    1e-6 and never -0), from the columns ``leg`` and ``cmd_heading_deg``."""
    legs = kicks["leg"].astype(str).to_numpy()
    sign = np.where(legs == "left", 1.0, -1.0)
    return legs, np.round(kicks["cmd_heading_deg"].to_numpy(float) * sign, 6) + 0.0


def fit_nodes(
    kicks, *, confidence: float = 0.95, command_range_m=COMMAND_RANGE_M, seed: int = 0
) -> list[NodeFit]:
    """One :class:`NodeFit` per (leg, heading to its outside) in a table of kicks with columns
    ``leg``, ``cmd_heading_deg``, ``interpolation_time_s``, ``distance_m`` and optionally
    ``kick_motion_s`` (the kicks to use). Each node's fastest time is the shortest swing its
    kicks took, or the end of the plateau the data show (:func:`plateau_end_s`). Each law is
    fitted to the commands over ``command_range_m`` (:func:`fit_to_commands`; its bootstrap
    seeded from ``seed`` and the node's place in the order), or is the regression when
    ``command_range_m`` is None."""
    legs, h_out = node_keys(kicks)
    t_all = effective_times(kicks)
    d_all = kicks["distance_m"].to_numpy(float)
    out: list[NodeFit] = []
    for leg in ("left", "right"):
        for h in sorted(set(h_out[legs == leg])):
            sel = (legs == leg) & (h_out == h)
            t_fast = max(float(t_all[sel].min()), plateau_end_s(t_all[sel], d_all[sel]))
            if t_fast >= float(t_all[sel].max()):
                raise ValueError(
                    f"{leg} leg at {h:g} deg to its outside: no detectable "
                    "dependence of distance on interpolation time (every time "
                    "gives the fastest kick's distance); check the data"
                )
            try:
                fit, n_times, F, p, pe = fit_on_time_means(
                    t_all[sel], d_all[sel], t_fastest_s=t_fast, confidence=confidence
                )
                law, err, reg_err = fit, math.nan, math.nan
                if command_range_m is not None:
                    law = fit_to_commands(
                        t_all[sel],
                        d_all[sel],
                        t_fastest_s=t_fast,
                        command_range_m=command_range_m,
                        confidence=confidence,
                        seed=int(seed) * 1000 + len(out),
                        start=fit,
                    )
                    times, means, _ = _response(t_all[sel], d_all[sel], t_fast)
                    err = command_error(law.a, law.b, times, means, command_range_m)
                    reg_err = command_error(fit.a, fit.b, times, means, command_range_m)
            except ValueError as e:
                raise ValueError(f"{leg} leg at {h:g} deg to its outside: {e}") from None
            out.append(
                NodeFit(
                    leg,
                    float(h),
                    t_fast,
                    law,
                    int(sel.sum()),
                    n_times,
                    F,
                    p,
                    pe,
                    regression=fit,
                    command_error=err,
                    regression_command_error=reg_err,
                )
            )
    return out


# --- the side kick -----------------------------------------------------------------------------
@dataclass(frozen=True)
class ResponseSmoothness:
    """How smoothly one node's mean distance follows the interpolation time, over the times above
    its fastest (those the joints do not slow; kicks at one time are repeats).

    - *Neighbouring times* (consecutive times of the sweep): ``n_pairs``, of which
      ``n_pairs_beyond_spread`` have means differing by more than the larger of the two times'
      standard deviations (issue 11's criterion); ``median_step_rel`` the median relative step of
      the mean and ``median_cv`` the median coefficient of variation of the kicks at one time.
      A response that follows the law steps by ``1 - exp(-dt / |a|)`` per ``dt``, so the
      criterion measures the law's slope against the kick's scatter as much as roughness.
    - *Jumps*: each interior time's mean ln d against the midpoint of its neighbours' (the second
      difference), divided by its standard error from the kicks; ``n_jumps`` of the
      ``n_interior`` times are beyond the 95 % Student t quantile (Welch-Satterthwaite degrees
      of freedom; about 5 % of a smooth response, whose curvature over two steps is well below
      the kicks' error), ``max_abs_z`` the largest ratio.
    - ``n_rises`` of ``n_steps``: the mean rising from one time to the next.
    """

    leg: str
    heading_outside_deg: float
    n_pairs: int
    n_pairs_beyond_spread: int
    median_step_rel: float
    median_cv: float
    n_interior: int
    n_jumps: int
    max_abs_z: float
    n_rises: int
    n_steps: int

    def document(self) -> dict:
        return {
            k: _finite_or_none(v) if isinstance(v, float) else v for k, v in asdict(self).items()
        }


JUMP_LEVEL = 0.95
"""A second difference beyond its two-sided Student t interval at this level (Welch-Satterthwaite
degrees of freedom: the standard error is estimated from a few kicks per time) counts as a jump;
a smooth response has about 1 - JUMP_LEVEL of its interior times beyond."""


def response_smoothness(kicks, nodes: list[NodeFit]) -> list[ResponseSmoothness]:
    """:class:`ResponseSmoothness` of each node, from the kicks :func:`fit_nodes` fitted it to
    (times with at least two kicks that moved the ball)."""
    from scipy import stats

    legs, h_out = node_keys(kicks)
    t_all = np.round(kicks["interpolation_time_s"].to_numpy(float), 9)
    d_all = kicks["distance_m"].to_numpy(float)
    out = []
    for n in nodes:
        sel = (legs == n.leg) & (h_out == n.heading_outside_deg) & (t_all > n.t_fastest_s + 1e-9)
        times = np.unique(t_all[sel])
        groups = [d_all[sel & (t_all == t)] for t in times]
        groups = [g for g in groups if g.size >= 2 and np.all(g > 0)]
        mean = np.array([g.mean() for g in groups])
        sd = np.array([g.std(ddof=1) for g in groups])
        ln_mean = np.array([np.log(g).mean() for g in groups])
        ln_u = np.array([np.log(g).var(ddof=1) / g.size for g in groups])  # se^2 of ln_mean
        dof = np.array([g.size - 1 for g in groups], dtype=float)
        steps = np.abs(np.diff(mean))
        beyond = int((steps > np.maximum(sd[:-1], sd[1:])).sum()) if mean.size > 1 else 0
        z, jumps = [], 0
        for i in range(1, mean.size - 1):
            u = ln_u[i - 1 : i + 2] * np.array([0.25, 1.0, 0.25])  # weights of the difference
            if u.sum() <= 0:
                continue
            zi = (ln_mean[i] - 0.5 * (ln_mean[i - 1] + ln_mean[i + 1])) / math.sqrt(u.sum())
            # Welch-Satterthwaite degrees of freedom of the three times' variance estimates
            df = u.sum() ** 2 / float((u**2 / dof[i - 1 : i + 2]).sum())
            z.append(zi)
            jumps += abs(zi) > stats.t.ppf(0.5 + JUMP_LEVEL / 2, df)
        z_arr = np.abs(np.array(z))
        out.append(
            ResponseSmoothness(
                leg=n.leg,
                heading_outside_deg=n.heading_outside_deg,
                n_pairs=max(mean.size - 1, 0),
                n_pairs_beyond_spread=beyond,
                median_step_rel=float(np.median(steps / mean[:-1])) if mean.size > 1 else math.nan,
                median_cv=float(np.median(sd / mean)) if mean.size else math.nan,
                n_interior=int(z_arr.size),
                n_jumps=int(jumps),
                max_abs_z=float(z_arr.max()) if z_arr.size else math.nan,
                n_rises=int((np.diff(mean) >= 0).sum()),
                n_steps=max(mean.size - 1, 0),
            )
        )
    return out


@dataclass(frozen=True)
class SideNodeFit:
    """The side kick's law of one leg: the distance law (:class:`NodeFit`) and the heading bias,
    the mean achieved minus commanded heading (to the leg's outside, deg) of its kicks, with its
    standard error and the kicks' standard deviation about it. A constant: with the sweep's
    Check Ball noise the heading scatters by about 6 deg, and the trend in the time seen without
    noise (about +6 deg at the fastest kick, +2 to +3 deg from 0.25 to 0.5 s) is not resolved
    by a sweep of this size."""

    node: NodeFit
    heading_bias_deg: float
    heading_bias_se_deg: float
    heading_sd_deg: float

    def document(self) -> dict:
        doc = {"kick_type": "side", **self.node.document()}
        doc.update(
            heading_bias_deg=float(self.heading_bias_deg),
            heading_bias_se_deg=_finite_or_none(self.heading_bias_se_deg),
            heading_sd_deg=_finite_or_none(self.heading_sd_deg),
        )
        return doc


def fit_side_nodes(kicks, *, confidence: float = 0.95) -> list[SideNodeFit]:
    """Per leg, the side kick's law (:func:`fit_nodes`) and heading bias, from kicks with the
    columns of :func:`fit_nodes` plus ``heading_error_deg`` (achieved minus commanded)."""
    nodes = fit_nodes(kicks, confidence=confidence, command_range_m=None)
    legs = kicks["leg"].astype(str).to_numpy()
    err = kicks["heading_error_deg"].to_numpy(float)
    out = []
    for n in nodes:
        e = (1.0 if n.leg == "left" else -1.0) * err[legs == n.leg]  # to the leg's outside
        sd = float(e.std(ddof=1)) if e.size > 1 else float("nan")
        out.append(SideNodeFit(n, float(e.mean()), sd / np.sqrt(e.size), sd))
    return out
