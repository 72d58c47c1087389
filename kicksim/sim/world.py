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

JOINT_SPEED_CEILING = 3.0
"""Multiple of the no-load speed at which Bullet's hard joint-speed clamp sits."""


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
        self.motors = tuple(n for n in C.MOVABLE_JOINTS if n in self.joint_index
                            and p.getJointInfo(body, self.joint_index[n], physicsClientId=client)[2]
                            == p.JOINT_REVOLUTE)
        self.motor_indices = [self.joint_index[n] for n in self.motors]
        self.foot_links = {self.link_index[C.L_FOOT], self.link_index[C.R_FOOT]}
        self._torso_com = np.array(p.getDynamicsInfo(body, -1, physicsClientId=client)[3])

    def sole_pose(self, leg: str) -> np.ndarray:
        """4x4 pose of the sole frame in the world frame (the sole is welded 45.11 mm below the
        ankle frame; the simulator merges it into the foot link)."""
        st = p.getLinkState(self.body, self.link_index[C.FOOT[leg]], computeForwardKinematics=True,
                            physicsClientId=self.client)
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
        p.resetBasePositionAndOrientation(self.body, com.tolist(), (0, 0, 0, 1),
                                          physicsClientId=self.client)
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

    def command(self, indices: list[int], targets: list[float], forces: list[float],
                gains: list[float], max_speeds: list[float],
                velocities: list[float] | None = None) -> None:
        """Position (and feed-forward velocity) targets for the joints: each motor gives at most
        ``forces`` (N·m) and turns at most ``max_speeds`` (rad/s, its no-load speed)."""
        vel = velocities if velocities is not None else [0.0] * len(indices)
        for i, q, dq, f, g, v in zip(indices, targets, vel, forces, gains, max_speeds, strict=True):
            p.setJointMotorControl2(self.body, i, p.POSITION_CONTROL, targetPosition=q,
                                    targetVelocity=dq, force=f, positionGain=g, velocityGain=1.0,
                                    maxVelocity=v, physicsClientId=self.client)

    def links_touching(self, other: int) -> set[int]:
        return {c[3] for c in p.getContactPoints(self.body, other, physicsClientId=self.client)}


