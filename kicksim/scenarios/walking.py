"""Kinematic walking of a 2010 Nao: speed and acceleration limits, walking to a pose, circling
the ball, and noisy odometry. No physics.

Motion model
    The walker keeps a velocity in the robot frame (forward ``vx``, left ``vy``, turn ``w``). Each
    step of ``dt`` seconds it computes a desired velocity, moves its velocity towards it by at most
    ``accel_mps2 * dt`` (translation, as a vector) and ``turn_accel_dps2 * dt`` (turn), and
    integrates the pose with the midpoint heading. Desired speeds respect the limits (an ellipse
    over forward/backward and sideways speed, a separate turn limit) and brake so that the robot
    can stop at the goal: ``v <= sqrt(2 a d)``.

Odometry noise
    Odometry errors are independent between walking strides and proportional to each stride's
    motion: a stride of ``odometry_stride_m`` has translation error std ``odometry_noise_rel``
    times its length (in x and in y of the robot frame); a turn of ``odometry_stride_turn_deg`` has
    heading error std ``odometry_turn_noise_rel`` times that angle; and each translational stride
    adds heading drift of std ``odometry_drift_deg``. For a motion (dx, dy, dtheta) of any length
    this gives variances that add up linearly with the motion, so the noise does not depend on
    the simulation step ``dt``::

        n_t = |(dx, dy)| / stride_m,   n_r = |dtheta| / stride_turn
        var_x = var_y = (rel * stride_m)^2 * n_t
        var_theta = (turn_rel * stride_turn)^2 * n_r + drift^2 * n_t

    The UKF (:mod:`kicksim.scenarios.localization`) uses the same formulas as its process noise.

Defaults: 2009-2010 walks reached 10-32 cm/s (shared/reference/nao.md); we default to a 20 cm/s
forward walk, half that backwards and sideways, 60 deg/s turning, a stride of 0.10 m (0.20 m/s x
0.5 s steps). The noise magnitudes are round assumptions (no 2010 measurement is at hand); the
``configs/noise`` presets scale them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

from kicksim.core.geometry import Pose2D, angle_diff, wrap_angle
from kicksim.experiment.schema import Param, Section


@dataclass(frozen=True)
class WalkParams:
    """Speed limits, accelerations and odometry noise of the kinematic walk (config units)."""

    max_forward_mps: float = 0.20
    max_backward_mps: float = 0.10
    max_side_mps: float = 0.10
    max_turn_dps: float = 60.0
    accel_mps2: float = 0.5
    turn_accel_dps2: float = 240.0
    odometry_noise_rel: float = 0.1
    odometry_turn_noise_rel: float = 0.1
    odometry_drift_deg: float = 0.5
    odometry_stride_m: float = 0.10
    odometry_stride_turn_deg: float = 30.0
    position_tolerance_m: float = 0.02
    heading_tolerance_deg: float = 2.0
    face_target_beyond_m: float = 0.5

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not math.isfinite(v) or v < 0:
                raise ValueError(f"WalkParams.{f.name} must be finite and >= 0, got {v!r}")
        for name in ("max_forward_mps", "max_backward_mps", "max_side_mps", "max_turn_dps",
                     "accel_mps2", "turn_accel_dps2", "odometry_stride_m", "odometry_stride_turn_deg"):
            if getattr(self, name) <= 0:
                raise ValueError(f"WalkParams.{name} must be > 0")

    @property
    def max_turn_rad_s(self) -> float:
        return math.radians(self.max_turn_dps)

    @property
    def turn_accel_rad_s2(self) -> float:
        return math.radians(self.turn_accel_dps2)

    def odometry_std(self, dx: float, dy: float, dtheta: float) -> tuple[float, float]:
        """(translation std per axis [m], heading std [rad]) of the odometry of this motion."""
        n_t = math.hypot(dx, dy) / self.odometry_stride_m
        stride_turn = math.radians(self.odometry_stride_turn_deg)
        n_r = abs(dtheta) / stride_turn
        sd_xy = self.odometry_noise_rel * self.odometry_stride_m * math.sqrt(n_t)
        var_th = (self.odometry_turn_noise_rel * stride_turn) ** 2 * n_r + math.radians(
            self.odometry_drift_deg
        ) ** 2 * n_t
        return sd_xy, math.sqrt(var_th)

    def to_params(self) -> dict:
        return asdict(self)


WALKING_SECTION = Section(
    {
        "max_forward_mps": Param("float", 0.20, "forward speed limit", "m/s", min=0.0, min_exclusive=True),
        "max_backward_mps": Param("float", 0.10, "backward speed limit", "m/s", min=0.0, min_exclusive=True),
        "max_side_mps": Param("float", 0.10, "sideways speed limit", "m/s", min=0.0, min_exclusive=True),
        "max_turn_dps": Param("float", 60.0, "turning speed limit", "deg/s", min=0.0, min_exclusive=True),
        "accel_mps2": Param("float", 0.5, "translational acceleration limit", "m/s^2", min=0.0, min_exclusive=True),
        "turn_accel_dps2": Param("float", 240.0, "turning acceleration limit", "deg/s^2", min=0.0, min_exclusive=True),
        "odometry_noise_rel": Param("float", 0.1, "odometry translation error std per stride, relative to the stride length", "", min=0.0, max=2.0),
        "odometry_turn_noise_rel": Param("float", 0.1, "odometry heading error std per turn stride, relative to the stride's turn", "", min=0.0, max=2.0),
        "odometry_drift_deg": Param("float", 0.5, "heading drift std per translational stride", "deg", min=0.0, max=45.0),
        "odometry_stride_m": Param("float", 0.10, "stride length the noise refers to (errors independent between strides)", "m", min=0.0, min_exclusive=True),
        "odometry_stride_turn_deg": Param("float", 30.0, "turn of one stride the turn noise refers to", "deg", min=0.0, min_exclusive=True),
        "position_tolerance_m": Param("float", 0.02, "a pose is reached within this distance", "m", min=0.0),
        "heading_tolerance_deg": Param("float", 2.0, "a pose is reached within this heading error", "deg", min=0.0),
        "face_target_beyond_m": Param("float", 0.5, "farther than this from the target, walk facing it", "m", min=0.0),
    },
    doc="Kinematic walk of a 2010 Nao (kicksim.scenarios.walking.WalkParams).",
)


def walk_params_from(params: dict) -> WalkParams:
    """WalkParams from a validated ``[walking]`` table (missing keys take the defaults)."""
    known = {f.name for f in fields(WalkParams)}
    return WalkParams(**{k: v for k, v in params.items() if k in known})


class Walker:
    """Moves a TRUE pose: deterministic, speed- and acceleration-limited; keeps its velocity."""

    def __init__(self, params: WalkParams | None = None):
        self.params = params or WalkParams()
        self._v = np.zeros(2)  # robot-frame (vx, vy), m/s
        self._w = 0.0  # rad/s

    def reset(self) -> None:
        """Stand still: clear the velocity state."""
        self._v[:] = 0.0
        self._w = 0.0

    @property
    def velocity(self) -> tuple[float, float, float]:
        """Current (vx [m/s], vy [m/s], w [rad/s]) in the robot frame."""
        return float(self._v[0]), float(self._v[1]), float(self._w)

    # --- commands -------------------------------------------------------------------------
    def walk_to(self, pose: Pose2D, target: Pose2D, dt: float) -> Pose2D:
        """One ``dt`` step of true motion towards ``target`` (position and final heading)."""
        p = self.params
        dist = math.hypot(target.x - pose.x, target.y - pose.y)
        if dist > p.face_target_beyond_m:
            heading = math.atan2(target.y - pose.y, target.x - pose.x)
        else:
            heading = target.theta
        if dist <= p.position_tolerance_m:
            remaining = 0.0
        else:
            remaining = dist
        return self._drive(pose, (target.x, target.y), heading, remaining, dt,
                           turn_first=dist > p.face_target_beyond_m)

    def reached(self, pose: Pose2D, target: Pose2D) -> bool:
        """Within the position and heading tolerances of ``target``."""
        p = self.params
        return (
            math.hypot(target.x - pose.x, target.y - pose.y) <= p.position_tolerance_m
            and abs(angle_diff(target.theta, pose.theta)) <= math.radians(p.heading_tolerance_deg)
        )

    def circle_ball(self, pose: Pose2D, ball_xy: tuple[float, float], radius: float,
                    target_heading: float, dt: float) -> Pose2D:
        """One ``dt`` step circling the ball at ``radius``, facing it, so that the robot->ball
        direction approaches ``target_heading`` (world rad).

        The robot follows a carrot on the circle at most 0.6 rad of arc ahead of its own angle
        around the ball (which also pulls it onto the circle from inside or outside) and turns to
        face the ball.
        """
        bx, by = ball_xy
        phi = math.atan2(pose.y - by, pose.x - bx)
        phi_goal = target_heading + math.pi
        delta = angle_diff(phi_goal, phi)
        step = max(-0.6, min(0.6, delta))
        cx, cy = bx + radius * math.cos(phi + step), by + radius * math.sin(phi + step)
        remaining = math.hypot(cx - pose.x, cy - pose.y) + radius * abs(delta - step)
        if remaining <= self.params.position_tolerance_m:
            remaining = 0.0
        face = math.atan2(by - pose.y, bx - pose.x)
        return self._drive(pose, (cx, cy), face, remaining, dt, turn_first=False)

    def stand(self, pose: Pose2D, dt: float) -> Pose2D:
        """One ``dt`` step decelerating to a stop."""
        return self._accelerate_and_move(pose, np.zeros(2), 0.0, dt)

    # --- odometry ---------------------------------------------------------------------------
    def odometry(self, before: Pose2D, after: Pose2D, rng: np.random.Generator) -> tuple[float, float, float]:
        """Noisy odometry (dx, dy, dtheta) of the motion before -> after, in the frame of ``before``."""
        dx, dy = before.to_local(after.x, after.y)
        dth = angle_diff(after.theta, before.theta)
        sd_xy, sd_th = self.params.odometry_std(dx, dy, dth)
        n = rng.standard_normal(3)
        return float(dx + sd_xy * n[0]), float(dy + sd_xy * n[1]), float(dth + sd_th * n[2])

    # --- internals ----------------------------------------------------------------------------
    def _drive(self, pose: Pose2D, goal_xy, heading: float, remaining: float, dt: float,
               turn_first: bool) -> Pose2D:
        p = self.params
        if dt <= 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        # turn: as fast as allowed, braking to stop at the heading, never overshooting in one step
        e_th = angle_diff(heading, pose.theta)
        tol = math.radians(p.heading_tolerance_deg)
        if abs(e_th) <= 0.25 * tol:
            w_des = 0.0
        else:
            w_des = math.copysign(
                min(p.max_turn_rad_s, math.sqrt(2.0 * p.turn_accel_rad_s2 * abs(e_th)), abs(e_th) / dt),
                e_th,
            )
        # translate towards the goal in the robot frame
        v_des = np.zeros(2)
        if remaining > 0.0:
            lx, ly = pose.to_local(*goal_xy)
            d = math.hypot(lx, ly)
            if d > 1e-9:
                ux, uy = lx / d, ly / d
                vx_max = p.max_forward_mps if ux >= 0 else p.max_backward_mps
                limit = 1.0 / math.sqrt((ux / vx_max) ** 2 + (uy / p.max_side_mps) ** 2)
                speed = min(limit, math.sqrt(2.0 * p.accel_mps2 * remaining), remaining / dt)
                if turn_first:
                    # walking far: slow down while the target is not ahead (cos of the bearing)
                    speed *= max(0.0, math.cos(math.atan2(ly, lx)))
                v_des = np.array([ux * speed, uy * speed])
        return self._accelerate_and_move(pose, v_des, w_des, dt)

    def _accelerate_and_move(self, pose: Pose2D, v_des: np.ndarray, w_des: float, dt: float) -> Pose2D:
        p = self.params
        dv = v_des - self._v
        n = math.hypot(dv[0], dv[1])
        lim = p.accel_mps2 * dt
        if n > lim:
            dv *= lim / n
        self._v = self._v + dv
        dw = w_des - self._w
        lim_w = p.turn_accel_rad_s2 * dt
        self._w += max(-lim_w, min(lim_w, dw))
        th_mid = pose.theta + 0.5 * self._w * dt
        c, s = math.cos(th_mid), math.sin(th_mid)
        vx, vy = float(self._v[0]), float(self._v[1])
        return Pose2D(
            pose.x + (c * vx - s * vy) * dt,
            pose.y + (s * vx + c * vy) * dt,
            wrap_angle(pose.theta + self._w * dt),
        )
