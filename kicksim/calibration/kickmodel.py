"""Fitting and validating the surrogate kick outcome model (see :mod:`kicksim.outcome.surrogate`).

:func:`fit_kick_model` turns a DataFrame of physics kicks into the model document stored in
``configs/kick_models/<surface>.json``; :func:`validate_kick_model` compares the surrogate with
held-out physics kicks condition by condition (two-sample KS on distance and heading, mean
distance, miss and fall rates).

Kick DataFrame columns (as the ``calibration`` kind's rows): ``cmd_distance_m``,
``cmd_heading_deg``, ``perception_noise_m``, ``distance_m``, ``heading_deg``, ``rest_dx_m``,
``rest_dy_m``, ``contact``, ``moved``, ``fell``, ``elapsed_s`` (and ``leg``, optional).
"""

from __future__ import annotations

import numpy as np

from kicksim.outcome.surrogate import (
    EVENT_FEATURES,
    FORMAT_VERSION,
    MEAN_FEATURES,
    SCALE_FEATURES,
    SurrogateKickModel,
    encode,
    features,
    gp_mean,
)

CONDITION_COLUMNS = ("cmd_distance_m", "cmd_heading_deg", "perception_noise_m")
REQUIRED_COLUMNS = CONDITION_COLUMNS + (
    "distance_m", "heading_deg", "rest_dx_m", "rest_dy_m", "contact", "moved", "fell", "elapsed_s",
)
RIDGE = 1e-6
"""Relative ridge on the least-squares fits (numerical stability only)."""
EVENT_RIDGE = 1.0
"""L2 penalty on the non-intercept weights of the miss and fall logistic fits."""


def _wrap_deg(x):
    return (np.asarray(x, dtype=float) + 180.0) % 360.0 - 180.0


