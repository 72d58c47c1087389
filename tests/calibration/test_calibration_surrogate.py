"""The surrogate kick model: building, sampling, interpolation, validation, files and the CLI
(no physics).

A known generator (the parametric model, and a skewed variant) stands in for the physics engine, so
the tests know what the surrogate should reproduce.
"""

import json
import math

import numpy as np
import pandas as pd
import pytest

from kicksim.calibration.kickmodel import (
    fit_kick_model,
    ks_pvalue,
    validate_kick_model,
    validation_summary,
)
from kicksim.cli import main
from kicksim.errors import ConfigError
from kicksim.outcome.base import KickCommand, KickContext, KickOutcomeModel, make_kick_model
from kicksim.outcome.parametric import ParametricKickModel
from kicksim.outcome.surrogate import SurrogateKickModel

DISTANCES = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
HEADINGS = (-30, -15, 0, 15, 30)
NOISES = (0.0, 0.01, 0.02)
GRID = [(d, h, n) for d in DISTANCES for h in HEADINGS for n in NOISES]


def _row(d, h, n, r):
    return dict(cmd_distance_m=d, cmd_heading_deg=h, perception_noise_m=n, distance_m=r.distance_m,
                heading_deg=math.degrees(r.heading_rad), rest_dx_m=r.rest_dx_m, rest_dy_m=r.rest_dy_m,
                contact=r.contact, moved=r.distance_m >= 0.05, fell=r.fell, elapsed_s=r.elapsed_s,
                leg=r.leg, error="")


def parametric_kicks(conds, n, seed, **kw):
    model = ParametricKickModel(**kw)
    rng = np.random.default_rng(seed)
    return pd.DataFrame([_row(d, h, nm, model.sample(KickCommand(d, math.radians(h)),
                                                     KickContext(perception_noise_m=max(nm, 0.005)), rng))
                         for d, h, nm in conds for _ in range(n)])


def skewed_kicks(conds, n, seed):
    """Distance short of the command by an exponential amount; heading error Laplace
    (heavy-tailed): shapes a Gaussian model would get wrong."""
    rng = np.random.default_rng(seed)
    rows = []
    for d, h, nm in conds:
        for _ in range(n):
            dist = d * math.exp(-rng.exponential(0.05 + 5.0 * nm))
            head = math.radians(h + rng.laplace(0.0, 2.0 + 100 * nm))
            rows.append(dict(cmd_distance_m=d, cmd_heading_deg=h, perception_noise_m=nm,
                             distance_m=dist, heading_deg=math.degrees(head),
                             rest_dx_m=dist * math.cos(head), rest_dy_m=dist * math.sin(head),
                             contact=True, moved=True, fell=False, elapsed_s=2.4, leg="right",
                             error=""))
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def fitted():
    train = parametric_kicks(GRID, 20, seed=1, p_miss=0.05, p_fall=0.03)
    return train, fit_kick_model(train, surface="test_carpet", calibration=(-0.2, 1.8))


def test_document_holds_the_grid_and_every_nodes_kicks(fitted):
    train, doc = fitted
    assert doc["grid"]["distance_m"] == list(DISTANCES)
    assert doc["grid"]["heading_deg"] == list(HEADINGS)
    assert doc["grid"]["perception_noise_m"] == list(NOISES)
    assert len(doc["nodes"]) == len(GRID) and all(len(nd["distance_m"]) == 20 for nd in doc["nodes"])
    assert doc["n_kicks"] == len(train) and doc["n_moved"] == int(train["moved"].sum())
    assert len(json.dumps(doc, separators=(",", ":"))) < 200_000


def test_a_draw_at_a_grid_node_is_one_stored_kick_jointly(fitted):
    train, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    g = train[(train.cmd_distance_m == 1.5) & (train.cmd_heading_deg == 15) & (train.perception_noise_m == 0.01)]
    stored = {(round(d, 4), round(h, 3), bool(f)) for d, h, f in zip(g.distance_m, g.heading_deg, g.fell,
                                                                     strict=True)}
    n = 20_000
    s = model.sample_batch(np.full(n, 1.5), np.full(n, math.radians(15)), np.full(n, 0.01),
                           np.random.default_rng(4))
    drawn = {(round(d, 4), round(math.degrees(h), 3), bool(f))
             for d, h, f in zip(s["distance_m"], s["heading_rad"], s["fell"], strict=True)}
    assert drawn == stored  # every draw is a stored kick (distance, heading, fall together), all occur
    assert s["moved"].mean() == pytest.approx(g["moved"].mean(), abs=0.02)


