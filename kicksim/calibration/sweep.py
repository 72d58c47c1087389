"""Physics kicks for the calibration sweep and the surrogate data: the ``calibration`` kind's trial.

:func:`run_trial` is what the experiment engine calls (``kicksim run experiments/calibration.toml``).
:func:`run_kicks` runs an :class:`~kicksim.experiment.config.ExperimentConfig` of this kind with
joblib, seeding every trial exactly as the engine does (``trial_streams(seed, condition.seed_key, i)``),
so ``kicksim calibrate`` and ``kicksim fit-kick-model`` get the same kicks as ``kicksim run`` would.
One physics model per worker process and (surface, variant, calibration).
"""

from __future__ import annotations

import math
from typing import Any

from kicksim.experiment.seeding import Streams, trial_streams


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
        "heading_deg": math.degrees(r.heading_rad),
        "rest_dx_m": float(r.rest_dx_m),
        "rest_dy_m": float(r.rest_dy_m),
        "contact": bool(r.contact),
        "fell": bool(r.fell),
        "moved": bool(r.distance_m >= kick["moved_min_m"]),
        "leg": str(r.leg),
        "elapsed_s": float(r.elapsed_s),
    }


_WORKER_STATE: dict = {}


def _run_chunk(tasks: list[tuple[dict, int, str, int, dict]]) -> list[dict]:
    rows = []
    for params, seed, seed_key, trial, values in tasks:
        row = {"condition_values": values, "trial": trial}
        try:
            row.update(run_trial(params, trial_streams(seed, seed_key, trial), _WORKER_STATE))
            row["error"] = ""
        except Exception as e:  # a failed kick is a row, as in the engine
            from kicksim.errors import UserError

            if isinstance(e, UserError | ImportError):
                raise
            row["error"] = f"{type(e).__name__}: {e}"
        rows.append(row)
    return rows


def run_kicks(cfg, *, n_jobs: int = 1):
    """Run every trial of a ``calibration``-kind config; a pandas DataFrame, one row per kick.

    Columns: the swept keys (by their dotted names), ``condition``, ``trial``, the trial's outcome
    columns and ``error`` (empty unless the kick raised).
    """
    seed = cfg.engine["seed"]
    trials = cfg.engine["trials"]
    tasks = []
    for c in cfg.conditions:
        tasks.extend((c.params, seed, c.seed_key, i, {"condition": c.id, **c.values})
                     for i in range(trials))
    return _run_tasks(tasks, n_jobs)


def run_design(kicks: list[dict], *, seed: int, n_jobs: int = 1):
    """One trial at each of a list of ``kick`` sections (a space-filling design, say).

    Each is validated against the kind's schema (defaults filled in); design point ``i`` draws from
    ``trial_streams(seed, <canonical JSON of i and its params>, 0)``. Returns a DataFrame like
    :func:`run_kicks` (``condition`` is the design index).
    """
    from kicksim.experiment.seeding import canonical_json
    from kicksim.kinds.calibration import KIND

    section = KIND.sections["kick"]
    tasks = []
    for i, kick in enumerate(kicks):
        params = {"kick": section.validate(kick, prefix="kick", source=f"<design point {i}>")}
        key = canonical_json({"kind": "calibration", "design_point": i, "kick": params["kick"]})
        tasks.append((params, int(seed), key, 0, {"condition": i}))
    return _run_tasks(tasks, n_jobs)


def _run_tasks(tasks, n_jobs):
    import pandas as pd
    from joblib import Parallel, delayed

    n_jobs = max(1, int(n_jobs))
    n_chunks = max(1, min(len(tasks), n_jobs * 4))
    chunks = [tasks[i::n_chunks] for i in range(n_chunks)]
    if n_jobs == 1:
        parts = [_run_chunk(ch) for ch in chunks]
    else:
        parts = Parallel(n_jobs=n_jobs, backend="loky")(delayed(_run_chunk)(ch) for ch in chunks)
    rows = []
    for part in parts:
        for r in part:
            vals = r.pop("condition_values")
            rows.append({**vals, **r})
    df = pd.DataFrame(rows)
    return df.sort_values(["condition", "trial"], kind="stable").reset_index(drop=True)


def build_config(data: dict, source: str = "<kicksim>"):
    """Validate a config dict of the ``calibration`` kind (engine rules) into an ExperimentConfig."""
    from kicksim.experiment.config import validate_config

    return validate_config(data, {}, source)
