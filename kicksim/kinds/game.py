"""Experiment kind ``game``: an attacker with the ball against a keeper and field opponents.

The project's main experiment: compare kick strategies (``strategy.name``: first_valid = the
paper's Algorithm 1, best_valid, sampling) under localization noise and opponents. Trial:
:func:`kicksim.scenarios.game.run_trial`. Sections ``walking``, ``perception`` and
``localization`` are the localization area's (same keys as the ``localization`` kind).
"""

import dataclasses

from kicksim.core.region import RegionParams
from kicksim.scenarios.localization import LOCALIZATION_SECTION
from kicksim.scenarios.localization_trial import NOISE_TABLES
from kicksim.scenarios.perception import PERCEPTION_SECTION
from kicksim.scenarios.walking import WALKING_SECTION
from kicksim.strategies.config import STRATEGY_SECTION
from kicksim.toolkit.schema import (
    ExperimentKind,
    Metric,
    Param,
    PresetKey,
    Section,
    section_from,
)

KEEPER_BEHAVIOURS = ("none", "stationary", "tracking")
OPPONENT_BEHAVIOURS = ("stationary", "chaser")


REGION_SECTION = section_from(
    RegionParams,
    doc="The kick region (kicksim.core.region; defaults = configs/region/paper_default.toml).",
)


def kick_model_names() -> tuple[str, ...]:
    """The registered kick outcome models (kicksim.outcome.base.register_kick_model)."""
    from kicksim.outcome.base import kick_model_names as names

    return tuple(names())


KICK_MODEL_SECTION = Section(
    {
        "name": Param(
            "str",
            "parametric",
            "kick outcome model (kicksim.outcome.base.make_kick_model)",
            choices=kick_model_names,
        ),
        "surface": Param(
            "str", "competition_carpet", "surface preset (surrogate and physics models)"
        ),
        "distance_sigma_rel": Param(
            "float",
            0.171,
            "parametric: std of ln(achieved / commanded distance) (default: the fitted competition-carpet model, ball on its spot, 1 cm Check Ball noise)",
            "",
            min=0.0,
            max=2.0,
        ),
        "heading_sigma_deg": Param(
            "float",
            5.59,
            "parametric: heading error std (default: as distance_sigma_rel)",
            "deg",
            min=0.0,
            max=90.0,
        ),
        "p_miss": Param(
            "float",
            0.0,
            "parametric: probability the foot misses a ball inside the envelope (outside it always misses)",
            "",
            min=0.0,
            max=1.0,
        ),
        "p_fall": Param(
            "float", 0.0, "parametric: probability the robot falls", "", min=0.0, max=1.0
        ),
        "kick_duration_s": Param(
            "float",
            2.05,
            "parametric: time a kick takes (default: the fitted model's median)",
            "s",
            min=0.0,
            min_exclusive=True,
            max=60.0,
        ),
        "check_ball_noise_m": Param(
            "float",
            0.01,
            "std (per axis) of the ball position the kick engine's Check Ball sees, the ball 15-25 cm ahead of the standing robot (docs/game_strategy.md, Final alignment)",
            "m",
            min=0.0,
            max=0.05,
        ),
    },
    doc="The kick outcome model the episode's kicks are drawn from.",
)

