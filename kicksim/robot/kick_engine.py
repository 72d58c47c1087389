"""Execution of a kick plan (paper, Section II; Table I) in a world that simulates it.

:func:`execute` drives any world object that answers in domain words (``step``,
``robot.command``, ``foot_touches_ball`` ...): the :class:`KickWorld` protocol below lists them,
and :class:`kicksim.sim.world.World` implements it, so this module never imports the simulator.
The configuration and the kick geometry are in :mod:`kicksim.robot.kick_config`, the planner in
:mod:`kicksim.robot.kick_plan`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from kicksim.core.field import BALL_RADIUS_M
from kicksim.robot import constants as C
from kicksim.robot.kick_config import CONTROL_PERIOD_S, KickEngineConfig, side_sign
from kicksim.robot.kick_plan import KickPlan


class KickRobot(Protocol):
    """The robot of a :class:`KickWorld`, as the execution loop drives it."""

    joint_index: dict[str, int]
    foot_links: set[int]

    def command(
        self,
        indices: list[int],
        targets: list[float],
        forces: list[float],
        gains: list[float],
        speeds: list[float],
        feedforward: list[float],
    ) -> None: ...

    def torso_tilt_rad(self) -> float: ...


class KickWorld(Protocol):
    """What :func:`execute` asks of a world (:class:`kicksim.sim.world.World` answers it): a
    robot to command, physics steps of a settable size, the ball and its contacts, snapshots of
    the shared prefix, the ball's release to a closed-form roll, fall and stability checks."""

    robot: KickRobot
    time_step_s: float

    def step(self) -> None: ...
    def set_time_step(self, dt: float) -> None: ...
    def restore(self) -> None: ...
    def save_snapshot(self, key, data) -> None: ...
    def restore_snapshot(self, key): ...
    def ball_position(self) -> np.ndarray: ...
    def place_ball(self, x: float, y: float) -> None: ...
    def robot_ball_links(self) -> set[int]: ...
    def foot_near_ball(self, leg: str, within_m: float) -> bool: ...
    def ball_free_of_robot(self) -> bool: ...
    def release_ball(self) -> None: ...
    def statically_stable(
        self, *, tilt_rad: float, speed_mps: float, rate_rad_s: float, margin_m: float
    ) -> bool: ...
    def sole_in_kick_frame(self, leg: str) -> np.ndarray: ...
    def non_foot_links_on_ground(self) -> bool: ...


@dataclass
class Execution:
    """What happened while the robot executed a plan."""

    contact: bool = False
    fell: bool = False
    state_times_s: dict[str, float] = field(default_factory=dict)
    swing_sole_at_end: dict[str, np.ndarray] = field(default_factory=dict)
    """Swing sole pose (kick frame, 4x4) at the end of each state."""
    trace: list[tuple[float, str]] = field(default_factory=list)
    """(time, state) at each state entry, in order."""
    stable_at_s: float | None = None
    """When the robot first stood still on both flat feet after Place Foot Down (with
    ``stop_when_stable`` the simulation stopped there; None: it never did)."""
    fell_at_s: float | None = None
    """When the fall was detected."""
    released_at_s: float | None = None
    """When the ball was released to roll in closed form (None: it was stepped to rest)."""
    simulated_s: float = 0.0
    """Robot time actually simulated."""


FALL_TILT_RAD = math.radians(45.0)


def leg_forces(config: KickEngineConfig, swing_leg: str | None) -> list[float]:
    """Torque caps of the 12 leg joints (left then right): the swing leg gets the URDF effort,
    the stance leg the stall torque (it holds the body against the swing's reaction); with no
    swing leg (standing) both get the stall torque."""
    out = []
    for leg in C.LEGS:
        for n in C.LEG_JOINTS[leg]:
            if leg == swing_leg:
                out.append(config.swing_force_scale * C.JOINT_BY_NAME[n].effort)
            else:
                out.append(config.stance_force_scale * C.stall_torque(n))
    return out


PREFIX_STATES = ("check_ball", "shift_weight")
"""States whose joint targets do not depend on the ball or the heading (only on the leg): their
simulation is the same for every kick of a leg and is replayed from a snapshot."""
IMPACT_STATES = ("kick", "move_foot_back")
"""States in which the foot can strike the ball (fine physics steps near it)."""
RELEASE_AFTER_S = 0.02
"""The ball is released (its roll computed in closed form) once no robot link has touched it for
20 ms and ``world.ball_free_of_robot()`` holds."""


def _watch_ball(world, robot, out, count_contact, touched_t, t_sub):
    """After a physics step: note a robot/ball touch (its time) and the first foot contact."""
    links = world.robot_ball_links()
    if links:
        touched_t = t_sub
        if count_contact and not out.contact and links & robot.foot_links:
            out.contact = True
    return touched_t


