"""The surrogate kick model: fitting, sampling, validation, files and the CLI (no physics).

A known generator (the parametric model, and a skewed variant) stands in for the physics engine, so
the tests know what the surrogate should reproduce.
"""

import json
import math

import numpy as np
import pandas as pd
import pytest

from kicksim.calibration.kickmodel import fit_kick_model, validate_kick_model, validation_summary
from kicksim.cli import main
from kicksim.errors import ConfigError
from kicksim.outcome.base import KickCommand, KickContext, KickOutcomeModel, make_kick_model
from kicksim.outcome.parametric import ParametricKickModel
from kicksim.outcome.surrogate import SurrogateKickModel

TRAIN = [(d, h, n) for d in (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5) for h in (-30, -15, 0, 15, 30)
         for n in (0.0, 0.02, 0.04)]
HELD = [(d, h, n) for d in (0.75, 2.75) for h in (-20, 10) for n in (0.01, 0.03)]


def _row(d, h, n, r):
    return dict(cmd_distance_m=d, cmd_heading_deg=h, perception_noise_m=n, distance_m=r.distance_m,
                heading_deg=math.degrees(r.heading_rad), rest_dx_m=r.rest_dx_m, rest_dy_m=r.rest_dy_m,
                contact=r.contact, moved=r.distance_m >= 0.05, fell=r.fell, elapsed_s=r.elapsed_s,
                leg=r.leg, error="")


def parametric_kicks(conds, n, seed, **kw):
    model = ParametricKickModel(**kw)
    rng = np.random.default_rng(seed)
    return pd.DataFrame([_row(d, h, nm, model.sample(KickCommand(d, math.radians(h)),
                                                     KickContext(perception_noise_m=nm), rng))
                         for d, h, nm in conds for _ in range(n)])


def skewed_kicks(conds, n, seed):
    """Distance short of the command by an exponential amount growing with noise; heading
    error Laplace (heavy-tailed): shapes a Gaussian surrogate would get wrong."""
    rng = np.random.default_rng(seed)
    rows = []
    for d, h, nm in conds:
        for _ in range(n):
            dist = d * math.exp(-rng.exponential(0.05 + 2.0 * nm))
            head = math.radians(h + rng.laplace(0.0, 2.0 + 40 * nm))
            rows.append(dict(cmd_distance_m=d, cmd_heading_deg=h, perception_noise_m=nm,
                             distance_m=dist, heading_deg=math.degrees(head),
                             rest_dx_m=dist * math.cos(head), rest_dy_m=dist * math.sin(head),
                             contact=True, moved=True, fell=False, elapsed_s=2.4, leg="right",
                             error=""))
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def fitted():
    train = parametric_kicks(TRAIN, 4, seed=1, p_miss=0.05, p_fall=0.03)
    return train, fit_kick_model(train, surface="test_carpet", calibration=(-0.2, 1.8))


def test_validation_against_held_out_generator_passes(fitted):
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    held = parametric_kicks(HELD, 40, seed=2, p_miss=0.05, p_fall=0.03)
    table = validate_kick_model(model, held, rng=np.random.default_rng(3), n_samples=20000)
    summ = validation_summary(table)
    assert summ["ks_not_rejected_share"] >= 0.9
    assert summ["max_mean_rel_err"] <= 0.05
    assert set(table.columns) >= {"ks_distance_p", "ks_heading_p", "mean_distance_physics_m",
                                  "mean_distance_surrogate_m", "miss_rate_surrogate"}


def test_validation_detects_a_wrong_model(fitted):
    """Held-out kicks from a generator with twice the spread and a 10% shortfall: rejected."""
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    held = parametric_kicks(HELD, 40, seed=4, distance_sigma_rel=0.2, heading_sigma_deg=10.0)
    held["distance_m"] *= 0.9
    summ = validation_summary(validate_kick_model(model, held, rng=np.random.default_rng(5)))
    assert not summ["passed"]
    assert summ["ks_not_rejected_share"] < 0.5


def test_event_rates_and_spread_are_recovered(fitted):
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    n = 200_000
    s = model.sample_batch(np.full(n, 2.0), np.zeros(n), np.full(n, 0.02), np.random.default_rng(0))
    assert s["moved"].mean() == pytest.approx(0.95, abs=0.02)
    assert s["fell"].mean() == pytest.approx(0.03, abs=0.015)
    hit = s["moved"]
    assert np.std(np.log(s["distance_m"][hit] / 2.0)) == pytest.approx(0.10, rel=0.15)
    assert np.degrees(np.std(s["heading_rad"][hit])) == pytest.approx(5.0, rel=0.15)
    assert np.all(s["interpolation_time_s"] == pytest.approx(-0.2 * math.log(2000) + 1.8))


