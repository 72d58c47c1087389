import os

os.environ.setdefault("MPLBACKEND", "Agg")


import subprocess  # noqa: E402
import sys  # noqa: E402

import pytest  # noqa: E402


def pytest_collection_modifyitems(config, items):  # noqa: ARG001 (pytest's hook signature)
    """A test marked ``interpreted`` spies on or patches the internals of a module that kicksim
    compiles (kicksim/compiled.py), which compiled code would not see. When this process runs
    the compiled modules, such a test runs in a subprocess that loads them from their sources
    (``KICKSIM_PURE_PYTHON=1``), so it checks the same code either way."""
    from kicksim.compiled import compiled_status

    if compiled_status() != "compiled":
        return
    for item in items:
        if item.get_closest_marker("interpreted") is not None:
            item.runtest = _in_interpreted_subprocess(item)


def _in_interpreted_subprocess(item):
    from kicksim.compiled import PURE_ENV

    def runtest():
        env = {**os.environ, PURE_ENV: "1"}
        proc = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", item.nodeid],
            cwd=str(item.config.rootpath),
            env=env,
            capture_output=True,
            text=True,
        )
        if proc.returncode != 0:
            pytest.fail(
                f"{item.nodeid} failed with KICKSIM_PURE_PYTHON=1:\n{proc.stdout}\n{proc.stderr}",
                pytrace=False,
            )

    return runtest


@pytest.fixture
def cli(capsys):
    """Run the kicksim CLI in-process; returns (exit code, stdout, stderr)."""
    from kicksim.cli import main

    def _run(*args):
        try:
            code = main([str(a) for a in args])
        except SystemExit as e:  # argparse refuses a flag value: usage and exit 2
            code = e.code
        out, err = capsys.readouterr()
        return code, out, err

    return _run


@pytest.fixture(autouse=True)
def kicksim_data_dir(tmp_path_factory, monkeypatch):
    """Each test's own user data directory (``KICKSIM_DATA_DIR``): what the commands write by
    default lands there, never in ``~/.local/share/kicksim`` or the checkout, and nothing a user
    made there is read."""
    d = tmp_path_factory.mktemp("kicksim-data")
    monkeypatch.setenv("KICKSIM_DATA_DIR", str(d))
    return d