STABLE_TILT_RAD = math.radians(10.0)
STABLE_SPEED_MPS = 0.05
STABLE_RATE_RAD_S = 0.3
STABLE_MARGIN_M = 0.01
"""Statically stable: both feet on the ground, the centre of mass at least 1 cm inside the
support polygon, the torso within 10 deg of upright, moving slower than 5 cm/s and turning
slower than 0.3 rad/s."""


def ball_clear_of_feet(ball_xy, config: KickEngineConfig, margin_m: float = 0.005) -> bool:
    """The ball (kick frame) does not touch either foot standing in the standard pose: then the
    robot's Check Ball and Shift Weight do not depend on where the ball is."""
    half = config.foot_spacing_m / 2
    r = BALL_RADIUS_M + margin_m
    for leg in C.LEGS:
        cy = side_sign(leg) * (half + C.SOLE_OUTBOARD_Y)
        dx = max(C.SOLE_HEEL_X - ball_xy[0], 0.0, ball_xy[0] - C.SOLE_TOE_X)
        dy = max(abs(ball_xy[1] - cy) - C.SOLE_WIDTH / 2, 0.0)
        if math.hypot(dx, dy) < r:
            return False
    return True


def execute(
    world: KickWorld, plan: KickPlan, config: KickEngineConfig, *, on_frame=None
) -> Execution:
    """Run the plan in ``world``: command joints at 100 Hz, step the physics, watch the ball/foot
    contact and falls. ``on_frame(world, state, t)`` is called every control tick (rendering).

    Three shortcuts keep the physics of the kick and only skip what cannot change the outcome
    (each can be switched off in :class:`KickEngineConfig`; none is taken while rendering):

    - ``reuse_prefix``: Check Ball and Shift Weight are the same for every kick of a leg (their
      targets do not depend on the ball); they are simulated once with the ball out of the way,
      snapshotted, and every kick starts Align from the snapshot with its ball placed at rest.
    - ``release_ball``: once the kicked ball rolls freely, clear of the robot and moving away
      from it, it leaves the simulation and its roll is finished in closed form
      (``World.roll_to_rest``).
    - ``stop_when_stable``: after Place Foot Down, the simulation stops as soon as the robot
      stands still on both flat feet (the rest of Shift Weight Back is a slow centre-of-mass
      shift between the feet); the remaining states still count in ``state_times_s``.
    """
    robot = world.robot
    names = plan.leg_joint_names
    idx = [robot.joint_index[n] for n in names]
    forces = leg_forces(config, plan.leg)
    gains = [config.position_gain] * len(idx)
    speeds = [C.JOINT_BY_NAME[n].velocity for n in names]
    substeps = max(1, int(round(CONTROL_PERIOD_S / world.time_step_s)))
    out = Execution()
    t = 0.0
    watch_contact = ("align", "kick", "move_foot_back")
    tick = 0
    first = 0
    ball_xy = world.ball_position()[:2].copy()
    n_prefix = 0
    while n_prefix < len(plan.states) and plan.states[n_prefix].name in PREFIX_STATES:
        n_prefix += 1
    key = None
    if (
        config.reuse_prefix
        and on_frame is None
        and n_prefix > 0
        and ball_clear_of_feet(ball_xy, config)
    ):
        key = (
            "prefix",
            plan.leg,
            tuple(forces),
            tuple(gains),
            config.velocity_feedforward,
            b"".join(st.targets.tobytes() for st in plan.states[:n_prefix]),
        )
        snap = world.restore_snapshot(key)
        if snap is None:
            world.place_ball(*PREFIX_BALL_XY)  # out of the way
            out, t, tick = _run_states(
                world,
                plan,
                config,
                out,
                0,
                n_prefix,
                idx,
                forces,
                gains,
                speeds,
                substeps,
                watch_contact,
                t,
                tick,
                None,
            )
            if not out.fell:
                world.save_snapshot(key, (out, t, tick))
                # continue exactly as every later kick will: from the kick's start state into
                # the snapshot (a restored state continues a little differently from a live one)
                world.restore()
                world.place_ball(*ball_xy)
                snap = world.restore_snapshot(key)
            else:  # never happens in the standard pose; replay it live with the ball in place
                return _execute_live(world, plan, config, on_frame, ball_xy)
        out0, t, tick = snap
        out = Execution(
            contact=out0.contact,
            fell=out0.fell,
            fell_at_s=out0.fell_at_s,
            state_times_s=dict(out0.state_times_s),
            swing_sole_at_end=dict(out0.swing_sole_at_end),
            trace=list(out0.trace),
        )
        world.place_ball(*ball_xy)
        first = n_prefix
    out, t, tick = _run_states(
        world,
        plan,
        config,
        out,
        first,
        len(plan.states),
        idx,
        forces,
        gains,
        speeds,
        substeps,
        watch_contact,
        t,
        tick,
        on_frame,
    )
    return out


