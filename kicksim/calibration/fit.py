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
        residual_sd_ln_d=float(np.sqrt(float(resid_y @ resid_y) / dof)) if dof > 0 else float("nan"),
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
    q = float(stats.t.ppf(0.5 + fit.confidence / 2.0, fit.n - 2))
    half_ln = q * fit.residual_sd_ln_d * np.sqrt(1.0 / fit.n + (t0 - fit.mean_t_s) ** 2 / fit.sxx_t)
    half = np.abs(fit.a) * half_ln
    return t0 - half, t0 + half
