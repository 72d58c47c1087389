"""The ``game`` experiment's episode: one attacker with the ball against a keeper and field opponents.

Lifecycle (one trial): draw the start (ball, attacker, opponents) from the ``world`` stream ->
every ``dt_s`` control cycle: camera frame (ball, robots, landmarks for the UKF) -> belief ->
the strategy decides on the belief -> the action moves the TRUE robot (kinematic walk) and the
odometry feeds the localizer -> opponents move -> referee. A kick is drawn from the kick outcome
model (``kick`` stream) in the robot frame and placed in the world with the TRUE pose, so
localization error becomes kick direction error. The episode ends at a goal, an own goal, a lost
ball (caught by the keeper or taken by a chaser) or the time limit.

Model choices (documented in docs/game_strategy.md):

* Time steps: one control cycle (camera frame, decision, walking step) every ``dt_s``; while the
  robot walks towards a ball more than 1 m away the step is ``far_dt_s`` (coarser: nothing is
  decided there but the walking target).
* Speed (docs/game_strategy.md, Performance): the loop keeps the true pose, the ball estimate and
  the detections as plain floats (the ``*_xy`` / ``*_rb`` methods of the walker, perception and
  opponent memory), takes every random number in the order of one draw per call (so a seed gives
  the same episode as a straightforward implementation), and reuses the per-condition setup
  within a worker (:func:`episode_for`).
* The robot acts in its belief frame: a walking target or circling centre it computes from its
  belief is turned into a motion relative to itself, applied to the true pose.
* Ball estimate, kept in the robot frame (moved by the odometry): a detection is accepted within
  1 m of the current estimate, or, once the estimate is 2 s old, any detection that lies on the
  field by the belief (false positives far from the ball are ignored); accepted detections are
  averaged into the estimate (weight 0.5). After its own kick the robot predicts the ball at the
  commanded landing point (stopped at the field lines); after a referee placement it knows the
  placement. The ball counts as lost - the strategy is told the ball position is unknown, and the
  robot searches: one turn on the spot, then towards the field centre - when it has not been seen
  for ``head_pan_period_s + 0.5`` s while the robot is within 0.6 m of the estimate or the estimate
  is off the field, or when it has not been seen for 8 s.
* Check Ball: before kicking, the engine looks at the ball; if it does not see it within
  ``kick_reach_m`` in front of the robot the kick is abandoned (``check_ball_time_s`` spent, the
  estimate corrected) and the strategy decides again. A kick whose ball is nevertheless out of
  reach (the true ball farther than ``kick_reach_m`` or behind) misses.
* The ball's roll is instantaneous; the kick itself takes the model's ``elapsed_s`` (plus
  ``getup_time_s`` after a fall), during which the opponents keep moving.
* Along the ball's straight path the first TRUE opponent whose disc (``opponent_body_radius_m``
  plus the ball radius) it meets blocks it: the ball rests ``block_rebound_m`` back along the
  path from the contact. Otherwise the referee rules of :class:`kicksim.core.field.Field`
  apply: a goal, an own goal, or a ball out placed by ``place_out_ball`` (play goes on).
* Keeper: ``none``, ``stationary`` (goal centre, ``keeper_line_offset_m`` in front of the line) or
  ``tracking`` (moves along that line towards the ball's y at ``keeper_speed_mps``, within the
  posts). A ball at rest within ``keeper_reach_m`` of the keeper is caught: ball lost.
* Field opponents: ``stationary`` or ``chaser`` (walks straight at the ball at
  ``opponent_speed_mps``; within ``take_radius_m`` of the resting ball it takes it: ball lost,
  even while the attacker is circling - the price of slow alignment).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol

import numpy as np

from kicksim.core.belief import PoseBelief
from kicksim.core.field import Field
from kicksim.core.geometry import Pose2D, wrap_angle
from kicksim.outcome.base import KickCommand, KickContext, KickResult, make_kick_model
from kicksim.robot.kick_config import KickEngineConfig, choose_leg
from kicksim.scenarios.localization import (
    FixedNoiseLocalizer,
    Localizer,
    localization_params_from,
    make_localizer,
)
from kicksim.scenarios.opponents import OpponentMemory
from kicksim.scenarios.perception import (
    FrameDraws,
    Perception,
    perception_params_from,
)
from kicksim.scenarios.walking import Walker, walk_params_from
from kicksim.strategies.base import Approach, Circle, Kick, Observation, Step, Wait
from kicksim.strategies.game import strategy_from_config
from kicksim.strategies.placement import BallPlacement
from kicksim.toolkit.seeding import Streams

OUTCOMES = ("goal", "own_goal", "lost", "timeout")

_BALL_GATE_M = 1.0
_BALL_STALE_S = 2.0
_BALL_KNOWN_VAR = 0.02**2  # variance of a ball estimate the robot was told or predicted (m^2)
_BALL_DEFAULT_VAR = 0.03**2  # detection variance without a perception model (m^2)
_SEARCH_NEAR_M = 0.6
_BALL_LOST_S = 8.0
_FIELD_MARGIN_M = 0.3
_TWO_PI = 2.0 * math.pi
_ENGINE_CHECK_BALL_S = KickEngineConfig().check_ball_s
"""Check Ball's share of a kick whose model does not report its states (parametric, surrogate)."""


def walk_towards(
    walker: Walker, X: float, Y: float, TH: float, belief, tgt: Pose2D, step: float
) -> tuple[float, float, float]:
    """A walking step towards a target the robot computed in its belief frame, applied to the
    true pose (X, Y, TH): the target's offset in the belief's robot frame becomes the true one's."""
    bx, by, bth = belief.x, belief.y, belief.theta
    cb, sb = math.cos(bth), math.sin(bth)
    ex, ey = tgt.x - bx, tgt.y - by
    lx, ly = cb * ex + sb * ey, -sb * ex + cb * ey
    rth = (tgt.theta - bth + math.pi) % _TWO_PI - math.pi
    c, s = math.cos(TH), math.sin(TH)
    return walker.walk_to_xy(
        X,
        Y,
        TH,
        X + c * lx - s * ly,
        Y + s * lx + c * ly,
        (TH + rth + math.pi) % _TWO_PI - math.pi,
        step,
    )


