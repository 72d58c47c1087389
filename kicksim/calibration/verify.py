"""Closing the loop: command distances with a calibration, measure what the physics achieves.

For a surface, :func:`verify_surface` commands distances (default 0.5 to 3.5 m in 0.5 m steps) with
each leg at headings from 10 deg inside to 30 deg outside (default -10, 0, 10, 20, 30: the 10 and
20 deg headings lie between the calibration's nodes, so they check its interpolation too), a few
kicks each with Check Ball noise, twice: with the surface's calibration (the per-leg, per-heading
laws the engine uses) and with the paper's constants. The two runs share their seeds, so each
command's kicks see the same perception noise under both calibrations (paired).

Figures (:func:`verify_summary`): the median over kicks of ``|achieved - commanded| / commanded``
per calibration, with a 95% bootstrap interval over the commands (conditions resampled, their kicks
kept together), and the paired difference refit - paper with its interval; the *floor*, the median
of ``|achieved - mean achieved at that command| / commanded`` (the kick's own scatter, which no
calibration can remove); and per leg the mean of achieved / commanded, whose ratio says whether the
legs agree.
"""

from __future__ import annotations

import numpy as np

from kicksim.calibration.fit import PAPER_A, PAPER_B

DEFAULT_DISTANCES_M = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
DEFAULT_HEADINGS_OUTSIDE_DEG = (-10.0, 0.0, 10.0, 20.0, 30.0)
DEFAULT_NOISE_M = 0.01
"""Check Ball noise of the verification kicks: the calibration sweep's (experiments/calibration.toml)."""
BOOTSTRAP_RESAMPLES = 2000


def verify_config_dict(
    surface: str,
    calibration: tuple[float, float] | None,
    *,
    distances_m,
    repeats: int,
    seed: int,
    robot_variant: str = "v33",
    perception_noise_m: float = DEFAULT_NOISE_M,
    headings_outside_deg=DEFAULT_HEADINGS_OUTSIDE_DEG,
) -> dict:
    """``calibration`` None: the engine's own (the surface's calibration file)."""
    kick = {
        "surface": surface,
        "robot_variant": robot_variant,
        "perception_noise_m": float(perception_noise_m),
    }
    if calibration is not None:
        kick.update(calibration_a_s=float(calibration[0]), calibration_b_s=float(calibration[1]))
    return {
        "experiment": {
            "kind": "calibration",
            "name": f"verify_{surface}",
            "trials": int(repeats),
            "seed": int(seed),
        },
        "sweep": {
            "kick.leg": ["left", "right"],
            "kick.heading_outside_deg": [float(h) for h in headings_outside_deg],
            "kick.distance_m": [float(d) for d in distances_m],
        },
        "kick": kick,
    }


def error_table(kicks, label: str):
    """Per (leg, heading to its outside, commanded distance): kicks, interpolation time, achieved
    median and mean, median absolute relative error and the floor (kick scatter)."""
    import pandas as pd

    k = _with_errors(kicks)
    rows = []
    for (leg, h, d), g in k.groupby(["leg", "heading_outside_deg", "cmd_distance_m"], sort=True):
        rows.append(
            {
                "calibration": label,
                "leg": leg,
                "heading_outside_deg": float(h),
                "cmd_distance_m": float(d),
                "n": len(g),
                "interpolation_time_s": float(g["interpolation_time_s"].iloc[0]),
                "achieved_median_m": float(g["distance_m"].median()),
                "achieved_mean_m": float(g["distance_m"].mean()),
                "median_abs_rel_err": float(g["abs_rel_err"].median()),
                "floor_abs_rel_dev": float(g["abs_rel_dev"].median()),
            }
        )
    return pd.DataFrame(rows)


def _with_errors(kicks):
    k = kicks[kicks["error"] == ""].copy()
    sign = np.where(k["leg"].astype(str) == "left", 1.0, -1.0)
    k["heading_outside_deg"] = np.round(k["cmd_heading_deg"].to_numpy(float) * sign, 6) + 0.0
    k["abs_rel_err"] = (k["distance_m"] - k["cmd_distance_m"]).abs() / k["cmd_distance_m"]
    cond = ["leg", "heading_outside_deg", "cmd_distance_m"]
    # the scatter about each calibration's own mean at the command: the two calibrations send
    # the same command at different times, so a mean over both would count their difference
    per_command = (["calibration"] if "calibration" in k.columns else []) + cond
    k["abs_rel_dev"] = (
        k["distance_m"] - k.groupby(per_command)["distance_m"].transform("mean")
    ).abs() / k["cmd_distance_m"]
    k["condition_key"] = k[cond].astype(str).agg("|".join, axis=1)
    return k