PREFIX_BALL_XY = (1.0, 0.0)
"""Where the ball waits (kick frame) while the shared prefix is simulated."""


def _execute_live(world, plan, config, on_frame, ball_xy):
    """Start over and simulate the whole plan live (the shared prefix fell: not snapshotted)."""
    world.restore()
    world.place_ball(*ball_xy)
    return execute(world, plan, replace(config, reuse_prefix=False), on_frame=on_frame)


def _run_states(
    world: KickWorld,
    plan,
    config,
    out,
    first,
    last,
    idx,
    forces,
    gains,
    speeds,
    substeps,
    watch_contact,
    t,
    tick,
    on_frame,
):
    """Simulate states ``first`` to ``last - 1`` of the plan from time ``t`` (control tick
    ``tick``), recording into ``out``; after the last state of the plan the robot settles."""
    q_last = plan.states[first - 1].targets[-1] if first > 0 else plan.states[0].targets[0]
    live = on_frame is None  # no shortcut is taken while rendering
    release = config.release_ball and live
    stop = config.stop_when_stable and live
    feet_down_from = _first_state_after(plan, "place_foot_down")
    steps = _TimeSteps(world, config, substeps, gains)
    first_touch_t = None  # simulated time of the first foot/ball contact
    released = False
    touched_t = -1.0  # simulated time of the last robot/ball touch
    watching = False
    ramp = config.ramp_targets
    for si in range(first, last):
        st = plan.states[si]
        out.trace.append((t, st.name))
        count_contact = st.name in watch_contact
        watching = watching or count_contact
        targets_arr = st.targets
        vel = np.diff(np.vstack([q_last, targets_arr]), axis=0) / CONTROL_PERIOD_S
        prev_arr = np.vstack([q_last, targets_arr[:-1]])
        q_last = targets_arr[-1]
        targets = targets_arr.tolist()
        feedforward = (config.velocity_feedforward * vel).tolist()
        # the ramped targets of every tick at the base step, at once (the same numbers as tick
        # by tick); a tick at the fine impact step ramps its own
        ramped = (
            (
                prev_arr[:, None, :]
                + (targets_arr - prev_arr)[:, None, :] * _ramp_fractions(substeps)[None]
            ).tolist()
            if ramp
            else None
        )
        for k in range(len(targets)):
            steps.set_fine(
                steps.can_refine
                and st.name in IMPACT_STATES
                and not released
                and (first_touch_t is None or t - first_touch_t < config.impact_fine_s)
                and world.foot_near_ball(plan.leg, config.impact_window_m)
            )
            n_sub, g = steps.current()
            if ramped is None:  # held over the tick
                tick_targets = targets[k]
                per_substep = False
            else:  # the base step's ramp, or a fine tick's own
                tick_targets = (
                    ramped[k] if n_sub == substeps else _ramp(prev_arr[k], targets_arr[k], n_sub)
                )
                per_substep = True
            touched_t = _simulate_tick(
                world,
                out,
                idx,
                tick_targets,
                per_substep,
                forces,
                g,
                speeds,
                feedforward[k],
                n_sub,
                t,
                watching and not released,
                count_contact,
                touched_t,
            )
            if first_touch_t is None and out.contact:
                first_touch_t = t
            t += CONTROL_PERIOD_S
            tick += 1
            if not out.fell and tick % FALL_CHECK_TICKS == 0 and robot_fell(world):
                out.fell = True
                out.fell_at_s = t
            if on_frame is not None:
                on_frame(world, st.name, t)
            if (
                release
                and not released
                and out.contact
                and t - touched_t >= RELEASE_AFTER_S - 1e-9
                and world.ball_free_of_robot()
            ):
                world.release_ball()
                released = True
                out.released_at_s = t
            if (
                live
                and out.stable_at_s is None
                and si >= feet_down_from
                and not out.fell
                and _stands_still(world)
            ):
                out.stable_at_s = t
                if stop:
                    break
        if steps.fine and (
            released or si + 1 >= last or plan.states[si + 1].name not in IMPACT_STATES
        ):
            steps.set_fine(False)
        _end_state(world, plan, out, st)
        if stop and out.stable_at_s is not None:
            # statically stable on both feet: the rest of the plan is a slow shift between the feet
            for rest in plan.states[si + 1 : last]:
                out.trace.append((t, rest.name))
                _end_state(world, plan, out, rest)
            out.simulated_s = t
            return out, t, tick
    if last < len(plan.states):
        return out, t, tick
    t = _settle(world, config, substeps, on_frame, t)
    if not out.fell and robot_fell(world):
        out.fell = True
        out.fell_at_s = t
    out.simulated_s = t
    return out, t, tick


