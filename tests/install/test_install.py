"""The shipped configs install with the package, and where kicksim reads and writes its data.

The fast tests check the lookup order (the user data directory, then ``$KICKSIM_CONFIG_DIR`` or
the shipped configs), the ``configs:`` include prefix and pyproject.toml's package list; the slow
one builds the wheel offline, installs it (not editable) into a fresh virtual environment and runs
``kicksim run`` on a copied experiment file and ``kicksim kick`` from an empty directory.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
from pathlib import Path

import pytest

from kicksim.compiled import read_manifest
from kicksim.errors import ConfigError
from kicksim.paths import (
    config_dir,
    config_file,
    data_dir,
    include_path,
    preset_path,
    shipped_config_dir,
    user_file,
)

REPO = Path(__file__).resolve().parents[2]


def test_every_package_is_listed_in_pyproject():
    """pyproject.toml lists the packages by hand (the configs join from outside kicksim/): a new
    subpackage left out of the list would be missing from a non-editable install."""
    listed = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    on_disk = {
        ".".join(p.parent.relative_to(REPO).parts) for p in (REPO / "kicksim").rglob("__init__.py")
    }
    assert set(listed) == on_disk | {"kicksim.configs", "kicksim.experiments"}


def test_from_a_checkout_the_shipped_configs_are_its_configs_folder(monkeypatch):
    monkeypatch.delenv("KICKSIM_CONFIG_DIR", raising=False)
    assert shipped_config_dir() == REPO / "configs" == config_dir()
    monkeypatch.setenv("KICKSIM_CONFIG_DIR", "/elsewhere")
    assert config_dir() == Path("/elsewhere") and shipped_config_dir() == REPO / "configs"


def test_user_data_dir_defaults(monkeypatch, tmp_path):
    monkeypatch.delenv("KICKSIM_DATA_DIR")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert data_dir() == tmp_path / "xdg" / "kicksim"
    monkeypatch.delenv("XDG_DATA_HOME")
    assert data_dir() == Path.home() / ".local" / "share" / "kicksim"


def test_calibrations_and_kick_models_load_from_the_user_dir_first(kicksim_data_dir):
    shipped = config_dir() / "kick_models" / "competition_carpet.json"
    assert config_file("kick_models", "competition_carpet.json") == shipped
    mine = user_file("kick_models", "competition_carpet.json")
    assert mine == kicksim_data_dir / "kick_models" / "competition_carpet.json"
    mine.parent.mkdir(parents=True)
    mine.write_text("{}")
    assert config_file("kick_models", "competition_carpet.json") == mine
    # only the categories the commands write are looked up there
    (kicksim_data_dir / "surfaces").mkdir()
    (kicksim_data_dir / "surfaces" / "hard_felt.toml").write_text("[surface]\n")
    assert preset_path("surfaces", "hard_felt") == config_dir() / "surfaces" / "hard_felt.toml"


def test_a_first_calibration_in_the_user_dir_keeps_the_side_laws_and_the_shipped_file(
    kicksim_data_dir,
):
    from kicksim.calibration.fit import fit_kick_law
    from kicksim.calibration.store import calibration_path, write_calibration
    from kicksim.sim.surfaces import load_calibration

    shipped = config_dir() / "calibration" / "competition_carpet.toml"
    before = shipped.read_bytes()
    t = [0.1, 0.2, 0.3, 0.4]
    fit = fit_kick_law(t, [2.5, 1.7, 1.1, 0.7])
    written = write_calibration("competition_carpet", fit, source="test")
    assert written == kicksim_data_dir / "calibration" / "competition_carpet.toml"
    assert shipped.read_bytes() == before and calibration_path("competition_carpet") == written
    doc = tomllib.loads(written.read_text())
    assert doc["side_law"] == tomllib.loads(before.decode())["side_law"]
    assert load_calibration("competition_carpet") == (
        doc["calibration"]["a"],
        doc["calibration"]["b"],
    )


def test_configs_prefix_includes_a_shipped_file(tmp_path):
    assert (
        include_path(tmp_path / "e.toml", "configs:region/paper_default.toml")
        == config_dir() / "region" / "paper_default.toml"
    )
    assert include_path(tmp_path / "e.toml", "../x.toml") == tmp_path / ".." / "x.toml"
    for bad in ("configs:", "configs:../pyproject.toml", "configs:/etc/passwd"):
        with pytest.raises(ConfigError, match="inside the shipped configs"):
            include_path(tmp_path / "e.toml", bad)


def test_a_copied_experiment_file_validates_anywhere(tmp_path, cli, monkeypatch):
    shutil.copy(REPO / "experiments" / "game.toml", tmp_path / "game.toml")
    monkeypatch.chdir(tmp_path)
    code, out, err = cli("validate", "game.toml")
    assert code == 0, err


def _site_packages(python: Path) -> Path:
    out = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    )
    return Path(out.stdout.strip())


@pytest.mark.slow
@pytest.mark.sim
def test_a_non_editable_install_runs_from_an_empty_directory(tmp_path):
    """Build the wheel offline from a copy of the source (nothing is written into the checkout),
    install it without its dependencies into a fresh virtual environment that sees this one's
    packages (numpy, pybullet, ...) through a .pth line, and run the console script from an empty
    directory, where no checkout is to be found."""
    pytest.importorskip("setuptools")
    pytest.importorskip("wheel")
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md", "LICENSE"):
        shutil.copy(REPO / name, src / name)
    # the checkout's own compiled modules stay behind: the wheel compiles its own
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.so", "compiled.json")
    shutil.copytree(REPO / "kicksim", src / "kicksim", ignore=ignore)
    shutil.copytree(REPO / "configs", src / "configs", ignore=ignore)
    shutil.copytree(REPO / "experiments", src / "experiments", ignore=ignore)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--no-input"]
    subprocess.run(
        [
            *pip,
            "wheel",
            "--quiet",
            "--no-deps",
            "--no-index",
            "--no-build-isolation",
            "-w",
            str(tmp_path / "dist"),
            str(src),
        ],
        check=True,
        cwd=tmp_path,
    )
    (wheel,) = (tmp_path / "dist").glob("kicksim-*.whl")

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    # this environment's packages, after the venv's own (so its kicksim is the one installed here)
    (_site_packages(python) / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run(
        [
            *pip,
            "--python",
            str(python),
            "install",
            "--quiet",
            "--no-deps",
            "--no-index",
            str(wheel),
        ],
        check=True,
        cwd=tmp_path,
    )

    work = tmp_path / "empty"
    work.mkdir()
    shutil.copy(REPO / "experiments" / "game.toml", work / "game.toml")
    env = {
        "PATH": f"{venv / 'bin'}:/usr/bin:/bin",
        "HOME": str(tmp_path / "home"),
        "KICKSIM_DATA_DIR": str(tmp_path / "data"),
        "MPLBACKEND": "Agg",
    }
    for var in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE"):
        if var in os.environ:
            env[var] = os.environ[var]

    def kicksim(*args):
        r = subprocess.run(
            [str(venv / "bin" / "kicksim"), *args],
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert r.returncode == 0, r.stderr
        return r

    where = subprocess.run(
        [
            str(python),
            "-c",
            "import kicksim, kicksim.paths as p, kicksim.compiled as c; print(kicksim.__file__); "
            "print(p.config_dir()); print(c.compiled_status().split()[0])",
        ],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    site = _site_packages(python)
    # the wheel compiled the game loop where this checkout's install could (a C compiler, mypy)
    compiled_here = read_manifest() is not None
    assert where == [
        str(site / "kicksim" / "__init__.py"),
        str(site / "kicksim" / "configs"),
        "compiled" if compiled_here else "source",
    ]
    sweeps = subprocess.run(  # kicksim calibrate's default sweeps ship with the package
        [
            str(python),
            "-c",
            "from kicksim.paths import shipped_experiment as e; "
            "print(e('calibration.toml'), e('calibration.toml').is_file(), "
            "e('calibration_side.toml').is_file())",
        ],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert sweeps == [str(site / "kicksim" / "experiments" / "calibration.toml"), "True", "True"]
    run = kicksim(
        "run", "game.toml", "--trials", "2", "--jobs", "1", "--no-progress", "--no-summary"
    )
    run_dir = Path(run.stdout.strip().splitlines()[-1].strip())
    assert (work / run_dir).is_dir() and (work / run_dir / "manifest.json").is_file()
    out = kicksim("kick", "--distance", "1.0").stdout  # PyBullet's own notes may follow the JSON
    kick, _ = json.JSONDecoder().raw_decode(out[out.index("{") :])
    assert kick["commanded"]["distance_m"] == 1.0 and 0.3 < kick["rest_dx_m"] < 2.0
    assert sorted(p.name for p in work.iterdir()) == ["game.toml", "results"]