def circle_ball(
    walker: Walker, X: float, Y: float, TH: float, belief, action: Circle, dt: float
) -> tuple[float, float, float]:
    """A step circling the ball the robot believes at ``action.ball_xy``, applied to the true
    pose (X, Y, TH) the same way."""
    bx, by, bth = belief.x, belief.y, belief.theta
    cb, sb = math.cos(bth), math.sin(bth)
    ex, ey = action.ball_xy[0] - bx, action.ball_xy[1] - by
    lx, ly = cb * ex + sb * ey, -sb * ex + cb * ey
    heading = action.target_heading_rad + (TH - bth)
    c, s = math.cos(TH), math.sin(TH)
    return walker.circle_ball_xy(
        X, Y, TH, X + c * lx - s * ly, Y + s * lx + c * ly, action.radius_m, heading, dt
    )


class MovingRobot(Protocol):
    """What :func:`move_robot` moves: a robot's true pose, the pose its localizer reads, this
    frame's odometry draws, its localizer and its ball estimate."""

    x: float
    y: float
    th: float
    frame: int
    true_now: TruePose
    odo_draws: FrameDraws
    loc: Localizer
    estimate: BallEstimate


def move_robot(
    walker: Walker, r: MovingRobot, nx: float, ny: float, nth: float, *, ukf: bool
) -> tuple[float, float, float]:
    """Move ``r``'s true pose to (nx, ny, nth); the noisy odometry of the motion feeds its UKF
    (``ukf``: the oracle and fixed localizers ignore it) and its ball estimate. Returns the
    odometry (dx, dy, dtheta)."""
    odx, ody, odth = walker.odometry_xy(
        r.x, r.y, r.th, nx, ny, nth, *r.odo_draws.at(r.frame).normal3()
    )
    r.x, r.y, r.th = nx, ny, nth
    tn = r.true_now
    tn.x, tn.y, tn.theta = nx, ny, nth
    if ukf:
        r.loc.predict((odx, ody, odth))
    r.estimate.move(odx, ody, odth)
    return odx, ody, odth


class TruePose:
    """The TRUE pose as the oracle and fixed localizers read it (``x``, ``y``, ``theta`` of a
    :class:`Pose2D`), one mutable object updated in place each step instead of a new Pose2D."""

    __slots__ = ("x", "y", "theta")

    def __init__(self, x: float, y: float, theta: float):
        self.x, self.y, self.theta = x, y, theta


@dataclass
class Opponent:
    role: str  # "keeper" or "field"
    behaviour: str  # "stationary", "tracking", "chaser"
    x: float
    y: float


@dataclass
class KickErrors:
    """Per kick that moved the ball: its own heading error (the ball's direction against the
    commanded heading in the TRUE robot frame) and the aim error (against the direction the robot
    meant by its belief), rad, from :class:`KickAttempt`; and the row columns every episode
    (game, passing, dribbling) reports them as."""

    heading_rad: list[float] = field(default_factory=list)
    aim_rad: list[float] = field(default_factory=list)

    def add(self, attempt: KickAttempt) -> None:
        self.heading_rad.append(attempt.heading_error_rad)
        self.aim_rad.append(attempt.aim_error_rad)

    def columns(self) -> dict:
        """``moved_kicks`` and the totals ``kick_heading_error_sum_deg``, ``aim_error_sum_deg``."""
        return {
            "moved_kicks": len(self.heading_rad),
            "kick_heading_error_sum_deg": math.degrees(float(np.sum(self.heading_rad))),
            "aim_error_sum_deg": math.degrees(float(np.sum(self.aim_rad))),
        }


@dataclass
class EpisodeResult:
    outcome: str
    lost_to: str
    duration_s: float
    time_to_goal_s: float
    kicks: int
    time_at_ball_s: float
    ball_out_count: int
    blocked_kicks: int
    timeout_kicks: int
    missed_kicks: int
    aborted_kicks: int
    falls: int
    progress_per_kick: list[float]
    final_ball: tuple[float, float]
    start_ball: tuple[float, float]
    sigma_at_kicks: list[float]
    kick_names: list[str]
    events: list[tuple[float, str, str]] = field(default_factory=list)
    frames: int = 0  # control cycles (camera frames, decisions) run; not a row column
    time_limit_s: float = math.nan
    alignment_steps: int = 0
    kick_errors: KickErrors = field(default_factory=KickErrors)

    def row(self) -> dict:
        n = self.kicks
        return {
            "outcome": self.outcome,
            "goal": self.outcome == "goal",
            "own_goal": self.outcome == "own_goal",
            "lost": self.outcome == "lost",
            "timeout": self.outcome == "timeout",
            "lost_to": self.lost_to,
            "time_to_goal_s": self.time_to_goal_s,
            "time_to_goal_restricted_s": (
                min(self.time_to_goal_s, self.time_limit_s)
                if self.outcome == "goal"
                else self.time_limit_s
            ),
            "duration_s": self.duration_s,
            "kicks": n,
            "time_at_ball_s": self.time_at_ball_s,
            "time_at_ball_per_kick_s": self.time_at_ball_s / n if n else math.nan,
            "ball_out_count": self.ball_out_count,
            "blocked_kicks": self.blocked_kicks,
            "timeout_kicks": self.timeout_kicks,
            "missed_kicks": self.missed_kicks,
            "aborted_kicks": self.aborted_kicks,
            "falls": self.falls,
            "mean_progress_per_kick_m": float(np.mean(self.progress_per_kick)) if n else math.nan,
            "progress_m": float(np.sum(self.progress_per_kick)) if n else 0.0,
            "final_ball_x_m": self.final_ball[0],
            "final_ball_y_m": self.final_ball[1],
            "start_ball_x_m": self.start_ball[0],
            "start_ball_y_m": self.start_ball[1],
            "mean_sigma_theta_deg": math.degrees(float(np.mean(self.sigma_at_kicks)))
            if n
            else math.nan,
            "sigma_theta_sum_deg": math.degrees(float(np.sum(self.sigma_at_kicks))) if n else 0.0,
            "gap_kicks": sum(1 for k in self.kick_names if "Gap" in k),
            "alignment_steps": self.alignment_steps,
            **self.kick_errors.columns(),
            "first_kick": self.kick_names[0] if n else "",
        }


