"""Planning of a kick (paper, Section II; Table I): pure numpy, no simulator.

From the estimated ball position, the commanded heading and leg and the interpolation time,
:class:`KickPlanner` builds, for each state of Table I, Cartesian targets of the torso and the
swing sole in the kick frame (ground, between the feet, x forward) and turns them into joint
targets at the 100 Hz of the Nao's joint controller with the closed-form leg IK (both legs share
HipYawPitch). Joint targets are rate-limited to the motors' no-load speeds, so a swing shorter
than the joints can follow saturates, as the paper observed below 0.05 s. The geometry of the
kick line is in :mod:`kicksim.robot.kick_config`; :mod:`kicksim.robot.kick_engine` executes a plan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from kicksim.core.field import BALL_RADIUS_M
from kicksim.robot import constants as C
from kicksim.robot import kinematics as K
from kicksim.robot.kick_config import (
    ARM_POSE,
    CONTROL_PERIOD_S,
    SIDE_HEADING_MAX_DEG,
    SIDE_HEADING_MIN_DEG,
    KickEngineConfig,
    check_kind,
    kick_point_offset,
    line_targets,
    other,
    side_heading_ok,
    side_sign,
)


@dataclass
class StatePlan:
    name: str
    duration_s: float
    targets: np.ndarray  # (ticks, 12): left leg joints then right leg joints
    swing_sole_end: np.ndarray  # swing sole position (x, y, z) in the kick frame at the state's end
    motion_s: float = 0.0
    """How long the state's motion takes: its duration, or longer when the joints' speed binds."""


@dataclass
class KickPlan:
    leg: str
    heading_rad: float
    interpolation_time_s: float
    ball_estimate: np.ndarray
    align_point: np.ndarray
    kick_point: np.ndarray
    states: list[StatePlan] = field(default_factory=list)
    bounded: bool = False
    aim_offset_m: float = 0.0
    """Sideways shift of the kick line (left of the kick direction positive) by the aim
    correction (:meth:`KickPlanner.plan`). (``bounded``: True when a bound moved the swing
    foot off the exact kick line.)"""
    kind: str = "forward"
    """``forward`` or ``side`` (:data:`KICK_KINDS`)."""

    @property
    def leg_joint_names(self) -> tuple[str, ...]:
        return C.LEG_JOINTS["left"] + C.LEG_JOINTS["right"]


KNEE_PITCH = 3
"""Index of KneePitch among a leg's six joints (:data:`kicksim.robot.constants.LEG_JOINTS`)."""
_LEG_COLUMNS = {"left": slice(0, 6), "right": slice(6, 12)}


def leg_columns(leg: str) -> slice:
    """The columns of ``leg``'s six joints in a plan's (ticks, 12) targets (left leg first)."""
    return _LEG_COLUMNS[leg]


def _ease(u):
    """Smooth interpolation 0 → 1 with zero speed at both ends (cosine profile)."""
    return 0.5 - 0.5 * np.cos(np.pi * np.clip(u, 0.0, 1.0))


def _ease_trapezoid(u, ramp_up: float, ramp_down: float | None = None):
    """Interpolation 0 → 1 at constant speed between a cosine speed-up over the first ``ramp_up``
    of the time and a cosine slow-down over the last ``ramp_down`` (default: ``ramp_up``), with
    zero speed at both ends. The constant speed is 1 / (1 - (ramp_up + ramp_down) / 2) times the
    mean (the cosine profile peaks at pi/2 times it)."""
    r1 = ramp_up
    r2 = ramp_up if ramp_down is None else ramp_down
    u = np.clip(u, 0.0, 1.0)
    v = 1.0 / (1.0 - 0.5 * (r1 + r2))
    x = np.minimum(u, r1)
    rise = 0.5 * v * (x - r1 / np.pi * np.sin(np.pi * x / r1))
    mid = v * np.clip(u - r1, 0.0, 1.0 - r1 - r2)
    y = np.clip(u - (1.0 - r2), 0.0, r2)
    fall = v * y - 0.5 * v * (y - r2 / np.pi * np.sin(np.pi * y / r2))
    return rise + mid + fall


