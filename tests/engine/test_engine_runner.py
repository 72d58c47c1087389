"""The runner: reproducible whatever the workers, backend and chunking; failures and resume."""

import json
import subprocess
import sys

import pandas as pd
import pytest

from kicksim.experiment.backends import Backend
from kicksim.experiment.config import load_experiment
from kicksim.experiment.runner import start_run
from kicksim.experiment.store import read_trials


def _run(cfg_path, out, jobs=1, backend="loky", chunk_size=None, overrides=()):
    cfg = load_experiment(cfg_path, list(overrides), chunk_size=chunk_size)
    start_run(cfg, Backend(backend, jobs), out=out, progress=False)
    return read_trials(out)


def test_trials_table_identical_across_jobs_chunks_and_dask(synthetic_text, tmp_path, write_toml):
    p = write_toml("syn.toml", synthetic_text)
    ref = _run(p, tmp_path / "j1", jobs=1)
    assert len(ref) == 4 * 40
    assert ref["failed"].any(), "the design includes failed trials"
    pd.testing.assert_frame_equal(ref, _run(p, tmp_path / "j2", jobs=2))
    pd.testing.assert_frame_equal(ref, _run(p, tmp_path / "c3", jobs=2, chunk_size=3))
    pd.testing.assert_frame_equal(ref, _run(p, tmp_path / "c40", jobs=1, chunk_size=40))
    pd.testing.assert_frame_equal(ref, _run(p, tmp_path / "dask", jobs=2, backend="dask"))


def test_same_seed_same_numbers_other_seed_other_numbers(synthetic_text, tmp_path, write_toml):
    p = write_toml("syn.toml", synthetic_text)
    a = _run(p, tmp_path / "a")
    b = _run(p, tmp_path / "b")
    c = _run(p, tmp_path / "c", overrides=["experiment.seed=12"])
    pd.testing.assert_frame_equal(a, b)
    assert not a["value"].equals(c["value"])


def test_condition_seeds_do_not_depend_on_sweep_position(synthetic_text, tmp_path, write_toml):
    p1 = write_toml("a.toml", synthetic_text)
    p2 = write_toml("b.toml", synthetic_text.replace("[0.2, 0.7]", "[0.7, 0.2]"))
    a, b = _run(p1, tmp_path / "a"), _run(p2, tmp_path / "b")
    key = ["workload.success_probability", "workload.value_mean", "trial"]
    a = a.sort_values(key).reset_index(drop=True).drop(columns="condition_id")
    b = b.sort_values(key).reset_index(drop=True).drop(columns="condition_id")
    pd.testing.assert_frame_equal(a, b)


def test_failing_trial_becomes_failed_row_with_error(synthetic_text, tmp_path, write_toml):
    df = _run(write_toml("syn.toml", synthetic_text), tmp_path / "r")
    failed = df[df["failed"]]
    assert len(failed) > 0
    assert failed["error"].str.contains("SyntheticTrialFailure").all()
    assert failed["value"].isna().all()
    assert df.loc[~df["failed"], "error"].isna().all()


def test_failure_rate_above_threshold_stops_with_message(synthetic_text, tmp_path, write_toml, cli):
    p = write_toml(
        "syn.toml", synthetic_text.replace("fail_probability = 0.05", "fail_probability = 0.6")
    )
    code, out, err = cli("run", p, "--out", tmp_path / "r", "--jobs", "1", "--no-progress")
    assert code == 1
    assert "max_failure_rate" in err and "SyntheticTrialFailure" in err
    manifest = json.loads((tmp_path / "r" / "manifest.json").read_text())
    assert manifest["status"] == "failed"
    assert manifest["chunks_done"], "finished chunks are kept"


