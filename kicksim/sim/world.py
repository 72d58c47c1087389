"""The PyBullet world of a kick: one DIRECT client per process, asked in domain words.

``World`` owns the client, the carpet, the ball and the robot. It answers ``world.ball_position()``,
``world.robot.sole_pose("left")`` and the like, applies the carpet's rolling resistance to the ball
every step, and resets between kicks by restoring a saved state (never by reloading).

Frames: the *kick frame* is the robot frame at the start of a kick: origin on the ground midway
between the two sole frames, x forward, y left. The world frame's x axis is the carpet's length;
the robot starts at ``surface.kick_start_x_m`` facing +x.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import time

import numpy as np
import pybullet as p

from kicksim.core.field import BALL_MASS_KG, BALL_RADIUS_M
from kicksim.robot import constants as C
from kicksim.robot.description import build_urdf
from kicksim.sim.surfaces import Surface

BALL_INERTIA_FACTOR = 2.0 / 3.0
"""I = k m r² of the ball: a hollow plastic street-hockey ball, taken as a thin shell (k = 2/3)."""

PHYSICS_TIME_STEP_S = 1.0 / 400.0
"""Physics step while the robot moves (2.5 ms, four steps per 100 Hz joint command)."""
ROLL_TIME_STEP_S = 1.0 / 60.0
"""Physics step once only the ball moves (the robot is frozen). At 1/40 s and longer, Bullet's
contact manifold props up a slow ball and the rolling distance drifts; at 1/60 s it matches the
rolling model within 1 % (``tests/kick/test_kick_physics.py``)."""


@contextlib.contextmanager
def _quiet_stdout():
    """Silence the C library's stdout (file descriptor 1), keeping ours clean for JSON."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(devnull)
        os.close(saved)


BALL_ON_CARPET_TOLERANCE_M = 0.01
"""Rolling resistance acts while the ball's centre is at most this above its resting height
(the long rolling steps let the contact jitter by a few millimetres)."""

BALL_FREE_HEIGHT_M = 0.002
"""A ball is *on the ground* for release when its centre is at most this above its resting height."""
BALL_FREE_VERTICAL_MPS = 0.05
"""... and its vertical speed is below this (no bounce left)."""
BALL_FREE_SLIP_MPS = 0.02
"""... and its contact point slips slower than this (it rolls: the closed form applies)."""
BALL_FREE_CLEARANCE_M = 0.30
"""... and its centre is this far (horizontally) from the torso and moving away: the feet reach
at most 0.10 (sole) + 0.11 (toe) + 0.0325 (ball radius) = 0.24 m ahead of the torso."""

JOINT_SPEED_CEILING = 3.0


MAX_SNAPSHOTS = 16
"""Multiple of the no-load speed at which Bullet's hard joint-speed clamp sits."""


def convex_hull(points) -> list[tuple[float, float]]:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    upper: list = []
    for q in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    return lower[:-1] + upper[:-1]


def inside_margin(point, hull) -> float:
    """Distance of ``point`` inside the counter-clockwise convex polygon ``hull`` to its nearest
    edge (negative outside; -inf for fewer than three vertices)."""
    if len(hull) < 3:
        return -math.inf
    best = math.inf
    for (x0, y0), (x1, y1) in zip(hull, hull[1:] + hull[:1], strict=True):
        ex, ey = x1 - x0, y1 - y0
        length = math.hypot(ex, ey)
        if length == 0:
            continue
        best = min(best, (ex * (point[1] - y0) - ey * (point[0] - x0)) / length)
    return best


