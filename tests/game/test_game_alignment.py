"""Final alignment and the kick at the ball's true offset: what the game's kicks depend on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kicksim.core.belief import PoseBelief
from kicksim.kinds.game import KIND
from kicksim.outcome.base import KickCommand, KickContext
from kicksim.outcome.parametric import ParametricKickModel
from kicksim.scenarios.game import GameEpisode
from kicksim.scenarios.walking import Walker, WalkParams
from kicksim.strategies.base import Kick, Observation, Step
from kicksim.strategies.game import AlignedKick, FirstValidKick
from kicksim.strategies.placement import BallPlacement, Placement, nominal_spot
from kicksim.toolkit.seeding import streams_for


def params(**over):
    """The kind's defaults with localization.mode: fixed, then ``section__key=value`` overrides."""
    return KIND.default_params(
        {"localization.mode": "fixed", **{k.replace("__", "."): v for k, v in over.items()}}
    )


def obs_at(ball_rel, *, x=0.0, y=0.0, theta=0.0, sigma_deg=2.0, t=0.0):
    """The robot at (x, y, theta) believing it exactly, the ball at ``ball_rel`` in its frame."""
    c, s = math.cos(theta), math.sin(theta)
    bx, by = x + c * ball_rel[0] - s * ball_rel[1], y + s * ball_rel[0] + c * ball_rel[1]
    belief = PoseBelief(x, y, theta, np.diag([1e-4, 1e-4, math.radians(sigma_deg) ** 2]))
    return Observation(t, belief, (bx, by), ())


# --- placement -----------------------------------------------------------------------------
def test_envelope_placement_accepts_the_envelope_less_its_margin_and_steps_to_its_edge():
    placer = BallPlacement()
    env = placer.envelope
    x0, x1, y0, y1 = env.bounds("right", 0.0)
    sx, sy = nominal_spot("right", 0.0)
    p = Placement("envelope", 0.01)
    inside = (sx + 0.5 * (x0 + x1), sy + 0.5 * (y0 + y1))
    assert placer.displacement("right", 0.0, inside, p) == (0.0, 0.0)
    # 5 cm to the left of the spot: the robot must step left until the ball is 1 cm inside the edge
    dx, dy = placer.displacement("right", 0.0, (sx + 0.02, sy + 0.05), p)
    assert dx == 0.0 and dy == pytest.approx(0.05 - (y1 - 0.01))
    assert not placer.contains("right", 0.0, (sx + 0.02, sy + 0.05))


def test_spot_placement_is_the_spot_kept_one_margin_inside_the_envelope():
    placer = BallPlacement()
    x0, x1, y0, y1 = placer.envelope.bounds("left", 0.0)
    sx, sy = nominal_spot("left", 0.0)
    p = Placement("spot", 0.01)
    off = (-0.05, 0.04)  # a ball well away from it: displacement = offset - target
    dx, dy = placer.displacement("left", 0.0, (sx + off[0], sy + off[1]), p)
    target = (off[0] - dx, off[1] - dy)  # where it wants the ball, as an offset from the spot
    # the near edge lies 5 mm behind the spot: the target is the spot moved to 1 cm inside it
    assert target[0] == pytest.approx(max(0.0, x0 + 0.01)) and target[0] <= x1 - 0.01
    assert target[1] == pytest.approx(min(max(0.0, y0 + 0.01), y1 - 0.01))
    # a ball within the margin of that target is placed
    assert placer.displacement(
        "left", 0.0, (sx + target[0] + 0.006, sy + target[1] - 0.006), p
    ) == (0.0, 0.0)


def test_fine_steps_are_bounded_and_take_the_step_period():
    w = Walker(WalkParams())
    x, y, th, dur = w.fine_step_xy(0.0, 0.0, 0.0, 0.5, 0.0, 1.0)
    assert (x, y) == pytest.approx((0.04, 0.0)) and th == pytest.approx(math.radians(10.0))
    assert dur == WalkParams().fine_step_period_s
    x, y, _, _ = w.fine_step_xy(0.0, 0.0, 0.0, 0.0, -0.2, 0.0)
    assert (x, y) == pytest.approx((0.0, -0.03))
    x, y, _, _ = w.fine_step_xy(0.0, 0.0, math.pi / 2, 0.01, 0.0, 0.0)  # in the robot's own frame
    assert (x, y) == pytest.approx((0.0, 0.01))


@pytest.mark.parametrize("cls", [FirstValidKick, AlignedKick])
def test_a_ball_outside_the_envelope_is_stepped_to_before_the_kick(cls):
    s = cls()
    s.reset()
    # in front of the own half, facing the goal: a kick is valid; the ball straight ahead at
    # 0.18 m lies between the feet, outside both legs' envelopes
    o = obs_at((0.18, 0.0), x=-2.0)
    a = s.decide(o)
    assert isinstance(a, Step), a
    kick = s.committed_kick
    assert kick is not None and kick.command.leg in ("left", "right")
    placer = BallPlacement()
    assert not placer.contains(kick.command.leg, kick.command.heading_rad, (0.18, 0.0))
    # the same observation with the ball already placed: the kick, for that leg
    sx, sy = nominal_spot(kick.command.leg, kick.command.heading_rad)
    d = placer.displacement(kick.command.leg, kick.command.heading_rad, (sx, sy), s.ball_placement)
    placed = (sx - d[0], sy - d[1])
    a2 = s.decide(obs_at(placed, x=-2.0, t=0.1))
    assert isinstance(a2, Kick) and a2.command.leg == kick.command.leg


