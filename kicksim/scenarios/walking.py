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
0.5 s steps). Final alignment (fine steps from standing, :meth:`Walker.fine_step_xy`): 0.36 s per
step of at most 4 cm forward, 2 cm back, 3 cm sideways and 10 deg, from 2009-2011 team code
(sources in docs/game_strategy.md, "Final alignment"). The noise magnitudes are round assumptions (no 2010 measurement is at hand); the
``configs/noise`` presets scale them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

from kicksim.core.geometry import Pose2D, angle_diff
from kicksim.toolkit.pickling import reduce_dataclass
from kicksim.toolkit.schema import param, params_from, section_from

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class WalkParams:
    """Speed limits, accelerations and odometry noise of the kinematic walk (config units).

    Each field is also a key of the ``[walking]`` config section (:data:`WALKING_SECTION`, made
    from these fields: default, unit, bounds and doc written once, here)."""

    max_forward_mps: float = param(0.20, "forward speed limit", "m/s", min=0.0, min_exclusive=True)
    max_backward_mps: float = param(
        0.10, "backward speed limit", "m/s", min=0.0, min_exclusive=True
    )
    max_side_mps: float = param(0.10, "sideways speed limit", "m/s", min=0.0, min_exclusive=True)
    max_turn_dps: float = param(60.0, "turning speed limit", "deg/s", min=0.0, min_exclusive=True)
    accel_mps2: float = param(
        0.5, "translational acceleration limit", "m/s^2", min=0.0, min_exclusive=True
    )
    turn_accel_dps2: float = param(
        240.0, "turning acceleration limit", "deg/s^2", min=0.0, min_exclusive=True
    )
    odometry_noise_rel: float = param(
        0.1,
        "odometry translation error std per stride, relative to the stride length",
        "",
        min=0.0,
        max=2.0,
    )
    odometry_turn_noise_rel: float = param(
        0.1,
        "odometry heading error std per turn stride, relative to the stride's turn",
        "",
        min=0.0,
        max=2.0,
    )
    odometry_drift_deg: float = param(
        0.5, "heading drift std per translational stride", "deg", min=0.0, max=45.0
    )
    odometry_stride_m: float = param(
        0.10,
        "stride length the noise refers to (errors independent between strides)",
        "m",
        min=0.0,
        min_exclusive=True,
    )
    odometry_stride_turn_deg: float = param(
        30.0, "turn of one stride the turn noise refers to", "deg", min=0.0, min_exclusive=True
    )
    position_tolerance_m: float = param(
        0.02, "a pose is reached within this distance", "m", min=0.0
    )
    heading_tolerance_deg: float = param(
        2.0, "a pose is reached within this heading error", "deg", min=0.0
    )
    face_target_beyond_m: float = param(
        0.5, "farther than this from the target, walk facing it", "m", min=0.0
    )
    fine_step_period_s: float = param(
        0.36,
        "final alignment: time of one fine step (UPennalizers 2011 Nao walk tStep; docs/game_strategy.md)",
        "s",
        min=0.0,
        min_exclusive=True,
        max=5.0,
    )
    fine_step_max_forward_m: float = param(
        0.04,
        "final alignment: longest fine step forward (UPennalizers 2011 final-approach maxStep)",
        "m",
        min=0.0,
        min_exclusive=True,
        max=0.2,
    )
    fine_step_max_backward_m: float = param(
        0.02,
        "final alignment: longest fine step backward (half the forward step, as the walk's backward speed)",
        "m",
        min=0.0,
        min_exclusive=True,
        max=0.2,
    )
    fine_step_max_side_m: float = param(
        0.03,
        "final alignment: longest fine step sideways (between rUNSWift 2010's 30 mm per cycle and UPenn's 45 mm per step)",
        "m",
        min=0.0,
        min_exclusive=True,
        max=0.2,
    )
    fine_step_max_turn_deg: float = param(
        10.0,
        "final alignment: largest turn of one fine step (below B-Human 2009's ~13 deg and UPenn's 17 deg per step)",
        "deg",
        min=0.0,
        min_exclusive=True,
        max=90.0,
    )

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not math.isfinite(v) or v < 0:
                raise ValueError(f"WalkParams.{f.name} must be finite and >= 0, got {v!r}")
        for name in (
            "max_forward_mps",
            "max_backward_mps",
            "max_side_mps",
            "max_turn_dps",
            "accel_mps2",
            "turn_accel_dps2",
            "odometry_stride_m",
            "odometry_stride_turn_deg",
            "fine_step_period_s",
            "fine_step_max_forward_m",
            "fine_step_max_backward_m",
            "fine_step_max_side_m",
            "fine_step_max_turn_deg",
        ):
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

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


