"""Building and validating the surrogate kick outcome model (see :mod:`kicksim.outcome.surrogate`).

:func:`fit_kick_model` turns a DataFrame of physics kicks on a Cartesian grid of conditions into
the model document stored in ``configs/kick_models/<surface>.json`` (the kicks of every grid node,
rounded); :func:`validate_kick_model` compares the surrogate with held-out physics kicks condition
by condition (two-sample KS on distance and heading of the kicks that moved the ball, mean
distance, miss and fall rates).

Kick DataFrame columns (as the ``calibration`` kind's rows): ``cmd_distance_m``,
``cmd_heading_deg``, ``perception_noise_m``, ``distance_m``, ``heading_deg``, ``rest_dx_m``,
``rest_dy_m``, ``contact``, ``moved``, ``fell``, ``elapsed_s`` (and ``leg``, optional).
"""

from __future__ import annotations

import numpy as np

from kicksim.outcome.surrogate import FORMAT_VERSION, SurrogateKickModel

CONDITION_COLUMNS = ("cmd_distance_m", "cmd_heading_deg", "perception_noise_m")
REQUIRED_COLUMNS = CONDITION_COLUMNS + (
    "distance_m", "heading_deg", "rest_dx_m", "rest_dy_m", "contact", "moved", "fell", "elapsed_s",
)
MIN_KICKS_PER_NODE = 2
DISTANCE_DECIMALS = 4
"""Stored distances are rounded to 0.1 mm."""
HEADING_DECIMALS = 3
"""Stored headings are rounded to 0.001 deg."""


MEAN_TOL = 0.05
"""The mean-distance tolerance of the validation (issue 4): the pass rule and the verdicts."""

Z_1PCT = 2.5758
"""Two-sided 1% normal quantile: |mean_diff_z| above it means the means differ beyond sampling error."""


def _check(df) -> None:
    missing = [c for c in REQUIRED_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"kick table lacks column(s) {', '.join(missing)}")


def fit_kick_model(df, *, surface: str, calibration: tuple[float, float],
                   provenance: dict | None = None, moved_min_m: float = 0.05) -> dict:
    """Store physics kicks on a full grid of conditions as the model document (JSON-able).

    Every combination of the distinct commanded distances, headings and noise levels must have at
    least ``MIN_KICKS_PER_NODE`` kicks. A kick "moved" the ball when it has foot contact and
    ``moved`` is true.
    """
    _check(df)
    df = df.reset_index(drop=True)
    axes = [np.unique(df[c].to_numpy(float)) for c in CONDITION_COLUMNS]
    if np.any(axes[0] <= 0):
        raise ValueError("commanded distances must be positive")
    groups = {k: g for k, g in df.groupby(list(CONDITION_COLUMNS), sort=True)}
    nodes = []
    for d in axes[0]:
        for h in axes[1]:
            for n in axes[2]:
                g = groups.get((d, h, n))
                if g is None or len(g) < MIN_KICKS_PER_NODE:
                    raise ValueError(
                        f"the grid node (distance {d:g} m, heading {h:g} deg, noise {n:g} m) has "
                        f"{0 if g is None else len(g)} kick(s); every node of the grid needs at least "
                        f"{MIN_KICKS_PER_NODE}")
                moved = (g["moved"].to_numpy(bool) & g["contact"].to_numpy(bool))
                nodes.append({
                    "distance_m": np.round(g["distance_m"].to_numpy(float), DISTANCE_DECIMALS).tolist(),
                    "heading_deg": np.round(g["heading_deg"].to_numpy(float), HEADING_DECIMALS).tolist(),
                    "moved": moved.astype(int).tolist(),
                    "fell": g["fell"].to_numpy(bool).astype(int).tolist(),
                    "elapsed_s": np.round(g["elapsed_s"].to_numpy(float), 3).tolist(),
                })
    h_cmd = df["cmd_heading_deg"].to_numpy(float)
    leg_left_pos = True
    if "leg" in df.columns and (h_cmd > 0).any():
        leg_left_pos = bool((df.loc[h_cmd > 0, "leg"] == "left").mean() >= 0.5)
    hit = df["moved"].to_numpy(bool) & df["contact"].to_numpy(bool)
    return {
        "format_version": FORMAT_VERSION,
        "surface": surface,
        "design": ("conditional empirical model: physics kicks per grid node, resampled jointly at "
                   "a node, quantile-wise multilinear interpolation between nodes"),
        "grid": {"distance_m": axes[0].tolist(), "heading_deg": axes[1].tolist(),
                 "perception_noise_m": axes[2].tolist(),
                 "node_order": "distance-major, then heading, then noise"},
        "calibration": {"a": float(calibration[0]), "b": float(calibration[1])},
        "moved_min_m": float(moved_min_m),
        "leg_left_for_positive_heading": leg_left_pos,
        "n_kicks": int(len(df)),
        "n_moved": int(hit.sum()),
        "n_fell": int(df["fell"].sum()),
        "provenance": dict(provenance or {}),
        "nodes": nodes,
    }