class BallEstimate:
    """The robot's ball estimate, kept in its own frame and moved by the odometry: a small Kalman
    filter per axis of the robot frame (x forward, y left) on a ball at rest.

    A detection at range r and bearing b counts with variance ``sigma_r(r)^2`` along the robot's
    x and ``(r sigma_b)^2`` along its y (the perception model's range and bearing noise; exact
    for a ball straight ahead, where the robot looks when it is at the ball); each motion adds
    the odometry's variance for it, and its turn's ``(r sigma_dtheta)^2``. So a robot standing at
    the ball averages its detections down, and a robot that walks trusts new ones more. A
    detection is accepted within ``_BALL_GATE_M`` of the estimate, or, once the estimate is
    ``_BALL_STALE_S`` old, any detection that lies on the field by the belief (false positives far
    from the ball are ignored; the estimate restarts there). The ball counts as lost
    (:meth:`lost_sight`) when it has not been seen for ``search_after_s`` while the robot is
    within ``_SEARCH_NEAR_M`` of the estimate or the estimate is off the field, or when it has not
    been seen for ``_BALL_LOST_S``.
    """

    __slots__ = (
        "x",
        "y",
        "px",
        "py",
        "seen_t",
        "search_after_s",
        "lim_x",
        "lim_y",
        "_perc",
        "_walk",
        "_odo",
    )

    def __init__(
        self,
        field_: Field,
        x: float,
        y: float,
        seen_t: float,
        search_after_s: float,
        perception=None,
        walk=None,
    ):
        self.x, self.y, self.seen_t = x, y, seen_t
        self.px = self.py = _BALL_KNOWN_VAR
        self.search_after_s = search_after_s
        self.lim_x = field_.half_length + _FIELD_MARGIN_M
        self.lim_y = field_.half_width + _FIELD_MARGIN_M
        self._perc = perception
        self._walk = walk
        # WalkParams.odometry_std's constants: (stride, stride turn, translation std per stride,
        # turn variance per turn stride, drift variance per stride); the same arithmetic per move
        self._odo = (
            None
            if walk is None
            else (
                walk.odometry_stride_m,
                math.radians(walk.odometry_stride_turn_deg),
                walk.odometry_noise_rel * walk.odometry_stride_m,
                (walk.odometry_turn_noise_rel * math.radians(walk.odometry_stride_turn_deg)) ** 2,
                math.radians(walk.odometry_drift_deg) ** 2,
            )
        )

    def distance(self) -> float:
        return math.hypot(self.x, self.y)

    def set(self, x: float, y: float, t: float, var: float = _BALL_KNOWN_VAR) -> None:
        """The ball is known to lie at (x, y) in the robot frame at time t (with this variance)."""
        self.x, self.y, self.seen_t = x, y, t
        self.px = self.py = var

    def _noise(self, r: float) -> tuple[float, float]:
        p = self._perc
        if p is None:
            return _BALL_DEFAULT_VAR, _BALL_DEFAULT_VAR
        sr = max(p.range_noise_min_m, p.range_noise_rel * r)
        sb = r * p.bearing_sigma_rad
        return sr * sr, sb * sb

    def observe(self, r: float, b: float, bx: float, by: float, bth: float, t: float) -> None:
        """A ball detection at range r, bearing b, the robot believing itself at (bx, by, bth)."""
        ux, uy = r * math.cos(b), r * math.sin(b)
        rx, ry = self._noise(r)
        if (
            t - self.seen_t > _BALL_STALE_S
        ):  # a new ball must at least lie on the field (by the belief)
            cb, sb = math.cos(bth), math.sin(bth)
            wx, wy = bx + cb * ux - sb * uy, by + sb * ux + cb * uy
            if abs(wx) <= self.lim_x and abs(wy) <= self.lim_y:
                self.x, self.y, self.seen_t = ux, uy, t
                self.px, self.py = rx, ry
        elif math.hypot(ux - self.x, uy - self.y) <= _BALL_GATE_M:
            kx = self.px / (self.px + rx)
            ky = self.py / (self.py + ry)
            self.x += kx * (ux - self.x)
            self.y += ky * (uy - self.y)
            self.px *= 1.0 - kx
            self.py *= 1.0 - ky
            self.seen_t = t

    def move(self, odx: float, ody: float, odth: float) -> None:
        """Into the robot frame after a motion (dx, dy, dtheta) measured by the odometry."""
        c, s = math.cos(odth), math.sin(odth)
        qx, qy = self.x - odx, self.y - ody
        self.x, self.y = c * qx + s * qy, -s * qx + c * qy
        odo = self._odo
        if odo is not None and (odx or ody or odth):
            stride, stride_turn, sd_t, var_r, var_d = odo
            n_t = math.hypot(odx, ody) / stride
            sd_xy = sd_t * math.sqrt(n_t)
            sd_th = math.sqrt(var_r * (abs(odth) / stride_turn) + var_d * n_t)
            r2 = self.x * self.x + self.y * self.y
            q = sd_xy * sd_xy + r2 * sd_th * sd_th
            self.px += q
            self.py += q

    def world(self, bx: float, by: float, bth: float) -> tuple[float, float]:
        """The estimate in the field frame by the belief (bx, by, bth)."""
        c, s = math.cos(bth), math.sin(bth)
        return bx + c * self.x - s * self.y, by + s * self.x + c * self.y

    def lost_sight(self, t: float, world_xy: tuple[float, float]) -> bool:
        unseen = t - self.seen_t
        if unseen > _BALL_LOST_S:
            return True
        if unseen <= self.search_after_s:
            return False
        off_field = abs(world_xy[0]) > self.lim_x or abs(world_xy[1]) > self.lim_y
        return off_field or math.hypot(self.x, self.y) <= _SEARCH_NEAR_M


