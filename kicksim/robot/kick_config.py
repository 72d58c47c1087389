"""The kick engine's configuration and the geometry of a kick (paper, Section II-B).

:class:`KickEngineConfig` holds every timing and length of the engine; the functions here are the
pure geometry the planner (:mod:`kicksim.robot.kick_plan`) and the outcome models share: the
Check Ball estimate, the leg choice, the kick envelope, the kick line and its bounds, the nominal
ball spots of the forward and the side kick.

Geometry of a kick: the swing foot's *kick point* is the point of its rounded toe that faces the
kick direction u = (cos h, sin h). Align puts it 8 cm behind the ball centre on the kick line;
Kick moves it along the line to 4 cm in front of the original ball centre, in the interpolation
time. Forward and side positions of the swing sole are bounded, to keep the leg away from IK
singularities (stretched knee) and the swing foot from clipping the stance foot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from kicksim.robot import constants as C
from kicksim.robot.description import toe_centre

STATES = (
    "check_ball",
    "shift_weight",
    "align",
    "kick",
    "move_foot_back",
    "place_foot_down",
    "shift_weight_back",
)
"""Table I, in order."""

CONTROL_PERIOD_S = 0.01
"""The Nao's DCM joint-command cycle (100 Hz)."""

ARM_POSE = {
    "LShoulderPitch": 1.45,
    "LShoulderRoll": 0.22,
    "LElbowYaw": -1.2,
    "LElbowRoll": -0.45,
    "RShoulderPitch": 1.45,
    "RShoulderRoll": -0.22,
    "RElbowYaw": 1.2,
    "RElbowRoll": 0.45,
    "LWristYaw": 0.0,
    "RWristYaw": 0.0,
    "HeadYaw": 0.0,
    "HeadPitch": 0.3,
}
"""Arms hanging beside the body, head tilted down at the ball (the fixed Check Ball pose)."""