class Robot:
    """The simulated Nao: joint indices by Aldebaran name, sole poses, contacts."""

    def __init__(self, client: int, body: int, variant: str):
        self.client, self.body, self.variant = client, body, variant
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {C.TORSO: -1}
        for i in range(p.getNumJoints(body, physicsClientId=client)):
            info = p.getJointInfo(body, i, physicsClientId=client)
            self.joint_index[info[1].decode()] = i
            self.link_index[info[12].decode()] = i
        self.motors = tuple(
            n
            for n in C.MOVABLE_JOINTS
            if n in self.joint_index
            and p.getJointInfo(body, self.joint_index[n], physicsClientId=client)[2]
            == p.JOINT_REVOLUTE
        )
        self.motor_indices = [self.joint_index[n] for n in self.motors]
        self.foot_links = {self.link_index[C.L_FOOT], self.link_index[C.R_FOOT]}
        self._torso_com = np.array(p.getDynamicsInfo(body, -1, physicsClientId=client)[3])
        self._masses: list[float] | None = None
        self._speeds_set: tuple[list[int], list[float]] | None = None
        self._link_ids: list[int] = []

    def sole_pose(self, leg: str) -> np.ndarray:
        """4x4 pose of the sole frame in the world frame (the sole is welded 45.11 mm below the
        ankle frame; the simulator merges it into the foot link)."""
        st = p.getLinkState(
            self.body,
            self.link_index[C.FOOT[leg]],
            computeForwardKinematics=True,
            physicsClientId=self.client,
        )
        T = np.eye(4)
        T[:3, :3] = np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)
        T[:3, 3] = np.asarray(st[4]) - C.FOOT_HEIGHT * T[:3, 2]
        return T

    def torso_pose(self) -> np.ndarray:
        """4x4 pose of the torso frame (PyBullet reports the base's centre of mass)."""
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        T = np.eye(4)
        T[:3, :3] = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        T[:3, 3] = np.asarray(pos) - T[:3, :3] @ self._torso_com
        return T

    def set_torso_position(self, xyz) -> None:
        """Put the torso frame (upright) at ``xyz`` of the world, at rest."""
        com = np.asarray(xyz, dtype=float) + self._torso_com
        p.resetBasePositionAndOrientation(
            self.body, com.tolist(), (0, 0, 0, 1), physicsClientId=self.client
        )
        p.resetBaseVelocity(self.body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)

    def torso_tilt_rad(self) -> float:
        """Angle between the torso's z axis and the vertical."""
        _, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        R = p.getMatrixFromQuaternion(orn)
        return math.acos(max(-1.0, min(1.0, R[8])))

    def joint_angles(self) -> dict[str, float]:
        states = p.getJointStates(self.body, self.motor_indices, physicsClientId=self.client)
        return {n: s[0] for n, s in zip(self.motors, states, strict=True)}

    def set_joint_angles(self, angles: dict[str, float]) -> None:
        for n, q in angles.items():
            if n not in self.motors:
                continue
            p.resetJointState(self.body, self.joint_index[n], q, 0.0, physicsClientId=self.client)

    def command(
        self,
        indices: list[int],
        targets: list[float],
        forces: list[float],
        gains: list[float],
        max_speeds: list[float],
        velocities: list[float] | None = None,
    ) -> None:
        """Position (and feed-forward velocity) targets for the joints: each motor gives at most
        ``forces`` (N·m) and turns at most ``max_speeds`` (rad/s, its no-load speed)."""
        vel = velocities if velocities is not None else [0.0] * len(indices)
        if self._speeds_set is None or self._speeds_set != (indices, max_speeds):
            for i, q, dq, f, g, v in zip(
                indices, targets, vel, forces, gains, max_speeds, strict=True
            ):
                p.setJointMotorControl2(
                    self.body,
                    i,
                    p.POSITION_CONTROL,
                    targetPosition=q,
                    targetVelocity=dq,
                    force=f,
                    positionGain=g,
                    velocityGain=1.0,
                    maxVelocity=v,
                    physicsClientId=self.client,
                )
            self._speeds_set = (list(indices), list(max_speeds))
            return
        # the motors keep the speed limit set above (the array call has no maxVelocity and
        # leaves it as it is); one call instead of twelve
        p.setJointMotorControlArray(
            self.body,
            indices,
            p.POSITION_CONTROL,
            targetPositions=targets,
            targetVelocities=vel,
            forces=forces,
            positionGains=gains,
            velocityGains=[1.0] * len(indices),
            physicsClientId=self.client,
        )

    def forget_motor_settings(self) -> None:
        """The next :meth:`command` sets every motor's speed limit again."""
        self._speeds_set = None

    def centre_of_mass_xy(self) -> tuple[float, float]:
        """Horizontal position of the whole robot's centre of mass (world frame)."""
        if self._masses is None:
            self._masses = [
                p.getDynamicsInfo(self.body, i, physicsClientId=self.client)[0]
                for i in range(-1, p.getNumJoints(self.body, physicsClientId=self.client))
            ]
            self._link_ids = list(range(len(self._masses) - 1))
        base, _ = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        m = self._masses
        x, y, total = m[0] * base[0], m[0] * base[1], m[0]
        for mi, st in zip(
            m[1:],
            p.getLinkStates(self.body, self._link_ids, physicsClientId=self.client),
            strict=True,
        ):
            x += mi * st[0][0]
            y += mi * st[0][1]
            total += mi
        return x / total, y / total

    def links_touching(self, other: int) -> set[int]:
        return {c[3] for c in p.getContactPoints(self.body, other, physicsClientId=self.client)}