BOUNDED_LINE_PASSES = 1
"""Passes of :meth:`KickPlanner._back_onto_line` when a bound moved the swing off the exact line
(``plan.bounded``; e.g. 30 deg outside kicks, where the ankle-roll limit clips): the clipped
joints cannot follow further passes, which then bend the path the other way."""
AIM_TOLERANCE_M = 2e-4
"""The aim correction re-plans only when the planned toe would miss the ball centre by more."""
TORSO_CACHE_SIZE = 64
"""Torso positions kept by a planner, least recently used dropped first (the keyframes every
kick of a leg shares stay)."""
STATE_CACHE_SIZE = 16
"""State plans kept by a planner (most recently used)."""
REACH_BISECTIONS = 7
"""Bisection steps of the reach bound (resolution 1/128 of the way)."""
COM_ITERATIONS = 4
"""Iterations placing the centre of mass over its target (Newton-like on the torso position with
a secant estimate of how the centre of mass follows the torso: 0.1 mm in two or three)."""
COM_GAIN = 0.75
"""First estimate of d(centre of mass)/d(torso position): the legs stay on the ground, so the
centre of mass moves about three quarters of a torso shift."""


class _Keyframes(NamedTuple):
    """What a plan's keyframes depend on besides the interpolation time (kick frame, m)."""

    stance: np.ndarray
    swing_home: np.ndarray
    swing_lift_home: np.ndarray
    swing_align: np.ndarray
    swing_kick: np.ndarray
    align_point: np.ndarray
    kick_point: np.ndarray
    bounded: bool
    torso_std: np.ndarray
    torso_shift: np.ndarray
    torso_align: np.ndarray
    torso_kick: np.ndarray
    torso_back: np.ndarray


