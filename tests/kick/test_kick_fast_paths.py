"""The kick's shortcuts: closed-form roll after release, the shared Check Ball / Shift Weight
snapshot, stopping once the robot stands stably; and the batched kinematics behind the planner."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kicksim.outcome.base import KickCommand, KickContext
from kicksim.robot import constants as C
from kicksim.robot import kinematics as K
from kicksim.robot.kick_config import ARM_POSE, KickEngineConfig
from kicksim.robot.kick_engine import ball_clear_of_feet
from kicksim.robot.kick_plan import KickPlanner
from kicksim.sim.surfaces import load_surface, surface_names


# --- pure ------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["competition_carpet", "thick_carpet", "hard_felt"])
def test_closed_form_roll_integrates_the_rolling_model(name):
    s = load_surface(name)
    for v0 in (0.2, 1.0, 2.5):
        t_stop = s.stop_time(v0)
        # the speed at the stop time is zero, the distance there is the rest distance
        a0, c = s.rolling_deceleration_mps2, s.rolling_drag_per_s
        speed_at_stop = (
            v0 - a0 * t_stop if c == 0 else (v0 + a0 / c) * math.exp(-c * t_stop) - a0 / c
        )
        assert speed_at_stop == pytest.approx(0.0, abs=1e-12)
        assert s.roll_distance(v0, t_stop) == pytest.approx(s.rest_distance(v0), rel=1e-12)
        assert s.roll_distance(v0, 10 * t_stop) == pytest.approx(s.rest_distance(v0), rel=1e-12)
        # against a fine explicit integration of dv/dt = -(a0 + c v)
        dt, v, x, t = 1e-4, v0, 0.0, 0.0
        while t < 0.5 * t_stop:
            v -= dt * s.deceleration(v)
            x += dt * v
            t += dt
        assert s.roll_distance(v0, t) == pytest.approx(x, rel=1e-3)


@settings(max_examples=50, deadline=None)
@given(v0=st.floats(0.01, 5.0), rest=st.floats(0.0, 0.009))
def test_stop_time_shrinks_with_the_rest_speed_and_distance_grows_with_time(v0, rest):
    s = load_surface("competition_carpet")
    assert s.stop_time(v0, rest) <= s.stop_time(v0) + 1e-12
    t = s.stop_time(v0)
    assert (
        s.roll_distance(v0, 0.3 * t) < s.roll_distance(v0, 0.6 * t) <= s.rest_distance(v0) + 1e-12
    )


def test_batched_centre_of_mass_equals_the_whole_body_one():
    rng = np.random.default_rng(3)
    for variant in C.VARIANTS:
        ql, qr = rng.uniform(-0.4, 0.4, (6, 6)), rng.uniform(-0.4, 0.4, (6, 6))
        batch = K.legs_centre_of_mass(ql, qr, ARM_POSE, variant)
        for i in range(6):
            angles = dict(ARM_POSE)
            angles.update(zip(C.LEG_JOINTS["left"], ql[i], strict=True))
            angles.update(zip(C.LEG_JOINTS["right"], qr[i], strict=True))
            np.testing.assert_allclose(batch[i], K.centre_of_mass(angles, variant), atol=1e-12)


def test_torso_placement_puts_the_centre_of_mass_over_its_target():
    pl = KickPlanner()
    left = np.array([[0.0, 0.05, 0.0], [0.06, 0.13, 0.025], [-0.03, 0.1, 0.02]])
    right = np.tile([0.0, -0.05, 0.0], (3, 1))
    target = (0.015, -0.045)
    torsos = pl.torsos_for_com(left, right, target, 0.30)
    ql, qr = pl.solve(torsos, left, right, strict=False)
    com = torsos + K.legs_centre_of_mass(ql, qr, ARM_POSE, pl.variant)
    np.testing.assert_allclose(com[:, :2], np.broadcast_to(target, (3, 2)), atol=2e-4)


def test_reach_bound_stops_where_the_leg_stops_reaching():
    pl = KickPlanner()
    stance = np.array([0.0, -0.05, 0.0])
    home = np.array([0.0, 0.05, 0.025])
    far = np.array([0.30, 0.05, 0.025])  # 30 cm ahead: beyond the leg
    com = (0.015, -0.045)
    got = pl._reach("left", stance, home, far, com, 0.30)
    assert home[0] < got[0] < far[0]
    assert pl.reachable("left", stance, got, com, 0.30)
    step = (far - home) / 2**7
    assert not pl.reachable("left", stance, got + step, com, 0.30)


def test_ball_clear_of_feet():
    cfg = KickEngineConfig()
    assert ball_clear_of_feet((0.15, -0.05), cfg)
    assert not ball_clear_of_feet((0.12, -0.05), cfg)  # touching the toe
    assert not ball_clear_of_feet((0.0, 0.0), cfg)  # between the feet: touches both
    assert ball_clear_of_feet((1.0, 0.0), cfg)


# --- physics -----------------------------------------------------------------------------------
@pytest.mark.sim
@pytest.mark.parametrize("name", ["competition_carpet", "thick_carpet", "hard_felt"])
def test_closed_form_roll_matches_the_stepped_roll(name):
    """The released ball's closed-form rest point equals stepping the same ball to rest: within
    0.6 % on the competition carpet and hard felt, 1.5 % on the thick carpet, where the 60 Hz
    steps fall 1.0-1.4 % short of the rolling model (the closed form is its exact solution)."""
    from kicksim.outcome.physics import shared_world

    w = shared_world(name, "v33", KickEngineConfig())
    for v, angle in ((0.4, 0.0), (1.2, 0.3), (1.9, -0.5)):
        vx, vy = v * math.cos(angle), v * math.sin(angle)
        ends = []
        for closed in (False, True):
            w.restore()
            w.roll_ball(0.3, 0.0, vx, vy)
            if closed:
                w.release_ball()
            w.roll_to_rest()
            ends.append(w.ball_position()[:2] - [0.3, 0.0])
        stepped, closed = ends
        tol = 0.015 if name == "thick_carpet" else 0.006
        assert np.linalg.norm(closed) == pytest.approx(np.linalg.norm(stepped), rel=tol)
        if w.surface.rest_distance(v) < 4.5:  # else it stops at the carpet's edge
            assert np.linalg.norm(closed) == pytest.approx(w.surface.rest_distance(v), rel=1e-3)
        assert math.atan2(closed[1], closed[0]) == pytest.approx(
            math.atan2(stepped[1], stepped[0]), abs=0.005
        )
    assert name in surface_names()


@pytest.mark.sim
def test_closed_form_roll_stops_at_the_carpet_edge():
    from kicksim.outcome.physics import shared_world

    w = shared_world("hard_felt", "v33", KickEngineConfig())
    w.restore()
    w.roll_ball(0.3, 0.0, 3.0, 0.0)  # would roll 15 m
    w.release_ball()
    w.roll_to_rest()
    edge = w.surface.carpet_length_m / 2 - w.surface.kick_start_x_m  # kick frame x of the edge
    assert w.ball_position()[0] == pytest.approx(edge, abs=1e-3)  # the feet stand at about -1.6 m


@pytest.fixture(scope="module")
def fast_and_full():
    from kicksim.outcome.physics import PhysicsKickModel

    full = dict(reuse_prefix=False, release_ball=False, stop_when_stable=False)
    paper = (-0.215, 1.824)  # fixed, so the tests do not move when a surface is recalibrated
    return PhysicsKickModel(calibration=paper), PhysicsKickModel(calibration=paper, engine=full)


@pytest.mark.sim
def test_kick_releases_the_ball_and_stops_once_stable(fast_and_full):
    fast, _ = fast_and_full
    r = fast.sample(
        KickCommand(2.0, 0.0, leg="right", interpolation_time_s=0.3),
        KickContext(),
        np.random.default_rng(1),
    )
    ex = fast.last_execution
    assert r.contact and not r.fell
    assert ex.released_at_s is not None and ex.stable_at_s is not None
    assert ex.simulated_s == pytest.approx(ex.stable_at_s)
    # the states not simulated still count: the robot would execute them
    assert r.elapsed_s == pytest.approx(sum(r.state_times_s.values()))
    assert ex.simulated_s <= r.elapsed_s + 1e-9


STABILITY_CASES = [
    (0.5, 0.0, "left"),
    (2.0, -20.0, "right"),
    (3.5, 30.0, "left"),
    (1.0, 10.0, "right"),
    (1.5, -10.0, "left"),
    (3.0, 0.0, "right"),
]


@pytest.mark.sim
def test_no_fall_after_the_robot_stood_stably(fast_and_full):
    """Simulating the whole plan: once the stability test passes, the robot never falls.

    A robot still rocking at the end never passes the test (and then runs the plan to its end);
    the property is checked on the kicks that do. (With the constant-speed swing, which stops
    within 5 % of the Kick state's time, most kicks leave the robot rocking until the plan ends:
    the stop saves less than it did with the cosine swing.)"""
    _, full = fast_and_full
    stable = 0
    for distance, angle, leg in STABILITY_CASES:
        r = full.sample(
            KickCommand(distance, math.radians(angle), leg=leg),
            KickContext(),
            np.random.default_rng(2),
        )
        ex = full.last_execution
        assert ex.released_at_s is None  # the full plan keeps the ball in the simulation
        if ex.stable_at_s is not None:
            stable += 1
            assert not r.fell or ex.fell_at_s < ex.stable_at_s
    assert stable >= 1


@pytest.mark.sim
@pytest.mark.parametrize(
    "distance,angle,leg", [(0.5, 0.0, "right"), (2.0, 20.0, "left"), (3.5, -10.0, "left")]
)
def test_shortcuts_keep_the_kick_outcome(fast_and_full, distance, angle, leg):
    """Same kicks with and without the shortcuts. The simulated kick is sensitive to tiny
    differences of its start (the snapshot starts Align from a restored state), so single
    kicks agree only to the kick's own scatter (heading sd about 2 deg); the means of six kicks
    with a little perception noise must agree."""
    fast, full = fast_and_full
    cmd = KickCommand(distance, math.radians(angle), leg=leg)
    ctx = KickContext(perception_noise_m=0.003)
    a = [fast.sample(cmd, ctx, np.random.default_rng(k)) for k in range(6)]
    b = [full.sample(cmd, ctx, np.random.default_rng(k)) for k in range(6)]
    assert all(r.contact and not r.fell for r in a + b)
    mean = lambda rs, f: sum(f(r) for r in rs) / len(rs)  # noqa: E731
    assert mean(a, lambda r: r.distance_m) == pytest.approx(
        mean(b, lambda r: r.distance_m), rel=0.15
    )
    heading = lambda r: math.degrees(r.heading_rad)  # noqa: E731
    assert mean(a, heading) == pytest.approx(mean(b, heading), abs=2.5)


RESTORE_CASES = [
    (2.0, 0.0, "right", None),
    (1.0, 0.0, "left", None),
    (3.5, -20.0, "right", 0.1),
    (1.5, 20.0, "left", None),
    (0.8, 30.0, "right", None),
    (2.5, -10.0, "left", None),
]


@pytest.mark.sim
def test_a_kick_restored_from_the_snapshot_equals_the_kick_simulated_live():
    """Issue 11: a kick restored from the Check Ball / Shift Weight snapshot and the same kick
    simulated live agree within 3 % in distance, kick by kick (with 1 cm of perception noise,
    each kick after the others, in both orders). They agree to rounding because no collision
    filter is switched between a snapshot and its restore (``World.freeze_robot``); switching
    one drops the robot's contact cache and moved mean distances by up to 10 %."""
    from kicksim.outcome.physics import PhysicsKickModel, shared_world

    paper = (-0.215, 1.824)
    restored = PhysicsKickModel(calibration=paper, engine={"reuse_prefix": True})
    live = PhysicsKickModel(calibration=paper, engine={"reuse_prefix": False})
    ctx = KickContext(perception_noise_m=0.01)

    def steps(model, cmd, rng):
        world = shared_world(model.surface, model.variant, model.config)
        before = world.steps
        r = model.sample(cmd, ctx, rng)
        return r, world.steps - before

    cases = RESTORE_CASES + RESTORE_CASES[::-1]
    for k, (distance, angle, leg, t) in enumerate(cases):
        cmd = KickCommand(distance, math.radians(angle), leg=leg, interpolation_time_s=t)
        a, n_restored = steps(restored, cmd, np.random.default_rng([11, k]))
        b, n_live = steps(live, cmd, np.random.default_rng([11, k]))
        assert n_restored <= n_live - 150  # the 200 steps of the prefix were not simulated
        assert a.contact and b.contact
        assert a.distance_m == pytest.approx(b.distance_m, rel=0.03)
        assert a.heading_rad == pytest.approx(b.heading_rad, abs=math.radians(0.5))