def test_skewed_shapes_survive_the_fit():
    train = skewed_kicks(TRAIN, 4, seed=11)
    model = SurrogateKickModel.from_document(fit_kick_model(train, surface="s", calibration=(-0.2, 1.8)))
    held = skewed_kicks(HELD, 60, seed=12)
    table = validate_kick_model(model, held, rng=np.random.default_rng(13))
    assert validation_summary(table)["ks_not_rejected_share"] >= 0.9
    n = 100_000
    s = model.sample_batch(np.full(n, 2.0), np.zeros(n), np.full(n, 0.03), np.random.default_rng(1))
    r = np.log(s["distance_m"][s["moved"]] / 2.0)
    assert np.mean(r) < np.median(r)  # left skew: occasional short kicks, never long ones


def test_same_seed_same_kicks_and_single_matches_protocol(fitted):
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    a = model.sample_batch([1.0, 2.0], [0.1, -0.2], [0.0, 0.03], np.random.default_rng(9))
    b = model.sample_batch([1.0, 2.0], [0.1, -0.2], [0.0, 0.03], np.random.default_rng(9))
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert isinstance(model, KickOutcomeModel)
    r = model.sample(KickCommand(1.5, 0.2), KickContext(surface="test_carpet"), np.random.default_rng(1))
    assert r.leg == "left" and r.elapsed_s > 0
    assert r.distance_m == pytest.approx(math.hypot(r.rest_dx_m, r.rest_dy_m))


def test_explicit_interpolation_time_maps_through_the_calibration(fitted):
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    t = -0.2 * math.log(1500) + 1.8
    n = 50_000
    s = model.sample_batch(np.full(n, 3.0), np.zeros(n), np.zeros(n), np.random.default_rng(2),
                           interpolation_time_s=np.full(n, t))
    assert np.median(s["distance_m"][s["moved"]]) == pytest.approx(1.5, rel=0.03)
    assert np.all(s["interpolation_time_s"] == t)


def test_commands_beyond_the_trained_box_saturate(fitted):
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    s = model.sample_batch(np.full(20000, 6.0), np.zeros(20000), np.zeros(20000), np.random.default_rng(0))
    assert np.median(s["distance_m"][s["moved"]]) == pytest.approx(3.5, rel=0.05)


def test_missing_model_file_names_file_and_command(tmp_path, monkeypatch):
    monkeypatch.setenv("KICKSIM_CONFIG_DIR", str(tmp_path))
    with pytest.raises(ConfigError) as e:
        SurrogateKickModel(surface="nowhere_carpet")
    msg = str(e.value)
    assert "nowhere_carpet.json" in msg and "kicksim fit-kick-model --surface nowhere_carpet" in msg
    with pytest.raises(ConfigError):
        make_kick_model("surrogate", surface="nowhere_carpet")


def test_wrong_surface_in_context_is_refused(fitted):
    model = SurrogateKickModel.from_document(fitted[1])
    with pytest.raises(ConfigError, match="fitted on surface 'test_carpet'"):
        model.sample(KickCommand(1.0), KickContext(surface="hard_felt"), np.random.default_rng(0))