def test_between_nodes_quantiles_are_averaged():
    """Two nodes with 10 kicks each; halfway (in ln distance) every draw's ln distance ratio is the
    mean of the two nodes' order statistics of the same rank, and the heading error likewise."""
    rng = np.random.default_rng(3)
    rows = []
    for d, spread in ((1.0, 0.05), (4.0, 0.3)):
        for _ in range(10):
            r = math.exp(rng.normal(0, spread))
            rows.append(dict(cmd_distance_m=d, cmd_heading_deg=0.0, perception_noise_m=0.01,
                             distance_m=round(d * r, 4), heading_deg=round(rng.normal(0, 3 * spread * 10), 3),
                             rest_dx_m=0.0, rest_dy_m=0.0, contact=True, moved=True, fell=False,
                             elapsed_s=2.0))
    df = pd.DataFrame(rows)
    model = SurrogateKickModel.from_document(fit_kick_model(df, surface="s", calibration=(-0.2, 1.8)))
    lr = [np.sort(np.log(g.distance_m / d)) for d, g in df.groupby("cmd_distance_m")]
    he = [np.sort(g.heading_deg) for _, g in df.groupby("cmd_distance_m")]
    expect_lr = 0.5 * (lr[0] + lr[1])
    expect_he = 0.5 * (he[0] + he[1])
    s = model.sample_batch(np.full(5000, 2.0), np.zeros(5000), np.full(5000, 0.01), np.random.default_rng(0))
    got_lr = np.log(s["distance_m"] / 2.0)
    assert np.abs(got_lr[:, None] - expect_lr[None, :]).min(axis=1).max() < 1e-9
    got_he = np.degrees(s["heading_rad"])
    assert np.abs(got_he[:, None] - expect_he[None, :]).min(axis=1).max() < 1e-6
    assert len(np.unique(np.round(got_lr, 9))) == 10


def test_rates_interpolate_linearly_between_nodes():
    rows = []
    for d, p in ((1.0, 0.0), (2.0, 0.5)):
        for i in range(20):
            miss = i < 20 * p
            rows.append(dict(cmd_distance_m=d, cmd_heading_deg=0.0, perception_noise_m=0.0,
                             distance_m=0.01 if miss else d, heading_deg=0.0, rest_dx_m=0.0, rest_dy_m=0.0,
                             contact=not miss, moved=not miss, fell=miss, elapsed_s=2.0))
    model = SurrogateKickModel.from_document(fit_kick_model(pd.DataFrame(rows), surface="s",
                                                            calibration=(-0.2, 1.8)))
    n = 100_000
    s = model.sample_batch(np.full(n, math.sqrt(2.0)), np.zeros(n), np.zeros(n), np.random.default_rng(1))
    assert 1 - s["moved"].mean() == pytest.approx(0.25, abs=0.01)
    assert s["fell"].mean() == pytest.approx(0.25, abs=0.01)
    assert np.all(s["distance_m"][~s["moved"]] == pytest.approx(0.01))


def test_ks_pvalue_is_the_two_sample_one():
    from scipy import stats

    rng = np.random.default_rng(0)
    rejected = 0
    for _ in range(400):
        a, b = rng.normal(size=20), rng.normal(size=20)
        D = stats.ks_2samp(a, b).statistic
        rejected += ks_pvalue(D, 20, 20) < 0.01
    assert rejected / 400 <= 0.03  # the one-sample reading (n = 20) would reject about 15%
    assert ks_pvalue(0.0, 20, 20) == 1.0


def test_validation_against_held_out_generator_passes(fitted):
    """Held-out kicks of the same generator (another seed) at the grid conditions."""
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    held = parametric_kicks(GRID, 20, seed=2, p_miss=0.05, p_fall=0.03)
    table = validate_kick_model(model, held, rng=np.random.default_rng(3), n_samples=20000)
    summ = validation_summary(table)
    assert summ["conditions"] == len(GRID)
    assert summ["ks_not_rejected_share"] >= 0.9
    assert summ["mean_z_not_rejected_share"] >= 0.9
    assert set(table.columns) >= {"ks_distance_p", "ks_heading_p", "mean_distance_physics_m",
                                  "mean_distance_surrogate_m", "miss_rate_surrogate", "n_model",
                                  "mean_diff_z"}
    assert (table["n_model"] <= 20).all()


