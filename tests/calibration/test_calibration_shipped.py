"""The shipped calibration and kick-model files: one per surface, loadable, with provenance."""

import json
import tomllib

import numpy as np
import pytest

from kicksim.calibration.fit import PAPER_A, PAPER_B
from kicksim.outcome.base import KickCommand, KickContext
from kicksim.outcome.surrogate import SurrogateKickModel, model_path_for
from kicksim.paths import REPO_ROOT, preset_names

SURFACES = preset_names("surfaces")


def test_at_least_three_surfaces_with_distinct_laws():
    assert len(SURFACES) >= 3
    laws = set()
    for s in SURFACES:
        doc = tomllib.loads((REPO_ROOT / "configs" / "calibration" / f"{s}.toml").read_text())
        laws.add((round(doc["calibration"]["a"], 3), round(doc["calibration"]["b"], 3)))
    assert len(laws) == len(SURFACES)


@pytest.mark.parametrize("surface", SURFACES)
def test_calibration_file_is_complete(surface):
    from kicksim.sim.surfaces import load_calibration

    doc = tomllib.loads((REPO_ROOT / "configs" / "calibration" / f"{surface}.toml").read_text())
    cal, fit, prov = doc["calibration"], doc["fit"], doc["provenance"]
    assert cal["a"] < 0 and cal["time_unit"] == "s" and cal["distance_unit"] == "mm"
    assert fit["ci_a"][0] <= cal["a"] <= fit["ci_a"][1]
    assert fit["ci_b"][0] <= cal["b"] <= fit["ci_b"][1]
    assert fit["n"] >= 20 and 0 < fit["r2"] <= 1 and fit["se_a"] > 0
    assert prov["source"] == "physics" and prov["surface"] == surface and prov["date"]
    assert load_calibration(surface) == (cal["a"], cal["b"]) != (PAPER_A, PAPER_B)


@pytest.mark.parametrize("surface", SURFACES)
def test_kick_model_file_is_loadable_and_validated(surface):
    path = model_path_for(surface)
    # about 23 bytes per kick (800-950 KB shipped); up to 800 kicks per condition (--precision)
    assert path.stat().st_size < 1_500_000
    doc = json.loads(path.read_text())
    assert doc["surface"] == surface and doc["n_kicks"] >= 300
    assert doc["provenance"]["source"] in ("physics", f"kicks:results/kick_models/{surface}_train.csv")
    assert doc["grid"]["distance_m"][0] <= 0.5 and doc["grid"]["distance_m"][-1] >= 3.5
    assert doc["grid"]["heading_deg"][0] <= -30 and doc["grid"]["heading_deg"][-1] >= 30
    assert min(len(nd["distance_m"]) for nd in doc["nodes"]) >= 10
    # the held-out comparison at the grid conditions is recorded, pass or fail
    assert doc["validation"]["conditions"] == len(doc["nodes"]) and doc["validation"]["at"] == "grid"
    cal = tomllib.loads((REPO_ROOT / "configs" / "calibration" / f"{surface}.toml").read_text())
    assert (doc["calibration"]["a"], doc["calibration"]["b"]) == (cal["calibration"]["a"],
                                                                  cal["calibration"]["b"])
    model = SurrogateKickModel(surface=surface)
    r = model.sample(KickCommand(2.0), KickContext(surface=surface), np.random.default_rng(0))
    assert r.elapsed_s > 0
    s = model.sample_batch(np.full(1000, 2.0), np.zeros(1000), np.full(1000, 0.01), np.random.default_rng(1))
    assert np.all(np.isfinite(s["distance_m"])) and np.median(s["distance_m"]) > 0.5