class KickPlanner:
    """Turns (ball estimate, heading, leg, interpolation time) into a :class:`KickPlan`."""

    def __init__(self, config: KickEngineConfig | None = None, variant: str = C.DEFAULT_VARIANT):
        self.config = config or KickEngineConfig()
        self.variant = variant
        self._torso_cache: dict = {}
        self._state_cache: dict = {}
        self._keyframe_cache: tuple[tuple, _Keyframes] | None = None
        self._bounded = False
        self._side_planner: KickPlanner | None = None

    # torso position so that the centre of mass lies over a ground point -----------------------
    def torso_for_com(
        self, soles: dict[str, np.ndarray], com_target_xy, torso_z: float, start_xy=None
    ) -> np.ndarray:
        key = self._torso_key(soles, com_target_xy, torso_z)
        hit = self._torso_cache.pop(key, None)
        if hit is not None:
            self._torso_cache[key] = hit  # most recently used last
            return hit.copy()
        torso = self.torsos_for_com(
            np.asarray(soles["left"], float)[None],
            np.asarray(soles["right"], float)[None],
            com_target_xy,
            torso_z,
            start_xy=None if start_xy is None else np.asarray(start_xy)[None],
        )[0]
        self._remember_torso(key, torso)
        return torso

    def _prefill_torsos(self, leg, stance, swings, com_target_xy, torso_z) -> None:
        """Solve several single-leg-support torso positions in one batch into the torso cache
        (the same values :meth:`torso_for_com` computes one by one)."""
        st = other(leg)
        todo = []
        for sw in swings:
            soles = {leg: np.asarray(sw, float), st: np.asarray(stance, float)}
            key = self._torso_key(soles, com_target_xy, torso_z)
            if key not in self._torso_cache:
                todo.append((key, soles))
        if not todo:
            return
        torsos = self.torsos_for_com(
            np.array([t[1]["left"] for t in todo]),
            np.array([t[1]["right"] for t in todo]),
            com_target_xy,
            torso_z,
        )
        for (key, _), torso in zip(todo, torsos, strict=True):
            self._remember_torso(key, torso)

    def _remember_torso(self, key, torso) -> None:
        while len(self._torso_cache) >= TORSO_CACHE_SIZE:  # least recently used first
            self._torso_cache.pop(next(iter(self._torso_cache)))
        self._torso_cache[key] = torso.copy()

    @staticmethod
    def _torso_key(soles, com_target_xy, torso_z):
        # exact inputs: a key rounded to 1e-6 let a torso solved for slightly different soles
        # stand in for this one, so a kick depended (by about 1e-7 m) on the kicks before it
        return (
            np.asarray(soles["left"], float).tobytes(),
            np.asarray(soles["right"], float).tobytes(),
            np.asarray(com_target_xy, float).tobytes(),
            float(torso_z),
        )

    def torsos_for_com(
        self, left, right, com_target_xy, torso_z: float, start_xy=None
    ) -> np.ndarray:
        """Batched: torso positions (N, 3) putting the centre of mass over ``com_target_xy`` for
        sole positions ``left``, ``right`` (N, 3) in the kick frame (upright torso). A fixed point
        on the torso's horizontal position; each row stops once its error is below 0.1 mm."""
        left, right = np.asarray(left, float), np.asarray(right, float)
        n = len(left)
        target = np.asarray(com_target_xy, float)
        torso = np.empty((n, 3))
        torso[:, :2] = target if start_xy is None else start_xy
        torso[:, 2] = torso_z
        active = np.ones(n, bool)
        gain = np.full((n, 2), COM_GAIN)
        prev_t = prev_c = None
        for _ in range(COM_ITERATIONS):
            rows = np.flatnonzero(active)
            ql, qr = self.solve(torso[rows], left[rows], right[rows], strict=False)
            com = torso[rows, :2] + K.legs_centre_of_mass(ql, qr, ARM_POSE, self.variant)[:, :2]
            err = target - com
            if (
                prev_t is not None and prev_c is not None
            ):  # secant: how far the centre of mass moved per torso shift
                dt = torso[rows, :2] - prev_t[rows]
                dc = com - prev_c[rows]
                ok = np.abs(dt) > 1e-9
                gain[rows] = np.where(ok, np.clip(dc / np.where(ok, dt, 1.0), 0.3, 1.5), gain[rows])
            prev_t = torso[:, :2].copy()
            prev_c = np.zeros((n, 2))
            prev_c[rows] = com
            torso[rows, :2] += err / gain[rows]
            active[rows] = np.abs(err).max(axis=1) >= 1e-4
            if not active.any():
                break
        return torso

    def _joint_angles(self, torso: np.ndarray, soles: dict[str, np.ndarray]) -> dict[str, float]:
        ql, qr = self.solve(torso, soles["left"][None], soles["right"][None], strict=False)
        angles = dict(ARM_POSE)
        angles.update(zip(C.LEG_JOINTS["left"], ql[0], strict=True))
        angles.update(zip(C.LEG_JOINTS["right"], qr[0], strict=True))
        return angles

    @staticmethod
    def solve(torso, left, right, strict=True):
        """Leg joints for torso and sole positions (N, 3) in the kick frame (upright torso)."""
        tl = K.sole_pose_from(*(np.asarray(left) - np.asarray(torso)).T)
        tr = K.sole_pose_from(*(np.asarray(right) - np.asarray(torso)).T)
        return K.legs_ik(tl, tr, strict=strict)

    def reachable(self, leg: str, stance, swing, com_xy, torso_z: float) -> bool:
        """The swing sole can be at ``swing`` with the centre of mass over ``com_xy``."""
        cfg = self.config
        swing = np.asarray(swing, float)
        soles = {leg: swing, other(leg): np.asarray(stance, float)}
        torso = self.torso_for_com(soles, com_xy, torso_z)  # cached: the plan reuses it
        ql, qr = self.solve(torso[None], soles["left"][None], soles["right"][None], strict=False)
        q = (ql if leg == "left" else qr)[0]
        return bool(
            K.within_limits(q, leg, -cfg.joint_limit_tolerance_rad)
            and q[KNEE_PITCH] >= cfg.knee_min_rad
        )

    def _reachable_batch(self, leg: str, stance, swings, com_xy, torso_z: float) -> np.ndarray:
        cfg = self.config
        stances = np.broadcast_to(np.asarray(stance, float), swings.shape)
        left, right = (swings, stances) if leg == "left" else (stances, swings)
        torsos = self.torsos_for_com(left, right, com_xy, torso_z)
        ql, qr = self.solve(torsos, left, right, strict=False)
        q = ql if leg == "left" else qr
        return K.within_limits(q, leg, -cfg.joint_limit_tolerance_rad) & (
            q[:, KNEE_PITCH] >= cfg.knee_min_rad
        )

    def _reach(self, leg, stance, home, target, com_xy, torso_z) -> np.ndarray:
        """The target, or the farthest point on the grid of 1/2^REACH_BISECTIONS of the way from
        home towards it up to which every point is reachable (what bisection finds when
        reachability is monotone along the way), evaluated in one batch."""
        if self.reachable(leg, stance, target, com_xy, torso_z):
            return np.asarray(target)
        n = 2**REACH_BISECTIONS
        frac = np.arange(n + 1) / n
        pts = home[None, :] + frac[:, None] * (np.asarray(target) - home)[None, :]
        ok = self._reachable_batch(leg, stance, pts, com_xy, torso_z)
        if ok[-1]:
            return np.asarray(target)
        bad = np.flatnonzero(~ok)
        k = max(0, int(bad[0]) - 1)
        return home + frac[k] * (target - home)

    def standard_pose(self) -> dict[str, float]:
        """Joint angles of the standard (Check Ball) pose: both feet down, centre of mass between."""
        cfg = self.config
        soles = self.standard_soles()
        torso = self.torso_for_com(soles, (cfg.com_forward_m, 0.0), cfg.torso_height_m)
        return self._joint_angles(torso, soles)

    def standard_soles(self) -> dict[str, np.ndarray]:
        """Both soles (x, y, z) in the kick frame in the standard pose: side by side, flat."""
        half = self.config.foot_spacing_m / 2
        return {"left": np.array([0.0, half, 0.0]), "right": np.array([0.0, -half, 0.0])}

    def plan(
        self,
        ball_estimate,
        heading_rad: float,
        leg: str,
        interpolation_time_s: float,
        kind: str = "forward",
    ) -> KickPlan:
        """The kick's plan. With ``config.aim_correction`` (and the line not bounded), a swing
        whose speed-capped path (FK of its joint targets) would meet the ball off the kick line
        is re-planned once with the line shifted sideways by that miss, so that the toe meets
        the ball centred (``plan.aim_offset_m``).

        ``kind="side"``: the same states with the side kick's line (``side_*`` fields of the
        configuration), planned by a planner of :meth:`KickEngineConfig.side_geometry`."""
        if check_kind(kind) == "side":
            if not side_heading_ok(heading_rad, leg):
                raise ValueError(
                    f"a side kick of the {leg} leg needs a heading "
                    f"{SIDE_HEADING_MIN_DEG:g}-{SIDE_HEADING_MAX_DEG:g} deg to its "
                    f"outside, got {math.degrees(heading_rad):g} deg"
                )
            side = self._side_planner
            if side is None:
                side = self._side_planner = KickPlanner(self.config.side_geometry(), self.variant)
            out = side.plan(ball_estimate, heading_rad, leg, interpolation_time_s)
            out.kind = "side"
            return out
        ball = np.asarray(ball_estimate, float)
        cfg = self.config
        if not (cfg.aim_correction and cfg.keep_kick_line):
            return self._plan_once(ball, heading_rad, leg, interpolation_time_s)
        # probe up to the Kick state (its state plans are cached for the full plan)
        probe = self._plan_once(ball, heading_rad, leg, interpolation_time_s, stop_after="kick")
        miss = float("nan") if probe.bounded else self.contact_offset(probe, ball)
        if not abs(miss) > AIM_TOLERANCE_M:  # also NaN: the path never reaches the ball
            return self._plan_once(ball, heading_rad, leg, interpolation_time_s)
        n = np.array([-math.sin(heading_rad), math.cos(heading_rad)])
        shifted = self._plan_once(ball - miss * n, heading_rad, leg, interpolation_time_s)
        if shifted.bounded:
            return self._plan_once(ball, heading_rad, leg, interpolation_time_s)
        shifted.ball_estimate = ball
        shifted.aim_offset_m = -miss
        return shifted

    def contact_offset(self, plan: KickPlan, ball) -> float:
        """Sideways offset (m, left of the kick direction positive) of the kick point from the
        ball centre where the planned Kick-state path (FK of the capped joint targets, stance
        foot fixed) first reaches the ball's surface; NaN if it never does."""
        leg, h = plan.leg, plan.heading_rad
        kick = next(st for st in plan.states if st.name == "kick")
        q = kick.targets
        stance = np.array([0.0, side_sign(other(leg)) * self.config.foot_spacing_m / 2, 0.0])
        swing = (
            stance[None, :]
            - K.leg_fk(q[:, leg_columns(other(leg))], other(leg))[:, :3, 3]
            + K.leg_fk(q[:, leg_columns(leg)], leg)[:, :3, 3]
        )
        rel = swing[:, :2] + kick_point_offset(leg, h) - np.asarray(ball, float)[None, :]
        u = np.array([math.cos(h), math.sin(h)])
        n = np.array([-u[1], u[0]])
        progress, lateral = rel @ u, rel @ n
        i = int(np.searchsorted(progress, -BALL_RADIUS_M))
        if i == 0 or i >= len(progress) or not np.all(np.diff(progress[: i + 1]) > 0):
            return float("nan")
        f = (-BALL_RADIUS_M - progress[i - 1]) / (progress[i] - progress[i - 1])
        return float(lateral[i - 1] + f * (lateral[i] - lateral[i - 1]))

    def _keyframes(self, ball_estimate, heading_rad: float, leg: str) -> _Keyframes:
        """What a plan's keyframes depend on besides the interpolation time: the stance and
        swing soles, the Align and Kick points, whether a bound moved the line, and the torso at
        each keyframe. The last result is kept: :meth:`plan` probes a kick up to its Kick state
        and then plans it whole from the same ball estimate."""
        key = (np.asarray(ball_estimate, float).tobytes(), heading_rad, leg)
        if self._keyframe_cache is not None and self._keyframe_cache[0] == key:
            return self._keyframe_cache[1]
        cfg = self.config
        s = side_sign(leg)
        st_leg = other(leg)
        soles = self.standard_soles()
        stance = soles[st_leg]
        swing_home = soles[leg].copy()
        z = cfg.torso_height_m
        align_xy, kick_xy, align_pt, kick_pt = line_targets(cfg, leg, ball_estimate, heading_rad)
        unb_align = align_pt - kick_point_offset(leg, heading_rad)
        unb_kick = kick_pt - kick_point_offset(leg, heading_rad)
        bounded = bool(
            np.abs(align_xy - unb_align).max() > 1e-9 or np.abs(kick_xy - unb_kick).max() > 1e-9
        )
        lift = cfg.lift_height_m
        com_one_foot = (stance[0] + cfg.com_forward_m, stance[1] + s * cfg.com_inward_m)

        def torso_at(swing, com_xy):
            sl = {leg: swing, st_leg: stance}
            return self.torso_for_com(sl, com_xy, z)

        swing_lift_home = np.array([swing_home[0], swing_home[1], lift])
        swing_align = np.array([align_xy[0], align_xy[1], lift])
        swing_kick = np.array([kick_xy[0], kick_xy[1], lift])
        # reach bound: pull a target towards the lifted home position until the leg reaches it
        # with the sole level, every joint inside its limits and the knee bent (no singularity)
        self._prefill_torsos(leg, stance, [swing_align, swing_kick], com_one_foot, z)
        for name in ("align", "kick"):
            target = swing_align if name == "align" else swing_kick
            reached = self._reach(leg, stance, swing_lift_home, target, com_one_foot, z)
            if np.abs(reached - target).max() > 1e-9:
                bounded = True
                if name == "align":
                    swing_align = reached
                else:
                    swing_kick = reached
        out = _Keyframes(
            stance=stance,
            swing_home=swing_home,
            swing_lift_home=swing_lift_home,
            swing_align=swing_align,
            swing_kick=swing_kick,
            align_point=align_pt,
            kick_point=kick_pt,
            bounded=bounded,
            torso_std=torso_at(swing_home, (cfg.com_forward_m, 0.0)),
            torso_shift=torso_at(swing_home, com_one_foot),
            torso_align=torso_at(swing_align, com_one_foot),
            torso_kick=torso_at(swing_kick, com_one_foot),
            torso_back=torso_at(swing_lift_home, com_one_foot),
        )
        self._keyframe_cache = (key, out)
        return out

    def _plan_once(
        self,
        ball_estimate,
        heading_rad: float,
        leg: str,
        interpolation_time_s: float,
        stop_after: str | None = None,
    ) -> KickPlan:
        cfg = self.config
        kf = self._keyframes(ball_estimate, heading_rad, leg)
        stance, swing_home, swing_lift_home = kf.stance, kf.swing_home, kf.swing_lift_home
        swing_align, swing_kick, bounded = kf.swing_align, kf.swing_kick, kf.bounded
        torso_std, torso_shift, torso_back = kf.torso_std, kf.torso_shift, kf.torso_back
        torso_align, torso_kick = kf.torso_align, kf.torso_kick

        # keyframes (torso, swing sole) at each state's end; the state interpolates from the last
        keys = [
            ("check_ball", cfg.check_ball_s, torso_std, swing_home),
            ("shift_weight", cfg.shift_weight_s, torso_shift, swing_home),
            ("align", cfg.align_s, torso_align, swing_align),
            ("kick", interpolation_time_s, torso_kick, swing_kick),
            ("move_foot_back", cfg.move_foot_back_s, torso_back, swing_lift_home),
            ("place_foot_down", cfg.place_foot_down_s, torso_shift, swing_home),
            ("shift_weight_back", cfg.shift_weight_back_s, torso_std, swing_home),
        ]
        self._bounded = bounded
        plan = KickPlan(
            leg=leg,
            heading_rad=heading_rad,
            interpolation_time_s=interpolation_time_s,
            ball_estimate=np.asarray(ball_estimate, float),
            align_point=kf.align_point,
            kick_point=kf.kick_point,
            bounded=bounded,
        )
        prev_torso, prev_swing = torso_std, swing_home
        q_prev = None
        for name, dur, torso_end, swing_end in keys:
            # cached by their exact inputs: Check Ball and Shift Weight are the same for every
            # kick of a leg, and plan() probes a kick up to its Kick state before planning it
            key = (
                name,
                leg,
                dur,
                np.asarray(prev_torso, float).tobytes(),
                np.asarray(torso_end, float).tobytes(),
                np.asarray(prev_swing, float).tobytes(),
                np.asarray(swing_end, float).tobytes(),
                np.asarray(stance, float).tobytes(),
                None if q_prev is None else q_prev.tobytes(),
                bounded,
            )
            hit = self._state_cache.pop(key, None)
            if hit is None:
                hit = self._state_targets(
                    name, dur, prev_torso, torso_end, prev_swing, swing_end, stance, leg, q_prev
                )
                while len(self._state_cache) >= STATE_CACHE_SIZE:
                    self._state_cache.pop(next(iter(self._state_cache)))
            self._state_cache[key] = hit  # most recently used last
            q, motion_s = hit[0].copy(), hit[1]
            q_prev = q[-1]
            plan.states.append(StatePlan(name, dur, q, np.asarray(swing_end, float), motion_s))
            if name == stop_after:
                break
            prev_torso, prev_swing = torso_end, swing_end
        return plan

    def _state_targets(self, name, dur, torso0, torso1, swing0, swing1, stance, leg, q_prev):
        """Joint targets of one state at 100 Hz, and the time its motion takes.

        With ``config.synchronized_speed_limit`` the whole path is slowed down uniformly when a
        joint would have to turn faster than its no-load speed (the foot stays on its line);
        otherwise (default) each joint is capped on its own, as the Nao's joint controllers do:
        the swing gets faster with shorter times until every joint saturates."""
        motion = dur
        sync_until = None
        if name == "kick" and self.config.kick_sync_until_fraction > 0:
            # slow the swing as a whole until no joint is over its speed up to the ball
            sync_until = self.config.kick_sync_until_fraction
        iterations = 4 if self.config.synchronized_speed_limit else (8 if sync_until else 1)
        for _ in range(iterations):
            # whole control ticks; the motion follows the exact duration (the last tick holds
            # the end), so the swing time is not rounded to 10 ms
            n = max(1, math.ceil(motion / CONTROL_PERIOD_S - 1e-9))
            frac = np.minimum(1.0, np.arange(1, n + 1) * CONTROL_PERIOD_S / motion)
            if name == "kick" and self.config.kick_ramp_fraction is not None:
                u = _ease_trapezoid(
                    frac, self.config.kick_ramp_fraction, self.config.kick_slowdown_fraction
                )[:, None]
            else:
                u = _ease(frac)[:, None]
            torsos = torso0 + u * (torso1 - torso0)
            swings = swing0 + u * (swing1 - swing0)
            if name == "align":
                # lift first, then travel: the sole rises over the first 40 % of the state
                uz = _ease(frac / 0.4)
                uxy = _ease((frac - 0.2) / 0.8)
                swings = np.column_stack(
                    [
                        swing0[0] + uxy * (swing1[0] - swing0[0]),
                        swing0[1] + uxy * (swing1[1] - swing0[1]),
                        swing0[2] + uz * (swing1[2] - swing0[2]),
                    ]
                )
            stances = np.broadcast_to(stance, swings.shape)
            left = swings if leg == "left" else stances
            right = stances if leg == "left" else swings
            ql, qr = self.solve(torsos, left, right, strict=False)
            q = np.concatenate(
                [K.clip_to_limits(ql, "left"), K.clip_to_limits(qr, "right")], axis=1
            )
            start = q_prev if q_prev is not None else q[0]
            steps = np.abs(np.diff(np.vstack([start, q]), axis=0))
            if sync_until is not None and not self.config.synchronized_speed_limit:
                steps = steps[: max(1, int(np.searchsorted(u[:, 0], sync_until)) + 1)]
            speed = steps.max(axis=0) / CONTROL_PERIOD_S
            ratio = float((speed / LEG_SPEED_LIMITS_RAD_S).max())
            if ratio <= 1.0 + 1e-9:
                break
            motion *= ratio * 1.01
        q_lim = _rate_limit(q, q_prev)
        if name == "kick" and self.config.keep_kick_line and len(q_lim) > 1:
            passes = BOUNDED_LINE_PASSES if self._bounded else self.config.kick_line_passes
            for _ in range(passes):
                q_lim = self._back_onto_line(
                    q_lim, q_prev, torso0, torso1, swing0, swing1, stance, leg
                )
        return q_lim, motion

    def _back_onto_line(self, q_lim, q_prev, torso0, torso1, swing0, swing1, stance, leg):
        """Keep a speed-limited swing on its line.

        Capping each joint at its speed slows the saturated pitch joints more than the roll
        joints, so the foot would move sideways ahead of its forward progress and meet the ball
        off the line. Here the foot's forward progress under the caps (FK of the capped targets)
        is kept, its position is put back onto the line at that progress, and the targets are
        solved and capped again: the swing stays as fast as the joints allow, on the line."""
        st = other(leg)
        swing_rel = K.leg_fk(q_lim[:, leg_columns(leg)], leg)[:, :3, 3]
        stance_rel = K.leg_fk(q_lim[:, leg_columns(st)], st)[:, :3, 3]
        swing_pos = (
            np.asarray(stance)[None, :] - stance_rel + swing_rel
        )  # kick frame, upright torso
        line = swing1 - swing0
        length2 = float(line @ line)
        if length2 < 1e-12:
            return q_lim
        s_frac = np.clip((swing_pos - swing0) @ line / length2, 0.0, 1.0)
        s_frac[-1] = 1.0
        swings = swing0 + s_frac[:, None] * line
        torsos = torso0 + s_frac[:, None] * (torso1 - torso0)
        stances = np.broadcast_to(stance, swings.shape)
        left = swings if leg == "left" else stances
        right = stances if leg == "left" else swings
        ql, qr = self.solve(torsos, left, right, strict=False)
        q = np.concatenate([K.clip_to_limits(ql, "left"), K.clip_to_limits(qr, "right")], axis=1)
        return _rate_limit(q, q_prev)


LEG_SPEED_LIMITS_RAD_S = np.array(
    [C.JOINT_BY_NAME[n].velocity for n in C.LEG_JOINTS["left"] + C.LEG_JOINTS["right"]]
)
"""No-load speeds (rad/s) of the 12 leg joints, left leg then right (the joint-target rate limit)."""


def _rate_limit(q: np.ndarray, q_prev: np.ndarray | None) -> np.ndarray:
    """Joint targets that move no faster than the motors' no-load speeds. When the joints cannot
    keep up, the state lasts longer: ticks are added until its final targets are reached."""
    if q_prev is None:
        return q
    step = LEG_SPEED_LIMITS_RAD_S * CONTROL_PERIOD_S
    out = []
    last = q_prev

    def advance(last, target):
        # each joint capped on its own, as the Nao's joint controllers do: in a fast swing the
        # pitch joints saturate before the roll joints and the foot's path bends a little
        return last + np.clip(target - last, -step, step)

    for i in range(len(q)):
        last = advance(last, q[i])
        out.append(last)
    while np.abs(q[-1] - last).max() > 1e-12:
        last = advance(last, q[-1])
        out.append(last)
    return np.array(out)
