"""The compiled game loop (kicksim/compiled.py): the same numbers as its source, and a guard that
never lets a stale build run.

The equality check runs the main study's three scenarios and the UKF game through ``kicksim run``
twice, compiled and with ``KICKSIM_PURE_PYTHON=1``, and compares the trial tables cell for cell.
It can detect any difference in the float arithmetic or the control flow mypyc's C code takes
on these trials (a different draw, branch or rounding changes a row); it cannot detect a
difference on a path these trials never take. It is skipped when this install is not compiled
(no C compiler or mypy at install time), and says so.
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import kicksim.scenarios.game
from kicksim.compiled import (
    COMPILED_MODULES,
    MANIFEST,
    PURE_ENV,
    SourceFinder,
    compiled_status,
    is_compiled,
    source_digest,
    source_path,
    stale_modules,
)

REPO = Path(__file__).resolve().parents[1]


def _fake_package(root: Path, edited: str | None = None) -> Path:
    """A package root holding copies of the compiled modules' sources and a manifest of them;
    ``edited``: one module whose source is changed after the 'build'."""
    pkg = root / "kicksim"
    sources = {}
    for m in COMPILED_MODULES:
        dst = source_path(m, pkg)
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_bytes(source_path(m).read_bytes())
        sources[m] = source_digest(dst)
    (pkg / MANIFEST).write_text(json.dumps({"mypy": "test", "sources": sources}))
    if edited is not None:
        path = source_path(edited, pkg)
        path.write_text(path.read_text() + "\n# edited\n")
    return pkg


def test_the_guard_names_an_edited_source_and_trusts_an_unchanged_build(tmp_path, monkeypatch):
    monkeypatch.delenv(PURE_ENV, raising=False)
    fresh = _fake_package(tmp_path / "a")
    assert compiled_status(fresh) == "compiled"
    edited = _fake_package(tmp_path / "b", edited="kicksim.scenarios.walking")
    assert stale_modules(json.loads((edited / MANIFEST).read_text()), edited) == [
        "kicksim.scenarios.walking"
    ]
    assert compiled_status(edited) == "source (edited since compiled: kicksim.scenarios.walking)"
    monkeypatch.setenv(PURE_ENV, "1")
    assert compiled_status(fresh) == f"source ({PURE_ENV}=1)"
    (fresh / MANIFEST).unlink()
    assert compiled_status(fresh) == "source (not compiled at install)"


def test_the_source_finder_loads_the_py_file_of_a_compiled_module(tmp_path):
    pkg = _fake_package(tmp_path)
    spec = SourceFinder(COMPILED_MODULES, pkg).find_spec("kicksim.scenarios.game")
    assert spec is not None and spec.origin == str(pkg / "scenarios" / "game.py")
    assert SourceFinder(COMPILED_MODULES, pkg).find_spec("kicksim.strategies.game") is None


def test_frozen_dataclasses_of_compiled_modules_pickle():
    """Tasks carry these to the worker processes; compiled, the default unpickling fails on a
    frozen dataclass (see kicksim.toolkit.pickling)."""
    from kicksim.core.belief import OpponentEstimate, PoseBelief
    from kicksim.core.geometry import Pose2D
    from kicksim.core.region import KickRegion, RegionParams
    from kicksim.scenarios.localization import LocalizationParams
    from kicksim.scenarios.perception import Detection, PerceptionParams
    from kicksim.scenarios.walking import WalkParams
    from kicksim.strategies.placement import Placement

    objs = [
        Pose2D(1.0, -2.0, 0.5),
        PoseBelief(1.0, 2.0, 0.1, np.diag([0.01, 0.02, 0.03])),
        OpponentEstimate(1.0, 2.0, 3.0),
        RegionParams(edge_buffer_m=0.25),
        KickRegion(RegionParams(edge_buffer_m=0.25)),
        LocalizationParams(mode="fixed", fixed_correlation_s=2.0),
        Detection("ball", 1.5, 0.2),
        PerceptionParams(fov_deg=50.0),
        WalkParams(),
        Placement("spot", 0.01),
    ]
    for o in objs:
        back = pickle.loads(pickle.dumps(o))
        assert type(back) is type(o) and repr(back) == repr(o)


def _run(experiment: str, out: Path, *, pure: bool, extra: tuple[str, ...] = ()) -> pd.DataFrame:
    env = {k: v for k, v in os.environ.items() if k != PURE_ENV}
    if pure:
        env[PURE_ENV] = "1"
    cmd = [sys.executable, "-m", "kicksim", "run", str(REPO / "experiments" / experiment)]
    cmd += ["--out", str(out), "--jobs", "1", "--no-progress", "--no-summary", *extra]
    subprocess.run(cmd, check=True, env=env, capture_output=True, text=True)
    return pd.read_parquet(out / "trials")


@pytest.mark.slow
def test_compiled_runs_give_the_rows_of_the_source(tmp_path):
    if not is_compiled(kicksim.scenarios.game):
        pytest.skip(f"this install runs the source ({compiled_status()}): nothing to compare")
    runs = [
        ("game_vs_challenge.toml", ("--trials", "4")),  # game, passing, dribbling x 3 noise levels
        ("game.toml", ("--trials", "6", "--set", "localization.mode=ukf")),
    ]
    for i, (experiment, extra) in enumerate(runs):
        compiled = _run(experiment, tmp_path / f"c{i}", pure=False, extra=extra)
        source = _run(experiment, tmp_path / f"s{i}", pure=True, extra=extra)
        assert len(compiled) > 0 and list(compiled.columns) == list(source.columns)
        pd.testing.assert_frame_equal(compiled, source, check_exact=True)