class OpponentTeam:
    """The keeper and the field opponents: how they move, when they take the ball, and the kicks
    they stop (the referee's ruling on a kick's path, :meth:`resolve_kick`)."""

    __slots__ = (
        "opponents",
        "g",
        "field",
        "_lim_y",
        "_keeper_speed",
        "_chaser_speed",
        "_keeper_reach",
        "_take_radius",
    )

    def __init__(self, opponents: list[Opponent], g: dict, field_: Field):
        self.opponents = opponents
        self.g = g
        self.field = field_
        self._lim_y = field_.post_inner_y - 0.1
        # the movers' and takers' parameters (a scenario without a keeper or chasers, like the
        # passing challenge's stationary robot, need not set them)
        self._keeper_speed: float = g.get("keeper_speed_mps", 0.0)
        self._chaser_speed: float = g.get("opponent_speed_mps", 0.0)
        self._keeper_reach: float = g.get("keeper_reach_m", 0.0)
        self._take_radius: float = g.get("take_radius_m", 0.0)

    def positions(self) -> list[tuple[float, float]]:
        return [(o.x, o.y) for o in self.opponents]

    def move(self, ball: tuple[float, float], dt: float) -> None:
        """``dt`` seconds of the keeper tracking the ball along its line and chasers walking at it."""
        lim_y = self._lim_y
        bx, by = ball
        for o in self.opponents:
            b = o.behaviour
            if b == "tracking":
                ty = -lim_y if by < -lim_y else (lim_y if by > lim_y else by)
                step = self._keeper_speed * dt
                e = ty - o.y
                if e != 0.0:
                    o.y += -step if e < -step else (step if e > step else e)
            elif b == "chaser":
                dx, dy = bx - o.x, by - o.y
                dist = math.hypot(dx, dy)
                if dist > 1e-9:
                    step = min(dist, self._chaser_speed * dt)
                    o.x += step * dx / dist
                    o.y += step * dy / dist

    def taken(self, ball: tuple[float, float]) -> str:
        """Who takes the resting ball: "keeper" (within its reach), "chaser", or ""."""
        reach, take = self._keeper_reach, self._take_radius
        bx, by = ball
        for o in self.opponents:
            d = math.hypot(o.x - bx, o.y - by)
            if o.role == "keeper" and d <= reach:
                return "keeper"
            if o.behaviour == "chaser" and d <= take:
                return "chaser"
        return ""

    def block(self, x0, y0, x1, y1) -> tuple[float, float] | None:
        """Rest point of a ball whose straight path (x0, y0) -> (x1, y1) meets an opponent first."""
        r = self.g["opponent_body_radius_m"] + self.field.spec.ball_radius_m
        dx, dy = x1 - x0, y1 - y0
        L2 = dx * dx + dy * dy
        if L2 <= 0.0:
            return None
        best = None
        for o in self.opponents:
            fx, fy = x0 - o.x, y0 - o.y
            b = fx * dx + fy * dy
            c = fx * fx + fy * fy - r * r
            if c <= 0.0:  # the ball starts touching it: kicked into it at once
                if b < 0.0:
                    t = 0.0
                else:
                    continue
            else:
                disc = b * b - L2 * c
                if disc < 0.0:
                    continue
                t = (-b - math.sqrt(disc)) / L2
                if not 0.0 <= t <= 1.0:
                    continue
            if best is None or t < best:
                best = t
        if best is None:
            return None
        L = math.sqrt(L2)
        back = min(best * L, self.g["block_rebound_m"])
        t = best - back / L
        return x0 + t * dx, y0 + t * dy

    def resolve_kick(
        self, x0: float, y0: float, x1: float, y1: float, kicker_x: float
    ) -> tuple[str, tuple[float, float], str]:
        """The ruling on a kick from (x0, y0) that would rest at (x1, y1): ``("blocked", rest, "")``
        when an opponent's body stops it, else :meth:`Field.resolve_roll`'s ruling with the point
        it names (goal crossing, placement after an out, or rest) and the line."""
        blocked = self.block(x0, y0, x1, y1) if self.opponents else None
        if blocked is not None:
            return "blocked", blocked, ""
        ruling, x, y, line = self.field.resolve_roll(x0, y0, x1, y1, kicker_x=kicker_x)
        return ruling, (x, y), line


class _EpisodeState:
    """What changes during one episode (the episode object holds what does not)."""

    __slots__ = (
        "t",
        "frame",
        "x",
        "y",
        "th",
        "true_now",
        "ball",
        "loc",
        "belief",
        "estimate",
        "team",
        "res",
        "res_done",
        "search_since",
        "lost_sight",
        "aligning",
        "check_s",
        "ball_draws",
        "robot_draws",
        "check_draws",
        "lm_frames",
        "odo_draws",
        "fixed_noise",
    )

    t: float
    frame: int
    x: float
    y: float
    th: float
    true_now: TruePose
    ball: tuple[float, float]
    loc: Localizer
    belief: PoseBelief
    estimate: BallEstimate
    team: OpponentTeam
    res: EpisodeResult
    res_done: bool
    search_since: float | None
    lost_sight: bool
    aligning: bool
    check_s: float
    ball_draws: FrameDraws
    robot_draws: FrameDraws
    check_draws: FrameDraws
    lm_frames: Any
    odo_draws: FrameDraws
    fixed_noise: (
        tuple[FixedNoiseLocalizer, FrameDraws] | None
    )  # fixed mode: the localizer, its draws

    def __init__(self) -> None:
        self.t = 0.0
        self.frame = 0
        self.res_done = False
        self.search_since = None
        self.lost_sight = False
        self.aligning = False
        self.check_s = 0.0


class KickAttempt(NamedTuple):
    """What one attempt to kick gave (:meth:`KickExecutor.attempt`).

    ``status``: ``"aborted"`` (Check Ball did not see the ball, or saw it outside the envelope:
    no kick), ``"missed"`` (the foot did not move the ball) or ``"moved"``. ``seen``: the ball
    Check Ball saw, robot frame (None when not visible). ``result``: the kick model's result (None
    when aborted). ``rest``: where the ball's straight roll ends, field frame (the start when it
    did not move). ``elapsed_s``: the time the attempt took (Check Ball alone when aborted; the
    kick, and getting up after a fall). ``check_s``: the part that was Check Ball.
    ``heading_error_rad``: the ball's direction against the commanded heading in the TRUE robot
    frame; ``aim_error_rad``: against the direction meant by the belief (NaN unless moved).
    """

    status: str
    leg: str
    seen: tuple[float, float] | None
    result: KickResult | None
    rest: tuple[float, float]
    elapsed_s: float
    check_s: float
    heading_error_rad: float
    aim_error_rad: float