def ks_pvalue(statistic: float, n: int, m: int) -> float:
    """Two-sample KS p-value for samples of sizes n and m (Kolmogorov distribution of the
    effective size n m / (n + m), as scipy's asymptotic two-sample test)."""
    from scipy import stats

    en = n * m / (n + m)
    return float(stats.kstwo.sf(statistic, max(1, int(round(en)))))


def validate_kick_model(model: SurrogateKickModel, held_out, *, n_samples: int = 20000,
                        rng: np.random.Generator, alpha: float = 0.01, mean_tol: float = MEAN_TOL):
    """Per-condition comparison of surrogate samples with held-out physics kicks (a DataFrame).

    Distance and heading are compared over the kicks that moved the ball (a miss is its own
    outcome, compared as a rate). The KS statistic is that of the held-out kicks against
    ``n_samples`` surrogate draws; its p-value is the *two-sample* one with the surrogate's side
    sized by the physics kicks its distribution rests on (``n_model``: the moved kicks of the
    neighbouring grid nodes with positive weight; at a grid node, that node's), because the
    surrogate's distribution is itself an estimate from that many kicks.
    ``mean_rel_err`` = ``|mean_surrogate / mean_physics - 1|`` of the distance (the criterion);
    ``mean_rel_diff`` is the same signed, with its 95% interval (``_lo``, ``_hi``), and
    ``mean_verdict`` says whether that interval shows the difference within ``mean_tol``
    (:func:`mean_verdict`).
    """
    import pandas as pd

    _check(held_out)
    rows = []
    for (d, hdeg, nm), g in held_out.groupby(list(CONDITION_COLUMNS), sort=True):
        s = model.sample_batch(np.full(n_samples, d), np.full(n_samples, np.radians(hdeg)),
                               np.full(n_samples, nm), rng)
        nodes, w = model.neighbours(np.array([d]), np.array([hdeg]), np.array([nm]))
        used = np.unique(nodes[0][w[0] > 1e-12])
        n_model = int(model._n_moved[used].sum())
        moved = (g["moved"] & g["contact"]).to_numpy(bool)
        # both sides at the model file's resolution (the stored kicks are rounded to it), so a
        # deterministic condition (no perception noise) compares equal values as equal
        pdist = np.round(g["distance_m"].to_numpy(float)[moved], DISTANCE_DECIMALS)
        ph = np.round(g["heading_deg"].to_numpy(float)[moved], HEADING_DECIMALS)
        sm = s["moved"]
        sdist = np.round(s["distance_m"][sm], DISTANCE_DECIMALS)
        sh = np.round(np.degrees(s["heading_rad"][sm]), HEADING_DECIMALS)
        enough = len(pdist) >= 2 and len(sdist) >= 2 and n_model >= 2
        if enough:
            from scipy import stats

            D_d = float(stats.ks_2samp(pdist, sdist).statistic)
            D_h = float(stats.ks_2samp(ph, sh).statistic)
            p_d, p_h = ks_pvalue(D_d, len(pdist), n_model), ks_pvalue(D_h, len(ph), n_model)
        else:
            D_d = D_h = p_d = p_h = float("nan")
        mp = float(pdist.mean()) if len(pdist) else float("nan")
        ms = float(sdist.mean()) if len(sdist) else float("nan")
        # standard error of the difference of the two means: held-out kicks, and the n_model
        # physics kicks the surrogate's mean rests on (its own draws' error is negligible)
        se_diff = (float(np.sqrt(pdist.var(ddof=1) / len(pdist) + sdist.var(ddof=1) / n_model))
                   if len(pdist) > 1 and len(sdist) > 1 and n_model > 0 else float("nan"))
        rel, rel_lo, rel_hi = _relative_difference(ms, mp, sdist, pdist, n_model)
        rows.append({
            "cmd_distance_m": d, "cmd_heading_deg": hdeg, "perception_noise_m": nm,
            "n_physics": len(g), "n_physics_moved": int(moved.sum()), "n_model": n_model,
            "ks_distance_D": D_d, "ks_distance_p": p_d, "ks_heading_D": D_h, "ks_heading_p": p_h,
            "mean_distance_physics_m": mp,
            "mean_distance_surrogate_m": ms,
            "mean_rel_err": abs(ms / mp - 1.0) if mp > 0 else float("inf"),
            "mean_diff_z": _z(ms - mp, se_diff),
            "mean_rel_diff": rel, "mean_rel_diff_lo": rel_lo, "mean_rel_diff_hi": rel_hi,
            "mean_physics_se_rel": (float(pdist.std(ddof=1) / np.sqrt(len(pdist)) / mp)
                                    if len(pdist) > 1 and mp > 0 else float("nan")),
            "mean_heading_physics_deg": float(ph.mean()) if len(ph) else float("nan"),
            "mean_heading_surrogate_deg": float(sh.mean()) if len(sh) else float("nan"),
            "sd_distance_physics_m": float(pdist.std(ddof=1)) if len(pdist) > 1 else float("nan"),
            "sd_distance_surrogate_m": float(sdist.std(ddof=1)) if len(sdist) > 1 else float("nan"),
            "miss_rate_physics": float(1 - moved.mean()),
            "miss_rate_surrogate": float(1 - sm.mean()),
            "fall_rate_physics": float(g["fell"].mean()),
            "fall_rate_surrogate": float(s["fell"].mean()),
        })
    table = pd.DataFrame(rows)
    if len(table):
        # NaN p (too few moved kicks to test) counts as not rejected only when both sides agree
        # that the ball (almost) never moves
        table["ks_distance_ok"] = ~(table["ks_distance_p"] < alpha)
        table["ks_heading_ok"] = ~(table["ks_heading_p"] < alpha)
        table["ks_ok"] = table["ks_distance_ok"] & table["ks_heading_ok"]
        table["mean_verdict"] = [mean_verdict(lo, hi, mean_tol)
                                 for lo, hi in zip(table["mean_rel_diff_lo"], table["mean_rel_diff_hi"],
                                                   strict=True)]
    return table


