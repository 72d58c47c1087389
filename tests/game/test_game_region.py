"""Each kick-region rule against hand-computed geometry (SPL 2010 field, default parameters).

Field numbers used below: goal line x = 3.0, side lines |y| = 2.0, post centres |y| = 0.75, inner
post edges |y| = 0.70, ball radius 0.0325 (so the ball is wholly in the goal past x = 3.0575 and
wholly between the posts at |y| <= 0.6675). Defaults: edge buffer 0.30, post angle 30 deg,
opening angle 30 deg (tan = 0.57735), shooting radius 1.2, own goal radius 1.0, opponent radius
0.15, front buffer 0.20, memory 6 s.
"""

from __future__ import annotations

import math

import pytest

from kicksim.core.belief import OpponentEstimate
from kicksim.core.region import (
    EDGE_BUFFER,
    OPENING_ANGLE,
    OPPONENT,
    OUT_OF_REGION,
    OWN_GOAL,
    POST_ANGLE,
    SHOOTING_RADIUS,
    KickRegion,
    RegionParams,
)

R = KickRegion()


def test_defaults_and_config_round_trip():
    p = RegionParams()
    cfg = p.to_config()
    assert cfg["post_angle_deg"] == pytest.approx(30.0)
    assert cfg["opponent_front_buffer_m"] == 0.20 and cfg["opponent_memory_s"] == 6.0
    assert RegionParams.from_config(cfg) == p
    with pytest.raises(KeyError, match="edge_bufer_m"):
        RegionParams.from_config({"edge_bufer_m": 0.3})
    with pytest.raises(ValueError):
        RegionParams(edge_buffer_m=-0.1)


def test_plain_forward_kick_is_valid():
    assert R.check(0.0, 0.0, 1.0, 0.0) is None


@pytest.mark.parametrize(
    "px, py, reason",
    [
        (1.0, 1.65, None),  # 0.05 inside the 1.70 edge-buffer line
        (1.0, 1.75, EDGE_BUFFER),  # in the 0.30 band inside the side line
        (1.0, -1.75, EDGE_BUFFER),
        (1.0, 2.10, OUT_OF_REGION),  # beyond the side line
    ],
)
def test_edge_buffer_and_side_line(px, py, reason):
    assert R.check(0.0, 0.0, px, py) == reason


def test_edge_buffer_width_is_the_parameter():
    wide = KickRegion(RegionParams(edge_buffer_m=0.5))
    assert wide.check(0.0, 0.0, 1.0, 1.55) == EDGE_BUFFER  # 1.55 > 2.0 - 0.5
    assert wide.check(0.0, 0.0, 1.0, 1.45) is None


def test_post_angle_funnel():
    # at x = 2.8 the funnel's half width is 0.75 + (3.0 - 2.8) tan 30 = 0.8655
    assert R.funnel_half_width(2.8) == pytest.approx(0.75 + 0.2 * math.tan(math.radians(30)))
    assert R.check(1.5, 0.0, 2.8, 0.85) is None
    assert R.check(1.5, 0.0, 2.8, 0.90) == POST_ANGLE
    assert R.check(1.5, 0.0, 2.8, -0.90) == POST_ANGLE
    # a steeper (smaller) post angle narrows the funnel further from the goal
    steep = KickRegion(RegionParams(post_angle_rad=math.radians(10)))
    # at x = 1.0: 0.75 + 2.0 tan 10 = 1.1027
    assert steep.check(0.0, 0.0, 1.0, 1.05) is None
    assert steep.check(0.0, 0.0, 1.0, 1.15) == POST_ANGLE


def test_opening_angle():
    # from the ball at the origin a landing point (0.5, 1.0) rises atan(0.5) = 26.6 deg < 30
    assert R.check(0.0, 0.0, 0.5, 1.0) == OPENING_ANGLE
    assert R.check(0.0, 0.0, 0.6, 1.0) is None  # 31.0 deg
    assert R.check(0.0, 0.0, -0.5, 0.0) == OPENING_ANGLE  # backwards
    flat = KickRegion(RegionParams(opening_angle_rad=0.0))
    assert flat.check(0.0, 0.0, 0.0, 1.0) is None  # sideways is enough at 0 deg


def test_shooting_radius_only_the_goal_is_valid():
    bx, by = 2.2, 0.3  # 0.854 m from the goal centre (3, 0): inside the 1.2 m shooting radius
    assert R.in_shooting_radius(bx, by)
    assert R.check(bx, by, 2.8, 0.5) == SHOOTING_RADIUS  # a pass inside the field
    assert R.check(bx, by, 4.0, 0.3) is None  # into the goal: crosses x = 3 at y = 0.3
    # crosses the goal line at y = 0.3 + (0.8 / 1.8) * 1.2 = 0.833 > 0.6675: beside the post
    assert R.check(bx, by, 4.0, 1.5) == SHOOTING_RADIUS
    # outside the shooting radius the same pass is fine
    assert not R.in_shooting_radius(1.5, 0.0)
    assert R.check(1.5, 0.0, 2.5, 0.3) is None


