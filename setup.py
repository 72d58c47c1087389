"""Build hook: compile the game loop's modules with mypyc (see kicksim/compiled.py).

Everything else about the package is in pyproject.toml. The compiled modules are optional: with
KICKSIM_COMPILE=0, without mypy or without a working C compiler the install is pure Python and
runs the same numbers, slower.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent


def _compiled_spec():
    """kicksim/compiled.py, loaded by path (importing the package would run its import guard)."""
    spec = importlib.util.spec_from_file_location(
        "_kicksim_compiled", HERE / "kicksim" / "compiled.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


COMPILED = _compiled_spec()


def _interpreted(reason: str) -> list:
    """No extension modules: the interpreted install (an earlier in-place build's manifest goes,
    so that its compiled modules are not used)."""
    print(f"kicksim: {reason}, installing the interpreted modules only", file=sys.stderr)
    (HERE / "kicksim" / COMPILED.MANIFEST).unlink(missing_ok=True)
    return []


def _ext_modules() -> list:
    if os.environ.get("KICKSIM_COMPILE", "1") == "0":
        return _interpreted("KICKSIM_COMPILE=0")
    try:
        from mypyc.build import mypycify
    except ImportError:
        return _interpreted("mypy (mypyc) not available")
    paths = [str(COMPILED.source_path(m, Path("kicksim"))) for m in COMPILED.COMPILED_MODULES]
    # the project's [tool.mypy] section is for `make typecheck`; here mypy only has to type the
    # compiled modules (its notes would count as errors and stop the build)
    try:
        exts = mypycify(
            [
                "--config-file=",
                "--python-version=3.11",
                "--ignore-missing-imports",
                "--disable-error-code=annotation-unchecked",
                *paths,
            ],
            opt_level="3",
            group_name="kicksim",
        )
    except (Exception, SystemExit) as e:  # a mypy version that refuses the code: stay interpreted
        return _interpreted(f"mypyc could not compile the game loop ({e!r})")
    for ext in exts:
        ext.optional = True  # no working C compiler: the interpreted install
    return exts


class BuildExtWithManifest(build_ext):
    """build_ext that records the digest of every compiled source (kicksim/compiled.json), so that
    kicksim can tell a compiled module from an edited source at import."""

    def run(self):
        out_root = Path("kicksim") if self.inplace else Path(self.build_lib) / "kicksim"
        manifest = out_root / COMPILED.MANIFEST
        manifest.unlink(missing_ok=True)
        outputs = [Path(self.get_ext_fullpath(ext.name)) for ext in self.extensions]
        for out in outputs:  # an earlier build's modules must not pass for this one's
            out.unlink(missing_ok=True)
        super().run()
        if not self.extensions:
            return
        if not all(out.is_file() for out in outputs):
            # a compiler failure (the extensions are optional): stay interpreted
            print(
                "kicksim: compiling failed, installing the interpreted modules only",
                file=sys.stderr,
            )
            return
        import mypy.version

        sources = {
            m: COMPILED.source_digest(COMPILED.source_path(m, HERE / "kicksim"))
            for m in COMPILED.COMPILED_MODULES
        }
        out_root.mkdir(parents=True, exist_ok=True)
        manifest.write_text(
            json.dumps({"mypy": mypy.version.__version__, "sources": sources}, indent=1)
        )


setup(ext_modules=_ext_modules(), cmdclass={"build_ext": BuildExtWithManifest})