class World:
    """One PyBullet DIRECT client with a carpet, a ball and a Nao."""

    def __init__(self, surface: Surface, variant: str = C.DEFAULT_VARIANT, *,
                 weld: dict[str, float] | None = None,
                 time_step_s: float = PHYSICS_TIME_STEP_S, roll_time_step_s: float = ROLL_TIME_STEP_S,
                 solver_iterations: int = 30):
        self.surface = surface
        self.variant = variant
        self.time_step_s = time_step_s
        self.roll_time_step_s = roll_time_step_s
        self.client = p.connect(p.DIRECT)
        self.step_wall_s = 0.0
        self.steps = 0
        cid = self.client
        p.setGravity(0, 0, -9.81, physicsClientId=cid)
        p.setPhysicsEngineParameter(fixedTimeStep=time_step_s, numSolverIterations=solver_iterations,
                                    physicsClientId=cid)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        carpet = p.createVisualShape(
            p.GEOM_BOX, halfExtents=(surface.carpet_length_m / 2, surface.carpet_width_m / 2, 0.0005),
            visualFramePosition=(0, 0, -0.0005), rgbaColor=(0.2, 0.55, 0.25, 1), physicsClientId=cid)
        self.ground = p.createMultiBody(0, plane, carpet, physicsClientId=cid)
        p.changeDynamics(self.ground, -1, lateralFriction=surface.lateral_friction,
                         restitution=surface.restitution, rollingFriction=0.0, spinningFriction=0.0,
                         physicsClientId=cid)
        # the ball: mass and inertia set explicitly, PyBullet's damping switched off
        sphere = p.createCollisionShape(p.GEOM_SPHERE, radius=BALL_RADIUS_M, physicsClientId=cid)
        vis = p.createVisualShape(p.GEOM_SPHERE, radius=BALL_RADIUS_M, rgbaColor=(1, 0.45, 0, 1),
                                  physicsClientId=cid)
        self.ball = p.createMultiBody(BALL_MASS_KG, sphere, vis, basePosition=(0, 0, BALL_RADIUS_M),
                                      physicsClientId=cid)
        inertia = BALL_INERTIA_FACTOR * BALL_MASS_KG * BALL_RADIUS_M**2
        p.changeDynamics(self.ball, -1, localInertiaDiagonal=(inertia,) * 3,
                         lateralFriction=surface.ball_lateral_friction,
                         restitution=surface.ball_restitution, rollingFriction=0.0,
                         spinningFriction=0.0, linearDamping=0.0, angularDamping=0.0,
                         ccdSweptSphereRadius=0.8 * BALL_RADIUS_M, physicsClientId=cid)
        # the robot, from the generated description
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, f"nao_{variant}.urdf")
            with open(path, "w") as f:
                f.write(build_urdf(variant, weld=weld))
            with _quiet_stdout():  # the URDF merger prints its progress on the C stdout
                body = p.loadURDF(path, basePosition=(surface.kick_start_x_m, 0, 0.4),
                                  flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_MERGE_FIXED_LINKS,
                                  physicsClientId=cid)
        self.robot = Robot(cid, body, variant)
        for i in range(-1, p.getNumJoints(body, physicsClientId=cid)):
            p.changeDynamics(body, i, linearDamping=0.0, angularDamping=0.0,
                             physicsClientId=cid)
        for n in self.robot.motors:
            # a hard ceiling well above the motors' speed (which the motor model enforces): Bullet
            # clamps joint speeds without conserving momentum, so the ceiling must never bind
            j = C.JOINT_BY_NAME[n]
            p.changeDynamics(body, self.robot.joint_index[n],
                             maxJointVelocity=JOINT_SPEED_CEILING * j.velocity, jointDamping=0.0,
                             physicsClientId=cid)
        for link in (C.L_FOOT, C.R_FOOT):
            p.changeDynamics(body, self.robot.link_index[link], lateralFriction=C.FOOT_FRICTION,
                             restitution=surface.foot_restitution, physicsClientId=cid)
        self._ball_inertia = inertia
        self._torso_mass = p.getDynamicsInfo(body, -1, physicsClientId=cid)[0]
        self._saved: int | None = None
        self.kick_frame = np.eye(4)

    # --- lifecycle ---------------------------------------------------------------------------
    def save(self) -> None:
        """Remember the current state (robot standing, ball placed) for :meth:`restore`."""
        if self._saved is not None:
            p.removeState(self._saved, physicsClientId=self.client)
        self._saved = p.saveState(physicsClientId=self.client)

    def restore(self) -> None:
        p.restoreState(self._saved, physicsClientId=self.client)
        p.setPhysicsEngineParameter(fixedTimeStep=self.time_step_s, physicsClientId=self.client)
        p.changeDynamics(self.robot.body, -1, mass=self._torso_mass, physicsClientId=self.client)
        self._robot_collisions(True)

    def _robot_collisions(self, on: bool) -> None:
        for i in range(-1, p.getNumJoints(self.robot.body, physicsClientId=self.client)):
            p.setCollisionFilterGroupMask(self.robot.body, i, 1 if on else 0, -1 if on else 0,
                                          physicsClientId=self.client)

    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    # --- stepping ----------------------------------------------------------------------------
    def step(self, dt: float | None = None) -> None:
        """One physics step, with the carpet's rolling resistance applied to the ball first."""
        cid = self.client
        (vx, vy, _), _ = p.getBaseVelocity(self.ball, physicsClientId=cid)
        speed2 = vx * vx + vy * vy
        if speed2 > 1e-8:  # below 0.1 mm/s the ball is at rest
            pos = p.getBasePositionAndOrientation(self.ball, physicsClientId=cid)[0]
            if pos[2] < BALL_RADIUS_M + BALL_ON_CARPET_TOLERANCE_M:  # on the carpet
                # decelerate the ball's translation and its rolling spin together, so that the
                # carpet's friction need not transmit the resistance (exact at any time step)
                speed = math.sqrt(speed2)
                a = min(self.surface.deceleration(speed), speed / (dt or self.time_step_s)) / speed
                f = BALL_MASS_KG * a
                tau = self._ball_inertia * a / BALL_RADIUS_M  # spin axis z x v
                p.applyExternalForce(self.ball, -1, (-f * vx, -f * vy, 0.0), pos, p.WORLD_FRAME,
                                     physicsClientId=cid)
                p.applyExternalTorque(self.ball, -1, (tau * vy, -tau * vx, 0.0), p.WORLD_FRAME,
                                      physicsClientId=cid)
        t0 = time.perf_counter()
        p.stepSimulation(physicsClientId=cid)
        self.step_wall_s += time.perf_counter() - t0
        self.steps += 1

    def freeze_robot(self, *, hold_pose: bool = False) -> None:
        """Take the robot out of the physics: no collisions, motors off, base pinned (mass 0), then
        take longer steps: only the ball is left moving. :meth:`restore` brings the robot back.
        ``hold_pose`` keeps the motors on (the legs keep their pose; for rendering)."""
        self._robot_collisions(False)
        idx = self.robot.motor_indices
        if not hold_pose:  # motors off: three times cheaper steps, the legs go limp
            p.setJointMotorControlArray(self.robot.body, idx, p.VELOCITY_CONTROL,
                                        forces=[0.0] * len(idx), physicsClientId=self.client)
        p.changeDynamics(self.robot.body, -1, mass=0.0, physicsClientId=self.client)
        p.resetBaseVelocity(self.robot.body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)
        p.setPhysicsEngineParameter(fixedTimeStep=self.roll_time_step_s, physicsClientId=self.client)

    # --- domain questions --------------------------------------------------------------------
    def place_ball(self, x: float, y: float) -> None:
        """Put the ball at rest at (x, y) of the kick frame."""
        wx, wy, _ = self.to_world((x, y, BALL_RADIUS_M))
        p.resetBasePositionAndOrientation(self.ball, (wx, wy, BALL_RADIUS_M), (0, 0, 0, 1),
                                          physicsClientId=self.client)
        p.resetBaseVelocity(self.ball, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)

    def roll_ball(self, x: float, y: float, vx: float, vy: float) -> None:
        """Put the ball at (x, y) of the kick frame rolling without slip at (vx, vy) m/s."""
        self.place_ball(x, y)
        R = self.kick_frame[:3, :3]
        v = R @ np.array([vx, vy, 0.0])
        w = np.cross(np.array([0.0, 0.0, 1.0]), v) / BALL_RADIUS_M
        p.resetBaseVelocity(self.ball, v.tolist(), w.tolist(), physicsClientId=self.client)

    def roll_to_rest(self, *, rest_speed_mps: float = 0.005, max_time_s: float = 30.0,
                     on_step=None) -> float:
        """Step (robot frozen, long steps) until the ball rests or leaves the carpet; the time.
        With ``on_step`` (rendering) the frozen robot keeps its pose."""
        self.freeze_robot(hold_pose=on_step is not None)
        t = 0.0
        while t < max_time_s and self.ball_on_carpet():
            self.step(self.roll_time_step_s)
            t += self.roll_time_step_s
            if on_step is not None:
                on_step()
            if self.ball_speed() < rest_speed_mps:
                break
        return t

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
        return (abs(x) <= self.surface.carpet_length_m / 2 and abs(y) <= self.surface.carpet_width_m / 2)

    def foot_touches_ball(self) -> bool:
        return bool(self.robot.links_touching(self.ball) & self.robot.foot_links)

    def robot_touches_ball(self) -> bool:
        return bool(self.robot.links_touching(self.ball))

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
        T[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
        T[:3, 3] = (mid[0], mid[1], 0.0)
        self.kick_frame = T