class KickExecutor:
    """Check Ball and the kick from a TRUE pose with the ball where it truly lies - the part of a
    kick every scenario shares (the game, the challenges).

    Check Ball (Table I): the robot stands and looks at the ball; it sees it with an error of
    ``check_ball_noise_m`` per axis. A ball it does not see (beyond the camera's range or behind)
    or sees outside the kick engine's envelope for the leg and heading is not kicked. Otherwise
    the kick is drawn from the kick model at the ball's true offset from the nominal spot, with
    the Check Ball noise as the engine's perception noise. A side kick (``cmd.kind == "side"``,
    the dribbling challenge) has no envelope: Check Ball only has to see the ball; the physics
    kicks it where it truly lies, a fitted model (which covers the side kick's nominal spot only)
    is asked for the spot's kick.
    """

    def __init__(
        self,
        kick_model,
        placer: BallPlacement,
        *,
        surface: str,
        check_ball_noise_m: float,
        check_ball_time_s: float,
        getup_time_s: float,
        ball_max_range_m: float,
    ):
        self.kick_model = kick_model
        self.placer = placer
        self.surface = surface
        self.check_ball_noise_m = check_ball_noise_m
        self.check_ball_time_s = check_ball_time_s
        self.getup_time_s = getup_time_s
        self.ball_max_range_m = ball_max_range_m
        self.side_ball_offsets = getattr(kick_model, "name", "") == "physics"
        """Side kicks: the physics kicks the ball where it truly lies; the fitted side model
        (surrogate) covers the nominal spot only and is asked for the spot's kick."""

    def attempt(
        self,
        pose: tuple[float, float, float],
        ball: tuple[float, float],
        belief_theta: float,
        cmd: KickCommand,
        draws,
        rng: np.random.Generator,
        ball_y_estimate: float = 0.0,
    ) -> KickAttempt:
        """One kick of ``cmd`` by the robot at the TRUE ``pose`` (x, y, theta), the ball at
        ``ball`` (field frame); ``draws`` give Check Ball's two normals, ``rng`` is the kick
        stream. ``ball_y_estimate`` picks the leg when the command leaves it open."""
        X, Y, TH = pose
        leg = cmd.leg or choose_leg(cmd.heading_rad, ball_y_estimate)
        c, s = math.cos(TH), math.sin(TH)
        ex, ey = ball[0] - X, ball[1] - Y
        lx, ly = c * ex + s * ey, -s * ex + c * ey  # the true ball in the robot frame
        noise = self.check_ball_noise_m
        seen = (lx + noise * draws.normal(), ly + noise * draws.normal())
        visible = (
            math.hypot(lx, ly) <= self.ball_max_range_m and abs(math.atan2(ly, lx)) < 0.5 * math.pi
        )
        nan = math.nan
        side = cmd.kind == "side"
        # the side kick has no envelope (only its nominal spot is calibrated): Check Ball asks
        # only that the ball is seen
        if not visible or (not side and not self.placer.contains(leg, cmd.heading_rad, seen)):
            return KickAttempt(
                "aborted",
                leg,
                seen if visible else None,
                None,
                ball,
                self.check_ball_time_s,
                self.check_ball_time_s,
                nan,
                nan,
            )
        if side and not self.side_ball_offsets:
            # the fitted side model covers the nominal spot only: its kick is the spot's
            ctx = KickContext(surface=self.surface, perception_noise_m=noise)
        else:
            ctx = KickContext(
                surface=self.surface, perception_noise_m=noise, ball_x_m=lx, ball_y_m=ly
            )
        kick_cmd = cmd if cmd.leg == leg else dataclasses.replace(cmd, leg=leg)
        kr = self.kick_model.sample(kick_cmd, ctx, rng)
        elapsed = kr.elapsed_s + (self.getup_time_s if kr.fell else 0.0)
        check = (kr.state_times_s or {}).get("check_ball", _ENGINE_CHECK_BALL_S)
        if not kr.contact:
            return KickAttempt("missed", leg, seen, kr, ball, elapsed, check, nan, nan)
        x0, y0 = ball
        x1 = x0 + c * kr.rest_dx_m - s * kr.rest_dy_m
        y1 = y0 + s * kr.rest_dx_m + c * kr.rest_dy_m
        went = math.atan2(y1 - y0, x1 - x0)
        err = (went - TH - cmd.heading_rad + math.pi) % _TWO_PI - math.pi
        aim = (went - belief_theta - cmd.heading_rad + math.pi) % _TWO_PI - math.pi
        return KickAttempt("moved", leg, seen, kr, (x1, y1), elapsed, check, abs(err), abs(aim))


def _kick_model_options(km: dict) -> dict:
    name = km["name"]
    if name == "parametric":
        keys = ("distance_sigma_rel", "heading_sigma_deg", "p_miss", "p_fall", "kick_duration_s")
        return {k: km[k] for k in keys}
    return {"surface": km["surface"]}


def build_kick_model(km: dict, cache: dict | None = None):
    """The episode's kick outcome model from a validated ``[kick_model]`` table (cached per worker)."""
    opts = _kick_model_options(km)
    key = (km["name"], tuple(sorted(opts.items())))
    if cache is not None and key in cache:
        return cache[key]
    model = make_kick_model(km["name"], **opts)
    if cache is not None:
        cache[key] = model
    return model


def worker_init(_params: dict) -> dict:
    """Per-worker state: a cache of kick outcome models (the surrogate loads a file) and of the
    episodes' per-condition setup (see :func:`episode_for`)."""
    return {"kick_models": {}, "episodes": {}}