def test_validation_detects_a_wrong_model(fitted):
    """Held-out kicks from a generator with twice the spread and a 20% shortfall: rejected."""
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    conds = [(d, h, n) for d in (1.0, 2.5) for h in (-15, 15) for n in (0.01, 0.02)]
    held = parametric_kicks(conds, 40, seed=4, distance_sigma_rel=0.2, heading_sigma_deg=10.0)
    held["distance_m"] *= 0.8
    summ = validation_summary(validate_kick_model(model, held, rng=np.random.default_rng(5)))
    assert not summ["passed"]
    assert summ["ks_not_rejected_share"] < 0.5


def test_skewed_shapes_survive():
    train = skewed_kicks(GRID, 20, seed=11)
    model = SurrogateKickModel.from_document(fit_kick_model(train, surface="s", calibration=(-0.2, 1.8)))
    held = skewed_kicks(GRID, 20, seed=12)
    table = validate_kick_model(model, held, rng=np.random.default_rng(13))
    assert validation_summary(table)["ks_not_rejected_share"] >= 0.9
    n = 100_000
    s = model.sample_batch(np.full(n, 2.0), np.zeros(n), np.full(n, 0.02), np.random.default_rng(1))
    r = np.log(s["distance_m"][s["moved"]] / 2.0)
    assert np.mean(r) < np.median(r)  # left skew: occasional short kicks, never long ones


def test_same_seed_same_kicks_and_single_matches_protocol(fitted):
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    a = model.sample_batch([1.0, 2.2], [0.1, -0.2], [0.0, 0.013], np.random.default_rng(9))
    b = model.sample_batch([1.0, 2.2], [0.1, -0.2], [0.0, 0.013], np.random.default_rng(9))
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert isinstance(model, KickOutcomeModel)
    r = model.sample(KickCommand(1.5, 0.2), KickContext(surface="test_carpet"), np.random.default_rng(1))
    assert r.leg == "left" and r.elapsed_s > 0
    assert r.distance_m == pytest.approx(math.hypot(r.rest_dx_m, r.rest_dy_m))
    one = model.sample_batch(1.5, 0.2, 0.0, np.random.default_rng(1))
    assert r.distance_m == pytest.approx(float(one["distance_m"][0]))


def test_explicit_interpolation_time_maps_through_the_calibration(fitted):
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    t = -0.2 * math.log(1500) + 1.8
    n = 50_000
    s = model.sample_batch(np.full(n, 3.0), np.zeros(n), np.full(n, 0.01), np.random.default_rng(2),
                           interpolation_time_s=np.full(n, t))
    ref = model.sample_batch(np.full(n, 1.5), np.zeros(n), np.full(n, 0.01), np.random.default_rng(2))
    np.testing.assert_allclose(s["distance_m"], ref["distance_m"])
    assert np.all(s["interpolation_time_s"] == t)


def test_commands_beyond_the_grid_saturate(fitted):
    _, doc = fitted
    model = SurrogateKickModel.from_document(doc)
    far = model.sample_batch(np.full(2000, 6.0), np.zeros(2000), np.zeros(2000), np.random.default_rng(0))
    edge = model.sample_batch(np.full(2000, 3.5), np.zeros(2000), np.zeros(2000), np.random.default_rng(0))
    np.testing.assert_allclose(far["distance_m"], edge["distance_m"])


def test_incomplete_grid_is_refused(fitted):
    train, _ = fitted
    part = train[~((train.cmd_distance_m == 2.0) & (train.cmd_heading_deg == 0))]
    with pytest.raises(ValueError, match="distance 2 m, heading 0 deg"):
        fit_kick_model(part, surface="s", calibration=(-0.2, 1.8))


def test_missing_or_stale_model_file_names_file_and_command(tmp_path, monkeypatch):
    monkeypatch.setenv("KICKSIM_CONFIG_DIR", str(tmp_path))
    with pytest.raises(ConfigError) as e:
        SurrogateKickModel(surface="nowhere_carpet")
    msg = str(e.value)
    assert "nowhere_carpet.json" in msg and "kicksim fit-kick-model --surface nowhere_carpet" in msg
    with pytest.raises(ConfigError):
        make_kick_model("surrogate", surface="nowhere_carpet")
    (tmp_path / "kick_models").mkdir()
    (tmp_path / "kick_models" / "old_carpet.json").write_text(json.dumps({"format_version": 3}))
    with pytest.raises(ConfigError, match="refit it"):
        SurrogateKickModel(surface="old_carpet")