class RecordingModel(ParametricKickModel):
    """The parametric model, recording every kick's context (where the ball truly lay)."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self.contexts: list[tuple[KickCommand, KickContext]] = []

    def sample(self, command, context, rng):
        self.contexts.append((command, context))
        return super().sample(command, context, rng)


@pytest.mark.parametrize("name", ["first_valid", "aligned", "best_valid"])
def test_the_engine_never_gets_a_ball_outside_its_envelope_when_check_ball_sees_true(name):
    """With an exact Check Ball, every kick the model draws has the ball inside the envelope: a
    ball elsewhere is stepped to (or Check Ball refuses it) - never kicked where it lies."""
    p = params(strategy__name=name, kick_model__check_ball_noise_m=0.0, game__field_opponents=1)
    model = RecordingModel()
    placer = BallPlacement()
    kicks = 0
    for seed in range(25):
        ep = GameEpisode(p, streams_for(seed), kick_model=model)
        r = ep.run()
        kicks += r.kicks
        assert r.missed_kicks == 0
    assert kicks >= 25 and len(model.contexts) == kicks
    for cmd, ctx in model.contexts:
        assert ctx.perception_noise_m == 0.0
        assert placer.contains(cmd.leg, cmd.heading_rad, (ctx.ball_x_m, ctx.ball_y_m))


def test_a_ball_outside_the_envelope_is_a_miss_for_every_kick_model():
    cmd = KickCommand(1.5, 0.0, "right")
    sx, sy = nominal_spot("right", 0.0)
    far = KickContext(ball_x_m=sx, ball_y_m=sy + 0.08)
    on = KickContext(ball_x_m=sx, ball_y_m=sy, perception_noise_m=0.01)
    rng = np.random.default_rng(1)
    from kicksim.outcome.surrogate import SurrogateKickModel

    for model in (ParametricKickModel(), SurrogateKickModel("competition_carpet")):
        assert not model.sample(cmd, far, rng).contact
        assert model.sample(cmd, on, rng).contact


@pytest.mark.interpreted  # spies on the compiled SurrogateKickModel.sample
def test_surrogate_kicks_in_the_game_scatter():
    """The game passes the Check Ball noise and the true offset: kicks of one command spread."""
    p = params(kick_model__name="surrogate", strategy__name="first_valid")
    seen: dict[str, list[float]] = {}
    ep = GameEpisode(p, streams_for(0))
    model = ep.kick_model
    orig = model.sample

    def spy(cmd, ctx, rng):
        r = orig(cmd, ctx, rng)
        if r.contact:
            seen.setdefault(f"{cmd.distance_m:.2f}", []).append(r.distance_m)
        return r

    model.sample = spy
    for seed in range(25):
        GameEpisode(p, streams_for(seed), kick_model=model).run()
    spreads = [np.std(v) / np.mean(v) for v in seen.values() if len(v) >= 8]
    assert spreads and min(spreads) > 0.03


def test_aligned_spends_more_time_at_the_ball_and_kicks_only_straight():
    """Paired seeds, the surrogate: the careful behaviour lines up longer per kick (totals over
    the episodes, docs/statistics.md; 60 episodes each) and takes only the straight kicks of
    Table III. Its kicks' heading error is NOT reliably smaller in this model
    (docs/game_strategy.md, main experiment): the Check Ball noise, not the placement, sets most
    of a kick's heading error."""
    from kicksim.strategies.kick_list import STRAIGHT_KICKS

    tot, names = {}, {}
    for name in ("first_valid", "aligned"):
        p = params(strategy__name=name, kick_model__name="surrogate", game__field_opponents=0)
        eps = [GameEpisode(p, streams_for(seed)).run() for seed in range(60)]
        kicks = sum(e.kicks for e in eps)
        tot[name] = sum(e.time_at_ball_s for e in eps) / kicks
        names[name] = {k for e in eps for k in e.kick_names}
    assert tot["aligned"] > 1.4 * tot["first_valid"]
    assert names["aligned"] <= {k.name for k in STRAIGHT_KICKS}
    assert not names["first_valid"] <= {k.name for k in STRAIGHT_KICKS}


def test_parametric_defaults_are_the_fitted_model_spread():
    """The parametric model's defaults (and the config's) are the shipped competition-carpet
    model's spread with the ball on its spot at the default Check Ball noise: regenerating the
    model without updating them fails here."""
    from kicksim.outcome.surrogate import SurrogateKickModel

    noise = KIND.sections["kick_model"].defaults()["check_ball_noise_m"]
    fit = SurrogateKickModel("competition_carpet").spread_at_spot(noise)
    m = ParametricKickModel()
    cfg = KIND.sections["kick_model"].defaults()
    assert m.heading_sigma_deg == pytest.approx(fit["heading_sigma_deg"], abs=0.01)
    assert m.distance_sigma_rel == pytest.approx(fit["distance_sigma_rel"], abs=0.001)
    assert m.p_miss == pytest.approx(fit["p_miss"], abs=1e-9) and m.p_fall == pytest.approx(
        fit["p_fall"], abs=1e-9
    )
    assert m.kick_duration_s == pytest.approx(fit["kick_duration_s"], abs=0.01)
    for k in ("heading_sigma_deg", "distance_sigma_rel", "p_miss", "p_fall", "kick_duration_s"):
        assert cfg[k] == getattr(m, k), k
