import os

os.environ.setdefault("MPLBACKEND", "Agg")


import pytest  # noqa: E402


@pytest.fixture
def cli(capsys):
    """Run the kicksim CLI in-process; returns (exit code, stdout, stderr)."""
    from kicksim.cli import main

    def _run(*args):
        code = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return code, out, err

    return _run