@pytest.mark.sim
def test_snapshot_replay_does_not_depend_on_the_kicks_before(fast_and_full):
    fast, _ = fast_and_full
    cmd = KickCommand(1.5, math.radians(-15), leg="right")
    first = fast.sample(cmd, KickContext(), np.random.default_rng(4))
    fast.sample(
        KickCommand(3.0, math.radians(25), leg="left"), KickContext(), np.random.default_rng(4)
    )
    fast.sample(KickCommand(0.6, 0.0, leg="right"), KickContext(), np.random.default_rng(4))
    again = fast.sample(cmd, KickContext(), np.random.default_rng(4))
    assert (first.rest_dx_m, first.rest_dy_m) == (again.rest_dx_m, again.rest_dy_m)


# --- aim correction (pure) ---------------------------------------------------------------------
@pytest.mark.parametrize("leg,heading_deg", [("right", 0.0), ("left", 0.0), ("left", -10.0)])
def test_aim_correction_centres_the_planned_toe_on_the_ball(leg, heading_deg):
    """A saturated swing's capped path meets the ball off the line; the corrected plan's path
    meets it centred (to a fraction of the uncorrected miss); slow swings move at most 1 mm."""
    from kicksim.robot.kick_config import default_ball_position

    h = math.radians(heading_deg)
    # joint-by-joint capping throughout (the engine's default slows a too-fast swing as a whole
    # up to the ball instead, which keeps it on its line: see the next test)
    cfg = KickEngineConfig(kick_sync_until_fraction=0.0, kick_ramp_fraction=None)
    ball = default_ball_position(cfg, leg, h)
    raw = KickPlanner(cfg.with_options(aim_correction=False)).plan(ball, h, leg, 0.07)
    fixed = KickPlanner(cfg).plan(ball, h, leg, 0.07)
    pl = KickPlanner(cfg)
    miss_raw, miss_fixed = pl.contact_offset(raw, ball), pl.contact_offset(fixed, ball)
    assert abs(miss_raw) > 1e-3  # about 2-4 mm at the joints' speed limit
    assert abs(miss_fixed) < 0.3 * abs(miss_raw)
    assert fixed.aim_offset_m == pytest.approx(-miss_raw)
    np.testing.assert_array_equal(fixed.ball_estimate, ball)
    slow = KickPlanner(cfg).plan(ball, h, leg, 0.45)
    assert abs(slow.aim_offset_m) < 1e-3
    if heading_deg == 0.0:
        assert slow.aim_offset_m == 0.0  # the straight slow swing is on its line