@dataclass(frozen=True)
class KickEngineConfig:
    """Timings (s) and geometry (m) of the engine. Every value is configurable."""

    check_ball_s: float = 0.05
    shift_weight_s: float = 0.45
    align_s: float = 0.30
    move_foot_back_s: float = 0.25
    place_foot_down_s: float = 0.25
    shift_weight_back_s: float = 0.40
    settle_s: float = 0.15
    """Time after Shift Weight Back during which a fall still counts (not a Table I state)."""
    torso_height_m: float = 0.30
    """Torso frame above the ground in the standard pose (legs straight: 0.333)."""
    foot_spacing_m: float = 2 * C.HIP_OFFSET_Y
    align_behind_m: float = 0.08
    kick_through_m: float = 0.04
    lift_height_m: float = 0.025
    """Swing sole above the ground during Align and Kick (the toe then meets the ball centre)."""
    com_forward_m: float = 0.015
    """Centre of mass target ahead of the stance ankle (the sole's support centre is ahead of it)."""
    com_inward_m: float = 0.005
    """Centre of mass target this far inside the stance ankle line when standing on one foot."""
    swing_x_min_m: float = -0.09
    swing_x_max_m: float = 0.13
    """Bounds of the swing sole's forward position relative to the stance sole. They bind only
    for balls off the nominal spot (the ball-placement envelope); the reach bound (``knee_min_rad``,
    joint limits) is what keeps the leg from stretching. Were -0.06 and 0.10 before the envelope
    was measured: the kicks of the nominal spot are the same with both."""
    swing_side_min_m: float = 0.083
    swing_side_max_m: float = 0.17
    """Bounds of the lateral distance between the sole frames (clipping the stance foot; hip roll)."""
    knee_min_rad: float = 0.25
    """The swing knee stays at least this bent at the Align and Kick targets (IK singularity)."""
    joint_limit_tolerance_rad: float = 0.30
    """Swing targets may ask a joint for this much beyond its limit; the limit clips it and the
    sole tilts by as much (up to 17 deg: at the far end of a 30 deg outside kick the ankle roll
    limit, 22.8 deg, cannot keep the sole level)."""
    default_ball_x_m: float = 0.15
    """Default ball centre ahead of the sole frames (the toe is 0.11 ahead of the ankle)."""
    clearance_margin_m: float = 0.004
    swing_force_scale: float = 1.0
    """Swing-leg torque cap as a multiple of the URDF effort (1.0: published continuous efforts)."""
    stance_force_scale: float = 1.0
    """Stance-leg torque cap as a multiple of the motors' stall torque (short peaks under load)."""
    position_gain: float = 0.3
    """PyBullet position-control gain of every joint."""
    keep_kick_line: bool = True
    """When the joints' speed caps bind in the Kick state, put the foot back onto the kick line
    at its capped forward progress (see ``KickPlanner._back_onto_line``)."""
    kick_line_passes: int = 1
    """Passes of the line correction (``keep_kick_line``) for a plan no bound moved off its line:
    each pass re-solves the capped swing with the foot put back onto the line at its capped
    forward progress; one pass halves the deviation. More passes keep the foot closer to the
    line but lengthen a saturated swing (three cut the longest kick from 3.9 to 2.5 m); the aim
    correction fixes the rest at the ball instead. Bounded plans get one pass."""
    aim_correction: bool = True
    """Shift the kick line sideways so that the planned (speed-capped) toe path meets the ball
    centred (:meth:`KickPlanner.plan`)."""
    synchronized_speed_limit: bool = False
    """Slow a whole state down when one joint hits its speed limit (keeps the foot on its line,
    but no swing can then be faster than the slowest joint allows)."""
    velocity_feedforward: float = 1.0
    """Fraction of the planned joint velocity given to the motors as a velocity target (0: none)."""
    reuse_prefix: bool = True
    """Simulate Check Ball and Shift Weight (the same for every kick of a leg) once and start
    later kicks from a snapshot (see :func:`execute`). A restored kick continues as the same
    kick simulated live (to about 1e-13 m) because no body's collision filter is switched
    between a snapshot and its restore (``World.freeze_robot``)."""
    release_ball: bool = True
    """Finish a freely rolling ball's roll in closed form once it is clear of the robot."""
    stop_when_stable: bool = True
    """Stop simulating once the robot stands still on both feet after Place Foot Down."""
    kick_ramp_fraction: float | None = 0.05
    """The Kick state speeds the foot up over this fraction of its time, moves it at constant
    speed, and slows it over the same fraction at the end (the toe meets the ball in the
    constant part, about 40 % along the 12 cm line). The cosine profile's speed would still
    rise after the impact, so the foot would catch the ball again and its speed would jump with
    the time; and its peak of pi/2 times the mean speed would reach the joints' speed limits at
    longer times, leaving fewer distances the interpolation time can set."""
    kick_slowdown_fraction: float | None = None
    """With ``kick_ramp_fraction``: the foot slows down over this last fraction of the Kick
    state's time (None: the same as the speed-up)."""
    kick_sync_until_fraction: float = 0.5
    """Up to this fraction of the kick line (the toe meets the ball at about 0.4 and passes its
    centre at 0.67), a Kick state too fast for the joints is slowed down as a whole (every joint
    keeps the planned profile, so the foot meets the ball on its line, level, at the fastest
    speed the joints allow); beyond it each joint is capped on its own (the ball has left).
    Without it (0), each joint is capped on its own throughout and the fastest kicks meet the
    ball with the ankle lagging, so that the ball's speed jumps with the time."""
    ball_contact_stiffness_npm: float = 1.0e4
    """Contact stiffness of the ball (N/m); 0: Bullet's rigid contact. A hollow plastic ball
    deforms on impact: at 1e4 N/m (the default) the foot's push builds up over about
    pi sqrt(m / k) = 7 ms instead of one solver step, whose impulse depends on how much of the
    gap the foot closes within the step. Applies to the ball's carpet contact too (0.05 mm
    of static sag)."""
    ball_contact_damping_nspm: float = 5.0
    """Contact damping of the ball (N s/m) with ``ball_contact_stiffness_npm``: 5 is about 11 %
    of critical (2 sqrt(k m) = 47 N s/m at 1e4 N/m), a restitution of about 0.7 for the
    spring-damper alone, close to the 0.72 foot-ball restitution product."""
    robot_contact_processing_threshold_m: float | None = 0.001
    """Contact points of the robot's links reach the constraint solver only once they are this
    close (m; PyBullet's ``contactProcessingThreshold``). None: Bullet's default, every point of
    a contact manifold, which keeps points up to the contact breaking distance: the standing
    robot's manifolds hold 11-12 points, 3-5 of them the toe cylinders' (which start
    ``TOE_LIFT`` = 4 mm above the sole so as never to meet the carpet) hovering 2.4-2.7 mm
    above it, each a speculative constraint the solver works on at every step. At 1 mm those
    are left out and a physics step costs 13 % fewer instructions; the soles' own points (on the
    carpet or within 1 mm of it) stay, so the stance is unchanged: the swing foot reaches its
    Align point as closely (median 1.73 mm, 40 kicks) and 92 of 96 kicks over the envelope at
    1 cm noise are bit-identical, the others within 1.5 % in distance. At 0 the points the soles
    are about to touch go too: faster again, but the Align point is missed by 2.64 mm (median)
    and single kicks move by up to 38 %."""
    ramp_targets: bool = True
    """Move each joint target linearly from the last tick's target to this tick's over the
    physics steps of a control tick (held targets make the foot's speed saw-tooth at 100 Hz, so
    the ball's speed would depend on where in a tick the toe meets it)."""
    impact_time_step_s: float = 0.001
    """Physics step while the foot can touch the ball (see ``impact_window_m``): the impulse of a
    one-step impact depends on how much of the gap the foot closes within the step; at 1 ms and
    with the ball's compliant contact the impact spans several steps. The motors' position gain
    is scaled with the step so that they respond the same per second."""
    impact_window_m: float = 0.015
    """Fine steps are taken in the control ticks (Kick, Move Foot Back) that start with
    the swing foot within this of the ball, from the approach until ``impact_fine_s`` after the
    first foot/ball contact."""
    impact_fine_s: float = 0.03
    """How long after the first foot/ball contact the fine steps go on: the impact itself lasts
    about 7 ms (the ball's compliant contact); what follows is the foot pushing or trailing the
    ball, which the normal step resolves."""
    side_align_behind_m: float = 0.055
    side_kick_through_m: float = 0.01
    """The side kick's line (``kind="side"``): Align puts the kick point this far behind the
    ball centre and Kick moves it this far past it. Shorter than the forward kick's 8 + 4 cm:
    the line runs almost sideways, and at the outer end of 9 cm the swing sole is 17.6 cm from
    the stance sole, where the hip roll is near 30 deg and the ankle roll at its limit."""
    side_swing_side_max_m: float = 0.20
    """The side kick's bound of the lateral distance between the sole frames (the forward
    kick's ``swing_side_max_m`` would stop its sweep half-way)."""
    side_sole_x_m: float = 0.02
    """Forward position of the swing sole (relative to the stance sole) at the start of the
    side kick's line; it sets the side kick's nominal ball spot (see
    :func:`default_side_ball_position`)."""

    def side_geometry(self) -> KickEngineConfig:
        """The configuration the side kick plans with: the forward kick's with the side kick's
        line and lateral bound."""
        return replace(
            self,
            align_behind_m=self.side_align_behind_m,
            kick_through_m=self.side_kick_through_m,
            swing_side_max_m=self.side_swing_side_max_m,
        )

    def state_durations(self, interpolation_time_s: float) -> dict[str, float]:
        return {
            "check_ball": self.check_ball_s,
            "shift_weight": self.shift_weight_s,
            "align": self.align_s,
            "kick": interpolation_time_s,
            "move_foot_back": self.move_foot_back_s,
            "place_foot_down": self.place_foot_down_s,
            "shift_weight_back": self.shift_weight_back_s,
        }

    def with_options(self, **options) -> KickEngineConfig:
        known = {f.name for f in fields(self)}
        bad = set(options) - known
        if bad:
            raise ValueError(f"unknown kick engine option(s): {', '.join(sorted(bad))}")
        return replace(self, **options)


