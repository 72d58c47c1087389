"""Closing the loop: command distances with a calibration, measure what the physics achieves.

For a surface, :func:`verify_surface` commands distances (default 0.5 to 3.5 m in 0.5 m steps, a few
kicks each) twice: with the surface's refitted calibration and with the paper's constants, and
reports achieved against commanded. The headline figure is the median over kicks of the absolute
relative error ``|achieved - commanded| / commanded``.
"""

from __future__ import annotations

import numpy as np

from kicksim.calibration.fit import PAPER_A, PAPER_B

DEFAULT_DISTANCES_M = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
DEFAULT_NOISE_M = 0.01
"""Check Ball noise of the verification kicks: the calibration sweep's (experiments/calibration.toml)."""


def verify_config_dict(surface: str, calibration: tuple[float, float], *, distances_m, repeats: int,
                       seed: int, robot_variant: str = "v33",
                       perception_noise_m: float = DEFAULT_NOISE_M) -> dict:
    return {
        "experiment": {"kind": "calibration", "name": f"verify_{surface}", "trials": int(repeats),
                       "seed": int(seed)},
        "sweep": {"kick.distance_m": [float(d) for d in distances_m]},
        "kick": {"surface": surface, "robot_variant": robot_variant,
                 "perception_noise_m": float(perception_noise_m),
                 "calibration_a_s": float(calibration[0]), "calibration_b_s": float(calibration[1])},
    }


def reach_m(calibration: tuple[float, float]) -> float:
    """The longest distance the law promises: the one at the shortest interpolation time (0.05 s)."""
    from kicksim.outcome.base import INTERPOLATION_TIME_MIN_S, distance_for

    return distance_for(INTERPOLATION_TIME_MIN_S, *calibration)


def error_table(kicks, label: str, reach: float = float("inf")):
    """Per commanded distance: achieved median/mean, median abs relative error; plus an 'all' row
    and a 'reachable' row (commands up to ``reach``, the law's distance at 0.05 s)."""
    import pandas as pd

    k = kicks[kicks["error"] == ""].copy()
    k["abs_rel_err"] = (k["distance_m"] - k["cmd_distance_m"]).abs() / k["cmd_distance_m"]
    rows = []
    for d, g in k.groupby("cmd_distance_m", sort=True):
        rows.append({
            "calibration": label, "cmd_distance_m": d, "n": len(g),
            "interpolation_time_s": float(g["interpolation_time_s"].iloc[0]),
            "achieved_median_m": float(g["distance_m"].median()),
            "achieved_mean_m": float(g["distance_m"].mean()),
            "median_abs_rel_err": float(g["abs_rel_err"].median()),
            "reachable": bool(d <= reach * (1 + 1e-9)),
        })
    r = k[k["cmd_distance_m"] <= reach * (1 + 1e-9)]
    for name, sub in (("all", k), ("reachable", r)):
        rows.append({
            "calibration": label, "cmd_distance_m": float("nan"), "n": len(sub),
            "interpolation_time_s": float("nan"),
            "achieved_median_m": float("nan"), "achieved_mean_m": float("nan"),
            "median_abs_rel_err": float(sub["abs_rel_err"].median()) if len(sub) else float("nan"),
            "reachable": name == "reachable",
        })
    return pd.DataFrame(rows)


def verify_surface(surface: str, calibration: tuple[float, float], *, distances_m=DEFAULT_DISTANCES_M,
                   repeats: int = 3, seed: int = 2010, n_jobs: int = 1, robot_variant: str = "v33",
                   include_paper: bool = True, perception_noise_m: float = DEFAULT_NOISE_M):
    """(table, kicks): the error table for the refit (and the paper's constants) and the raw kicks."""
    import pandas as pd

    from kicksim.calibration.sweep import build_config, run_kicks

    tables, raw = [], []
    runs = [("refit", calibration)]
    if include_paper:
        runs.append(("paper", (PAPER_A, PAPER_B)))
    for label, cal in runs:
        cfg = build_config(verify_config_dict(surface, cal, distances_m=distances_m, repeats=repeats,
                                              seed=seed, robot_variant=robot_variant,
                                              perception_noise_m=perception_noise_m),
                           source=f"<verify {surface}>")
        kicks = run_kicks(cfg, n_jobs=n_jobs)
        kicks.insert(0, "calibration", label)
        raw.append(kicks)
        tables.append(error_table(kicks, label, reach_m(calibration)))
    return pd.concat(tables, ignore_index=True), pd.concat(raw, ignore_index=True)


def headline(table, *, reachable: bool = False) -> dict[str, float]:
    """{label: median abs relative error over all kicks} (or over the reachable commands)."""
    rows = table[np.isnan(table["cmd_distance_m"].to_numpy(float)) & (table["reachable"] == reachable)]
    return {r.calibration: float(r.median_abs_rel_err) for r in rows.itertuples()}
