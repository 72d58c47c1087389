"""Mean-distance intervals of the surrogate validation, and ``--precision`` (sequential kicks per
condition) in ``fit-kick-model`` and ``validate-kick-model``, with a stand-in for the physics
whose distance scatters more with more perception noise, as the engine's does."""

import json
import math

import numpy as np
import pytest

from kicksim.calibration import sweep
from kicksim.calibration.kickmodel import _relative_difference, mean_verdict
from kicksim.cli import main
from kicksim.outcome.base import KickResult


def test_mean_verdict_reads_the_interval():
    assert mean_verdict(-0.03, 0.04, 0.05) == "within"
    assert mean_verdict(0.06, 0.09, 0.05) == "outside"
    assert mean_verdict(-0.12, -0.07, 0.05) == "outside"
    assert mean_verdict(0.01, 0.08, 0.05) == "undetermined"
    assert mean_verdict(-0.2, 0.2, 0.05) == "undetermined"
    assert mean_verdict(float("nan"), 0.01, 0.05) == "undetermined"
    # a deterministic condition: the interval is a point
    assert mean_verdict(0.0, 0.0, 0.05) == "within"


def test_relative_difference_interval_covers_the_true_ratio():
    """Surrogate mean from 40 kicks, physics mean from 30, true ratio 1.04, 20% scatter: the
    95% interval covers the true difference in 95% +- 3 binomial standard deviations of 2000
    repeats (94.8%; with the normal quantile instead of Student's t it would be 94.4%)."""
    rng = np.random.default_rng(11)
    cover = 0
    n = 2000
    for _ in range(n):
        s = rng.normal(2.08, 0.4, 40)
        p = rng.normal(2.0, 0.4, 30)
        rel, lo, hi = _relative_difference(s.mean(), p.mean(), s, p, len(s))
        assert lo <= rel <= hi
        cover += lo <= 0.04 <= hi
    assert 0.935 <= cover / n <= 0.965


class ScatteringPhysics:
    """Distance d exp(N(0, 0.02 + 10 noise)): 2% scatter without perception noise, 22% at 2 cm."""

    name = "stand-in"

    def __init__(self, calibration):
        self.calibration = calibration

    def sample(self, command, context, rng):
        d = command.distance_m * math.exp(rng.normal(0.0, 0.02 + 10.0 * context.perception_noise_m))
        h = command.heading_rad
        return KickResult.from_displacement(d * math.cos(h), d * math.sin(h), contact=True,
                                            fell=False, elapsed_s=2.4,
                                            interpolation_time_s=command.interpolation_time_s or 0.2)


@pytest.fixture
def scattering(tmp_path, monkeypatch):
    cfg = tmp_path / "configs"
    (cfg / "surfaces").mkdir(parents=True)
    (cfg / "surfaces" / "lab_carpet.toml").write_text("[surface]\n")
    monkeypatch.setenv("KICKSIM_CONFIG_DIR", str(cfg))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sweep, "_model", lambda kick, state: ScatteringPhysics(sweep._calibration(kick)))
    return cfg


GRID_ARGS = ["--surface", "lab_carpet", "--distances-m", "1.0,2.0", "--headings-deg", "0",
             "--noise-m", "0,0.02", "--repeats", "6"]


def test_precision_gives_the_noisy_conditions_more_kicks(scattering, capsys):
    """Without noise 6 kicks pin the mean to +-1.6%: they stay at 6. At 2 cm the scatter is 22%,
    which needs about 74 kicks for +-5%: they get rounds of 6 up to the cap of 60. The held-out
    kicks of --validate follow the same rule."""
    code = main(["fit-kick-model", *GRID_ARGS, "--precision", "0.05", "--max-repeats", "60",
                 "--validate", "--json"])
    out = json.loads(capsys.readouterr().out)
    doc = json.loads((scattering / "kick_models" / "lab_carpet.json").read_text())
    sizes = {(d, n): len(node["distance_m"]) for node, (d, n) in
             zip(doc["nodes"], [(1.0, 0.0), (1.0, 0.02), (2.0, 0.0), (2.0, 0.02)], strict=True)}
    assert sizes == {(1.0, 0.0): 6, (1.0, 0.02): 60, (2.0, 0.0): 6, (2.0, 0.02): 60}
    assert doc["provenance"]["precision"] == 0.05 and doc["provenance"]["max_repeats"] == 60
    assert "--precision 0.05 --max-repeats 60" in doc["provenance"]["command"]
    v = out["validation"]
    assert v["conditions"] == 4
    assert v["mean_within_established"] + v["mean_outside_established"] + v["mean_undetermined"] == 4
    # the deterministic-looking conditions (2% scatter, 6 kicks a side) are shown within 5%
    assert v["mean_within_established"] >= 2
    assert code == 0  # the model was built; a failed validation is reported, not an error
    import pandas as pd

    held = pd.read_csv(scattering.parent / "results" / "kick_models" / "lab_carpet_holdout.csv")
    counts = held.groupby(["cmd_distance_m", "perception_noise_m"]).size()
    assert counts.xs(0.0, level=1).tolist() == [6, 6]
    assert all(18 <= n <= 60 and n % 6 == 0 for n in counts.xs(0.02, level=1))


def test_validation_prints_intervals_and_verdicts(scattering, capsys):
    assert main(["fit-kick-model", *GRID_ARGS]) == 0
    capsys.readouterr()
    code = main(["validate-kick-model", "--surface", "lab_carpet", "--repeats", "6"])
    out = capsys.readouterr().out
    assert "95% interval" in out and "verdict" in out
    assert "mean distance by its 95% interval: within 5% shown in" in out
    assert code in (0, 1)


@pytest.mark.parametrize("args,message", [
    (["--precision", "0"], "--precision must be in (0, 1), got 0"),
    (["--precision", "1.5"], "--precision must be in (0, 1), got 1.5"),
    (["--precision", "0.02", "--max-repeats", "4"], "--max-repeats (4) must be at least --repeats (6)"),
])
def test_bad_precision_arguments_exit_2_before_any_kick(scattering, capsys, args, message):
    assert main(["fit-kick-model", *GRID_ARGS, *args]) == 2
    assert message in capsys.readouterr().err
    assert not (scattering / "kick_models").exists()
    assert not (scattering.parent / "results" / "kick_model_lab_carpet").exists()