WALKING_SECTION = section_from(
    WalkParams, doc="Kinematic walk of a 2010 Nao (kicksim.scenarios.walking.WalkParams)."
)


def walk_params_from(params: dict) -> WalkParams:
    """WalkParams from a validated ``[walking]`` table (missing keys take the defaults; a key
    that is not a walking key is a ConfigError naming it)."""
    return params_from(WalkParams, params, section="walking")


class Walker:
    """Moves a TRUE pose: deterministic, speed- and acceleration-limited; keeps its velocity.

    The ``*_xy`` methods take and return plain ``(x, y, theta)`` floats (the episode loop's fast
    path); the :class:`Pose2D` methods wrap them.
    """

    def __init__(self, params: WalkParams | None = None):
        self.params = p = params or WalkParams()
        self._vx = 0.0  # robot-frame forward velocity, m/s
        self._vy = 0.0  # robot-frame left velocity, m/s
        self._w = 0.0  # rad/s
        # per-walker constants (SI)
        self._max_w = p.max_turn_rad_s
        self._acc_w = p.turn_accel_rad_s2
        self._tol_th = math.radians(p.heading_tolerance_deg)
        self._tol_xy = p.position_tolerance_m
        self._face = p.face_target_beyond_m
        self._stride = p.odometry_stride_m
        self._stride_turn = math.radians(p.odometry_stride_turn_deg)
        self._sd_t = p.odometry_noise_rel * p.odometry_stride_m  # translation std per stride
        self._var_r = (p.odometry_turn_noise_rel * self._stride_turn) ** 2  # per turn stride
        self._var_d = math.radians(p.odometry_drift_deg) ** 2  # per translational stride
        self._fwd, self._back, self._side = p.max_forward_mps, p.max_backward_mps, p.max_side_mps
        self._acc = p.accel_mps2

    def reset(self) -> None:
        """Stand still: clear the velocity state."""
        self._vx = self._vy = 0.0
        self._w = 0.0

    @property
    def velocity(self) -> tuple[float, float, float]:
        """Current (vx [m/s], vy [m/s], w [rad/s]) in the robot frame."""
        return float(self._vx), float(self._vy), float(self._w)

    # --- commands -------------------------------------------------------------------------
    def walk_to(self, pose: Pose2D, target: Pose2D, dt: float) -> Pose2D:
        """One ``dt`` step of true motion towards ``target`` (position and final heading)."""
        return Pose2D(
            *self.walk_to_xy(pose.x, pose.y, pose.theta, target.x, target.y, target.theta, dt)
        )

    def walk_to_xy(
        self, x: float, y: float, th: float, tx: float, ty: float, tth: float, dt: float
    ) -> tuple[float, float, float]:
        """:meth:`walk_to` on plain floats: returns the new (x, y, theta)."""
        dist = math.hypot(tx - x, ty - y)
        far = dist > self._face
        heading = math.atan2(ty - y, tx - x) if far else tth
        remaining = 0.0 if dist <= self._tol_xy else dist
        return self._drive(x, y, th, tx, ty, heading, remaining, dt, far)

    def reached(self, pose: Pose2D, target: Pose2D) -> bool:
        """Within the position and heading tolerances of ``target``."""
        p = self.params
        return math.hypot(target.x - pose.x, target.y - pose.y) <= p.position_tolerance_m and abs(
            angle_diff(target.theta, pose.theta)
        ) <= math.radians(p.heading_tolerance_deg)

    def circle_ball(
        self,
        pose: Pose2D,
        ball_xy: tuple[float, float],
        radius: float,
        target_heading: float,
        dt: float,
    ) -> Pose2D:
        """One ``dt`` step circling the ball at ``radius``, facing it, so that the robot->ball
        direction approaches ``target_heading`` (world rad).

        The robot follows a carrot on the circle at most 0.6 rad of arc ahead of its own angle
        around the ball (which also pulls it onto the circle from inside or outside) and turns to
        face the ball.
        """
        return Pose2D(
            *self.circle_ball_xy(
                pose.x, pose.y, pose.theta, ball_xy[0], ball_xy[1], radius, target_heading, dt
            )
        )

    def circle_ball_xy(
        self,
        x: float,
        y: float,
        th: float,
        bx: float,
        by: float,
        radius: float,
        target_heading: float,
        dt: float,
    ) -> tuple[float, float, float]:
        """:meth:`circle_ball` on plain floats: returns the new (x, y, theta)."""
        phi = math.atan2(y - by, x - bx)
        delta = (
            target_heading - phi
        ) % _TWO_PI - math.pi  # angle_diff(phi_goal, phi), phi_goal = h + pi
        step = -0.6 if delta < -0.6 else (0.6 if delta > 0.6 else delta)
        cx, cy = bx + radius * math.cos(phi + step), by + radius * math.sin(phi + step)
        remaining = math.hypot(cx - x, cy - y) + radius * abs(delta - step)
        if remaining <= self._tol_xy:
            remaining = 0.0
        face = math.atan2(by - y, bx - x)
        return self._drive(x, y, th, cx, cy, face, remaining, dt, False)

    def stand(self, pose: Pose2D, dt: float) -> Pose2D:
        """One ``dt`` step decelerating to a stop."""
        return Pose2D(*self.stand_xy(pose.x, pose.y, pose.theta, dt))

    def stand_xy(self, x: float, y: float, th: float, dt: float) -> tuple[float, float, float]:
        """:meth:`stand` on plain floats."""
        return self._move(x, y, th, 0.0, 0.0, 0.0, dt)

    def fine_step_xy(
        self, x: float, y: float, th: float, dx: float, dy: float, dth: float
    ) -> tuple[float, float, float, float]:
        """One fine alignment step from standing towards the robot-frame displacement (dx, dy)
        and turn dth: the displacement is scaled down to fit the step's limits (an ellipse over
        forward/backward and sideways length, like the speeds; the turn separately), applied
        exactly (the odometry carries the noise), and the robot stands again. Returns the new
        (x, y, theta) and the step's duration."""
        p = self.params
        fx = p.fine_step_max_forward_m if dx >= 0.0 else p.fine_step_max_backward_m
        n = math.hypot(dx / fx, dy / p.fine_step_max_side_m)
        if n > 1.0:
            dx, dy = dx / n, dy / n
        lim = math.radians(p.fine_step_max_turn_deg)
        dth = -lim if dth < -lim else (lim if dth > lim else dth)
        c, s = math.cos(th), math.sin(th)
        self.reset()
        return (
            x + c * dx - s * dy,
            y + s * dx + c * dy,
            (th + dth + math.pi) % _TWO_PI - math.pi,
            p.fine_step_period_s,
        )

    def walk_velocity_xy(
        self, x: float, y: float, th: float, vx: float, vy: float, w: float, dt: float
    ) -> tuple[float, float, float]:
        """One ``dt`` step towards the robot-frame velocity (vx, vy [m/s], w [rad/s]) within the
        acceleration limits (walking through the ball while dribbling, at the strategy's speed)."""
        if dt <= 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        return self._move(x, y, th, vx, vy, w, dt)

    # --- odometry ---------------------------------------------------------------------------
    def odometry(
        self, before: Pose2D, after: Pose2D, rng: np.random.Generator
    ) -> tuple[float, float, float]:
        """Noisy odometry (dx, dy, dtheta) of the motion before -> after, in the frame of ``before``."""
        n = rng.standard_normal(3)
        return self.odometry_xy(
            before.x,
            before.y,
            before.theta,
            after.x,
            after.y,
            after.theta,
            float(n[0]),
            float(n[1]),
            float(n[2]),
        )

    def odometry_xy(
        self,
        x0: float,
        y0: float,
        th0: float,
        x1: float,
        y1: float,
        th1: float,
        n0: float,
        n1: float,
        n2: float,
    ) -> tuple[float, float, float]:
        """:meth:`odometry` on plain floats, with the three standard normal draws given."""
        c, s = math.cos(th0), math.sin(th0)
        ex, ey = x1 - x0, y1 - y0
        dx, dy = c * ex + s * ey, -s * ex + c * ey
        dth = (th1 - th0 + math.pi) % _TWO_PI - math.pi
        # WalkParams.odometry_std, with the per-walker constants
        n_t = math.hypot(dx, dy) / self._stride
        sd_xy = self._sd_t * math.sqrt(n_t)
        sd_th = math.sqrt(self._var_r * (abs(dth) / self._stride_turn) + self._var_d * n_t)
        return dx + sd_xy * n0, dy + sd_xy * n1, dth + sd_th * n2

    # --- internals ----------------------------------------------------------------------------
    def _drive(
        self,
        x: float,
        y: float,
        th: float,
        gx: float,
        gy: float,
        heading: float,
        remaining: float,
        dt: float,
        turn_first: bool,
    ) -> tuple[float, float, float]:
        if dt <= 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        # turn: as fast as allowed, braking to stop at the heading, never overshooting in one step
        e_th = (heading - th + math.pi) % _TWO_PI - math.pi
        a_th = abs(e_th)
        if a_th <= 0.25 * self._tol_th:
            w_des = 0.0
        else:
            w_des = math.copysign(
                min(self._max_w, math.sqrt(2.0 * self._acc_w * a_th), a_th / dt), e_th
            )
        # translate towards the goal in the robot frame
        vx_des = vy_des = 0.0
        if remaining > 0.0:
            c, s = math.cos(th), math.sin(th)
            ex, ey = gx - x, gy - y
            lx, ly = c * ex + s * ey, -s * ex + c * ey
            d = math.hypot(lx, ly)
            if d > 1e-9:
                ux, uy = lx / d, ly / d
                vx_max = self._fwd if ux >= 0 else self._back
                limit = 1.0 / math.sqrt((ux / vx_max) ** 2 + (uy / self._side) ** 2)
                speed = min(limit, math.sqrt(2.0 * self._acc * remaining), remaining / dt)
                if turn_first:
                    # walking far: slow down while the target is not ahead (cos of the bearing)
                    speed *= ux if ux > 0.0 else 0.0
                vx_des, vy_des = ux * speed, uy * speed
        return self._move(x, y, th, vx_des, vy_des, w_des, dt)

    def _move(
        self, x: float, y: float, th: float, vx_des: float, vy_des: float, w_des: float, dt: float
    ) -> tuple[float, float, float]:
        dvx, dvy = vx_des - self._vx, vy_des - self._vy
        n = math.hypot(dvx, dvy)
        lim = self._acc * dt
        if n > lim:
            k = lim / n
            dvx *= k
            dvy *= k
        vx = self._vx = self._vx + dvx
        vy = self._vy = self._vy + dvy
        dw = w_des - self._w
        lim_w = self._acc_w * dt
        w = self._w = self._w + (-lim_w if dw < -lim_w else (lim_w if dw > lim_w else dw))
        th_mid = th + 0.5 * w * dt
        c, s = math.cos(th_mid), math.sin(th_mid)
        return (
            x + (c * vx - s * vy) * dt,
            y + (s * vx + c * vy) * dt,
            (th + w * dt + math.pi) % _TWO_PI - math.pi,
        )
