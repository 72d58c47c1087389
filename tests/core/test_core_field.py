"""The SPL 2010 field model against the reference numbers (shared/reference/spl2010.md)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from kicksim.core.field import BALL_RADIUS_M, Field, FieldSpec

F = Field()
R = BALL_RADIUS_M


def test_dimensions_from_reference():
    assert F.half_length == 3.0 and F.half_width == 2.0
    assert F.outer_half_length == pytest.approx(3.025)
    assert F.carpet_half_length == pytest.approx(3.7) and F.carpet_half_width == pytest.approx(2.7)
    assert F.penalty_cross_x == pytest.approx(1.2)
    assert F.throw_in_y == pytest.approx(1.6)


def test_goal_width_readings():
    clear = Field(FieldSpec(goal_width_reading="clear"))
    centres = Field(FieldSpec(goal_width_reading="post_centres"))
    assert clear.post_inner_y == pytest.approx(0.70)  # 1.40 m clear between the posts
    assert clear.post_centre_y == pytest.approx(0.75)
    assert centres.post_centre_y == pytest.approx(0.70)
    assert centres.post_inner_y == pytest.approx(0.65)
    with pytest.raises(ValueError):
        FieldSpec(goal_width_reading="wide")


def test_ball_out_only_when_completely_beyond_the_outer_line_edge():
    edge = F.outer_half_width
    assert F.ball_out(0.0, edge + R - 1e-6) is None  # still touching the line
    assert F.ball_out(0.0, edge + R + 1e-6) == "side_left"
    assert F.ball_out(1.0, -(edge + R + 0.1)) == "side_right"
    assert F.ball_out(F.outer_half_length + R + 0.01, 1.5) == "end_opponent"
    assert F.ball_out(-(F.outer_half_length + R + 0.01), 1.5) == "end_own"


def test_goal_needs_the_whole_ball_over_the_line_between_the_posts():
    x_in = F.outer_half_length + R + 0.01
    assert F.goal_scored(x_in, 0.0) == "opponent"
    assert F.goal_scored(F.outer_half_length + R - 0.005, 0.0) is None  # not whole ball over
    assert F.goal_scored(x_in, F.post_inner_y + 0.01) is None  # outside the posts
    assert F.goal_scored(-x_in, 0.2) == "own"


def test_first_out_crossing_finds_the_first_line():
    line, x, y = F.first_out_crossing(2.0, 1.5, 4.0, 3.5)  # diagonal towards the corner
    assert line == "end_opponent" or line == "side_left"
    line, x, y = F.first_out_crossing(0.0, 0.0, 0.0, 3.0)
    assert line == "side_left" and y == pytest.approx(F.outer_half_width + R) and x == 0.0
    assert F.first_out_crossing(0.0, 0.0, 1.0, 1.0) is None


def test_out_placement_rules():
    # end line of the opponent goal: midfield or 1 m behind the robot, whichever is worse
    p = F.place_out_ball("end_opponent", 3.1, 0.9, kicker_x=2.5)
    assert (p.x, p.y) == (pytest.approx(0.0), pytest.approx(1.6))
    p = F.place_out_ball("end_opponent", 3.1, -0.9, kicker_x=0.5)
    assert (p.x, p.y) == (pytest.approx(-0.5), pytest.approx(-1.6))
    # side line: throw-in line, 1 m back towards the kicker's own goal, clamped to [-2, 2]
    p = F.place_out_ball("side_left", 1.0, 2.1, kicker_x=0.0)
    assert (p.x, p.y) == (pytest.approx(0.0), pytest.approx(1.6))
    p = F.place_out_ball("side_right", -2.5, -2.1, kicker_x=0.0)
    assert p.x == pytest.approx(-2.0)
    p = F.place_out_ball("end_own", -3.1, 0.5, kicker_x=-2.0)
    assert p.x == pytest.approx(-2.0)


def test_landmarks_include_posts_crosses_and_intersections():
    lms = F.landmarks()
    kinds = {lm.kind for lm in lms}
    assert {"goal_post", "penalty_cross", "corner_L", "junction_T", "cross_X"} <= kinds
    posts = [lm for lm in lms if lm.kind == "goal_post"]
    assert len(posts) == 4 and all(lm.goal in ("opponent", "own") for lm in posts)
    assert len({lm.name for lm in lms}) == len(lms)


def test_penalty_area_and_centre_circle():
    assert F.in_penalty_area(-2.8, 0.0, "own") and not F.in_penalty_area(-2.3, 0.0, "own")
    assert F.in_penalty_area(2.7, 1.0, "opponent") and not F.in_penalty_area(2.7, 1.2, "opponent")
    assert F.in_centre_circle(0.5, 0.3) and not F.in_centre_circle(0.6, 0.3)


@given(st.floats(-3.5, 3.5), st.floats(-2.5, 2.5))
def test_field_queries_are_mirror_symmetric_in_y(x, y):
    assert F.inside_field(x, y) == F.inside_field(x, -y)
    assert (F.goal_scored(x, y) is None) == (F.goal_scored(x, -y) is None)
    a, b = F.ball_out(x, y), F.ball_out(x, -y)
    mirror = {"side_left": "side_right", "side_right": "side_left"}
    assert b == mirror.get(a, a)


@given(st.floats(-3.0, 3.0), st.floats(-2.0, 2.0), st.floats(0, 2 * math.pi), st.floats(0.1, 6.0))
def test_crossing_point_lies_on_the_segment_at_the_out_boundary(x, y, h, d):
    x1, y1 = x + d * math.cos(h), y + d * math.sin(h)
    hit = F.first_out_crossing(x, y, x1, y1)
    if hit is None:
        assert F.ball_out(x1, y1) is None
    else:
        _, cx, cy = hit
        assert min(x, x1) - 1e-9 <= cx <= max(x, x1) + 1e-9
        on_x = abs(abs(cx) - (F.outer_half_length + R)) < 1e-9
        on_y = abs(abs(cy) - (F.outer_half_width + R)) < 1e-9
        assert on_x or on_y