def _first_state_after(plan: KickPlan, name: str) -> int:
    """Index of the state after ``name`` in the plan (past the end when it has no such state)."""
    names = [st.name for st in plan.states]
    return names.index(name) + 1 if name in names else len(names)


class _TimeSteps:
    """The physics time step: the base step of the control tick's substeps, or the fine impact
    step (``config.impact_time_step_s``) while the swing foot is near the ball."""

    def __init__(self, world: KickWorld, config: KickEngineConfig, substeps: int, gains):
        self.world = world
        self.base_dt = CONTROL_PERIOD_S / substeps
        self.fine_dt = config.impact_time_step_s
        self.can_refine = 0 < self.fine_dt < self.base_dt - 1e-12
        self.substeps, self.gains = substeps, gains
        self.fine_substeps = (
            max(1, int(round(CONTROL_PERIOD_S / self.fine_dt))) if self.can_refine else substeps
        )
        self.fine_gains = [
            g * (CONTROL_PERIOD_S / self.fine_substeps) / self.base_dt for g in gains
        ]
        self.fine = False

    def set_fine(self, fine: bool) -> None:
        if fine != self.fine:
            self.fine = fine
            self.world.set_time_step(self.fine_dt if fine else self.base_dt)

    def current(self):
        """(substeps per control tick, position gains) of the current step."""
        return (self.fine_substeps, self.fine_gains) if self.fine else (self.substeps, self.gains)


def _simulate_tick(
    world: KickWorld,
    out,
    idx,
    targets,
    per_substep: bool,
    forces,
    gains,
    speeds,
    feedforward,
    n_sub: int,
    t: float,
    watch: bool,
    count_contact: bool,
    touched_t: float,
):
    """One control tick from time ``t``: command the joints and take ``n_sub`` physics steps,
    watching the ball after each when ``watch``. ``targets``: the tick's joint targets, held over
    the substeps; with ``per_substep``, the targets of each substep (``n_sub`` lists, the ramp of
    :func:`_ramp`). Returns the time of the last robot/ball touch."""
    robot = world.robot
    if not per_substep:
        robot.command(idx, targets, forces, gains, speeds, feedforward)
    dt_sub = CONTROL_PERIOD_S / n_sub
    t_sub = t
    for j in range(1, n_sub + 1):
        if per_substep:
            robot.command(idx, targets[j - 1], forces, gains, speeds, feedforward)
        world.step()
        t_sub += dt_sub
        if watch:
            touched_t = _watch_ball(world, robot, out, count_contact, touched_t, t_sub)
    return touched_t


def _ramp(prev: np.ndarray, cur: np.ndarray, n_sub: int) -> list:
    """The joint targets of each of a tick's ``n_sub`` substeps, moving linearly from ``prev`` to
    ``cur`` (the same numbers as a row of the state's batched ramp in :func:`_run_states`)."""
    return (prev + (cur - prev) * _ramp_fractions(n_sub)).tolist()


@functools.cache
def _ramp_fractions(n_sub: int) -> np.ndarray:
    """The column (j / n_sub for j = 1..n_sub) of a control tick's ramped targets."""
    return (np.arange(1, n_sub + 1) / n_sub)[:, None]


def _stands_still(world: KickWorld) -> bool:
    return world.statically_stable(
        tilt_rad=STABLE_TILT_RAD,
        speed_mps=STABLE_SPEED_MPS,
        rate_rad_s=STABLE_RATE_RAD_S,
        margin_m=STABLE_MARGIN_M,
    )


def _end_state(world: KickWorld, plan: KickPlan, out: Execution, st) -> None:
    """Record a state's time and the swing sole's pose at its end."""
    out.state_times_s[st.name] = len(st.targets) * CONTROL_PERIOD_S
    out.swing_sole_at_end[st.name] = world.sole_in_kick_frame(plan.leg)


def _settle(world: KickWorld, config: KickEngineConfig, substeps: int, on_frame, t: float) -> float:
    """Simulate ``config.settle_s`` after the last state (a fall then still counts)."""
    for _ in range(int(round(config.settle_s / CONTROL_PERIOD_S))):
        for _ in range(substeps):
            world.step()
        t += CONTROL_PERIOD_S
        if on_frame is not None:
            on_frame(world, "settle", t)
    return t


FALL_CHECK_TICKS = 2
"""Falls are checked every 20 ms."""


def robot_fell(world) -> bool:
    """Torso tilted more than 45 deg, or a link other than the feet on the ground."""
    return world.robot.torso_tilt_rad() > FALL_TILT_RAD or world.non_foot_links_on_ground()