GAME_SECTION = Section(
    {
        "time_limit_s": Param(
            "float",
            120.0,
            "episode ends after this game time",
            "s",
            min=0.0,
            min_exclusive=True,
            max=3600.0,
        ),
        "dt_s": Param("float", 0.1, "control cycle = camera frame period", "s", min=0.01, max=1.0),
        "far_dt_s": Param(
            "float",
            0.3,
            "step while walking to a ball more than far_distance_m away (>= dt_s; = dt_s for one frame per dt everywhere)",
            "s",
            min=0.01,
            max=1.0,
        ),
        "far_distance_m": Param(
            "float",
            1.0,
            "farther than this from the ball estimate, the robot walks in steps of far_dt_s",
            "m",
            min=0.0,
            max=10.0,
        ),
        "noise_level": Param(
            "str",
            "",
            "name of a configs/noise preset applied over walking/perception/localization ('' = none)",
        ),
        "ball_x_min_m": Param("float", -1.5, "start: ball x uniform from", "m", min=-3.0, max=3.0),
        "ball_x_max_m": Param("float", 1.5, "start: ball x uniform to", "m", min=-3.0, max=3.0),
        "ball_y_abs_max_m": Param(
            "float", 1.6, "start: ball y uniform in [-this, this]", "m", min=0.0, max=2.0
        ),
        "robot_distance_min_m": Param(
            "float", 0.5, "start: attacker this far from the ball at least", "m", min=0.0, max=6.0
        ),
        "robot_distance_max_m": Param(
            "float", 1.5, "start: attacker at most this far", "m", min=0.0, max=6.0
        ),
        "robot_angle_spread_deg": Param(
            "float",
            90.0,
            "start: attacker within this angle of the spot behind the ball (away from the goal), facing the ball",
            "deg",
            min=0.0,
            max=180.0,
        ),
        "keeper": Param(
            "str",
            "tracking",
            "keeper: none, stationary (goal centre) or tracking (follows the ball along its goal line)",
            choices=KEEPER_BEHAVIOURS,
        ),
        "keeper_speed_mps": Param(
            "float", 0.15, "tracking keeper's speed along the goal line", "m/s", min=0.0, max=2.0
        ),
        "keeper_line_offset_m": Param(
            "float", 0.15, "keeper stands this far in front of its goal line", "m", min=0.0, max=1.0
        ),
        "keeper_reach_m": Param(
            "float",
            0.30,
            "a resting ball this close to the keeper is caught (ball lost)",
            "m",
            min=0.0,
            max=2.0,
        ),
        "field_opponents": Param("int", 0, "field opponents besides the keeper", "", min=0, max=6),
        "field_opponent_behaviour": Param(
            "str",
            "chaser",
            "field opponents: stationary or chaser (walks to the ball, takes it on reaching it)",
            choices=OPPONENT_BEHAVIOURS,
        ),
        "opponent_speed_mps": Param(
            "float", 0.10, "chasers' walking speed", "m/s", min=0.0, max=2.0
        ),
        "opponent_x_min_m": Param(
            "float", 0.0, "start: field opponents x uniform from", "m", min=-3.0, max=3.0
        ),
        "opponent_x_max_m": Param(
            "float", 2.4, "start: field opponents x uniform to", "m", min=-3.0, max=3.0
        ),
        "opponent_y_abs_max_m": Param(
            "float", 1.5, "start: field opponents y uniform in [-this, this]", "m", min=0.0, max=2.0
        ),
        "opponent_min_start_distance_m": Param(
            "float",
            1.0,
            "start: field opponents at least this far from the ball",
            "m",
            min=0.0,
            max=6.0,
        ),
        "opponent_body_radius_m": Param(
            "float", 0.15, "radius of an opponent's body that stops the ball", "m", min=0.0, max=1.0
        ),
        "take_radius_m": Param(
            "float",
            0.20,
            "a chaser this close to the resting ball takes it (ball lost)",
            "m",
            min=0.0,
            max=2.0,
        ),
        "block_rebound_m": Param(
            "float",
            0.30,
            "a kick blocked by an opponent rests this far back along its path from the contact",
            "m",
            min=0.0,
            max=3.0,
        ),
        "check_ball_time_s": Param(
            "float",
            0.5,
            "time of Check Ball when it does not see the ball inside the kick engine's envelope (kick abandoned, the robot aligns again)",
            "s",
            min=0.0,
            max=10.0,
        ),
        "getup_time_s": Param("float", 6.0, "time to get up after a fall", "s", min=0.0, max=60.0),
    },
    doc="The game episode: time limit, start distribution, keeper and field opponents, referee.",
)