ROUGH_KICK_OPTIONS = {
    "kick_ramp_fraction": None,
    "kick_sync_until_fraction": 0.0,
    "ramp_targets": False,
    "impact_time_step_s": 0.0,
    "ball_contact_stiffness_npm": 0.0,
    "ball_contact_damping_nspm": 0.0,
    "robot_contact_processing_threshold_m": None,
}
"""The engine before its distance response was smoothed (issue 11; docs/kick_engine.md "The
distance response"): cosine swing capped joint by joint, targets held over a control tick, one
rigid-contact impact step, every contact point of the robot in the solver. For comparisons only
(``benchmarks/bench_kick.py --rough``); the shipped calibrations and kick models are for the
defaults."""


def other(leg: str) -> str:
    return "right" if leg == "left" else "left"


def side_sign(leg: str) -> float:
    return 1.0 if leg == "left" else -1.0


# --- Check Ball --------------------------------------------------------------------------------
def estimate_ball(
    true_xy,
    *,
    noise_m: float,
    head_offset_m=(0.0, 0.0),
    correct_head_offset=True,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """The Check Ball estimate: camera-like Gaussian noise plus the robot's head offset.

    A robot whose head is mis-calibrated by ``head_offset_m`` sees the ball shifted by it; the
    per-robot calibration (paper, II-B) removes the shift when ``correct_head_offset``.
    """
    est = np.asarray(true_xy, dtype=float) + np.asarray(head_offset_m, dtype=float)
    if noise_m > 0:
        if rng is None:
            raise ValueError("perception noise needs a random generator")
        est = est + rng.normal(0.0, noise_m, size=2)
    if correct_head_offset:
        est = est - np.asarray(head_offset_m, dtype=float)
    return est


def choose_leg(heading_rad: float, ball_y_m: float | None) -> str:
    """The leg when the command gives none: headings beyond 10 deg need the leg whose outside
    they are on; otherwise the ball's side decides (left of centre: left leg)."""
    inside = math.radians(10.0)
    if heading_rad > inside:
        return "left"
    if heading_rad < -inside:
        return "right"
    if ball_y_m is None:
        return "left" if heading_rad > 0 else "right"
    return "left" if ball_y_m >= 0 else "right"


KICK_KINDS = ("forward", "side")
"""The engine's kicks: the forward kick of Section II (10 deg inside to 30 deg outside) and the
side kick of the dribbling challenge (Section IV: about 80 deg to the kicking leg's outside)."""
SIDE_HEADING_DEG = 80.0
"""The side kick's nominal heading to the kicking leg's outside."""
SIDE_HEADING_MIN_DEG = 70.0
SIDE_HEADING_MAX_DEG = 90.0
"""Headings a side kick may be commanded to (to the leg's outside); calibrated at 80 deg."""


def check_kind(kind: str) -> str:
    if kind not in KICK_KINDS:
        raise ValueError(f"unknown kick kind {kind!r}; known: {', '.join(KICK_KINDS)}")
    return kind


def side_leg(heading_rad: float) -> str:
    """The side kick's leg: the one whose outside the heading is on (the foot sweeps outward)."""
    return "left" if heading_rad > 0 else "right"


def side_heading_ok(heading_rad: float, leg: str) -> bool:
    """A side kick's heading lies 70-90 deg to the kicking leg's outside."""
    h = math.degrees(heading_rad) * side_sign(leg)
    return SIDE_HEADING_MIN_DEG - 1e-9 <= h <= SIDE_HEADING_MAX_DEG + 1e-9


def heading_in_envelope(heading_rad: float, leg: str) -> bool:
    """Section II: 10 deg to the inside of the kicking leg to 30 deg to the outside."""
    h = math.degrees(heading_rad) * side_sign(leg)  # positive: outside
    return -10.0 - 1e-9 <= h <= 30.0 + 1e-9


# --- geometry ------------------------------------------------------------------------------------
def kick_point_offset(leg: str, heading_rad: float) -> np.ndarray:
    """Kick point relative to the sole frame (level, unyawed foot): the toe facing u."""
    cx, cy = toe_centre(leg)
    return np.array(
        [cx + C.TOE_RADIUS * math.cos(heading_rad), cy + C.TOE_RADIUS * math.sin(heading_rad)]
    )


def stance_sole_xy(cfg: KickEngineConfig, leg: str) -> np.ndarray:
    """The stance (other) sole's position in the kick frame."""
    return np.array([0.0, side_sign(other(leg)) * cfg.foot_spacing_m / 2])


def bound_swing(cfg: KickEngineConfig, leg: str, sole_xy) -> np.ndarray:
    """Clamp a swing sole position to the forward and side bounds."""
    st = stance_sole_xy(cfg, leg)
    s = side_sign(leg)
    x = min(max(sole_xy[0], st[0] + cfg.swing_x_min_m), st[0] + cfg.swing_x_max_m)
    lateral = (sole_xy[1] - st[1]) * s  # distance outward from the stance sole
    lateral = min(max(lateral, cfg.swing_side_min_m), cfg.swing_side_max_m)
    return np.array([x, st[1] + s * lateral])


def line_targets(cfg: KickEngineConfig, leg: str, ball_xy, heading_rad: float):
    """Swing sole positions at the end of Align and of Kick (bounded), and the unbounded kick
    points for reference: (align_sole, kick_sole, align_point, kick_point)."""
    u = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    ball_xy = np.asarray(ball_xy, dtype=float)
    align_point = ball_xy - cfg.align_behind_m * u
    kick_point = ball_xy + cfg.kick_through_m * u
    off = kick_point_offset(leg, heading_rad)
    return (
        bound_swing(cfg, leg, align_point - off),
        bound_swing(cfg, leg, kick_point - off),
        align_point,
        kick_point,
    )


def default_ball_position(cfg: KickEngineConfig, leg: str, heading_rad: float) -> np.ndarray:
    """A ball in front of the kicking foot, where a robot aligning to kick would put it: the
    swing sole's sideways travel along the kick line is centred on the foot's standing position,
    then shifted just enough that the whole line stays within the side bounds."""
    s = side_sign(leg)
    nat_y = s * (cfg.foot_spacing_m / 2)
    st = stance_sole_xy(cfg, leg)
    off = kick_point_offset(leg, heading_rad)
    u = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    # sole y at the middle of the line = nat_y
    mid = 0.5 * (cfg.kick_through_m - cfg.align_behind_m)
    ball = np.array([cfg.default_ball_x_m, nat_y + off[1] - mid * u[1]])
    for _ in range(2):
        soles = [ball - cfg.align_behind_m * u - off, ball + cfg.kick_through_m * u - off]
        lateral = [(sp[1] - st[1]) * s for sp in soles]
        lo = cfg.swing_side_min_m + cfg.clearance_margin_m
        hi = cfg.swing_side_max_m - cfg.clearance_margin_m
        shift = max(0.0, lo - min(lateral)) - max(0.0, max(lateral) - hi)
        ball = ball + np.array([0.0, s * shift])
    return ball


def default_side_ball_position(cfg: KickEngineConfig, leg: str, heading_rad: float) -> np.ndarray:
    """The side kick's nominal ball spot: beside the kicking foot's toe, to its outside. The
    line starts with the swing sole as close to the stance sole as the side bound allows (plus
    the clearance margin) and ``side_sole_x_m`` ahead of it, so that the whole sweep outward
    (``side_align_behind_m + side_kick_through_m`` along the heading) is the kick's travel."""
    s = side_sign(leg)
    st = stance_sole_xy(cfg, leg)
    u = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    sole = np.array(
        [st[0] + cfg.side_sole_x_m, st[1] + s * (cfg.swing_side_min_m + cfg.clearance_margin_m)]
    )
    return sole + kick_point_offset(leg, heading_rad) + cfg.side_align_behind_m * u