def test_paired_design_shares_seeds_across_paired_axis(synthetic_text, tmp_path, write_toml):
    text = synthetic_text.replace(
        "max_failure_rate = 0.5",
        'max_failure_rate = 0.5\npaired = true\npaired_axes = ["workload.value_mean"]',
    )
    df = _run(write_toml("syn.toml", text), tmp_path / "r")
    a = df[(df["workload.value_mean"] == 0.0) & (df["workload.success_probability"] == 0.2)]
    b = df[(df["workload.value_mean"] == 1.0) & (df["workload.success_probability"] == 0.2)]
    ok = ~(a["failed"].to_numpy() | b["failed"].to_numpy())
    diff = b["value"].to_numpy()[ok] - a["value"].to_numpy()[ok]
    assert diff == pytest.approx(1.0)
    paired = pd.read_csv(tmp_path / "r" / "paired.csv")
    row = paired[(paired["metric"] == "success")].iloc[0]
    assert row["mcnemar_p"] == 1.0 and row["diff_b_minus_a"] == 0.0


def test_sequential_stopping_grows_only_unfinished_conditions(synthetic_text, tmp_path, write_toml):
    text = """
    [experiment]
    kind = "synthetic"
    trials = 20
    chunk_size = 20
    [sweep]
    "workload.value_sd" = [0.1, 3.0]
    [workload]
    work_s = 0.0
    [stop]
    metric = "value"
    ci_halfwidth = 0.5
    max_trials = 200
    """
    df = _run(write_toml("seq.toml", text), tmp_path / "r")
    n = df.groupby("workload.value_sd").size()
    assert n[0.1] == 20  # already tight after the first round
    assert 20 < n[3.0] <= 200  # kept going until the interval was narrow enough


def test_resume_refuses_changed_config(synthetic_text, tmp_path, write_toml, cli):
    p = write_toml("syn.toml", synthetic_text)
    code, *_ = cli("run", p, "--out", tmp_path / "r", "--jobs", "1", "--no-progress")
    assert code == 0
    p.write_text(synthetic_text.replace("seed = 11", "seed = 12"))
    code, _, err = cli("run", "--resume", tmp_path / "r", "--jobs", "1", "--no-progress")
    assert code == 2 and "experiment.seed" in err


def test_out_dir_that_is_not_empty_is_refused(synthetic_text, tmp_path, write_toml, cli):
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "x").write_text("keep me")
    code, _, err = cli(
        "run", write_toml("syn.toml", synthetic_text), "--out", tmp_path / "r", "--no-progress"
    )
    assert code == 2 and "--out" in err
    assert (tmp_path / "r" / "x").read_text() == "keep me"


def test_run_cli_prints_summary_and_ends_with_run_dir(synthetic_text, tmp_path, write_toml, cli):
    p = write_toml("syn.toml", synthetic_text)
    code, out, _ = cli(
        "run", p, "--out", tmp_path / "r", "--jobs", "1", "--no-progress", "--trials", "10"
    )
    assert code == 0
    lines = out.strip().splitlines()
    assert lines[-1] == str(tmp_path / "r")
    assert "success: rate; denominator: trials; Wilson" in out and "MCSE" in out
    summary = pd.read_csv(tmp_path / "r" / "summary.csv")
    assert set(summary["metric"]) == {"success", "value"}
    assert (summary["trials"] == 10).all()
    manifest = json.loads((tmp_path / "r" / "manifest.json").read_text())
    for key in (
        "config",
        "config_hash",
        "root_seed",
        "git",
        "versions",
        "host",
        "started_at",
        "ended_at",
        "chunks_done",
    ):
        assert key in manifest
    # whether the game loop ran compiled (the rows are the same; the run time is not)
    from kicksim.compiled import compiled_status

    assert manifest["host"]["game_loop"] == compiled_status()
    code, out, _ = cli("export", tmp_path / "r", "--csv")
    assert code == 0
    csv = pd.read_csv(out.strip().splitlines()[-1])
    assert len(csv) == 40 and {"condition_id", "trial", "failed", "error", "value"} <= set(
        csv.columns
    )


def test_help_does_not_import_pybullet():
    code = "import sys, kicksim.cli as c; c.build_parser(); print('pybullet' in sys.modules, 'numpy' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.split()[0] == "False"