def _bootstrap_median(groups: list[np.ndarray], rng, n: int = BOOTSTRAP_RESAMPLES):
    """95% percentile interval of the median over kicks, resampling whole conditions."""
    if not groups:
        return float("nan"), float("nan")
    idx = rng.integers(0, len(groups), size=(n, len(groups)))
    meds = np.array([np.median(np.concatenate([groups[j] for j in row])) for row in idx])
    lo, hi = np.percentile(meds, [2.5, 97.5])
    return float(lo), float(hi)


def verify_summary(kicks, *, seed: int = 0) -> dict:
    """The headline figures of a verification (see the module doc). ``kicks`` has a
    ``calibration`` column ('refit', optionally 'paper')."""
    rng = np.random.default_rng(seed)
    k = _with_errors(kicks)
    out: dict = {
        "n_kicks": {},
        "median_abs_rel_err": {},
        "median_abs_rel_err_ci95": {},
        "interval": "95% percentile bootstrap over commands (conditions resampled, "
        f"{BOOTSTRAP_RESAMPLES} resamples)",
    }
    keys = sorted(k["condition_key"].unique())
    per = {}
    for label, g in k.groupby("calibration"):
        groups = {c: gg["abs_rel_err"].to_numpy() for c, gg in g.groupby("condition_key")}
        per[label] = groups
        out["n_kicks"][label] = int(len(g))
        out["median_abs_rel_err"][label] = float(g["abs_rel_err"].median())
        out["median_abs_rel_err_ci95"][label] = _bootstrap_median(list(groups.values()), rng)
    refit = k[k["calibration"] == "refit"]
    out["floor_abs_rel_dev"] = float(refit["abs_rel_dev"].median()) if len(refit) else float("nan")
    if {"refit", "paper"} <= set(per):
        common = [c for c in keys if c in per["refit"] and c in per["paper"]]
        diffs = []
        idx = rng.integers(0, len(common), size=(BOOTSTRAP_RESAMPLES, len(common)))
        for row in idx:
            a = np.concatenate([per["refit"][common[j]] for j in row])
            b = np.concatenate([per["paper"][common[j]] for j in row])
            diffs.append(np.median(a) - np.median(b))
        lo, hi = np.percentile(diffs, [2.5, 97.5])
        out["refit_minus_paper"] = {
            "median_abs_rel_err": out["median_abs_rel_err"]["refit"]
            - out["median_abs_rel_err"]["paper"],
            "ci95": [float(lo), float(hi)],
        }
    ratio = {}
    for leg, g in refit.groupby("leg"):
        ratio[leg] = float((g["distance_m"] / g["cmd_distance_m"]).mean())
    out["mean_achieved_over_commanded_by_leg"] = ratio
    if {"left", "right"} <= set(ratio):
        out["legs_relative_difference"] = abs(ratio["left"] - ratio["right"]) / ratio["right"]
    by_h = {}
    for h, g in refit.groupby("heading_outside_deg"):
        by_h[f"{h:g}"] = float(g["abs_rel_err"].median())
    out["median_abs_rel_err_by_heading_outside"] = by_h
    return out


def verify_surface(
    surface: str,
    *,
    distances_m=DEFAULT_DISTANCES_M,
    repeats: int = 3,
    seed: int = 2010,
    n_jobs: int = 1,
    robot_variant: str = "v33",
    include_paper: bool = True,
    perception_noise_m: float = DEFAULT_NOISE_M,
    headings_outside_deg=DEFAULT_HEADINGS_OUTSIDE_DEG,
):
    """(table, kicks): the error table for the surface's calibration (and the paper's constants)
    and the raw kicks (column ``calibration``)."""
    import pandas as pd

    from kicksim.calibration.sweep import build_config, run_kicks

    tables, raw = [], []
    runs: list[tuple[str, tuple[float, float] | None]] = [("refit", None)]
    if include_paper:
        runs.append(("paper", (PAPER_A, PAPER_B)))
    for label, cal in runs:
        cfg = build_config(
            verify_config_dict(
                surface,
                cal,
                distances_m=distances_m,
                repeats=repeats,
                seed=seed,
                robot_variant=robot_variant,
                perception_noise_m=perception_noise_m,
                headings_outside_deg=headings_outside_deg,
            ),
            source=f"<verify {surface}>",
        )
        kicks = run_kicks(cfg, n_jobs=n_jobs)
        kicks.insert(0, "calibration", label)
        raw.append(kicks)
        tables.append(error_table(kicks, label))
    return pd.concat(tables, ignore_index=True), pd.concat(raw, ignore_index=True)