def test_cli_fits_from_kicks_and_validates(tmp_path, monkeypatch, capsys, fitted):
    cfg = tmp_path / "configs"
    (cfg / "surfaces").mkdir(parents=True)
    (cfg / "surfaces" / "test_carpet.toml").write_text("[surface]\n")
    monkeypatch.setenv("KICKSIM_CONFIG_DIR", str(cfg))
    monkeypatch.chdir(tmp_path)
    train, _ = fitted
    train.to_csv(tmp_path / "train.csv", index=False)
    parametric_kicks(HELD, 40, seed=2, p_miss=0.05, p_fall=0.03).to_csv(tmp_path / "held.csv", index=False)
    assert main(["fit-kick-model", "--surface", "test_carpet", "--from-kicks", "train.csv", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    path = cfg / "kick_models" / "test_carpet.json"
    assert out["model"] == str(path) and path.stat().st_size < 200_000
    doc = json.loads(path.read_text())
    assert doc["provenance"]["source"] == "kicks:train.csv" and doc["n_kicks"] == len(train)
    code = main(["validate-kick-model", "--surface", "test_carpet", "--from-kicks", "held.csv", "--record"])
    out = capsys.readouterr().out
    assert code == 0 and "PASS" in out
    assert json.loads(path.read_text())["validation"]["passed"] is True
    assert (tmp_path / "results" / "kick_models" / "test_carpet_validation.csv").is_file()
    m = make_kick_model("surrogate", surface="test_carpet")
    assert m.sample(KickCommand(2.0), KickContext(surface="test_carpet"), np.random.default_rng(0)).contact in (True, False)


def test_cli_refuses_a_kick_table_without_columns(tmp_path, monkeypatch, capsys):
    cfg = tmp_path / "configs"
    (cfg / "surfaces").mkdir(parents=True)
    (cfg / "surfaces" / "test_carpet.toml").write_text("[surface]\n")
    monkeypatch.setenv("KICKSIM_CONFIG_DIR", str(cfg))
    monkeypatch.chdir(tmp_path)
    (tmp_path / "k.csv").write_text("distance_m\n1.0\n")
    assert main(["fit-kick-model", "--surface", "test_carpet", "--from-kicks", "k.csv"]) == 2
    assert "missing column(s) cmd_distance_m" in capsys.readouterr().err


def test_one_kick_path_draws_from_the_same_distribution_as_the_batch(fitted):
    from scipy import stats

    model = SurrogateKickModel.from_document(fitted[1])
    rng = np.random.default_rng(21)
    cmd, ctx = KickCommand(2.5, math.radians(12)), KickContext(surface="test_carpet", perception_noise_m=0.03)
    one = [model.sample(cmd, ctx, rng) for _ in range(3000)]
    batch = model.sample_batch(np.full(20000, 2.5), np.full(20000, math.radians(12)), np.full(20000, 0.03), rng)
    d1 = np.array([r.distance_m for r in one if r.contact])
    h1 = np.array([r.heading_rad for r in one if r.contact])
    assert stats.ks_2samp(d1, batch["distance_m"][batch["moved"]]).pvalue > 0.001
    assert stats.ks_2samp(h1, batch["heading_rad"][batch["moved"]]).pvalue > 0.001
    assert np.mean([not r.contact for r in one]) == pytest.approx(1 - batch["moved"].mean(), abs=0.02)
    assert np.mean([r.fell for r in one]) == pytest.approx(batch["fell"].mean(), abs=0.02)


def test_latin_hypercube_design_is_stratified_seeded_and_in_the_box():
    from kicksim.commands.fit_kick_model import lhs_design
    from kicksim.errors import UserError

    a = lhs_design("s", 100, [0.5, 3.5], [-30, 30], [0.0, 0.02], seed=4)
    assert a == lhs_design("s", 100, [0.5, 3.5], [-30, 30], [0.0, 0.02], seed=4)
    assert a != lhs_design("s", 100, [0.5, 3.5], [-30, 30], [0.0, 0.02], seed=5)
    d = np.array([k["distance_m"] for k in a])
    h = np.array([k["heading_deg"] for k in a])
    assert d.min() >= 0.5 and d.max() <= 3.5 and h.min() >= -30 and h.max() <= 30
    # one point in each of the 100 equal strata of every axis
    assert len(set(np.minimum((d - 0.5) / 3.0 * 100, 99).astype(int))) >= 99
    with pytest.raises(UserError, match="LO,HI"):
        lhs_design("s", 100, [3.5, 0.5], [-30, 30], [0.0, 0.02], seed=4)


def test_tabulated_gp_correction_matches_the_gp():
    """A response with a bump the trend cannot follow: the GP picks it up, and the table the
    sampler interpolates from agrees with the exact GP mean (vector and one-kick paths alike)."""
    from kicksim.outcome.surrogate import encode

    rng = np.random.default_rng(5)
    rows = []
    for _ in range(300):
        d, h, nm = rng.uniform(0.5, 3.5), rng.uniform(-30, 30), rng.uniform(0, 0.02)
        ratio = math.exp(0.3 * math.exp(-((d - 2.0) / 0.3) ** 2) + rng.normal(0, 0.03))
        head = h + rng.normal(0, 2.0)
        rows.append(dict(cmd_distance_m=d, cmd_heading_deg=h, perception_noise_m=nm, distance_m=d * ratio,
                         heading_deg=head, rest_dx_m=0.0, rest_dy_m=0.0, contact=True, moved=True,
                         fell=False, elapsed_s=2.4))
    model = SurrogateKickModel.from_document(fit_kick_model(pd.DataFrame(rows), surface="s",
                                                            calibration=(-0.2, 1.8)))
    x = np.column_stack(encode(rng.uniform(0.6, 3.4, 500), rng.uniform(-29, 29, 500), rng.uniform(0, 0.02, 500)))
    exact, table = model._gp_correction(x), model._gp_interp(x)
    amp = np.abs(exact).max(axis=0)
    assert amp[0] > 0.05  # the bump is in the GP, not in the trend
    assert np.all(np.abs(table - exact).max(axis=0) <= 0.03 * amp + 1e-9)
    one = np.array([model._gp_interp_scalar(tuple(r)) for r in x[:50]])
    np.testing.assert_allclose(one, table[:50], atol=1e-12)
    # and the sampled median follows the bump
    s = model.sample_batch(np.full(20000, 2.0), np.zeros(20000), np.zeros(20000), rng)
    assert np.median(s["distance_m"][s["moved"]]) == pytest.approx(2.0 * math.exp(0.3), rel=0.04)
