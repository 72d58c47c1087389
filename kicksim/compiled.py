"""The game loop's modules compiled to C with mypyc, and the guard that keeps them honest.

The per-frame work of a game episode (perception, the ball estimate, the walk, the localizer, the
referee, the kick region's checks) is about 140 small Python calls per camera frame; compiled with
mypyc (the compiler that ships with mypy) the same source runs a game episode 2.1-2.5 times as
fast with fixed noise (benchmarks/bench_game.py), with the same IEEE-754 arithmetic, so every row
comes out bit-identical (``tests/test_compiled.py`` checks
that against the source). ``setup.py`` compiles :data:`COMPILED_MODULES` when it can (a C
compiler and mypy at install time; ``KICKSIM_COMPILE=0`` skips it) and records the SHA-256 of
each module's source in ``kicksim/compiled.json``.

A compiled module shadows its ``.py`` file, so an edited source would be silently ignored. On
``import kicksim``, :func:`activate` compares the recorded digests with the sources: if any differ
(or ``KICKSIM_PURE_PYTHON=1`` is set, e.g. to profile or to debug), every compiled module is
loaded from its source instead (all or none: compiled modules call each other directly), with a
warning naming the edited files. Reinstalling (``pip install -e .``, or ``make`` after an edit)
compiles them again.

Strategies (``kicksim/strategies/game.py`` and the other strategy modules) stay interpreted, so a
user can subclass and edit them freely.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import os
import sys
import warnings
from pathlib import Path

#: The modules setup.py compiles: the per-frame path of the game, passing and dribbling episodes
#: (with the observation and action classes they build every frame, the surrogate kick model's
#: sampling and the per-frame random streams).
COMPILED_MODULES = (
    "kicksim.core.belief",
    "kicksim.core.geometry",
    "kicksim.core.region",
    "kicksim.outcome.surrogate",
    "kicksim.scenarios.game",
    "kicksim.scenarios.localization",
    "kicksim.scenarios.opponents",
    "kicksim.scenarios.perception",
    "kicksim.scenarios.walking",
    "kicksim.strategies.actions",
    "kicksim.strategies.candidates",
    "kicksim.strategies.placement",
    "kicksim.toolkit.seeding",
)

#: Written by setup.py next to the compiled modules: ``{"mypy": version, "sources": {module: sha256}}``.
MANIFEST = "compiled.json"

#: Set to 1 to run every compiled module from its source.
PURE_ENV = "KICKSIM_PURE_PYTHON"

_PACKAGE_ROOT = Path(__file__).resolve().parent


def source_path(module: str, package_root: Path = _PACKAGE_ROOT) -> Path:
    """The ``.py`` file of ``module`` (a dotted name under ``kicksim``)."""
    parts = module.split(".")
    assert parts[0] == "kicksim", module
    return package_root.joinpath(*parts[1:]).with_suffix(".py")


def source_digest(path: Path) -> str:
    """SHA-256 of a source file's bytes."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def read_manifest(package_root: Path = _PACKAGE_ROOT) -> dict | None:
    """The build's manifest, or None for an interpreted install (nothing compiled)."""
    path = package_root / MANIFEST
    if not path.is_file():
        return None
    return json.loads(path.read_text())


def stale_modules(manifest: dict, package_root: Path = _PACKAGE_ROOT) -> list[str]:
    """The compiled modules whose source differs from what was compiled (or is gone)."""
    stale = []
    for module, digest in manifest["sources"].items():
        path = source_path(module, package_root)
        if not path.is_file() or source_digest(path) != digest:
            stale.append(module)
    return stale


class SourceFinder:
    """A meta path finder that loads the named modules from their ``.py`` files, ahead of the
    compiled extension modules beside them."""

    def __init__(self, modules, package_root: Path = _PACKAGE_ROOT):
        self.paths = {m: source_path(m, package_root) for m in modules}

    def find_spec(self, fullname, path=None, target=None):  # noqa: ARG002 (the finder protocol)
        src = self.paths.get(fullname)
        if src is None or not src.is_file():
            return None
        loader = importlib.machinery.SourceFileLoader(fullname, str(src))
        return importlib.util.spec_from_file_location(fullname, src, loader=loader)


def compiled_status(package_root: Path = _PACKAGE_ROOT) -> str:
    """What this process runs: 'compiled', 'source (KICKSIM_PURE_PYTHON=1)', 'source (edited
    since compiled: ...)' or 'source (not compiled at install)'."""
    manifest = read_manifest(package_root)
    if manifest is None:
        return "source (not compiled at install)"
    if os.environ.get(PURE_ENV, "") not in ("", "0"):
        return f"source ({PURE_ENV}=1)"
    stale = stale_modules(manifest, package_root)
    if stale:
        return "source (edited since compiled: " + ", ".join(stale) + ")"
    return "compiled"


def is_compiled(module) -> bool:
    """Whether an imported module is the compiled extension (not its source)."""
    return not str(getattr(module, "__file__", "")).endswith(".py")


def activate(package_root: Path = _PACKAGE_ROOT) -> str:
    """Load the compiled modules from source unless the build is complete and current (see the
    module docstring): when it is stale, when ``KICKSIM_PURE_PYTHON`` asks for it, and when no
    manifest says a build finished (so that the stray extension modules of a failed or older
    build are never imported). Returns :func:`compiled_status`."""
    status = compiled_status(package_root)
    if status == "compiled":
        return status
    if status.startswith("source (edited"):
        warnings.warn(
            f"kicksim: {status[len('source (') : -1]}; running all compiled modules from their "
            "source (slower). Reinstall (`pip install -e .` or `make`) to compile them again.",
            RuntimeWarning,
            stacklevel=3,
        )
    if not any(isinstance(f, SourceFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, SourceFinder(COMPILED_MODULES, package_root))
    return status
