"""The physics-backed kick outcome model: the Nao kicks a ball on a carpet in PyBullet.

One :class:`~kicksim.sim.world.World` per (surface, robot variant) and process, built once and
reset between kicks by restoring a saved state (robot standing in the standard pose). A kick is:
Check Ball estimate (noise, head offset) → plan (Table I) → execute at 100 Hz → the ball rolls to
rest (or off the carpet): in closed form once it rolls freely clear of the robot, else stepped with
the robot frozen and a longer time step → result in the robot frame. (The shortcuts of
:func:`kicksim.robot.kick_engine.execute` — Check Ball / Shift Weight snapshot, ball release,
stopping once the robot stands stably — are ``engine`` options.)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kicksim.outcome.base import KickCommand, KickContext, KickResult, interpolation_time_for
from kicksim.robot import constants as C
from kicksim.robot.kick_config import (
    ARM_POSE,
    KickEngineConfig,
    check_kind,
    choose_leg,
    default_ball_position,
    default_side_ball_position,
    estimate_ball,
    side_leg,
)
from kicksim.robot.kick_engine import execute, leg_forces
from kicksim.robot.kick_plan import KickPlanner
from kicksim.sim.surfaces import load_calibration_table, load_surface

REST_SPEED_MPS = 0.005
MAX_ROLL_S = 30.0

_WORLDS: dict[tuple, object] = {}


def shared_world(surface: str, variant: str, config: KickEngineConfig):
    """The process's world for (surface, variant, engine config), created on first use."""
    key = (surface, variant, config)
    w = _WORLDS.get(key)
    if w is None:
        from kicksim.sim.world import World

        w = World(
            load_surface(surface),
            variant,
            weld=ARM_POSE,
            ball_contact_stiffness_npm=config.ball_contact_stiffness_npm,
            ball_contact_damping_nspm=config.ball_contact_damping_nspm,
            robot_contact_processing_threshold_m=config.robot_contact_processing_threshold_m,
        )
        prepare_world(w, KickPlanner(config, variant))
        _WORLDS[key] = w
    return w


def prepare_world(world, planner: KickPlanner) -> None:
    """Stand the robot in the standard pose on the carpet, let it settle, save the state."""
    cfg = planner.config
    angles = planner.standard_pose()
    world.robot.set_joint_angles(angles)
    soles = planner.standard_soles()
    torso = planner.torso_for_com(soles, (cfg.com_forward_m, 0.0), cfg.torso_height_m)
    x0 = world.surface.kick_start_x_m
    world.robot.set_torso_position((x0 + torso[0], torso[1], torso[2] + 0.001))
    names = list(world.robot.motors)
    idx = [world.robot.joint_index[n] for n in names]
    targets = [angles.get(n, 0.0) for n in names]
    leg_caps = dict(
        zip(C.LEG_JOINTS["left"] + C.LEG_JOINTS["right"], leg_forces(cfg, None), strict=True)
    )
    forces = [leg_caps[n] for n in names]
    world.robot.command(
        idx,
        targets,
        forces,
        [cfg.position_gain] * len(idx),
        [C.JOINT_BY_NAME[n].velocity for n in names],
    )
    world.place_ball(1.0, 0.0)  # out of the way until a kick places it
    for _ in range(int(0.5 / world.time_step_s)):
        world.step()
    world.set_kick_frame_from_feet()
    world.place_ball(1.0, 0.0)
    world.save()
    # every kick starts from a restore after a freeze (the robot pinned, its motors holding),
    # and (with ``reuse_prefix``) Align starts from the leg's snapshot of Check Ball and Shift
    # Weight, restored after an earlier kick: go through that cycle once per leg, so that the
    # first kick of a process equals all later ones
    world.freeze_robot()
    world.restore()
    for leg in C.LEGS:
        ball = default_ball_position(cfg, leg, 0.0)
        plan = planner.plan(ball, 0.0, leg, 0.3)
        world.restore()
        world.place_ball(*ball)
        execute(world, plan, cfg)
        world.roll_to_rest(rest_speed_mps=REST_SPEED_MPS, max_time_s=MAX_ROLL_S)


