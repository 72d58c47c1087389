"""Physics kicks for the calibration sweep and the surrogate data: the ``calibration`` kind's trial.

:func:`run_trial` is what the experiment engine calls (``kicksim run experiments/calibration.toml``).
:func:`run_kicks` runs an :class:`~kicksim.experiment.config.ExperimentConfig` of this kind through
the experiment engine, so ``kicksim calibrate`` and ``kicksim fit-kick-model`` get the same kicks,
seeds and stored runs as ``kicksim run`` would.
One physics model per worker process and (surface, variant, calibration).
"""

from __future__ import annotations

import math
from typing import Any

from kicksim.experiment.seeding import Streams


def worker_init(params: dict) -> dict:
    """Per-process cache of physics models, keyed by (surface, variant, calibration)."""
    return {}


def _calibration(kick: dict) -> tuple[float, float] | None:
    a, b = kick.get("calibration_a_s"), kick.get("calibration_b_s")
    if a is None and b is None:
        return None
    if a is None or b is None:
        from kicksim.errors import ConfigError

        raise ConfigError("set both kick.calibration_a_s and kick.calibration_b_s, or neither",
                          key="kick.calibration_a_s")
    return float(a), float(b)


def _model(kick: dict, state: dict | None):
    from kicksim.outcome.physics import PhysicsKickModel

    cal = _calibration(kick)
    key = (kick["surface"], kick["robot_variant"], cal)
    if state is None:
        state = {}
    m = state.get(key)
    if m is None:
        m = PhysicsKickModel(surface=kick["surface"], variant=kick["robot_variant"], calibration=cal)
        state[key] = m
    return m


def run_trial(params: dict, streams: Streams, state: Any) -> dict:
    """One physics kick; the row has the command, the outcome and whether the ball moved."""
    from kicksim.outcome.base import KickCommand, KickContext

    kick = params["kick"]
    model = _model(kick, state if isinstance(state, dict) else None)
    cmd = KickCommand(
        distance_m=float(kick["distance_m"]),
        heading_rad=math.radians(kick["heading_deg"]),
        interpolation_time_s=kick["interpolation_time_s"],
    )
    ctx = KickContext(surface=kick["surface"], perception_noise_m=float(kick["perception_noise_m"]),
                      robot_variant=kick["robot_variant"])
    r = model.sample(cmd, ctx, streams.kick)
    return {
        **_row(kick, cmd, r),
        "at_carpet_edge": _at_carpet_edge(kick["surface"], r.rest_dx_m, r.rest_dy_m),
    }


CARPET_EDGE_MARGIN_M = 0.3
"""A ball resting this close to the carpet's edge may have been stopped by it (the physics ends a
roll when the ball leaves the carpet): its distance is censored, and a fit leaves it out."""


def _at_carpet_edge(surface: str, dx: float, dy: float) -> bool:
    from kicksim.errors import ConfigError

    try:
        from kicksim.sim.surfaces import load_surface

        s = load_surface(surface)
    except (ConfigError, ImportError):
        return False
    x = s.kick_start_x_m + dx  # the robot stands at kick_start_x_m facing +x
    return bool(x >= s.carpet_length_m / 2 - CARPET_EDGE_MARGIN_M
                or abs(dy) >= s.carpet_width_m / 2 - CARPET_EDGE_MARGIN_M)


def _row(kick: dict, cmd, r) -> dict:
    return {
        "cmd_distance_m": float(kick["distance_m"]),
        "cmd_heading_deg": float(kick["heading_deg"]),
        "perception_noise_m": float(kick["perception_noise_m"]),
        "interpolation_time_s": float(r.interpolation_time_s),
        "distance_m": float(r.distance_m),
        "distance_per_command": float(r.distance_m) / float(kick["distance_m"]),
        "heading_deg": math.degrees(r.heading_rad),
        "rest_dx_m": float(r.rest_dx_m),
        "rest_dy_m": float(r.rest_dy_m),
        "contact": bool(r.contact),
        "fell": bool(r.fell),
        "moved": bool(r.distance_m >= kick["moved_min_m"]),
        "leg": str(r.leg),
        "elapsed_s": float(r.elapsed_s),
    }


def run_kicks(cfg, *, n_jobs: int = 1, results_root: str = "results", progress: bool = True):
    """Run every trial of a ``calibration``-kind config through the experiment engine.

    The kicks are stored as a run (``results/<experiment>/<run-id>/``, its path on stderr), seeded
    and parallelised like any ``kicksim run``. Returns a DataFrame, one row per kick: the swept
    keys (by their dotted names), ``condition``, ``trial``, the trial's outcome columns and
    ``error`` (empty unless the kick raised; such kicks are recorded, not fatal).
    """
    import sys

    from kicksim.experiment.runner import Backend, start_run
    from kicksim.experiment.store import read_trials

    result = start_run(cfg, Backend("loky", max(1, int(n_jobs))), results_root=results_root,
                       progress=progress)
    print(f"physics kicks stored in {result.run_dir}", file=sys.stderr)
    df = read_trials(result.run_dir).rename(columns={"condition_id": "condition"})
    df["error"] = df["error"].fillna("").astype(str)
    return df


def build_config(data: dict, source: str = "<kicksim>"):
    """Validate a config dict of the ``calibration`` kind (engine rules) into an ExperimentConfig.

    A kick that raises is recorded and left out of the fit, so by default no failure rate stops
    the sweep (``experiment.max_failure_rate = 1``).
    """
    import copy

    from kicksim.experiment.config import validate_config

    data = copy.deepcopy(data)
    data.setdefault("experiment", {}).setdefault("max_failure_rate", 1.0)
    return validate_config(data, {}, source)