def _lstsq(X: np.ndarray, Y: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
    """(Weighted) least squares with a tiny relative ridge."""
    lam = RIDGE * len(X)
    Xw = X if w is None else X * w[:, None]
    A = Xw.T @ X + lam * np.eye(X.shape[1])
    return np.linalg.solve(A, Xw.T @ Y)


MEAN_CANDIDATES = (
    ("1",),
    ("1", "u", "h", "n"),
    ("1", "u", "h", "habs", "n"),
    ("1", "u", "u2", "h", "habs", "h2", "n"),
    ("1", "u", "u2", "h", "habs", "h2", "uh", "uhabs", "n", "nu", "n2", "nhabs"),
    MEAN_FEATURES,
)
SCALE_CANDIDATES = (("1",), ("1", "n"), ("1", "logn"), ("1", "u", "n"), ("1", "u", "logn"),
                    ("1", "u", "h", "habs", "n"), SCALE_FEATURES)
"""Nested feature sets; each target takes the one with the lowest BIC (so a flat response is
not fitted with a quadratic's estimation noise)."""


def _select_fit(all_names, candidates, u, h, n, y, w=None) -> tuple[np.ndarray, tuple[str, ...]]:
    """(Weighted) least squares of y on the BIC-best candidate set; coefficients over ``all_names``."""
    best = None
    m = len(y)
    ww = np.ones(m) if w is None else w / w.mean()
    for names in candidates:
        X = features(names, u, h, n)
        c = _lstsq(X, y, ww)
        rss = float((ww * (y - X @ c) ** 2).sum())
        bic = m * np.log(max(rss, 1e-300) / m) + len(names) * np.log(m)
        if best is None or bic < best[0] - 1e-9:
            best = (bic, names, c)
    _, names, c = best
    full = np.zeros(len(all_names))
    for k, v in zip(names, c, strict=True):
        full[all_names.index(k)] = v
    return full, names


GP_MIN_LENGTHSCALE = 0.15
"""Shortest kernel lengthscale in encoded units (15% in distance, 4.5 deg, 7.5 mm of noise): the GP
follows the response's structure, not single kicks."""
GP_MAX_POINTS = 600
"""At most this many training kicks enter the residual Gaussian process (a seeded subset beyond)."""


def _gp_fit(X: np.ndarray, r: np.ndarray, v: np.ndarray | None = None) -> tuple[dict | None, np.ndarray]:
    """Zero-mean Gaussian process (ARD squared-exponential kernel plus white noise) on the
    residuals ``r`` of the parametric mean, hyperparameters by maximum marginal likelihood.

    ``v`` (relative noise variance per kick, mean 1) makes the white noise heteroscedastic.
    Returns (the GP as JSON-able dict or None when r has no spread, leave-one-out residuals).
    The leave-one-out residuals ``alpha_i / [K^-1]_ii`` are what the kick-to-kick noise looks like
    once the GP's smooth correction is taken out, without the in-sample shrinkage of a smoother.
    """
    from scipy.linalg import solve_triangular
    from scipy.optimize import minimize

    sd0 = float(np.std(r))
    if not sd0 > 1e-12:
        return None, r.copy()
    rs = r / sd0
    m = len(rs)
    v = np.ones(m) if v is None else np.asarray(v, dtype=float) / float(np.mean(v))

    def kern(A, B, ls):
        A, B = A / ls, B / ls
        d2 = (A * A).sum(1)[:, None] + (B * B).sum(1)[None, :] - 2.0 * A @ B.T
        return np.exp(-0.5 * np.maximum(d2, 0.0))

    D = [(X[:, k][:, None] - X[:, k][None, :]) ** 2 for k in range(3)]

    def nll(p):
        """Negative log marginal likelihood and its gradient in the log hyperparameters."""
        ls, sf2, sn2 = np.exp(p[:3]), np.exp(2 * p[3]), np.exp(2 * p[4])
        Kse = np.exp(-0.5 * sum(D[k] / ls[k] ** 2 for k in range(3)))
        Ky = sf2 * Kse + np.diag(sn2 * v + 1e-8)
        try:
            L = np.linalg.cholesky(Ky)
        except np.linalg.LinAlgError:
            return 1e10, np.zeros_like(p)
        Linv = solve_triangular(L, np.eye(m), lower=True)
        a = Linv.T @ (Linv @ rs)
        W = Linv.T @ Linv - np.outer(a, a)  # K^-1 - a a^T
        f = 0.5 * float(rs @ a) + float(np.log(np.diag(L)).sum())
        g = np.empty(5)
        sfK = sf2 * Kse
        for k in range(3):
            g[k] = 0.5 * float((W * (sfK * D[k] / ls[k] ** 2)).sum())
        g[3] = float((W * sfK).sum())
        g[4] = float(np.diag(W) @ v) * sn2
        return f, g

    p0 = np.log([0.5, 0.5, 0.5, 0.5, 0.8])
    bounds = [(np.log(GP_MIN_LENGTHSCALE), np.log(20.0))] * 3 + [(np.log(1e-3), np.log(10.0)), (np.log(1e-2), np.log(10.0))]
    res = minimize(nll, p0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": 80})
    ls, sf2, sn2 = np.exp(res.x[:3]), np.exp(2 * res.x[3]), np.exp(2 * res.x[4])
    Ky = sd0**2 * (sf2 * kern(X, X, ls) + np.diag(sn2 * v + 1e-8))
    Kinv = np.linalg.inv(Ky)
    alpha = Kinv @ r
    loo = alpha / np.diag(Kinv)
    gp = {"lengthscales": ls.tolist(), "signal_var": float(sd0**2 * sf2), "noise_var": float(sd0**2 * sn2),
          "alpha": alpha.tolist()}
    return gp, loo


def _log_abs(r: np.ndarray) -> np.ndarray:
    absr = np.abs(r)
    return np.log(absr + max(1e-3 * float(np.median(absr)), 1e-12))


def _fit_logistic(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Penalised logistic regression with half a pseudo-event and half a pseudo-non-event."""
    from scipy.optimize import minimize

    Xa = np.vstack([X, X.mean(axis=0), X.mean(axis=0)])
    ya = np.concatenate([y.astype(float), [1.0, 0.0]])
    wa = np.concatenate([np.ones(len(y)), [0.5, 0.5]])

    def loss(w):
        z = Xa @ w
        nll = np.sum(wa * (np.logaddexp(0.0, z) - ya * z))
        return nll + EVENT_RIDGE * float(w[1:] @ w[1:])

    def grad(w):
        z = Xa @ w
        p = 1.0 / (1.0 + np.exp(-z))
        g = Xa.T @ (wa * (p - ya))
        g[1:] += 2 * EVENT_RIDGE * w[1:]
        return g

    w0 = np.zeros(X.shape[1])
    w0[0] = np.log((y.sum() + 0.5) / (len(y) - y.sum() + 0.5))
    res = minimize(loss, w0, jac=grad, method="L-BFGS-B")
    return res.x


def _check(df) -> None:
    missing = [c for c in REQUIRED_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"kick table lacks column(s) {', '.join(missing)}")


def fit_kick_model(df, *, surface: str, calibration: tuple[float, float],
                   provenance: dict | None = None, moved_min_m: float = 0.05,
                   use_gp: bool = True) -> dict:
    """Fit the surrogate to physics kicks; returns the JSON-able model document."""
    _check(df)
    df = df.reset_index(drop=True)
    d_cmd = df["cmd_distance_m"].to_numpy(float)
    h_cmd = df["cmd_heading_deg"].to_numpy(float)
    noise = df["perception_noise_m"].to_numpy(float)
    hit = (df["moved"].to_numpy(bool) & df["contact"].to_numpy(bool))
    n_hit = int(hit.sum())
    if n_hit < 3 * len(MEAN_FEATURES):
        raise ValueError(f"only {n_hit} kicks moved the ball; need at least {3 * len(MEAN_FEATURES)} to fit")
    u, h, n = encode(d_cmd, h_cmd, noise)

    uh, hh, nh = u[hit], h[hit], n[hit]
    Y = np.column_stack([
        np.log(df["distance_m"].to_numpy(float)[hit] / d_cmd[hit]),
        _wrap_deg(df["heading_deg"].to_numpy(float)[hit] - h_cmd[hit]),
        df["elapsed_s"].to_numpy(float)[hit],
    ])
    G = features(MEAN_FEATURES, uh, hh, nh)
    K = features(SCALE_FEATURES, uh, hh, nh)
    beta = np.zeros((len(MEAN_FEATURES), 3))
    gamma = np.zeros((len(SCALE_FEATURES), 3))
    chosen = {}
    Xg = np.column_stack([uh, hh, nh])
    gp_idx = np.arange(len(Xg))
    if len(gp_idx) > GP_MAX_POINTS:
        gp_idx = np.sort(np.random.default_rng(0).choice(len(Xg), GP_MAX_POINTS, replace=False))
    gps = []
    R = np.zeros_like(Y)
    for j, target in enumerate(("distance", "heading", "duration")):
        y = Y[:, j]
        # pass 1: ordinary least squares, then the scale of its residuals
        b0, _ = _select_fit(MEAN_FEATURES, MEAN_CANDIDATES, uh, hh, nh, y)
        g0, _ = _select_fit(SCALE_FEATURES, SCALE_CANDIDATES, uh, hh, nh, _log_abs(y - G @ b0))
        var0 = np.exp(2.0 * (K @ g0))
        # pass 2: weighted by 1 / scale^2 (low-noise kicks show the response's structure best)
        beta[:, j], mean_names = _select_fit(MEAN_FEATURES, MEAN_CANDIDATES, uh, hh, nh, y, 1.0 / var0)
        r = y - G @ beta[:, j]
        gp = None
        if use_gp:
            gp, loo = _gp_fit(Xg[gp_idx], r[gp_idx], var0[gp_idx])
            if gp is not None:
                r = r - gp_mean(gp, Xg[gp_idx], Xg)
                r[gp_idx] = loo
        gps.append(gp)
        R[:, j] = r
        gamma[:, j], scale_names = _select_fit(SCALE_FEATURES, SCALE_CANDIDATES, uh, hh, nh, _log_abs(r))
        chosen[target] = {"mean": list(mean_names), "scale": list(scale_names),
                          "gp": gp is not None}
    Z = R / np.exp(K @ gamma)

    E = features(EVENT_FEATURES, u, h, n)
    w_miss = _fit_logistic(E, ~hit)
    w_fall = _fit_logistic(E, df["fell"].to_numpy(bool))

    miss_xy = df.loc[~hit, ["rest_dx_m", "rest_dy_m"]].to_numpy(float)[:500]
    elapsed = df["elapsed_s"].to_numpy(float)
    miss_elapsed = float(elapsed[~hit].mean()) if (~hit).any() else float(elapsed.mean())
    leg_left_pos = True
    if "leg" in df.columns and (h_cmd > 0).any():
        leg_left_pos = bool((df.loc[h_cmd > 0, "leg"] == "left").mean() >= 0.5)

    def r(a, digits=6):
        return np.round(np.asarray(a, dtype=float), digits).tolist()

    return {
        "format_version": FORMAT_VERSION,
        "surface": surface,
        "design": "location-scale regression, jointly resampled standardised residuals",
        "features": {"mean": list(MEAN_FEATURES), "scale": list(SCALE_FEATURES),
                     "events": list(EVENT_FEATURES)},
        "targets": ["ln(distance / commanded distance)", "heading error (deg)", "kick duration (s)"],
        "selected_features": chosen,
        "box": {
            "distance_m": [float(d_cmd.min()), float(d_cmd.max())],
            "heading_deg": [float(h_cmd.min()), float(h_cmd.max())],
            "perception_noise_m": [float(noise.min()), float(noise.max())],
        },
        "calibration": {"a": float(calibration[0]), "b": float(calibration[1])},
        "moved_min_m": float(moved_min_m),
        "mean": r(beta, 8),
        "gp": {"points": r(Xg[gp_idx], 6), "targets": [
            None if g is None else {"lengthscales": r(g["lengthscales"], 6), "signal_var": g["signal_var"],
                                    "noise_var": g["noise_var"], "alpha": r(g["alpha"], 7)}
            for g in gps]},
        "scale": r(gamma, 8),
        "residuals": r(Z, 5),
        "miss": r(w_miss, 8),
        "fall": r(w_fall, 8),
        "miss_displacements_m": r(miss_xy, 4),
        "miss_elapsed_s": miss_elapsed,
        "leg_left_for_positive_heading": leg_left_pos,
        "n_kicks": int(len(df)),
        "n_moved": n_hit,
        "n_fell": int(df["fell"].sum()),
        "provenance": dict(provenance or {}),
    }


def validate_kick_model(model: SurrogateKickModel, held_out, *, n_samples: int = 20000,
                        rng: np.random.Generator, alpha: float = 0.01):
    """Per-condition comparison of surrogate samples with held-out physics kicks (a DataFrame).

    Distance and heading are compared over the kicks that moved the ball (a miss is its own
    outcome, compared as a rate): two-sample KS tests, and ``mean_rel_err`` =
    ``|mean_surrogate / mean_physics - 1|`` of the distance. Means over all kicks (misses count as
    their short roll) are reported too.
    """
    import pandas as pd
    from scipy import stats

    _check(held_out)
    rows = []
    for (d, hdeg, nm), g in held_out.groupby(list(CONDITION_COLUMNS), sort=True):
        s = model.sample_batch(np.full(n_samples, d), np.full(n_samples, np.radians(hdeg)),
                               np.full(n_samples, nm), rng)
        moved = (g["moved"] & g["contact"]).to_numpy(bool)
        pdist = g["distance_m"].to_numpy(float)[moved]
        ph = g["heading_deg"].to_numpy(float)[moved]
        sm = s["moved"]
        sdist = s["distance_m"][sm]
        sh = np.degrees(s["heading_rad"][sm])
        enough = len(pdist) >= 2 and len(sdist) >= 2
        ks_d = stats.ks_2samp(pdist, sdist) if enough else None
        ks_h = stats.ks_2samp(ph, sh) if enough else None
        mp = float(pdist.mean()) if len(pdist) else float("nan")
        ms = float(sdist.mean()) if len(sdist) else float("nan")
        rows.append({
            "cmd_distance_m": d, "cmd_heading_deg": hdeg, "perception_noise_m": nm,
            "n_physics": len(g), "n_physics_moved": int(moved.sum()),
            "ks_distance_p": float(ks_d.pvalue) if ks_d is not None else float("nan"),
            "ks_heading_p": float(ks_h.pvalue) if ks_h is not None else float("nan"),
            "mean_distance_physics_m": mp,
            "mean_distance_surrogate_m": ms,
            "mean_rel_err": abs(ms / mp - 1.0) if mp > 0 else float("inf"),
            "mean_physics_se_rel": (float(pdist.std(ddof=1) / np.sqrt(len(pdist)) / mp)
                                    if len(pdist) > 1 and mp > 0 else float("nan")),
            "mean_distance_all_physics_m": float(g["distance_m"].mean()),
            "mean_distance_all_surrogate_m": float(s["distance_m"].mean()),
            "mean_heading_physics_deg": float(ph.mean()) if len(ph) else float("nan"),
            "mean_heading_surrogate_deg": float(sh.mean()) if len(sh) else float("nan"),
            "sd_distance_physics_m": float(pdist.std(ddof=1)) if len(pdist) > 1 else float("nan"),
            "sd_distance_surrogate_m": float(sdist.std(ddof=1)) if len(sdist) > 1 else float("nan"),
            "sd_heading_physics_deg": float(ph.std(ddof=1)) if len(ph) > 1 else float("nan"),
            "sd_heading_surrogate_deg": float(sh.std(ddof=1)) if len(sh) > 1 else float("nan"),
            "miss_rate_physics": float(1 - moved.mean()),
            "miss_rate_surrogate": float(1 - sm.mean()),
            "fall_rate_physics": float(g["fell"].mean()),
            "fall_rate_surrogate": float(s["fell"].mean()),
        })
    table = pd.DataFrame(rows)
    table["ks_ok"] = (table["ks_distance_p"] >= alpha) & (table["ks_heading_p"] >= alpha)
    return table


def validation_summary(table, *, alpha: float = 0.01, ks_share: float = 0.9,
                       mean_tol: float = 0.05) -> dict:
    share = float(table["ks_ok"].mean()) if len(table) else 0.0
    worst = float(table["mean_rel_err"].max()) if len(table) else float("inf")
    return {
        "conditions": int(len(table)),
        "alpha": alpha,
        "ks_not_rejected_share": share,
        "max_mean_rel_err": worst,
        "ks_pass": share >= ks_share,
        "mean_pass": worst <= mean_tol,
        "passed": share >= ks_share and worst <= mean_tol,
    }
