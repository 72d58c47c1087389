"""Kick engine planning (Table I, Section II-B/C): pure, no physics."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kicksim.outcome.base import interpolation_time_for
from kicksim.robot import constants as C
from kicksim.robot import kinematics as K
from kicksim.robot.kick_config import (
    CONTROL_PERIOD_S,
    STATES,
    KickEngineConfig,
    choose_leg,
    default_ball_position,
    estimate_ball,
    heading_in_envelope,
    kick_point_offset,
    line_targets,
)
from kicksim.robot.kick_plan import KickPlanner

TABLE_I = (
    "check_ball",
    "shift_weight",
    "align",
    "kick",
    "move_foot_back",
    "place_foot_down",
    "shift_weight_back",
)


@pytest.fixture(scope="module")
def planner():
    return KickPlanner()


def test_states_follow_table_i(planner):
    assert STATES == TABLE_I
    cfg = planner.config
    plan = planner.plan(default_ball_position(cfg, "right", 0.0), 0.0, "right", 0.3)
    assert [s.name for s in plan.states] == list(TABLE_I)
    durations = cfg.state_durations(0.3)
    for s in plan.states:
        assert len(s.targets) * CONTROL_PERIOD_S == pytest.approx(durations[s.name], abs=0.0101)


def test_interpolation_time_matches_the_paper_and_clamps():
    assert interpolation_time_for(0.5) == pytest.approx(-0.215 * math.log(500) + 1.824)
    assert interpolation_time_for(0.5) == pytest.approx(0.488, abs=1e-3)
    assert interpolation_time_for(3.5) == pytest.approx(0.070, abs=1e-3)
    assert interpolation_time_for(0.3) == 0.5  # longer than 0.5 s: clamped
    assert interpolation_time_for(20.0) == 0.05  # shorter than 0.05 s: clamped


@pytest.mark.parametrize(
    "leg,heading_deg",
    [("right", 0), ("left", 0), ("right", -30), ("left", 30), ("right", 10), ("left", -10)],
)
def test_align_and_kick_points_lie_on_the_kick_line(leg, heading_deg):
    cfg = KickEngineConfig()
    h = math.radians(heading_deg)
    ball = default_ball_position(cfg, leg, h)
    align_sole, kick_sole, align_pt, kick_pt = line_targets(cfg, leg, ball, h)
    u = np.array([math.cos(h), math.sin(h)])
    np.testing.assert_allclose(align_pt, ball - 0.08 * u, atol=1e-12)
    np.testing.assert_allclose(kick_pt, ball + 0.04 * u, atol=1e-12)
    # the default ball keeps the whole line inside the side and forward bounds
    np.testing.assert_allclose(align_sole + kick_point_offset(leg, h), align_pt, atol=1e-9)
    np.testing.assert_allclose(kick_sole + kick_point_offset(leg, h), kick_pt, atol=1e-9)


def test_side_bound_keeps_the_swing_foot_off_the_stance_foot():
    cfg = KickEngineConfig()
    ball = np.array([0.15, 0.0])  # between the feet: the right foot would have to cross over
    align_sole, kick_sole, _, _ = line_targets(cfg, "right", ball, math.radians(-30))
    stance_y = cfg.foot_spacing_m / 2
    for sole in (align_sole, kick_sole):
        assert stance_y - sole[1] >= cfg.swing_side_min_m - 1e-12
        # the two sole boxes do not overlap
        assert (stance_y + C.SOLE_OUTBOARD_Y - C.SOLE_WIDTH / 2) > (
            sole[1] - C.SOLE_OUTBOARD_Y + C.SOLE_WIDTH / 2
        )
    far = line_targets(cfg, "right", np.array([0.40, -0.05]), 0.0)[1]
    assert far[0] <= cfg.swing_x_max_m + 1e-12


def test_plan_is_bounded_when_the_ball_is_out_of_reach(planner):
    plan = planner.plan(np.array([0.40, -0.06]), 0.0, "right", 0.3)
    assert plan.bounded
    exact = planner.plan(default_ball_position(planner.config, "right", 0.0), 0.0, "right", 0.3)
    assert not exact.bounded


def test_planned_joint_targets_respect_limits_and_speeds(planner):
    cfg = planner.config
    plan = planner.plan(
        default_ball_position(cfg, "left", math.radians(20)), math.radians(20), "left", 0.05
    )
    q = np.vstack([s.targets for s in plan.states])
    names = C.LEG_JOINTS["left"] + C.LEG_JOINTS["right"]
    lo = np.array([C.JOINT_BY_NAME[n].lower for n in names])
    hi = np.array([C.JOINT_BY_NAME[n].upper for n in names])
    vmax = np.array([C.JOINT_BY_NAME[n].velocity for n in names])
    assert np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12)
    assert np.all(np.abs(np.diff(q, axis=0)) <= vmax * CONTROL_PERIOD_S + 1e-12)
    np.testing.assert_allclose(q[:, 0], q[:, 6])  # one HipYawPitch motor


def test_fast_swing_saturates_at_the_joint_speed(planner):
    """Joint targets never turn faster than the no-load speeds: a swing commanded faster than the
    joints can go ends up no faster (the paper: below 0.05 s the time made no difference)."""
    cfg = planner.config
    ball = default_ball_position(cfg, "right", 0.0)
    names = C.LEG_JOINTS["left"] + C.LEG_JOINTS["right"]
    vmax = np.array([C.JOINT_BY_NAME[n].velocity for n in names])

    def kick_targets(t, **opts):
        p = KickPlanner(cfg.with_options(**opts)) if opts else planner
        return p.plan(ball, 0.0, "right", t).states[3]

    def peak(state):
        return (np.abs(np.diff(state.targets, axis=0)).max(axis=0) / CONTROL_PERIOD_S / vmax).max()

    assert peak(kick_targets(0.03)) == pytest.approx(1.0)
    assert peak(kick_targets(0.45)) < 1.0
    # a 0.02 s and a 0.01 s swing reach the end of the line equally late: the Kick state lasts
    # as long as the joints need, and the same for both (without the aim correction, which
    # shifts each line by its own planned miss)
    q2 = kick_targets(0.02, aim_correction=False).targets
    q1 = kick_targets(0.01, aim_correction=False).targets
    assert len(q1) > 2 and abs(len(q2) - len(q1)) <= 3
    np.testing.assert_allclose(q2[-1], q1[-1], atol=1e-9)
    slow = kick_targets(0.45).targets
    np.testing.assert_allclose(q2[-1], slow[-1], atol=1e-9)
    # synchronized: the whole path slows down, the foot stays on its line
    sync = kick_targets(0.02, synchronized_speed_limit=True)
    assert sync.motion_s > 0.02 and peak(sync) == pytest.approx(1.0, abs=0.03)


def test_shift_weight_puts_the_centre_of_mass_over_the_stance_foot(planner):
    cfg = planner.config
    plan = planner.plan(default_ball_position(cfg, "right", 0.0), 0.0, "right", 0.3)
    q = plan.states[1].targets[-1]
    from kicksim.robot.kick_config import ARM_POSE

    angles = dict(ARM_POSE)
    angles.update(zip(C.LEG_JOINTS["left"] + C.LEG_JOINTS["right"], q, strict=True))
    com = K.centre_of_mass(angles)
    stance = K.leg_fk(q[:6], "left")[:3, 3]  # the left sole in the torso frame
    assert com[0] - stance[0] == pytest.approx(cfg.com_forward_m, abs=2e-3)
    assert com[1] - stance[1] == pytest.approx(-cfg.com_inward_m, abs=2e-3)


def test_check_ball_estimate_noise_and_head_offset():
    true = np.array([0.15, -0.05])
    rng = np.random.default_rng(0)
    np.testing.assert_allclose(estimate_ball(true, noise_m=0.0), true)
    biased = estimate_ball(
        true, noise_m=0.0, head_offset_m=(0.02, -0.01), correct_head_offset=False
    )
    np.testing.assert_allclose(biased, true + [0.02, -0.01])
    corrected = estimate_ball(
        true, noise_m=0.0, head_offset_m=(0.02, -0.01), correct_head_offset=True
    )
    np.testing.assert_allclose(corrected, true)
    draws = np.array([estimate_ball(true, noise_m=0.01, rng=rng) for _ in range(2000)])
    assert draws.std(axis=0) == pytest.approx([0.01, 0.01], rel=0.1)
    with pytest.raises(ValueError):
        estimate_ball(true, noise_m=0.01)


@settings(max_examples=100, deadline=None)
@given(heading=st.floats(-30, 30), ball_y=st.one_of(st.none(), st.floats(-0.2, 0.2)))
def test_leg_choice_keeps_the_heading_in_the_envelope(heading, ball_y):
    leg = choose_leg(math.radians(heading), ball_y)
    assert heading_in_envelope(math.radians(heading), leg)


def test_envelope_is_10_inside_30_outside():
    assert heading_in_envelope(math.radians(30), "left") and heading_in_envelope(
        math.radians(-10), "left"
    )
    assert not heading_in_envelope(math.radians(-15), "left")
    assert heading_in_envelope(math.radians(-30), "right") and not heading_in_envelope(
        math.radians(12), "right"
    )


def test_config_rejects_unknown_options():
    with pytest.raises(ValueError, match="unknown"):
        KickEngineConfig().with_options(shift_wieght_s=1.0)


def _swing_path(planner, q, leg):
    """Swing sole positions (kick frame) of the joint targets ``q``, the stance foot fixed."""
    other_leg = "right" if leg == "left" else "left"
    lo, so = (0, 6) if leg == "left" else (6, 0)
    stance = np.array([0.0, (-1 if leg == "left" else 1) * planner.config.foot_spacing_m / 2, 0.0])
    return (
        stance
        - K.leg_fk(q[:, so : so + 6], other_leg)[:, :3, 3]
        + K.leg_fk(q[:, lo : lo + 6], leg)[:, :3, 3]
    )


@pytest.mark.parametrize("leg,heading_deg", [("left", 10.0), ("right", -10.0), ("left", -10.0)])
def test_speed_capped_swing_stays_on_the_kick_line(leg, heading_deg):
    """Joint-by-joint capping (no slowing of the swing as a whole, cosine profile): with the
    joints' speed caps binding (a 0.07 s swing), the line correction keeps the planned foot path
    at least as close to the line as capping alone."""
    h = math.radians(heading_deg)

    def max_off_line_mm(keep):
        p = KickPlanner(
            KickEngineConfig(
                keep_kick_line=keep, kick_sync_until_fraction=0.0, kick_ramp_fraction=None
            )
        )
        ball = default_ball_position(p.config, leg, h)
        plan = p.plan(ball, h, leg, 0.07)
        swing = _swing_path(p, plan.states[3].targets, leg)
        a, b = plan.states[2].swing_sole_end[:2], plan.states[3].swing_sole_end[:2]
        d = (b - a) / np.linalg.norm(b - a)
        rel = swing[:, :2] - a
        return 1000 * np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0]).max()

    kept, bent = max_off_line_mm(True), max_off_line_mm(False)
    assert kept < 7.0 and kept <= bent


@pytest.mark.parametrize(
    "leg,heading_deg", [("left", 10.0), ("right", -10.0), ("left", -10.0), ("right", 0.0)]
)
def test_too_fast_swing_is_slowed_as_a_whole_up_to_the_ball(leg, heading_deg):
    """Default engine: a 0.07 s swing is too fast for the joints; up to half-way along the line
    (past the ball's first contact) it keeps the planned path, so the toe meets the ball on the
    line, and no joint there is asked for more than its speed."""
    h = math.radians(heading_deg)
    p = KickPlanner(KickEngineConfig())
    ball = default_ball_position(p.config, leg, h)
    plan = p.plan(ball, h, leg, 0.07)
    kick = plan.states[3]
    assert kick.motion_s > 0.15  # slowed down
    q = np.vstack([plan.states[2].targets[-1], kick.targets])
    swing = _swing_path(p, q, leg)
    a, b = plan.states[2].swing_sole_end[:2], plan.states[3].swing_sole_end[:2]
    d = (b - a) / np.linalg.norm(b - a)
    rel = swing[:, :2] - a
    along = rel @ d / np.linalg.norm(b - a)
    first_half = along <= 0.5
    off = np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0])[first_half]
    assert 1000 * off.max() < 3.0  # mm; the Align end may sit up to 3 mm off (inside kicks)
    from kicksim.robot.kick_config import CONTROL_PERIOD_S
    from kicksim.robot.kick_plan import LEG_SPEED_LIMITS_RAD_S

    speed = np.abs(np.diff(q, axis=0))[first_half[1:]] / CONTROL_PERIOD_S
    assert (speed <= LEG_SPEED_LIMITS_RAD_S * (1 + 1e-6)).all()


def test_a_plan_does_not_depend_on_the_plans_before_it():
    """The planner's caches answer only for exactly the same inputs: a plan made after one for a
    ball estimate 0.3 um away is bit-identical to the same plan from a fresh planner (a cache key
    rounded to 1e-6 once reused the other ball's torsos, so a kick depended on the kicks before
    it and on how a sweep was split among workers)."""
    cfg = KickEngineConfig()
    ball = np.asarray(default_ball_position(cfg, "left", 0.0)) + np.array([0.01, -0.004])
    after = KickPlanner(cfg)
    after.plan(ball + 3e-7, 0.0, "left", 0.3)
    fresh = KickPlanner(cfg).plan(ball, 0.0, "left", 0.3)
    again = after.plan(ball, 0.0, "left", 0.3)
    assert [st.name for st in again.states] == [st.name for st in fresh.states]
    for a, b in zip(again.states, fresh.states, strict=True):
        assert a.targets.tobytes() == b.targets.tobytes(), a.name