class PhysicsKickModel:
    """``sample(command, context, rng) -> KickResult`` by simulating the kick.

    ``surface``/``variant`` are the defaults when the context does not name them (the context's
    own values win when they differ from the dataclass defaults). ``calibration`` (a, b) overrides
    the surface's calibration file; None looks it up (``configs/calibration/<surface>.toml``,
    else the paper's law). ``engine`` holds :class:`KickEngineConfig` options.
    ``side_heading_calibration``: a side kick (``KickCommand(kind="side")``) aims off its
    commanded heading by its law's measured heading bias (``KickLaw.heading_bias_deg``); False
    aims at the command (the side kick's calibration sweep, which measures that bias).
    """

    name = "physics"

    def __init__(
        self,
        *,
        surface: str = "competition_carpet",
        variant: str = C.DEFAULT_VARIANT,
        calibration: tuple[float, float] | None = None,
        engine: dict | None = None,
        record_trace: bool = False,
        side_heading_calibration: bool = True,
    ):
        if variant not in C.VARIANTS:
            raise ValueError(f"unknown Nao variant {variant!r}; known: {', '.join(C.VARIANTS)}")
        load_surface(surface)  # fail early on an unknown preset
        self.surface = surface
        self.variant = variant
        self.calibration = (
            None if calibration is None else (float(calibration[0]), float(calibration[1]))
        )
        self.engine = dict(engine or {})
        self.record_trace = record_trace
        self.side_heading_calibration = bool(side_heading_calibration)
        self.config = KickEngineConfig().with_options(**self.engine)
        self.last_plan: Any = None  # the last kick's KickPlan and Execution (for tests and replay)
        self.last_execution: Any = None
        self._planners: dict[str, KickPlanner] = {}

    def get_params(self) -> dict:
        return {
            "surface": self.surface,
            "variant": self.variant,
            "calibration": self.calibration,
            "engine": dict(self.engine),
            "record_trace": self.record_trace,
            "side_heading_calibration": self.side_heading_calibration,
        }

    def calibration_for(
        self, surface: str, leg: str | None = None, heading_rad: float = 0.0
    ) -> tuple[float, float]:
        """(a, b) of the law used for ``leg`` at ``heading_rad``: the fixed ``calibration``, else
        the surface's calibration table (per leg and heading; ``default`` without a leg)."""
        if self.calibration is not None:
            return self.calibration
        a, b, _ = load_calibration_table(surface).constants(leg, heading_rad)
        return a, b

    def world_for(self, context: KickContext):
        surface = context.surface if context.surface != KickContext.surface else self.surface
        variant = (
            context.robot_variant
            if context.robot_variant != KickContext.robot_variant
            else self.variant
        )
        return shared_world(surface, variant, self.config), surface

    def sample(
        self, command: KickCommand, context: KickContext, rng: np.random.Generator, *, on_frame=None
    ) -> KickResult:
        world, surface = self.world_for(context)
        cfg = self.config
        heading = command.heading_rad
        given_ball = context.ball_x_m is not None and context.ball_y_m is not None
        if command.leg is not None and command.leg not in C.LEGS:
            raise ValueError(f"leg must be 'left' or 'right', not {command.leg!r}")
        # Check Ball: the leg from the command, else from heading and the ball's (estimated) side
        if given_ball:
            true_ball = np.array([context.ball_x_m, context.ball_y_m], float)
        est_side = None
        if given_ball:
            est_side = float(true_ball[1])
        kind = check_kind(command.kind)
        if kind == "side":
            leg = command.leg or side_leg(heading)
        else:
            leg = command.leg or choose_leg(heading, est_side)
        if not given_ball:
            true_ball = (
                default_side_ball_position(cfg, leg, heading)
                if kind == "side"
                else default_ball_position(cfg, leg, heading)
            )
        estimate = estimate_ball(
            true_ball,
            noise_m=context.perception_noise_m,
            head_offset_m=context.head_offset_m,
            correct_head_offset=context.correct_head_offset,
            rng=rng,
        )
        if command.interpolation_time_s is not None:
            t_interp = float(command.interpolation_time_s)
        elif self.calibration is not None:
            t_interp = interpolation_time_for(command.distance_m, *self.calibration)
        else:  # the surface's law for this kick, leg and heading
            t_interp = load_calibration_table(surface).time_for(
                command.distance_m, leg, heading, kind=kind
            )
        planner = self._planners.get(world.variant)
        if planner is None:  # kept: it caches the torso positions every kick of a leg shares
            planner = self._planners[world.variant] = KickPlanner(cfg, world.variant)
        aim = heading
        if kind == "side" and self.side_heading_calibration:
            # aim off the command by the side law's measured heading bias at this time
            bias = load_calibration_table(surface).side_law(leg).heading_bias_deg
            aim = heading - math.radians(bias) * (1.0 if leg == "left" else -1.0)
        plan = planner.plan(estimate, aim, leg, t_interp, kind=kind)  # plan.heading_rad: the aim

        world.restore()
        world.place_ball(*true_ball)
        start = world.ball_position()
        ex = execute(world, plan, cfg, on_frame=on_frame)
        # the ball rolls on with the robot asleep
        world.roll_to_rest(
            rest_speed_mps=REST_SPEED_MPS,
            max_time_s=MAX_ROLL_S,
            on_step=None if on_frame is None else lambda: on_frame(world, "roll", None),
        )
        end = world.ball_position()
        dx, dy = float(end[0] - start[0]), float(end[1] - start[1])
        if math.hypot(dx, dy) < 1e-3:
            dx = dy = 0.0
        self.last_plan, self.last_execution = plan, ex
        return KickResult.from_displacement(
            dx,
            dy,
            contact=ex.contact,
            fell=ex.fell,
            elapsed_s=sum(ex.state_times_s.values()),
            interpolation_time_s=t_interp,
            leg=leg,
            state_times_s=dict(ex.state_times_s),
            kick_motion_s=next((st.motion_s for st in plan.states if st.name == "kick"), None),
        )
