"""`kicksim calibrate --surface` and `--verify` end to end, with a stand-in for the physics.

The stand-in kicks the ball to exp((t - b) / a) mm with 3% noise on a surface with known a, b and
does not move the ball at t >= 0.48 s, so the tests know the answer. The `calibration` kind's rows
and seeding are checked against the engine's contract.
"""

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from kicksim.calibration import sweep
from kicksim.cli import main
from kicksim.experiment.config import load_experiment
from kicksim.kinds import calibration as calibration_kind
from kicksim.kinds.calibration import KIND
from kicksim.outcome.base import KickResult, interpolation_time_for
from kicksim.toolkit.seeding import streams_for, trial_streams

TRUE_A, TRUE_B = -0.19, 1.70


class StandInPhysics:
    name = "stand-in"

    def __init__(self, calibration):
        self.calibration = calibration

    def sample(self, command, context, rng):
        t = command.interpolation_time_s
        if t is None and self.calibration is not None:
            t = interpolation_time_for(command.distance_m, *self.calibration)
        elif t is None:  # as the physics model: the surface's table, per leg and heading
            from kicksim.sim.surfaces import load_calibration_table

            t = load_calibration_table(context.surface).time_for(
                command.distance_m, command.leg, command.heading_rad
            )
        d = (
            0.0
            if t >= 0.48
            else math.exp((t - TRUE_B) / TRUE_A) / 1000 * math.exp(rng.normal(0, 0.03))
        )
        h = command.heading_rad
        return KickResult.from_displacement(
            d * math.cos(h),
            d * math.sin(h),
            contact=d > 0,
            fell=False,
            elapsed_s=2.4,
            interpolation_time_s=t,
            leg=command.leg or "right",
        )


@pytest.fixture
def stand_in(tmp_path, monkeypatch):
    cfg = tmp_path / "configs"
    (cfg / "surfaces").mkdir(parents=True)
    # a surface that loads (validation loads every surface a run will use before it starts), on a
    # carpet large enough that no stand-in kick stops at its edge
    shipped = (
        Path(__file__).resolve().parents[2] / "configs" / "surfaces" / "competition_carpet.toml"
    )
    text = shipped.read_text().replace("carpet_length_m = 7.4", "carpet_length_m = 100.0")
    (cfg / "surfaces" / "lab_carpet.toml").write_text(
        text.replace("carpet_width_m = 5.4", "carpet_width_m = 100.0")
    )
    monkeypatch.setenv("KICKSIM_CONFIG_DIR", str(cfg))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(
        calibration_kind,
        "_model",
        lambda kick, state: StandInPhysics(calibration_kind._calibration(kick)),
    )
    return cfg


def test_shipped_experiment_file_is_a_valid_calibration_sweep():
    cfg = load_experiment("experiments/calibration.toml")
    times = cfg.resolved["sweep"]["kick.interpolation_time_s"]
    assert cfg.kind.name == "calibration" and cfg.engine["trials"] == 4
    assert min(times) == 0.05 and max(times) == 0.5 and len(times) >= 13
    assert cfg.resolved["sweep"]["kick.leg"] == ["left", "right"]
    assert min(cfg.resolved["sweep"]["kick.heading_outside_deg"]) == -10.0
    assert max(cfg.resolved["sweep"]["kick.heading_outside_deg"]) == 30.0


def test_trial_row_and_seeding_follow_the_engine(stand_in):
    params = {
        "kick": KIND.sections["kick"].validate(
            {"interpolation_time_s": 0.2}, prefix="kick", source="test"
        )
    }
    row = calibration_kind.run_trial(params, streams_for(1), {})
    assert row["interpolation_time_s"] == 0.2 and row["moved"] and row["contact"]
    assert set(row) >= {"distance_m", "heading_deg", "fell", "cmd_distance_m", "perception_noise_m"}
    cfg = sweep.build_config(
        {
            "experiment": {"kind": "calibration", "trials": 2, "seed": 5},
            "kick": {"surface": "lab_carpet"},
            "sweep": {"kick.interpolation_time_s": [0.1, 0.3]},
        }
    )
    kicks = sweep.run_kicks(cfg)
    c = cfg.conditions[1]
    again = calibration_kind.run_trial(c.params, trial_streams(5, c.seed_key, 1), {})
    got = kicks[(kicks["condition"] == 1) & (kicks["trial"] == 1)].iloc[0]
    assert got["distance_m"] == again["distance_m"]
    assert list(kicks["kick.interpolation_time_s"]) == [0.1, 0.1, 0.3, 0.3]


def test_sweep_time_outside_range_is_a_config_error(stand_in, capsys):
    assert main(["calibrate", "--surface", "lab_carpet", "--times-s", "0.04,0.2"]) == 2
    assert "kick.interpolation_time_s" in capsys.readouterr().err


