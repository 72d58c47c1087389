"""kicksim: Monte Carlo experiments for robot-soccer kicking under uncertainty.

Implements the system of Barrett, Genter, Hester, Quinlan and Stone, "Controlled Kicking under
Uncertainty" (UT Austin Villa, RoboCup 2010): a parameterised kick engine for the Nao, the game
kick-selection strategy (kick region, Algorithm 1) and the challenge strategies, run as batches of
reproducible trials.
"""

__version__ = (
    "0.1.0"  # the one version number: pyproject.toml reads it (setuptools dynamic version)
)

__all__ = ["Run", "compare", "open_run"]

# the game loop's compiled modules, or their sources when edited since the build (kicksim/compiled.py)
from kicksim.compiled import activate as _activate_compiled  # noqa: E402

_activate_compiled()


def __getattr__(name: str):
    """``kicksim.open_run``, ``kicksim.compare`` and ``kicksim.Run``, imported on first use (so
    that ``import kicksim`` stays light for the command line)."""
    if name in __all__:
        from kicksim.analysis import run as _run

        return getattr(_run, name)
    raise AttributeError(f"module 'kicksim' has no attribute {name!r}")