def test_wrong_surface_in_context_is_refused(fitted):
    model = SurrogateKickModel.from_document(fitted[1])
    with pytest.raises(ConfigError, match="fitted on surface 'test_carpet'"):
        model.sample(KickCommand(1.0), KickContext(surface="hard_felt"), np.random.default_rng(0))


def _config(tmp_path, monkeypatch):
    cfg = tmp_path / "configs"
    (cfg / "surfaces").mkdir(parents=True)
    (cfg / "surfaces" / "test_carpet.toml").write_text("[surface]\n")
    monkeypatch.setenv("KICKSIM_CONFIG_DIR", str(cfg))
    monkeypatch.chdir(tmp_path)
    return cfg


def test_cli_fits_from_kicks_and_validates(tmp_path, monkeypatch, capsys, fitted):
    cfg = _config(tmp_path, monkeypatch)
    train, _ = fitted
    train.to_csv(tmp_path / "train.csv", index=False)
    held = parametric_kicks(GRID, 20, seed=2, p_miss=0.05, p_fall=0.03)
    held.to_csv(tmp_path / "held.csv", index=False)
    assert main(["fit-kick-model", "--surface", "test_carpet", "--from-kicks", "train.csv", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    path = cfg / "kick_models" / "test_carpet.json"
    assert out["model"] == str(path) and path.stat().st_size < 200_000
    doc = json.loads(path.read_text())
    assert doc["provenance"]["source"] == "kicks:train.csv" and doc["n_kicks"] == len(train)
    code = main(["validate-kick-model", "--surface", "test_carpet", "--from-kicks", "held.csv", "--record",
                 "--json"])
    out = json.loads(capsys.readouterr().out)
    v = json.loads(path.read_text())["validation"]
    assert v["conditions"] == len(GRID) and v["ks_not_rejected_share"] >= 0.9
    assert code == (0 if v["passed"] else 1) and out["passed"] == v["passed"]
    assert len(out["table"]) == len(GRID)
    assert (tmp_path / "results" / "kick_models" / "test_carpet_validation.csv").is_file()
    m = make_kick_model("surrogate", surface="test_carpet")
    assert m.sample(KickCommand(2.0), KickContext(surface="test_carpet"), np.random.default_rng(0)).contact in (True, False)


def test_cli_refuses_bad_kick_tables(tmp_path, monkeypatch, capsys, fitted):
    cfg = _config(tmp_path, monkeypatch)
    (tmp_path / "k.csv").write_text("distance_m\n1.0\n")
    assert main(["fit-kick-model", "--surface", "test_carpet", "--from-kicks", "k.csv"]) == 2
    assert "missing column(s) cmd_distance_m" in capsys.readouterr().err
    train, _ = fitted
    gap = (train.cmd_distance_m == 2.0) & (train.cmd_heading_deg == 0) & (train.perception_noise_m == 0.01)
    train[~gap].to_csv(tmp_path / "gap.csv", index=False)
    assert main(["fit-kick-model", "--surface", "test_carpet", "--from-kicks", "gap.csv"]) == 2
    err = capsys.readouterr().err
    assert "cannot build the kick model" in err and "needs at least 2" in err
    assert not (cfg / "kick_models" / "test_carpet.json").exists()


def test_one_kick_path_gives_the_batch_draws(fitted):
    """sample() is a plain-Python one-element sample_batch: same generator state, same kick."""
    model = SurrogateKickModel.from_document(fitted[1])
    rng = np.random.default_rng(8)
    for i in range(300):
        d, h, nm = rng.uniform(0.3, 4.0), rng.uniform(-40, 40), rng.uniform(0.0, 0.03)
        t = rng.uniform(0.05, 0.5) if i % 5 == 0 else None
        seed = int(rng.integers(2**31))
        r = model.sample(KickCommand(d, math.radians(h), interpolation_time_s=t),
                         KickContext(surface="test_carpet", perception_noise_m=nm), np.random.default_rng(seed))
        b = model.sample_batch(d, math.radians(h), nm, np.random.default_rng(seed), interpolation_time_s=t)
        assert r.contact == bool(b["moved"][0]) and r.fell == bool(b["fell"][0])
        assert r.distance_m == pytest.approx(float(b["distance_m"][0]), abs=1e-9)
        assert r.heading_rad == pytest.approx(float(b["heading_rad"][0]), abs=1e-9)
        assert r.elapsed_s == pytest.approx(float(b["elapsed_s"][0]))
        assert r.interpolation_time_s == pytest.approx(float(b["interpolation_time_s"][0]))