@pytest.mark.parametrize("leg,heading_deg", [("right", 0.0), ("left", 0.0), ("left", -10.0)])
def test_default_fast_swing_meets_the_ball_centred_without_correction(leg, heading_deg):
    """Slowed as a whole up to the ball, a too-fast swing keeps its planned path there: the
    uncorrected toe already meets the ball within 1 mm of its centre."""
    from kicksim.robot.kick_config import default_ball_position

    h = math.radians(heading_deg)
    cfg = KickEngineConfig()
    ball = default_ball_position(cfg, leg, h)
    raw = KickPlanner(cfg.with_options(aim_correction=False)).plan(ball, h, leg, 0.07)
    assert abs(KickPlanner(cfg).contact_offset(raw, ball)) < 1e-3


@pytest.mark.sim
def test_hovering_toe_contacts_left_out_of_the_solver_change_no_stance():
    """``robot_contact_processing_threshold_m`` (1 mm) keeps the toe cylinders' points, which
    hover 2.4-2.7 mm above the carpet, out of the solver: the stance is Bullet's default one, so
    the swing foot reaches its Align point as closely and the kick goes as far."""
    from kicksim.outcome.physics import PhysicsKickModel
    from kicksim.robot.kick_config import kick_point_offset

    def kick(threshold):
        model = PhysicsKickModel(
            calibration=(-0.215, 1.824),
            engine={"robot_contact_processing_threshold_m": threshold},
        )
        r = model.sample(
            KickCommand(1.0, 0.0, leg="right", interpolation_time_s=0.4),
            KickContext(),
            np.random.default_rng(1),
        )
        plan, ex = model.last_plan, model.last_execution
        T = ex.swing_sole_at_end["align"]
        point = T[:2, 3] + T[:2, :2] @ kick_point_offset(plan.leg, plan.heading_rad)
        return r.distance_m, 1000 * float(np.linalg.norm(point - plan.align_point))

    (d_all, e_all), (d_1mm, e_1mm) = kick(None), kick(0.001)
    assert KickEngineConfig().robot_contact_processing_threshold_m == 0.001
    assert d_1mm == pytest.approx(d_all, rel=0.02) and e_1mm == pytest.approx(e_all, abs=0.2)