def _relative_difference(ms: float, mp: float, sdist, pdist, n_model: int) -> tuple[float, float, float]:
    """``ms / mp - 1`` and its 95% interval: delta method, the surrogate's mean resting on the
    ``n_model`` physics kicks behind it and the physics mean on the held-out kicks, with the
    Student-t quantile at the Welch-Satterthwaite degrees of freedom of the two parts."""
    from scipy import stats

    if not (mp > 0 and np.isfinite(ms)):
        return float("nan"), float("nan"), float("nan")
    r = ms / mp
    n_p = len(pdist)
    a = sdist.var(ddof=1) / n_model / mp**2 if len(sdist) > 1 and n_model > 1 else 0.0
    b = r**2 * pdist.var(ddof=1) / n_p / mp**2 if n_p > 1 else 0.0
    se = float(np.sqrt(a + b))
    if se == 0.0:
        return r - 1.0, r - 1.0, r - 1.0
    parts = (a**2 / (n_model - 1) if a > 0 else 0.0) + (b**2 / (n_p - 1) if b > 0 else 0.0)
    q = float(stats.t.ppf(0.975, (a + b) ** 2 / parts))
    return r - 1.0, r - 1.0 - q * se, r - 1.0 + q * se


def mean_verdict(lo: float, hi: float, tol: float) -> str:
    """What the 95% interval of the relative mean difference says about ``|difference| <= tol``:
    ``within`` (the interval lies inside +-tol), ``outside`` (it lies beyond), else
    ``undetermined`` (too few kicks to tell)."""
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return "undetermined"
    if -tol <= lo and hi <= tol:
        return "within"
    if lo > tol or hi < -tol:
        return "outside"
    return "undetermined"


def _z(diff: float, se: float) -> float:
    """Difference over its standard error; equal means (to rounding) are 0, whatever the error."""
    if not np.isfinite(se):
        return float("nan")
    if abs(diff) <= 1e-9:
        return 0.0
    return diff / se if se > 0 else float("inf")


def validation_summary(table, *, alpha: float = 0.01, ks_share: float = 0.9,
                       mean_tol: float = MEAN_TOL) -> dict:
    if not len(table):
        return {"conditions": 0, "alpha": alpha, "passed": False}
    err = table["mean_rel_err"].replace([np.inf], np.nan)
    worst = float(table["mean_rel_err"].max())
    share = float(table["ks_ok"].mean())
    return {
        "conditions": int(len(table)),
        "alpha": alpha,
        "ks_not_rejected_share": share,
        "ks_distance_not_rejected_share": float(table["ks_distance_ok"].mean()),
        "ks_heading_not_rejected_share": float(table["ks_heading_ok"].mean()),
        "max_mean_rel_err": worst,
        "median_mean_rel_err": float(err.median()),
        "mean_within_tol_share": float((table["mean_rel_err"] <= mean_tol).mean()),
        "mean_tol": mean_tol,
        "mean_z_not_rejected_share": float((table["mean_diff_z"].abs() <= Z_1PCT).mean()),
        "mean_within_established": int((table["mean_verdict"] == "within").sum()),
        "mean_outside_established": int((table["mean_verdict"] == "outside").sum()),
        "mean_undetermined": int((table["mean_verdict"] == "undetermined").sum()),
        "ks_pass": share >= ks_share,
        "mean_pass": worst <= mean_tol,
        "passed": share >= ks_share and worst <= mean_tol,
    }


def midpoints(axis) -> list[float]:
    """Points halfway between neighbouring grid values (geometric for distances is not used:
    the arithmetic midpoint is what a user commands)."""
    a = [float(v) for v in axis]
    return [round((x + y) / 2, 6) for x, y in zip(a[:-1], a[1:], strict=True)]