class GameEpisode:
    """One attack episode; ``run()`` returns an :class:`EpisodeResult`."""

    def __init__(
        self,
        params: dict,
        streams: Streams,
        *,
        kick_model=None,
        strategy=None,
        start: dict | None = None,
        field_: Field | None = None,
    ):
        g = params["game"]
        if g.get("noise_level"):
            from kicksim.errors import ConfigError
            from kicksim.paths import preset_names
            from kicksim.scenarios.localization_trial import apply_noise_level

            known = preset_names("noise")
            if g["noise_level"] not in known:
                raise ConfigError(
                    f"no noise level {g['noise_level']!r} (known: {', '.join(known)})",
                    key="game.noise_level",
                )
            params = apply_noise_level(params, g["noise_level"])
            g = params["game"]
        self.params = params
        self.g = g
        self.field = field_ or Field()
        self.streams = streams
        walk = walk_params_from(params["walking"])
        perc = perception_params_from(params["perception"])
        self.locp = localization_params_from(params["localization"], walk, perc)
        self._loc_mode = self.locp.mode  # read every frame
        self.walk = walk
        self.perc = perc
        self.walker = Walker(walk)
        self.perception = Perception(self.field, perc)
        # called every camera frame with the truth (robot x, y, theta; ball; opponents), if set:
        # the replay's recorder (kicksim.analysis.episode)
        self.on_frame: Callable[[float, float, float, tuple, list], None] | None = None
        self.kick_model = (
            kick_model if kick_model is not None else build_kick_model(params["kick_model"])
        )
        if strategy is None:
            km = params["kick_model"]
            strategy = strategy_from_config(
                params["strategy"],
                params["region"],
                field=self.field,
                kick_model=self.kick_model,
                check_ball_noise_m=km["check_ball_noise_m"],
            )
        self.strategy = strategy
        self.memory = OpponentMemory(memory_s=params["region"]["opponent_memory_s"])
        self.context = KickContext(surface=params["kick_model"]["surface"])
        self._start = start
        self._placer = getattr(self.strategy, "placer", None) or BallPlacement()
        self._dt = g["dt_s"]
        self._inv_dt = 1.0 / g["dt_s"]
        self._far_dt = max(g["dt_s"], g["far_dt_s"])
        self._far_m = g["far_distance_m"]
        self._head_yaw = self.perc.head_yaw
        self._at_ball_m = self.strategy.max_distance_from_ball_m
        self._track_within = self._at_ball_m + 0.2  # the head tracks the ball this close
        self.kicker = KickExecutor(
            self.kick_model,
            self._placer,
            surface=params["kick_model"]["surface"],
            check_ball_noise_m=params["kick_model"]["check_ball_noise_m"],
            check_ball_time_s=g["check_ball_time_s"],
            getup_time_s=g["getup_time_s"],
            ball_max_range_m=self.perc.ball_max_range_m,
        )
        self.strategy_decide = self.strategy.decide

    def rebind(self, streams: Streams) -> None:
        """Ready a cached episode for another trial: its streams, and a start drawn anew."""
        self.streams = streams
        self._start = None

    # --- start --------------------------------------------------------------------------------
    def draw_start(self, rng: np.random.Generator) -> dict:
        """Ball, attacker pose and opponents of the start, from the ``world`` stream."""
        g = self.g
        lo, hi = sorted((g["ball_x_min_m"], g["ball_x_max_m"]))
        bx = float(rng.uniform(lo, hi))
        by = float(rng.uniform(-g["ball_y_abs_max_m"], g["ball_y_abs_max_m"]))
        dlo, dhi = sorted((g["robot_distance_min_m"], g["robot_distance_max_m"]))
        d = float(rng.uniform(dlo, dhi))
        spread = math.radians(g["robot_angle_spread_deg"])
        behind = math.atan2(by, bx - self.field.half_length)  # from the goal through the ball
        a = behind + float(rng.uniform(-spread, spread))
        hw = self.field.half_width - 0.05
        hl = self.field.half_length - 0.05
        rx = max(-hl, min(hl, bx + d * math.cos(a)))
        ry = max(-hw, min(hw, by + d * math.sin(a)))
        robot = Pose2D(rx, ry, math.atan2(by - ry, bx - rx))
        opps: list[Opponent] = []
        if g["keeper"] != "none":
            kx = self.field.half_length - g["keeper_line_offset_m"]
            opps.append(Opponent("keeper", g["keeper"], kx, 0.0))
        olo, ohi = sorted((g["opponent_x_min_m"], g["opponent_x_max_m"]))
        for _ in range(g["field_opponents"]):
            for _attempt in range(100):
                ox = float(rng.uniform(olo, ohi))
                oy = float(rng.uniform(-g["opponent_y_abs_max_m"], g["opponent_y_abs_max_m"]))
                if math.hypot(ox - bx, oy - by) >= g["opponent_min_start_distance_m"]:
                    break
            opps.append(Opponent("field", g["field_opponent_behaviour"], ox, oy))
        return {"ball": (bx, by), "robot": robot, "opponents": opps}

    # --- the episode ----------------------------------------------------------------------------
    def run(self) -> EpisodeResult:
        """Initialize the episode, then run control cycles - observe, decide, act (walk, fine
        step or kick), step the world, referee - until the episode ends."""
        ep = self._initialize()
        t_end = self.g["time_limit_s"]
        while ep.t < t_end and not ep.res_done:
            obs = self._observe(ep)
            action = self.strategy_decide(obs)
            self._act(ep, obs, action)
        return self._finish(ep)

    def _initialize(self) -> _EpisodeState:
        """Streams, start, localizer, ball estimate, opponents and strategy of a new episode."""
        g = self.g
        streams = self.streams
        mode = self.locp.mode
        # streams are created on first use: the kick stream at the first kick, the strategy
        # stream only for a stochastic strategy, the localization stream not for the oracle
        rng_loc = streams["localization"] if mode != "oracle" else None
        start = self._start or self.draw_start(streams.world)
        ep = _EpisodeState()
        ep.team = OpponentTeam(
            [Opponent(o.role, o.behaviour, o.x, o.y) for o in start["opponents"]], g, self.field
        )
        # per-frame noise is indexed by the frame (round(t / dt_s)), not by draw order, so paired
        # strategies see the same noise at the same game time after their paths diverge
        # (FrameDraws over FrameStreams); lanes keep a frame's consumers apart: 0 ball, 1 robots,
        # 2 landmarks (UKF), 3 Check Ball; the odometry and the fixed localizer's errors have
        # streams of their own
        n_opp = len(ep.team.opponents)
        sensors = streams.frames("sensors")
        ep.ball_draws = FrameDraws(sensors, 0, normals=2, uniforms=4)
        ep.robot_draws = FrameDraws(sensors, 1, normals=2 * n_opp, uniforms=n_opp + 3)
        ep.check_draws = FrameDraws(sensors, 3, normals=2, uniforms=4, block=1)
        ep.lm_frames = sensors if mode == "ukf" else None
        ep.odo_draws = FrameDraws(streams.frames("odometry"), 0, normals=3, uniforms=0)
        loc_draws = (
            FrameDraws(streams.frames("localization"), 0, normals=3, uniforms=0)
            if mode == "fixed"
            else None
        )
        ep.ball = tuple(start["ball"])
        s0 = start["robot"]
        ep.x, ep.y, ep.th = float(s0.x), float(s0.y), float(s0.theta)
        ep.true_now = TruePose(
            ep.x, ep.y, ep.th
        )  # updated in place every step (read by the localizer)
        locp = self.locp
        ep.loc = make_localizer(mode, self.field, locp, rng_loc, true_pose_fn=lambda: ep.true_now)
        loc = ep.loc
        ep.fixed_noise = (
            (loc, loc_draws)
            if isinstance(loc, FixedNoiseLocalizer) and loc_draws is not None
            else None
        )
        if rng_loc is not None:  # not the oracle (which ignores the initial estimate)
            P0 = np.diag(
                [
                    locp.init_sigma_xy_m**2,
                    locp.init_sigma_xy_m**2,
                    math.radians(locp.init_sigma_theta_deg) ** 2,
                ]
            )
            e0 = np.sqrt(np.diag(P0)) * rng_loc.standard_normal(3)
            ep.loc.reset(Pose2D(s0.x + e0[0], s0.y + e0[1], wrap_angle(s0.theta + e0[2])), P0)
        self.walker.reset()
        self.memory.clear()
        strategy = self.strategy
        strategy.reset(streams.strategy if getattr(strategy, "stochastic", True) else None)
        self.strategy_decide = strategy.decide
        c0, s0_ = math.cos(ep.th), math.sin(ep.th)
        ex, ey = ep.ball[0] - ep.x, ep.ball[1] - ep.y
        ep.estimate = BallEstimate(
            self.field,
            c0 * ex + s0_ * ey,
            -s0_ * ex + c0 * ey,
            0.0,
            self.perc.head_pan_period_s + 0.5,
            self.perc,
            self.walk,
        )
        ep.res = EpisodeResult(
            "timeout",
            "",
            g["time_limit_s"],
            math.nan,
            0,
            0.0,
            0,
            0,
            0,
            0,
            0,
            0,
            [],
            ep.ball,
            ep.ball,
            [],
            [],
            time_limit_s=g["time_limit_s"],
        )
        return ep

    def _observe(self, ep: _EpisodeState) -> Observation:
        """One camera frame: localization update, ball and robot detections, the belief."""
        t = ep.t
        frame = int(t * self._inv_dt + 0.5)
        ep.frame = frame
        X, Y, TH = ep.x, ep.y, ep.th
        if self.on_frame is not None:
            self.on_frame(X, Y, TH, ep.ball, ep.team.positions())
        loc = ep.loc
        fixed = ep.fixed_noise
        if fixed is not None:
            fixed_loc, loc_draws = fixed
            fixed_loc.update_with(*loc_draws.at(frame).normal3(), t)
        elif self._loc_mode == "ukf":
            loc.update(
                self.perception.landmarks(Pose2D(X, Y, TH), t, ep.lm_frames.at(frame, 2).rng), t
            )
        belief = loc.belief()
        ep.belief = belief
        est = ep.estimate
        # at the ball the head tracks it; elsewhere it scans
        head = (
            math.atan2(est.y, est.x) if est.distance() <= self._track_within else self._head_yaw(t)
        )
        det = self.perception.ball_rb(
            X, Y, TH, ep.ball[0], ep.ball[1], head, ep.ball_draws.at(frame)
        )
        if det is not None:
            est.observe(det[0], det[1], belief.x, belief.y, belief.theta, t)
        team = ep.team
        if team.opponents:
            self.memory.observe_rb(
                belief.x,
                belief.y,
                belief.theta,
                self.perception.robots_rb(
                    X, Y, TH, team.positions(), head, ep.robot_draws.at(frame)
                ),
                t,
            )
            seen_opps = self.memory.remembered_tuple(t)
        else:
            seen_opps = ()
        ball_est = est.world(belief.x, belief.y, belief.theta)
        lost_sight = est.lost_sight(t, ball_est)
        if not lost_sight:
            ep.search_since = None
        ep.lost_sight = lost_sight
        ep.res.frames += 1
        return Observation(t, belief, None if lost_sight else ball_est, seen_opps)

    def _act(self, ep: _EpisodeState, obs: Observation, action) -> None:
        """Carry out the action (a walking step, a fine step or a kick), step the world for its
        duration and let the referee rule."""
        kind = type(action)
        d_est = ep.estimate.distance()
        at_ball = not ep.lost_sight and d_est <= self._at_ball_m
        if kind is Kick or isinstance(action, Kick):
            t0 = ep.t
            self._kick(ep, action)
            if at_ball or ep.aligning:  # Check Ball is time at the ball
                ep.res.time_at_ball_s += ep.check_s
            ep.aligning = False
            if ep.res_done:
                return
            self._referee(ep, ep.t - t0, moved=False)
            return
        X, Y, TH = ep.x, ep.y, ep.th
        belief = ep.belief
        dt = self._dt
        step = dt
        if kind is Step or isinstance(action, Step):
            nx, ny, nth, step = self.walker.fine_step_xy(
                X, Y, TH, action.dx_m, action.dy_m, action.dtheta_rad
            )
            ep.res.alignment_steps += 1
            ep.aligning = True
            at_ball = True
        elif kind is Approach or isinstance(action, Approach):
            ep.aligning = False
            if d_est > self._far_m:  # walking far from the ball: a coarser step (game.far_dt_s)
                step = self._far_dt
            nx, ny, nth = walk_towards(self.walker, X, Y, TH, belief, action.target, step)
        elif kind is Circle or isinstance(action, Circle):
            ep.aligning = False
            nx, ny, nth = circle_ball(self.walker, X, Y, TH, belief, action, dt)
        elif obs.ball_xy is None and isinstance(action, Wait):
            ep.aligning = False
            if ep.search_since is None:
                ep.search_since = ep.t
            nx, ny, nth = self._search_xy(
                X, Y, TH, belief.x, belief.y, belief.theta, ep.t - ep.search_since, dt
            )
        else:
            nx, ny, nth = self.walker.stand_xy(X, Y, TH, dt)
        if at_ball:
            ep.res.time_at_ball_s += step
        move_robot(self.walker, ep, nx, ny, nth, ukf=self._loc_mode == "ukf")
        self._referee(ep, step, moved=True)

    def _referee(self, ep: _EpisodeState, elapsed: float, *, moved: bool) -> None:
        """Advance the clock and the opponents by ``elapsed`` (a kick moved them already) and
        rule: a ball taken by an opponent ends the episode."""
        team = ep.team
        if moved and team.opponents:
            team.move(ep.ball, elapsed)
        if moved:
            ep.t += elapsed
        if team.opponents:
            taken = team.taken(ep.ball)
            if taken:
                res = ep.res
                res.outcome, res.lost_to, res.duration_s = "lost", taken, ep.t
                ep.res_done = True

    def _finish(self, ep: _EpisodeState) -> EpisodeResult:
        res = ep.res
        if res.outcome == "timeout":
            res.duration_s = ep.t
        res.final_ball = ep.ball
        return res

    def _search_xy(self, x, y, th, bx, by, bth, searching_s: float, dt: float):
        """Ball search from the true pose (x, y, th) with the belief (bx, by, bth): one full turn on
        the spot, then walk towards the field centre (the robot aims by its belief) while the head
        keeps scanning. Returns the new true (x, y, theta)."""
        rate = math.radians(self.walk.max_turn_dps)
        if searching_s * rate < 2.0 * math.pi:
            return self.walker.walk_to_xy(x, y, th, x, y, wrap_angle(th + rate * dt), dt)
        # the field centre by the belief, as a true-frame target
        c, s = math.cos(bth), math.sin(bth)
        lx, ly = c * -bx + s * -by, -s * -bx + c * -by
        c, s = math.cos(th), math.sin(th)
        return self.walker.walk_to_xy(x, y, th, x + c * lx - s * ly, y + s * lx + c * ly, th, dt)

    # --- the kick ---------------------------------------------------------------------------------
    def _kick(self, ep: _EpisodeState, action: Kick) -> None:
        """Check Ball and the kick (:class:`KickExecutor`), then the referee's ruling on the
        ball's path. An aborted kick costs Check Ball's time; the estimate takes the seen ball
        and the strategy decides again (it aligns anew)."""
        res = ep.res
        t = ep.t
        cmd = action.command
        belief = ep.belief
        k = self.kicker.attempt(
            (ep.x, ep.y, ep.th),
            ep.ball,
            belief.theta,
            cmd,
            ep.check_draws.at(ep.frame),
            self.streams.kick,
            ep.estimate.y,
        )
        ep.check_s = k.check_s
        if k.status == "aborted":
            res.aborted_kicks += 1
            res.events.append((t, "check_ball_failed", action.name))
            ep.t = t + k.elapsed_s
            if k.seen is not None:
                ep.estimate.set(k.seen[0], k.seen[1], ep.t)
            ep.team.move(ep.ball, k.elapsed_s)
            return
        kr = k.result
        assert kr is not None  # a kick that moved the ball has its result
        res.kicks += 1
        res.kick_names.append(action.name)
        res.sigma_at_kicks.append(belief.sigma_theta)
        if action.reason == "circling timeout":
            res.timeout_kicks += 1
        if kr.fell:
            res.falls += 1
        f = self.field
        gx = f.half_length
        ball = ep.ball
        d_before = math.hypot(gx - ball[0], ball[1])
        outcome = ""
        placed = moved = False
        if k.status == "missed":
            res.missed_kicks += 1
            new_ball = ball
            res.events.append((t, "miss", action.name))
        else:
            moved = True
            res.kick_errors.add(k)
            ruling, new_ball, line = ep.team.resolve_kick(
                ball[0], ball[1], k.rest[0], k.rest[1], kicker_x=ep.x
            )
            if ruling == "blocked":
                res.blocked_kicks += 1
                res.events.append((t, "blocked", action.name))
            else:
                if ruling in ("goal", "own_goal"):
                    outcome = ruling
                elif ruling == "out":
                    res.ball_out_count += 1
                    placed = True
                    res.events.append((t, "out", line))
                res.events.append((t, "kick", action.name))
        res.progress_per_kick.append(
            d_before if outcome == "goal" else d_before - math.hypot(gx - new_ball[0], new_ball[1])
        )
        # time passes during the kick (and getting up); opponents move meanwhile
        elapsed = k.elapsed_s
        if not outcome and ep.team.opponents:
            n = max(1, int(math.ceil(elapsed / self._dt)))
            for _ in range(n):
                ep.team.move(new_ball, elapsed / n)
        t = t + elapsed
        ep.t = t
        ep.ball = new_ball
        self.walker.reset()
        if outcome:
            res.outcome = outcome
            res.duration_s = t
            if outcome == "goal":
                res.time_to_goal_s = t
            ep.res_done = True
            return
        # the robot's ball estimate: the known placement after an out, the commanded landing
        # after a kick that moved the ball (stopped at the field's lines), unchanged after a miss
        bp = belief.pose
        if placed:
            ep.estimate.set(*bp.to_local(*new_ball), t)
        elif moved:
            h = cmd.heading_rad
            est = ep.estimate
            px, py = bp.to_world(
                est.x + cmd.distance_m * math.cos(h), est.y + cmd.distance_m * math.sin(h)
            )
            px = max(-f.half_length, min(f.half_length, px))
            py = max(-f.half_width, min(f.half_width, py))
            # the landing is as uncertain as the kick: a fifth of its length (the fitted kicks'
            # distance spread is 15%) - the first detection takes over
            est.set(*bp.to_local(px, py), t, (0.2 * cmd.distance_m) ** 2)


