"""The episode loop's fast paths give the same answers as the plain ones.

first_valid_kick against evaluate_kicks, decide()'s deferred Decision against evaluate(), the
blocked random draws against one draw per call, and the per-worker episode cache against a
fresh episode per trial.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kicksim.core.belief import OpponentEstimate, PoseBelief
from kicksim.core.field import Field
from kicksim.core.geometry import Pose2D
from kicksim.core.region import KickRegion
from kicksim.kinds.game import KIND
from kicksim.scenarios.game import run_trial, worker_init
from kicksim.scenarios.perception import BufferedDraws, GeneratorDraws, Perception
from kicksim.strategies.base import Circle, Kick, Observation, Step
from kicksim.strategies.candidates import evaluate_kicks, first_valid_kick
from kicksim.strategies.game import BestValidKick, FirstValidKick
from kicksim.toolkit.seeding import streams_for

REGION = KickRegion()


@settings(max_examples=300, deadline=None)
@given(
    bx=st.floats(-3.2, 3.2),
    by=st.floats(-2.2, 2.2),
    theta=st.floats(-math.pi, math.pi),
    r=st.floats(0.0, 0.6),
    arc=st.booleans(),
    opps=st.lists(st.tuples(st.floats(-3.0, 3.0), st.floats(-2.0, 2.0)), max_size=3),
)
def test_first_valid_kick_is_the_first_valid_candidate(bx, by, theta, r, opps, arc):
    cands, _ = evaluate_kicks(REGION, bx, by, theta, r, tuple(opps), first_only=True, arc=arc)
    valid = [c.index for c in cands if c.valid]
    expected = valid[0] if valid else None
    assert first_valid_kick(REGION, bx, by, theta, r, tuple(opps), arc=arc) == expected


def _obs(ball, robot, sigma_deg, opponents, t=0.0):
    s = math.radians(sigma_deg)
    belief = PoseBelief(robot[0], robot[1], robot[2], np.diag([0.0, 0.0, s * s]))
    return Observation(t, belief, ball, tuple(OpponentEstimate(x, y, 0.0) for x, y in opponents))


@settings(max_examples=150, deadline=None)
@given(
    bx=st.floats(-2.8, 2.8),
    by=st.floats(-1.9, 1.9),
    heading=st.floats(-math.pi, math.pi),
    sigma=st.floats(0.0, 20.0),
    best=st.booleans(),
    opps=st.lists(st.tuples(st.floats(-3.0, 3.0), st.floats(-2.0, 2.0)), max_size=2),
)
def test_decide_at_the_ball_matches_a_full_evaluation(bx, by, heading, sigma, best, opps):
    robot = (bx - 0.18 * math.cos(heading), by - 0.18 * math.sin(heading), heading)
    o = _obs((bx, by), robot, sigma, opps)
    s = BestValidKick() if best else FirstValidKick()
    full = (BestValidKick() if best else FirstValidKick()).evaluate(o, all_candidates=False)
    action = s.decide(o)
    if full.chosen is None:
        assert isinstance(action, Circle)
    else:
        if isinstance(action, Step):  # placing the ball for the kick first
            action = s.committed_kick
        assert isinstance(action, Kick) and action.name == full.chosen
        assert repr(action.decision) == repr(full)
    # built on demand while circling, the same Decision (compared by repr: a candidate's NaN
    # expected score is a fresh float object from compiled code, and nan != nan)
    assert repr(s.last_decision) == repr(full)


def test_buffered_draws_repeat_per_seed_and_normals_match_single_draws():
    a, b = (
        BufferedDraws(np.random.default_rng(7), block=16),
        BufferedDraws(np.random.default_rng(7), block=16),
    )
    seq_a = [(a.normal(), a.uniform(), a.poisson(0.3)) for _ in range(100)]
    assert seq_a == [(b.normal(), b.uniform(), b.poisson(0.3)) for _ in range(100)]
    # a normals-only stream gives the generator's numbers in order, whatever the block size
    c = BufferedDraws(np.random.default_rng(3), block=5)
    got = [c.normal() for _ in range(12)] + list(c.normal3())
    assert np.allclose(got, np.random.default_rng(3).standard_normal(15), rtol=0, atol=0)


def test_poisson_by_inversion_has_the_poisson_moments():
    d = BufferedDraws(np.random.default_rng(11))
    for lam in (0.02, 0.5, 3.0):
        k = np.array([d.poisson(lam) for _ in range(40000)])
        assert abs(k.mean() - lam) < 5 * math.sqrt(lam / 40000)
        assert abs(k.var() - lam) < 0.1 * lam + 0.01
    assert d.poisson(0.0) == 0


def test_float_perception_matches_the_detection_api():
    per = Perception(Field())
    pose = Pose2D(0.3, -0.2, 0.4)
    for seed in range(50):
        det = per.ball(pose, (1.2, 0.3), 0.1 * seed, np.random.default_rng(seed))
        rb = per.ball_rb(
            0.3,
            -0.2,
            0.4,
            1.2,
            0.3,
            per.params.head_yaw(0.1 * seed),
            GeneratorDraws(np.random.default_rng(seed)),
        )
        assert (det is None and rb is None) or (det.range_m, det.bearing_rad) == rb


def _params(**over):
    return KIND.default_params(over)


def test_cached_episodes_give_the_rows_of_fresh_ones_in_any_order():
    conds = [
        _params(**{"localization.mode": "fixed", "game.time_limit_s": 30.0}),
        _params(
            **{"localization.mode": "oracle", "game.time_limit_s": 30.0, "game.field_opponents": 1}
        ),
    ]
    fresh = {(c, i): run_trial(conds[c], streams_for(i), None) for c in range(2) for i in range(4)}
    state = worker_init(conds[0])
    order = [(1, 3), (0, 0), (0, 2), (1, 0), (0, 1), (1, 2), (0, 3), (1, 1)]
    for c, i in order:  # one worker, interleaved conditions and trials
        row = run_trial(conds[c], streams_for(i), state)
        assert all(
            row[k] == v or (isinstance(v, float) and math.isnan(v) and math.isnan(row[k]))
            for k, v in fresh[(c, i)].items()
        )


def test_frame_draws_depend_on_the_frame_not_on_earlier_draws():
    from kicksim.scenarios.perception import FrameDraws
    from kicksim.toolkit.seeding import streams_for as sf

    a = FrameDraws(sf(5).frames("sensors"), 0, normals=2, uniforms=2, block=8)
    b = FrameDraws(sf(5).frames("sensors"), 0, normals=2, uniforms=2, block=8)
    a.at(3).normal()  # a draws a little at frame 3, b a lot (into the overflow) and skips frames
    d = b.at(3)
    _ = [d.normal() for _ in range(6)] + [d.uniform() for _ in range(5)]
    for k in (7, 8, 30):
        assert [a.at(k).normal(), a.normal(), a.uniform(), a.normal()] == [
            b.at(k).normal(),
            b.normal(),
            b.uniform(),
            b.normal(),
        ]
    # overflow numbers also belong to their frame, and differ between frames and lanes
    x = [a.at(9).normal() for _ in range(4)]
    y = [b.at(9).normal() for _ in range(4)]
    assert x == y and x != [a.at(10).normal() for _ in range(4)]
    c = FrameDraws(sf(5).frames("sensors"), 1, normals=2, uniforms=2, block=8)
    assert c.at(7).normal() != a.at(7).normal()
    assert FrameDraws(sf(6).frames("sensors"), 0, 2, 2, 8).at(7).normal() != a.at(7).normal()


@pytest.mark.interpreted  # spies on FrameDraws.normal3
def test_paired_episodes_share_the_frame_noise_after_diverging():
    """first_valid and sampling from the same seed diverge, yet at every frame both reach they
    draw the same odometry and localization noise (the numbers depend on the frame only)."""
    from kicksim.scenarios.perception import FrameDraws

    seen: list[dict] = []
    orig = FrameDraws.normal3

    def spy(self):
        out = orig(self)
        key = tuple(int(w) for w in self._fs._bg.state["state"]["key"])
        seen[-1].setdefault(key, {})[self._frame] = out
        return out

    FrameDraws.normal3 = spy
    rows = []
    try:
        for name in ("first_valid", "sampling"):
            params = KIND.default_params(
                {"strategy.name": name, "localization.mode": "fixed", "game.field_opponents": 1}
            )
            seen.append({})
            rows.append(run_trial(params, streams_for(11), worker_init(params)))
    finally:
        FrameDraws.normal3 = orig
    assert rows[0]["kicks"] != rows[1]["kicks"] or rows[0]["duration_s"] != rows[1]["duration_s"]
    assert set(seen[0]) == set(seen[1]) and len(seen[0]) == 2  # odometry and localization
    for key in seen[0]:
        a, b = seen[0][key], seen[1][key]
        common = set(a) & set(b)
        assert len(common) > 20 and len(set(a) ^ set(b)) > 0  # the paths differ in their frames
        assert all(a[k] == b[k] for k in common)