_RATES = {
    "goal": "the episode ended with a goal",
    "own_goal": "the episode ended with an own goal",
    "lost": "an opponent took the ball (keeper catch or chaser)",
    "timeout": "the time limit passed",
}
# denominators: docs/statistics.md
_FIGURES: dict[str, Metric] = {
    "time_to_goal_restricted_s": Metric(
        "mean",
        "restricted mean time to goal: the goal's game time, or the time limit for an episode without a goal (a loss or an own goal ends the attack: no goal)",
        "s",
        low=0.0,
    ),
    "time_to_goal_s": Metric(
        "mean", "game time until the goal", "s", low=0.0, given="given a goal"
    ),
    "goals_per_min": Metric(
        "ratio",
        "goals per minute of game time: total goals / total game time",
        "1/min",
        num="goal",
        den="duration_s",
        scale=60.0,
        low=0.0,
    ),
    "duration_s": Metric("mean", "game time of the episode", "s", low=0.0),
    "kicks": Metric("count", "kicks taken"),
    "time_at_ball_s": Metric(
        "mean",
        "time at the ball: every cycle within MAX_DISTANCE_FROM_BALL of it or aligning (circling, fine steps), and Check Ball",
        "s",
        low=0.0,
    ),
    "alignment_steps": Metric("count", "fine steps taken to place the ball before kicks"),
    "kick_heading_error_deg": Metric(
        "ratio",
        "the kick's own heading error, |direction the ball went - commanded heading in the true robot frame|, per kick that moved the ball: total / moved kicks",
        "deg",
        num="kick_heading_error_sum_deg",
        den="moved_kicks",
        low=0.0,
    ),
    "aim_error_deg": Metric(
        "ratio",
        "|direction the ball went - direction the robot meant by its belief| (localization error included) per kick that moved the ball: total / moved kicks",
        "deg",
        num="aim_error_sum_deg",
        den="moved_kicks",
        low=0.0,
    ),
    "time_at_ball_per_kick_s": Metric(
        "ratio",
        "time at the ball per kick: total time at the ball / total kicks",
        "s",
        num="time_at_ball_s",
        den="kicks",
        low=0.0,
    ),
    "ball_out_count": Metric("count", "balls out (referee placements)"),
    "blocked_kicks": Metric("count", "kicks stopped by an opponent"),
    "timeout_kicks": Metric("count", "short kicks after the circling timeout"),
    "missed_kicks": Metric("count", "kicks without contact"),
    "aborted_kicks": Metric("count", "kicks abandoned in Check Ball (ball not seen within reach)"),
    "falls": Metric("count", "robot falls while kicking"),
    "mean_progress_per_kick_m": Metric(
        "ratio",
        "gain in distance to the goal centre per kick: total gain / total kicks",
        "m",
        num="progress_m",
        den="kicks",
    ),
    "final_ball_x_m": Metric("mean", "ball x at the end", "m"),
    "mean_sigma_theta_deg": Metric(
        "ratio",
        "sigma_theta of the belief per kick decision: total / total kicks",
        "deg",
        num="sigma_theta_sum_deg",
        den="kicks",
        low=0.0,
    ),
}

_HEADLINE = (
    "goal",
    "lost",
    "time_to_goal_restricted_s",
    "time_to_goal_s",
    "goals_per_min",
    "kicks",
    "time_at_ball_per_kick_s",
    "ball_out_count",
)

KIND = ExperimentKind(
    name="game",
    description="Attack episodes: kick strategy (Algorithm 1 and alternatives) vs keeper and opponents.",
    sections={
        "game": GAME_SECTION,
        "region": REGION_SECTION,
        "strategy": STRATEGY_SECTION,
        "kick_model": KICK_MODEL_SECTION,
        "walking": WALKING_SECTION,
        "perception": PERCEPTION_SECTION,
        "localization": LOCALIZATION_SECTION,
    },
    trial="kicksim.scenarios.game:run_trial",
    worker_init="kicksim.scenarios.game:worker_init",
    metrics={
        **{k: Metric("rate", doc, headline=k in _HEADLINE) for k, doc in _RATES.items()},
        **{k: dataclasses.replace(m, headline=k in _HEADLINE) for k, m in _FIGURES.items()},
    },
    paired_default=("strategy.name",),
    check="kicksim.kinds.game:check",
    columns={
        "outcome": "str",
        "lost_to": "str",
        "first_kick": "str",
        "gap_kicks": "int",
        "kicks": "int",
        "ball_out_count": "int",
        "blocked_kicks": "int",
        "timeout_kicks": "int",
        "missed_kicks": "int",
        "aborted_kicks": "int",
        "falls": "int",
        "alignment_steps": "int",
        "moved_kicks": "int",
        "final_ball_y_m": "float",
        "start_ball_x_m": "float",
        "start_ball_y_m": "float",
    },
    presets={"game.noise_level": PresetKey("noise", NOISE_TABLES)},
)


def check(params: dict) -> None:
    """Before a run: the noise preset and the kick model's surface (and, for the surrogate, its
    fitted file) exist and load; start ranges are ordered; far_dt_s is at least dt_s; every
    [strategy] key the strategy does not take is at its default."""
    from kicksim.kinds import _checks
    from kicksim.strategies.config import refuse_untaken_keys

    g, km = params["game"], params["kick_model"]
    refuse_untaken_keys(params["strategy"]["name"], params["strategy"])
    _checks.noise_level(g["noise_level"], "game.noise_level")
    if km["name"] != "parametric":
        _checks.surface(km["surface"], "kick_model.surface", calibration=km["name"] == "physics")
    if km["name"] == "surrogate":
        _checks.kick_model_file(km["surface"], "kick_model.surface")
    if g["far_dt_s"] < g["dt_s"]:
        from kicksim.errors import ConfigError

        raise ConfigError(
            f"expected at least game.dt_s ({g['dt_s']:g} s), got {g['far_dt_s']:g}",
            key="game.far_dt_s",
        )
    _checks.ordered(g, "game", "ball_x_min_m", "ball_x_max_m")
    _checks.ordered(g, "game", "robot_distance_min_m", "robot_distance_max_m")
    _checks.ordered(g, "game", "opponent_x_min_m", "opponent_x_max_m")