def run_episode(params: dict, streams: Streams, **kw) -> EpisodeResult:
    """One episode with full params (all sections of the game kind, validated)."""
    return GameEpisode(params, streams, **kw).run()


_EPISODE_CACHE_SIZE = 16


def cached_episode(episode_cls, params: dict, streams: Streams, state=None):
    """The episode of one trial of ``episode_cls`` (built as ``episode_cls(params, streams,
    kick_model=...)``), ready to ``run()``.

    With a dict ``state`` (the worker's, with ``kick_models`` and ``episodes`` caches), the
    episode's setup - field numbers, walk, perception, strategy, kick region, memory - is built
    once per condition and reused, readied for the trial by its ``rebind(streams)``: every part
    is reset at the start of ``run()``, so a result depends only on the params and the streams,
    never on what the worker ran before. Shared by the game and the dribbling challenge."""
    cache = state.get("kick_models") if isinstance(state, dict) else None
    model = build_kick_model(params["kick_model"], cache)
    if not isinstance(state, dict):
        return episode_cls(params, streams, kick_model=model)
    episodes = state.setdefault("episodes", {})
    entries = episodes.setdefault((episode_cls.__name__, threading.get_ident(), id(model)), [])
    for snapshot, ep in entries:
        if snapshot == params:
            ep.rebind(streams)
            return ep
    ep = episode_cls(params, streams, kick_model=model)
    entries.insert(0, (copy.deepcopy(params), ep))
    del entries[_EPISODE_CACHE_SIZE:]
    return ep


def episode_for(params: dict, streams: Streams, state=None) -> GameEpisode:
    """The game episode of one trial (:func:`cached_episode`)."""
    return cached_episode(GameEpisode, params, streams, state)


def run_trial(params: dict, streams: Streams, state) -> dict:
    """One game trial -> one row (see kicksim.kinds.game for the columns)."""
    return episode_for(params, streams, state).run().row()