def test_goal_crossing_needs_the_whole_ball_between_the_posts():
    # from (1, 0), a kick to (4, 2 * 0.66) crosses x = 3 at y = 0.66 (< 0.6675): goal
    assert R.enters_goal(1.0, 0.0, 4.0, 0.99)
    # to (4, 1.02) it crosses at y = 0.68 (> 0.6675): hits the post side, out
    assert not R.enters_goal(1.0, 0.0, 4.0, 1.02)
    assert R.check(1.0, 0.0, 4.0, 1.02) == OUT_OF_REGION
    # short of the goal line the ball does not enter the goal
    assert not R.enters_goal(1.0, 0.0, 3.05, 0.0)


def test_own_goal_semicircle():
    # ball in front of the own goal, kicked diagonally forward, ends at (-2.3, 0.0): 0.7 m from
    # the own goal centre (-3, 0) < 1.0
    assert R.check(-2.9, -0.6, -2.3, 0.0) == OWN_GOAL
    assert R.check(-2.9, -0.6, -1.8, 0.5) is None  # 1.31 m away
    none = KickRegion(RegionParams(own_goal_radius_m=0.0))
    assert none.check(-2.9, -0.6, -2.3, 0.0) is None


def test_opponent_shadow_behind_and_front_buffer():
    opp = [(1.0, 0.0)]  # 1 m ahead; its 0.15 m disc subtends asin(0.15) = 8.63 deg
    assert R.check(0.0, 0.0, 2.0, 0.2, opp) == OPPONENT  # 5.7 deg off, behind it
    assert R.check(0.0, 0.0, 2.0, 0.4, opp) is None  # 11.3 deg off
    assert R.check(0.0, 0.0, 0.85, 0.0, opp) == OPPONENT  # 0.15 m in front: within 0.20
    assert R.check(0.0, 0.0, 0.75, 0.0, opp) is None  # 0.25 m in front
    # an opponent behind the ball shadows nothing ahead
    assert R.check(0.0, 0.0, 2.0, 0.0, [(-1.0, 0.0)]) is None


def test_opponent_memory_six_seconds():
    seen = [OpponentEstimate(1.0, 0.0, seen_at_s=10.0)]
    assert R.active_opponents(seen, 16.0) == [(1.0, 0.0)]
    assert R.active_opponents(seen, 16.01) == []


def test_corner_behaviour_adds_area_in_front_of_goal():
    bx, by = 2.6, 1.5  # 0.4 m from the end line; the funnel there is 0.98 wide: a corner
    assert not R.in_shooting_radius(bx, by)
    assert R.in_corner(bx, by)
    # back towards the front of the goal: fails the opening angle, but lies in the corner area
    assert R.check(bx, by, 2.5, 0.3) is None
    plain = KickRegion(RegionParams(corner_behaviour=False))
    assert plain.check(bx, by, 2.5, 0.3) == OPENING_ANGLE
    # the extra area is only in front of the goal
    assert R.check(bx, by, 1.5, 0.3) == OPENING_ANGLE


def test_gaps_with_an_opponent_between_the_posts():
    bx, by = 1.0, 0.0
    keeper = (2.85, -0.1)
    g = R.gaps(bx, by, [keeper])
    left = math.atan2(0.75, 3.05 - 1.0)
    right = -left
    opp = math.atan2(-0.1, 1.85)
    assert g.left_post_bearing == pytest.approx(left)
    assert g.right_post_bearing == pytest.approx(right)
    assert g.opponent_bearing == pytest.approx(opp)
    assert g.large_gap == pytest.approx(left - opp)
    assert g.small_gap == pytest.approx(opp - right)
    assert g.large_side == "left"
    assert g.large_heading == pytest.approx(0.5 * (left + opp))
    assert g.small_heading == pytest.approx(0.5 * (opp + right))


def test_gaps_without_opponent_aim_inside_the_near_post():
    g = R.gaps(1.0, 0.5, [])
    assert g.opponent_bearing is None
    # the near post is the left one; aim 0.10 inside its inner edge (y = 0.60) on the goal line
    assert g.large_heading == pytest.approx(math.atan2(0.60 - 0.5, 2.0))
    assert g.small_heading == pytest.approx(math.atan2(-0.5, 2.0))  # the goal centre
    g = R.gaps(1.0, -0.5, [(0.0, 0.0), (2.0, 1.9)])  # opponents not between the posts
    assert g.opponent_bearing is None and g.large_side == "right"
    assert g.large_heading == pytest.approx(math.atan2(-0.60 + 0.5, 2.0))


def test_arc_check_finds_an_opponent_between_two_valid_ends():
    # a keeper 2.35 m away subtends 3.66 deg; landing points at +-5 deg pass either side of it
    bx, by, d, r = 0.5, 0.0, 3.5, math.radians(5.0)
    keeper = [(2.85, 0.0)]
    for s in (1, -1):
        a = s * r
        assert R.check(bx, by, bx + d * math.cos(a), by + d * math.sin(a), keeper) is None
    assert R.arc_reason(bx, by, d, 0.0, r, keeper) == OPPONENT
    assert R.arc_reason(bx, by, d, 0.0, r, []) is None