def test_calibrate_surface_refits_and_writes_everything(stand_in, capsys, kicksim_data_dir):
    code = main(
        [
            "calibrate",
            "--surface",
            "lab_carpet",
            "--json",
            "--times-s",
            "0.05,0.1,0.15,0.2,0.25,0.3,0.35,0.4,0.45,0.5",
        ]
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    out = json.loads(captured.out)
    # 2 legs x 4 headings x 10 times x 4 kicks; t = 0.5 s does not move the ball. The default
    # law is fitted on the per-time means of the straight kicks: 9 times that moved it
    assert out["n"] == 9 and out["n_excluded"] == 32
    assert out["ci_a"][0] <= TRUE_A <= out["ci_a"][1] and out["ci_b"][0] <= TRUE_B <= out["ci_b"][1]
    assert len(out["laws"]) == 8
    for law in out["laws"]:  # the stand-in's law is the same for every leg and heading
        assert abs(law["a"] - TRUE_A) < 4 * law["se_a"] and law["n_times"] == 9
    # written to the user data directory, never into the configs it read
    written = kicksim_data_dir / "calibration" / "lab_carpet.toml"
    assert out["written"] == str(written) and f"wrote {written}" in captured.err
    assert not (stand_in / "calibration").exists()
    doc = tomllib.loads(written.read_text())
    assert doc["calibration"]["a"] == pytest.approx(out["a"])
    assert len(doc["law"]) == 8 and {x["leg"] for x in doc["law"]} == {"left", "right"}
    assert doc["fit"]["n_excluded"] == 32 and doc["provenance"]["source"] == "physics"
    assert doc["provenance"]["repeats"] == 4
    from kicksim.sim.surfaces import load_calibration

    assert load_calibration("lab_carpet") == (doc["calibration"]["a"], doc["calibration"]["b"])
    kicks = (stand_in.parent / "results" / "calibration" / "lab_carpet_kicks.csv").read_text()
    assert kicks.count("\n") == 321 and "False" in kicks
    assert (stand_in.parent / "results" / "calibration" / "lab_carpet_fit.png").is_file()
    nodes_png = stand_in.parent / "results" / "calibration" / "lab_carpet_fit_nodes.png"
    assert nodes_png.stat().st_size > 1000
    assert "wrote results/calibration/lab_carpet_fit_nodes.png" in captured.err


def test_verify_shows_refit_beats_stale_constants(stand_in, capsys):
    assert main(["calibrate", "--surface", "lab_carpet", "--repeats", "2"]) == 0
    capsys.readouterr()
    assert main(["calibrate", "--verify", "--surface", "lab_carpet", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    err = out["median_abs_rel_err"]
    assert err["refit"] <= 0.05 < err["paper"]
    cmds = sorted({r["cmd_distance_m"] for r in out["table"] if r["cmd_distance_m"] is not None})
    assert cmds == [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]


def test_verify_without_calibration_says_how_to_make_it(stand_in, capsys):
    assert main(["calibrate", "--verify", "--surface", "lab_carpet"]) == 2
    assert "kicksim calibrate --surface lab_carpet" in capsys.readouterr().err


def test_surface_is_required_and_checked(stand_in, capsys):
    assert main(["calibrate"]) == 2
    assert "--surface" in capsys.readouterr().err
    assert main(["calibrate", "--surface", "nope"]) == 2
    assert "lab_carpet" in capsys.readouterr().err


def test_calibration_row_failure_is_recorded_not_fatal(stand_in, monkeypatch):
    class Broken(StandInPhysics):
        def sample(self, command, context, rng):
            if command.interpolation_time_s == 0.3:
                raise RuntimeError("solver blew up")
            return super().sample(command, context, rng)

    monkeypatch.setattr(calibration_kind, "_model", lambda kick, state: Broken(None))
    cfg = sweep.build_config(
        {
            "experiment": {"kind": "calibration", "trials": 1},
            "kick": {"surface": "lab_carpet"},
            "sweep": {"kick.interpolation_time_s": [0.1, 0.3]},
        }
    )
    kicks = sweep.run_kicks(cfg)
    assert list(kicks["error"] == "") == [True, False]
    assert "solver blew up" in kicks["error"].iloc[1]
    assert np.isnan(kicks["distance_m"].iloc[1])


def test_kicks_stopped_by_the_carpet_edge_are_left_out(stand_in, capsys):
    (stand_in / "surfaces" / "short_carpet.toml").write_text(
        "[surface]\nrolling_deceleration_mps2 = 0.3\nrolling_drag_per_s = 0.2\nlateral_friction = 0.6\n"
        "restitution = 0.1\nball_lateral_friction = 0.8\nball_restitution = 0.6\nfoot_restitution = 0.6\n"
        "carpet_length_m = 4.0\ncarpet_width_m = 3.0\nkick_start_x_m = 0.0\n"
    )
    code = main(
        [
            "calibrate",
            "--surface",
            "short_carpet",
            "--json",
            "--no-write",
            "--times-s",
            "0.05,0.1,0.2,0.3,0.35,0.4",
        ]
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    out = json.loads(captured.out)
    # edge at x = 2.0 - 0.3 = 1.7 m: the stand-in reaches 2.7 m at 0.2 s, 1.6 m at 0.3 s; the
    # three shortest times x 8 legs and headings x 4 kicks stop at the edge
    assert out["n_at_carpet_edge"] == 96 and out["n"] == 3


def test_calibrate_from_an_engine_run(stand_in, capsys, tmp_path, kicksim_data_dir):
    """`kicksim run experiments/calibration.toml` then `kicksim calibrate --from-run RUN_DIR`."""
    from kicksim.paths import REPO_ROOT

    exp = REPO_ROOT / "experiments" / "calibration.toml"
    code = main(
        [
            "run",
            str(exp),
            "--trials",
            "2",
            "--jobs",
            "1",
            "--results",
            str(tmp_path / "res"),
            "--no-progress",
            "--set",
            'kick.surface="lab_carpet"',
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    run_dir = out.strip().splitlines()[-1].strip()
    assert main(["calibrate", "--from-run", run_dir, "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    # 18 times x 8 legs and headings x 2 kicks; t >= 0.48 s does not move the ball
    assert fit["n"] == 16 and fit["n_excluded"] == 32 and fit["surface"] == "lab_carpet"
    assert fit["ci_a"][0] <= TRUE_A <= fit["ci_a"][1]
    doc = tomllib.loads((kicksim_data_dir / "calibration" / "lab_carpet.toml").read_text())
    assert doc["provenance"]["source"] == f"run:{run_dir}"
    assert main(["calibrate", "--from-run", str(tmp_path)]) == 2


def test_data_without_a_trend_is_an_error_not_a_traceback(
    stand_in, monkeypatch, capsys, kicksim_data_dir
):
    class Flat(StandInPhysics):
        def sample(self, command, context, rng):
            d = 1.0 + 0.1 * rng.choice([-1.0, 1.0])  # the same spread at every time, no trend
            return KickResult.from_displacement(
                d,
                0.0,
                contact=True,
                fell=False,
                elapsed_s=2.4,
                interpolation_time_s=command.interpolation_time_s,
            )

    monkeypatch.setattr(calibration_kind, "_model", lambda kick, state: Flat(None))
    assert (
        main(
            [
                "calibrate",
                "--surface",
                "lab_carpet",
                "--times-s",
                "0.1,0.2,0.3",
                "--repeats",
                "4",
                "--seed",
                "1",
            ]
        )
        == 1
    )
    err = capsys.readouterr().err
    assert "no detectable dependence" in err and "Traceback" not in err
    assert not (kicksim_data_dir / "calibration" / "lab_carpet.toml").exists()


@pytest.mark.parametrize("where", ["default law", "leg law"])
def test_a_non_finite_physics_fit_is_refused_before_the_calibration_is_written(
    stand_in, monkeypatch, capsys, where, kicksim_data_dir
):
    import dataclasses

    from kicksim.calibration import fit as fit_mod

    real_law, real_nodes = fit_mod.fit_to_commands, fit_mod.fit_nodes

    def nan_default(*args, **kwargs):  # the default law only (fit_nodes below uses the real one)
        return dataclasses.replace(real_law(*args, **kwargs), a=float("nan"))

    def nodes(*args, **kwargs):
        monkeypatch.setattr(fit_mod, "fit_to_commands", real_law)
        try:
            got = real_nodes(*args, **kwargs)
        finally:
            monkeypatch.setattr(fit_mod, "fit_to_commands", nan_default)
        return got

    def nan_node(*args, **kwargs):
        got = real_nodes(*args, **kwargs)
        return [
            dataclasses.replace(got[0], fit=dataclasses.replace(got[0].fit, b=float("inf"))),
            *got[1:],
        ]

    if where == "default law":
        monkeypatch.setattr(fit_mod, "fit_to_commands", nan_default)
        monkeypatch.setattr(fit_mod, "fit_nodes", nodes)
    else:
        monkeypatch.setattr(fit_mod, "fit_nodes", nan_node)
    code = main(
        ["calibrate", "--surface", "lab_carpet", "--times-s", "0.1,0.2,0.3,0.4", "--repeats", "1"]
    )
    err = capsys.readouterr().err
    assert code == 2 and "not finite" in err and "lab_carpet" in err and "Traceback" not in err, err
    assert ("leg at" in err) == (where == "leg law")
    assert not (kicksim_data_dir / "calibration" / "lab_carpet.toml").exists()


def test_verify_floor_is_each_calibrations_own_scatter():
    """The floor is the scatter of a calibration's kicks about their own mean at each command:
    kicks that repeat exactly have a floor of 0 however far the paper's constants send the same
    command (a mean pooled over both calibrations gave the refit a floor of 9 %, against 3 %)."""
    import pandas as pd

    from kicksim.calibration.verify import verify_summary

    rows = []
    for calibration, achieved in (("refit", 1.0), ("paper", 1.4)):
        for trial in range(3):
            rows.append(
                {
                    "calibration": calibration,
                    "leg": "left",
                    "cmd_heading_deg": 0.0,
                    "cmd_distance_m": 1.0,
                    "distance_m": achieved,
                    "trial": trial,
                    "error": "",
                }
            )
    summary = verify_summary(pd.DataFrame(rows))
    assert summary["floor_abs_rel_dev"] == 0.0
    assert summary["median_abs_rel_err"]["paper"] == pytest.approx(0.4)