class World:
    """One PyBullet DIRECT client with a carpet, a ball and a Nao."""

    def __init__(
        self,
        surface: Surface,
        variant: str = C.DEFAULT_VARIANT,
        *,
        weld: dict[str, float] | None = None,
        time_step_s: float = PHYSICS_TIME_STEP_S,
        roll_time_step_s: float = ROLL_TIME_STEP_S,
        solver_iterations: int = 30,
        ball_contact_stiffness_npm: float = 0.0,
        ball_contact_damping_nspm: float = 0.0,
        robot_contact_processing_threshold_m: float | None = None,
    ):
        self.surface = surface
        self.variant = variant
        self.time_step_s = time_step_s
        self._dt: float | None = (
            time_step_s  # the step Bullet has now (None: unknown, set it again)
        )
        self.roll_time_step_s = roll_time_step_s
        self.client = p.connect(p.DIRECT)
        self.step_wall_s = 0.0
        self.steps = 0
        cid = self.client
        p.setGravity(0, 0, -9.81, physicsClientId=cid)
        p.setPhysicsEngineParameter(
            fixedTimeStep=time_step_s,
            numSolverIterations=solver_iterations,
            deterministicOverlappingPairs=1,
            physicsClientId=cid,
        )
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        carpet = p.createVisualShape(
            p.GEOM_BOX,
            halfExtents=(surface.carpet_length_m / 2, surface.carpet_width_m / 2, 0.0005),
            visualFramePosition=(0, 0, -0.0005),
            rgbaColor=(0.2, 0.55, 0.25, 1),
            physicsClientId=cid,
        )
        self.ground = p.createMultiBody(0, plane, carpet, physicsClientId=cid)
        p.changeDynamics(
            self.ground,
            -1,
            lateralFriction=surface.lateral_friction,
            restitution=surface.restitution,
            rollingFriction=0.0,
            spinningFriction=0.0,
            physicsClientId=cid,
        )
        # the ball: mass and inertia set explicitly, PyBullet's damping switched off
        sphere = p.createCollisionShape(p.GEOM_SPHERE, radius=BALL_RADIUS_M, physicsClientId=cid)
        vis = p.createVisualShape(
            p.GEOM_SPHERE, radius=BALL_RADIUS_M, rgbaColor=(1, 0.45, 0, 1), physicsClientId=cid
        )
        self.ball = p.createMultiBody(
            BALL_MASS_KG, sphere, vis, basePosition=(0, 0, BALL_RADIUS_M), physicsClientId=cid
        )
        inertia = BALL_INERTIA_FACTOR * BALL_MASS_KG * BALL_RADIUS_M**2
        p.changeDynamics(
            self.ball,
            -1,
            localInertiaDiagonal=(inertia,) * 3,
            lateralFriction=surface.ball_lateral_friction,
            restitution=surface.ball_restitution,
            rollingFriction=0.0,
            spinningFriction=0.0,
            linearDamping=0.0,
            angularDamping=0.0,
            ccdSweptSphereRadius=0.8 * BALL_RADIUS_M,
            physicsClientId=cid,
        )
        if ball_contact_stiffness_npm > 0:
            # a compliant ball (KickEngineConfig.ball_contact_stiffness_npm): its contacts act as
            # a spring-damper instead of Bullet's rigid one-step contact
            p.changeDynamics(
                self.ball,
                -1,
                contactStiffness=ball_contact_stiffness_npm,
                contactDamping=ball_contact_damping_nspm,
                physicsClientId=cid,
            )
        # the robot, from the generated description
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, f"nao_{variant}.urdf")
            with open(path, "w") as f:
                f.write(build_urdf(variant, weld=weld))
            with _quiet_stdout():  # the URDF merger prints its progress on the C stdout
                body = p.loadURDF(
                    path,
                    basePosition=(surface.kick_start_x_m, 0, 0.4),
                    flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_MERGE_FIXED_LINKS,
                    physicsClientId=cid,
                )
        self.robot = Robot(cid, body, variant)
        for i in range(-1, p.getNumJoints(body, physicsClientId=cid)):
            p.changeDynamics(body, i, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        for n in self.robot.motors:
            # a hard ceiling well above the motors' speed (which the motor model enforces): Bullet
            # clamps joint speeds without conserving momentum, so the ceiling must never bind
            j = C.JOINT_BY_NAME[n]
            p.changeDynamics(
                body,
                self.robot.joint_index[n],
                maxJointVelocity=JOINT_SPEED_CEILING * j.velocity,
                jointDamping=0.0,
                physicsClientId=cid,
            )
        for link in (C.L_FOOT, C.R_FOOT):
            p.changeDynamics(
                body,
                self.robot.link_index[link],
                lateralFriction=C.FOOT_FRICTION,
                restitution=surface.foot_restitution,
                physicsClientId=cid,
            )
        if robot_contact_processing_threshold_m is not None:
            # contacts of the robot's links (with the carpet and the ball) reach the solver only
            # once they are this close (KickEngineConfig.robot_contact_processing_threshold_m)
            for i in range(-1, p.getNumJoints(body, physicsClientId=cid)):
                p.changeDynamics(
                    body,
                    i,
                    contactProcessingThreshold=robot_contact_processing_threshold_m,
                    physicsClientId=cid,
                )
        self._ball_inertia = inertia
        self._torso_mass = p.getDynamicsInfo(body, -1, physicsClientId=cid)[0]
        self._saved: int | None = None
        self._snapshots: dict = {}
        self._ball_simulated = True
        self._ball_may_move = True
        self._rest_steps = 0
        self.released: tuple[np.ndarray, np.ndarray] | None = None
        """(position, velocity) in the world frame of a ball taken out by :meth:`release_ball`."""
        self.kick_frame = np.eye(4)

    # --- lifecycle ---------------------------------------------------------------------------
    def save(self) -> None:
        """Remember the current state (robot standing, ball placed) for :meth:`restore`."""
        if self._saved is not None:
            p.removeState(self._saved, physicsClientId=self.client)
        self._saved = p.saveState(physicsClientId=self.client)

    def restore(self) -> None:
        self._ball_may_move = True
        self._rest_steps = 0
        self.robot.forget_motor_settings()
        p.restoreState(self._saved, physicsClientId=self.client)
        self._dt = None  # set it again whatever it was
        self.set_time_step(self.time_step_s)
        p.changeDynamics(self.robot.body, -1, mass=self._torso_mass, physicsClientId=self.client)
        self._ball_in_simulation(True)

    def save_snapshot(self, key, data) -> None:
        """Remember the current state under ``key`` with ``data`` (see :meth:`restore_snapshot`).
        Used for the part of a kick that is the same for every kick (Check Ball, Shift Weight)."""
        if key in self._snapshots:
            return
        if len(self._snapshots) >= MAX_SNAPSHOTS:
            old = next(iter(self._snapshots))
            p.removeState(self._snapshots.pop(old)[0], physicsClientId=self.client)
        self._snapshots[key] = (p.saveState(physicsClientId=self.client), data)

    def restore_snapshot(self, key):
        """Restore the state saved under ``key`` and return its data; None if there is none.
        The dynamics switched by :meth:`restore` (masses, collision filters) are not part of a
        snapshot: snapshots are taken and restored between ``restore()`` and the kick's end."""
        hit = self._snapshots.get(key)
        if hit is None:
            return None
        self._ball_may_move = True
        self._rest_steps = 0
        self.robot.forget_motor_settings()
        p.restoreState(hit[0], physicsClientId=self.client)
        self._dt = None  # set it again whatever it was
        self.set_time_step(self.time_step_s)
        return hit[1]

    def _ball_in_simulation(self, on: bool) -> None:
        if on == self._ball_simulated:
            return
        p.setCollisionFilterGroupMask(
            self.ball, -1, 1 if on else 0, -1 if on else 0, physicsClientId=self.client
        )
        p.changeDynamics(
            self.ball, -1, mass=BALL_MASS_KG if on else 0.0, physicsClientId=self.client
        )
        if on:
            p.changeDynamics(
                self.ball,
                -1,
                localInertiaDiagonal=(self._ball_inertia,) * 3,
                physicsClientId=self.client,
            )
        self._ball_simulated = on
        self.released = None

    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    # --- stepping ----------------------------------------------------------------------------
    def set_time_step(self, dt: float) -> None:
        """Physics step length from now on (the kick uses 1 ms steps while the foot is near the
        ball, :func:`kicksim.robot.kick_engine.execute`)."""
        if dt != self._dt:
            p.setPhysicsEngineParameter(fixedTimeStep=dt, physicsClientId=self.client)
            self._dt = dt

    def step(self, dt: float | None = None) -> None:
        """One physics step, with the carpet's rolling resistance applied to the ball first."""
        cid = self.client
        if not self._ball_simulated:  # released: its roll is computed in closed form
            t0 = time.perf_counter()
            p.stepSimulation(physicsClientId=cid)
            self.step_wall_s += time.perf_counter() - t0
            self.steps += 1
            return
        self._rest_steps += 1
        if not self._ball_may_move and self._rest_steps % 4:
            # a ball placed at rest stays at rest until something touches it: look every 4th
            # step (and whenever the robot touches it, robot_ball_links), not every step
            speed2 = 0.0
        else:
            (vx, vy, _), _ = p.getBaseVelocity(self.ball, physicsClientId=cid)
            speed2 = vx * vx + vy * vy
            self._ball_may_move = speed2 > 1e-8
        if speed2 > 1e-8:  # below 0.1 mm/s the ball is at rest
            pos = p.getBasePositionAndOrientation(self.ball, physicsClientId=cid)[0]
            if pos[2] < BALL_RADIUS_M + BALL_ON_CARPET_TOLERANCE_M:  # on the carpet
                # decelerate the ball's translation and its rolling spin together, so that the
                # carpet's friction need not transmit the resistance (exact at any time step)
                speed = math.sqrt(speed2)
                step_s = dt or self._dt
                assert (
                    step_s is not None
                )  # set_time_step ran (the constructor's, or after a restore)
                a = min(self.surface.deceleration(speed), speed / step_s) / speed
                f = BALL_MASS_KG * a
                tau = self._ball_inertia * a / BALL_RADIUS_M  # spin axis z x v
                p.applyExternalForce(
                    self.ball, -1, (-f * vx, -f * vy, 0.0), pos, p.WORLD_FRAME, physicsClientId=cid
                )
                p.applyExternalTorque(
                    self.ball, -1, (tau * vy, -tau * vx, 0.0), p.WORLD_FRAME, physicsClientId=cid
                )
        t0 = time.perf_counter()
        p.stepSimulation(physicsClientId=cid)
        self.step_wall_s += time.perf_counter() - t0
        self.steps += 1

    def freeze_robot(self) -> None:
        """Pin the robot where it stands (base mass 0, motors holding the current pose), then take
        longer steps: only the ball is left moving. :meth:`restore` brings the robot back.

        The robot's collisions stay on. Switching a body's collision filter re-creates its
        broadphase pairs and drops their contact manifolds, which :meth:`restore` cannot bring
        back: the next kick would start with the robot's contact cache empty, and a kick
        restored from a snapshot would continue differently from the same kick simulated live
        (docs/kick_engine.md, "The snapshot shortcut and the live kick")."""
        rb = self.robot
        rb.forget_motor_settings()
        idx = rb.motor_indices
        held = [s[0] for s in p.getJointStates(rb.body, idx, physicsClientId=self.client)]
        p.setJointMotorControlArray(
            rb.body,
            idx,
            p.POSITION_CONTROL,
            targetPositions=held,
            targetVelocities=[0.0] * len(idx),
            forces=[C.JOINT_BY_NAME[n].effort for n in rb.motors],
            physicsClientId=self.client,
        )
        p.changeDynamics(rb.body, -1, mass=0.0, physicsClientId=self.client)
        p.resetBaseVelocity(rb.body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)
        self.set_time_step(self.roll_time_step_s)

    # --- domain questions --------------------------------------------------------------------
    def place_ball(self, x: float, y: float) -> None:
        """Put the ball at rest at (x, y) of the kick frame."""
        self._ball_in_simulation(True)
        wx, wy, _ = self.to_world((x, y, BALL_RADIUS_M))
        p.resetBasePositionAndOrientation(
            self.ball, (wx, wy, BALL_RADIUS_M), (0, 0, 0, 1), physicsClientId=self.client
        )
        p.resetBaseVelocity(self.ball, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)

    def roll_ball(self, x: float, y: float, vx: float, vy: float) -> None:
        """Put the ball at (x, y) of the kick frame rolling without slip at (vx, vy) m/s."""
        self.place_ball(x, y)
        R = self.kick_frame[:3, :3]
        v = R @ np.array([vx, vy, 0.0])
        w = np.cross(np.array([0.0, 0.0, 1.0]), v) / BALL_RADIUS_M
        p.resetBaseVelocity(self.ball, v.tolist(), w.tolist(), physicsClientId=self.client)
        self._ball_may_move = True

    def roll_to_rest(
        self, *, rest_speed_mps: float = 0.005, max_time_s: float = 30.0, on_step=None
    ) -> float:
        """Let the ball roll until it rests or leaves the carpet; the rolling time.

        A ball taken out by :meth:`release_ball` (rolling freely, clear of the robot) rolls in
        closed form (:meth:`Surface.roll`): along its direction of travel, to its rest point or to
        where its centre crosses the carpet's edge. Otherwise the robot is frozen and the ball
        stepped (long steps) until its speed drops below ``rest_speed_mps``. With ``on_step``
        (rendering) the frozen robot keeps its pose and the ball is always stepped."""
        if self.released is not None and on_step is None:
            # the robot is frozen as for a stepped roll, so that the next restore() starts from
            # the same simulator state whichever way the last ball rolled
            self.freeze_robot()
            return self._roll_closed_form(max_time_s, rest_speed_mps)
        if not self._ball_simulated:  # released, but rendering wants the frames
            assert self.released is not None
            pos, vel = self.released
            self._ball_in_simulation(True)
            self._set_rolling(pos, vel)
        self.freeze_robot()
        t = 0.0
        while t < max_time_s and self.ball_on_carpet():
            self.step(self.roll_time_step_s)
            t += self.roll_time_step_s
            if on_step is not None:
                on_step()
            if self.ball_speed() < rest_speed_mps:
                break
        return t

    def _roll_closed_form(self, max_time_s: float, rest_speed_mps: float) -> float:
        assert self.released is not None  # called after the ball was released
        pos, vel = self.released
        speed = float(math.hypot(vel[0], vel[1]))
        end = np.array(pos, float)
        t = 0.0
        if speed > 0.0:
            u = np.array([vel[0], vel[1]]) / speed
            t = min(self.surface.stop_time(speed, rest_speed_mps), max_time_s)
            d = self.surface.roll_distance(speed, t)
            d = min(d, self._distance_to_carpet_edge(end[:2], u))
            end[:2] = end[:2] + d * u
        end[2] = BALL_RADIUS_M
        p.resetBasePositionAndOrientation(
            self.ball, end.tolist(), (0, 0, 0, 1), physicsClientId=self.client
        )
        return t

    def _distance_to_carpet_edge(self, xy, u) -> float:
        """How far the ball's centre travels from ``xy`` along ``u`` before it leaves the carpet."""
        best = math.inf
        for k, half in (
            (0, self.surface.carpet_length_m / 2),
            (1, self.surface.carpet_width_m / 2),
        ):
            if abs(u[k]) > 1e-12:
                edge = half if u[k] > 0 else -half
                best = min(best, max(0.0, (edge - xy[k]) / u[k]))
        return best

    def ball_free_of_robot(self) -> bool:
        """The ball rolls on the carpet (on the ground, no bounce, no slip), clear of the robot's
        reach and moving away from it: nothing but the carpet acts on it any more."""
        (x, y, z), _ = p.getBasePositionAndOrientation(self.ball, physicsClientId=self.client)
        (vx, vy, vz), (wx, wy, _) = p.getBaseVelocity(self.ball, physicsClientId=self.client)
        if z > BALL_RADIUS_M + BALL_FREE_HEIGHT_M or abs(vz) > BALL_FREE_VERTICAL_MPS:
            return False
        # contact point velocity: v + w x (-r z) = (vx - r wy, vy + r wx)
        if math.hypot(vx - BALL_RADIUS_M * wy, vy + BALL_RADIUS_M * wx) > BALL_FREE_SLIP_MPS:
            return False
        (tx, ty, _), _ = p.getBasePositionAndOrientation(
            self.robot.body, physicsClientId=self.client
        )
        dx, dy = x - tx, y - ty
        return math.hypot(dx, dy) > BALL_FREE_CLEARANCE_M and dx * vx + dy * vy > 0.0

    def release_ball(self) -> None:
        """Take the freely rolling ball out of the simulation (no collisions, pinned), remembering
        its position and velocity: :meth:`roll_to_rest` finishes its roll in closed form."""
        pos, _ = p.getBasePositionAndOrientation(self.ball, physicsClientId=self.client)
        vel, _ = p.getBaseVelocity(self.ball, physicsClientId=self.client)
        self._ball_in_simulation(False)
        self.released = (np.array(pos, float), np.array(vel, float))
        p.resetBaseVelocity(self.ball, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)

    def _set_rolling(self, pos, vel) -> None:
        v = np.array([vel[0], vel[1], 0.0])
        w = np.cross(np.array([0.0, 0.0, 1.0]), v) / BALL_RADIUS_M
        p.resetBasePositionAndOrientation(
            self.ball, [pos[0], pos[1], BALL_RADIUS_M], (0, 0, 0, 1), physicsClientId=self.client
        )
        p.resetBaseVelocity(self.ball, v.tolist(), w.tolist(), physicsClientId=self.client)
        self._ball_may_move = True

    def robot_ball_links(self) -> set[int]:
        """Links of the robot touching the ball (empty once the ball is released)."""
        if not self._ball_simulated:
            return set()
        links = self.robot.links_touching(self.ball)
        if links:
            self._ball_may_move = True
        return links

    def statically_stable(
        self, *, tilt_rad: float, speed_mps: float, rate_rad_s: float, margin_m: float
    ) -> bool:
        """Both feet on the ground, the whole body's centre of mass at least ``margin_m`` inside
        the support polygon (convex hull of the ground contact points), the torso within
        ``tilt_rad`` of upright and moving slower than ``speed_mps`` / ``rate_rad_s``."""
        rb = self.robot
        if rb.torso_tilt_rad() > tilt_rad:
            return False
        (vx, vy, vz), (wx, wy, wz) = p.getBaseVelocity(rb.body, physicsClientId=self.client)
        if (
            vx * vx + vy * vy + vz * vz > speed_mps**2
            or wx * wx + wy * wy + wz * wz > rate_rad_s**2
        ):
            return False
        contacts = p.getContactPoints(rb.body, self.ground, physicsClientId=self.client)
        if {c[3] for c in contacts} & rb.foot_links != rb.foot_links:
            return False
        hull = convex_hull([(c[5][0], c[5][1]) for c in contacts])
        return inside_margin(rb.centre_of_mass_xy(), hull) >= margin_m

    def ball_position(self) -> np.ndarray:
        """Ball centre in the kick frame."""
        pos, _ = p.getBasePositionAndOrientation(self.ball, physicsClientId=self.client)
        return self.to_kick_frame(pos)

    def ball_world_position(self) -> np.ndarray:
        return np.array(p.getBasePositionAndOrientation(self.ball, physicsClientId=self.client)[0])

    def ball_speed(self) -> float:
        (vx, vy, vz), _ = p.getBaseVelocity(self.ball, physicsClientId=self.client)
        return math.sqrt(vx * vx + vy * vy + vz * vz)

    def ball_on_carpet(self) -> bool:
        x, y, _ = self.ball_world_position()
        return (
            abs(x) <= self.surface.carpet_length_m / 2 and abs(y) <= self.surface.carpet_width_m / 2
        )

    def foot_near_ball(self, leg: str, within_m: float) -> bool:
        """The ``leg``'s foot is within ``within_m`` of the ball (or touches it)."""
        if not self._ball_simulated:
            return False
        return bool(
            p.getClosestPoints(
                self.robot.body,
                self.ball,
                within_m,
                linkIndexA=self.robot.link_index[C.FOOT[leg]],
                physicsClientId=self.client,
            )
        )

    def foot_touches_ball(self) -> bool:
        return bool(self.robot_ball_links() & self.robot.foot_links)

    def robot_touches_ball(self) -> bool:
        return bool(self.robot_ball_links())

    def non_foot_links_on_ground(self) -> bool:
        touching = self.robot.links_touching(self.ground)
        return bool(touching - self.robot.foot_links)

    def to_world(self, xyz) -> np.ndarray:
        return (self.kick_frame @ np.array([xyz[0], xyz[1], xyz[2], 1.0]))[:3]

    def to_kick_frame(self, xyz) -> np.ndarray:
        inv = np.linalg.inv(self.kick_frame)
        return (inv @ np.array([xyz[0], xyz[1], xyz[2], 1.0]))[:3]

    def sole_in_kick_frame(self, leg: str) -> np.ndarray:
        return np.linalg.inv(self.kick_frame) @ self.robot.sole_pose(leg)

    def set_kick_frame_from_feet(self) -> None:
        """Kick frame: ground point between the soles, x along the robot's heading."""
        left, right = self.robot.sole_pose("left"), self.robot.sole_pose("right")
        mid = 0.5 * (left[:3, 3] + right[:3, 3])
        yaw = math.atan2(left[1, 0] + right[1, 0], left[0, 0] + right[0, 0])
        T = np.eye(4)
        c, s = math.cos(yaw), math.sin(yaw)
        T[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        T[:3, 3] = (mid[0], mid[1], 0.0)
        self.kick_frame = T
