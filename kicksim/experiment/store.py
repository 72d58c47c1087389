"""The results store: ``results/<experiment>/<run-id>/`` with manifest, trial parts and summary.

Every file is written to a temporary name in the same folder and renamed into place, so a crash or
a kill never leaves a half-written part or manifest. The part files are the source of truth for
which chunks are done; the manifest records the same for people and tools.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import json
import os
import platform
import socket
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

import pandas as pd

from kicksim.errors import ConfigError

MANIFEST = "manifest.json"
TRIALS_DIR = "trials"
SUMMARY = "summary.csv"
PAIRED = "paired.csv"
PART_FMT = "part-{:05d}.parquet"
ENGINE_COLUMNS = ("condition_id", "trial", "failed", "error")

_VERSION_PACKAGES = (
    "kicksim", "numpy", "scipy", "pandas", "pyarrow", "joblib", "filterpy", "pybullet",
    "matplotlib", "dask", "distributed",
)


def now_iso() -> str:
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


@contextlib.contextmanager
def atomic_path(path: Path):
    """Yield a temporary path next to ``path``; on success rename it into place, else remove it."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: Path, data: bytes) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=False, default=str) + "\n")


def atomic_write_frame(path: Path, df: pd.DataFrame, fmt: str = "parquet") -> None:
    with atomic_path(path) as tmp:
        if fmt == "parquet":
            df.to_parquet(tmp, index=False, engine="pyarrow")
        else:
            df.to_csv(tmp, index=False)


def package_versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in _VERSION_PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def git_state(repo: Path) -> dict[str, Any]:
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, timeout=10
        )
        if commit.returncode != 0:
            return {"commit": None, "dirty": None}
        status = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=repo,
            capture_output=True, text=True, timeout=10,
        )
        return {"commit": commit.stdout.strip(), "dirty": bool(status.stdout.strip())}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}


def host_info() -> dict[str, Any]:
    return {
        "hostname": socket.gethostname(),
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
    }


class RunStore:
    """One run directory."""

    def __init__(self, root: Path):
        self.root = Path(root)

    @property
    def manifest_path(self) -> Path:
        return self.root / MANIFEST

    @property
    def trials_dir(self) -> Path:
        return self.root / TRIALS_DIR

    def part_path(self, chunk_index: int) -> Path:
        return self.trials_dir / PART_FMT.format(chunk_index)

    @classmethod
    def create(cls, root: Path, manifest: dict[str, Any]) -> RunStore:
        root = Path(root)
        if root.exists() and any(root.iterdir()):
            raise ConfigError(
                "the output directory exists and is not empty (use --resume to continue a run)",
                source=str(root), key="--out",
            )
        (root / TRIALS_DIR).mkdir(parents=True, exist_ok=True)
        store = cls(root)
        store.write_manifest(manifest)
        return store

    @classmethod
    def open(cls, root: Path) -> RunStore:
        store = cls(root)
        if not store.manifest_path.is_file():
            raise ConfigError("not a kicksim run directory (no manifest.json)", source=str(root))
        return store

    def read_manifest(self) -> dict[str, Any]:
        try:
            return json.loads(self.manifest_path.read_text())
        except json.JSONDecodeError as e:
            raise ConfigError(f"manifest.json is not valid JSON: {e}", source=str(self.manifest_path)) from None

    def write_manifest(self, manifest: dict[str, Any]) -> None:
        atomic_write_json(self.manifest_path, manifest)

    def done_chunks(self) -> set[int]:
        """Chunk indices whose part file is complete; stray temporary files are removed."""
        done = set()
        if not self.trials_dir.is_dir():
            return done
        for p in self.trials_dir.iterdir():
            if p.name.endswith(".tmp"):
                p.unlink(missing_ok=True)
            elif p.name.startswith("part-") and p.suffix == ".parquet":
                done.add(int(p.stem.split("-")[1]))
        return done

    def stored_trials(self) -> int:
        """Rows in the finished part files (from their metadata, without reading them)."""
        import pyarrow.parquet as pq

        return sum(pq.read_metadata(self.part_path(i)).num_rows for i in self.done_chunks())

    def write_part(self, chunk_index: int, df: pd.DataFrame) -> None:
        atomic_write_frame(self.part_path(chunk_index), df)

    def read_trials(self) -> pd.DataFrame:
        return read_trials(self.root)


def present_columns(part: Path, wanted) -> list[str]:
    """Those of ``wanted`` that a part file has (a chunk of failed trials lacks the outcomes)."""
    import pyarrow.parquet as pq

    names = set(pq.read_schema(part).names)
    return [c for c in wanted if c in names]


def read_part_columns(part: Path, columns) -> pd.DataFrame:
    return pd.read_parquet(part, engine="pyarrow", columns=present_columns(part, columns))


def read_trials(run_dir: str | Path, columns: list[str] | None = None) -> pd.DataFrame:
    """All trial rows of a run, sorted by condition and trial: the run's trials table.

    ``columns`` reads only those (where a part has them): summaries of millions of trials read
    just their metric columns.
    """

    tdir = Path(run_dir) / TRIALS_DIR
    parts = sorted(tdir.glob("part-*.parquet")) if tdir.is_dir() else []
    if not parts:
        return pd.DataFrame(columns=list(ENGINE_COLUMNS))
    frames = [pd.read_parquet(p, engine="pyarrow") if columns is None else read_part_columns(p, columns)
              for p in parts]
    nonempty = [f for f in frames if len(f)]
    if not nonempty:
        return frames[0]
    df = pd.concat(nonempty, ignore_index=True, sort=False)
    del frames, nonempty
    df = df.sort_values(["condition_id", "trial"], kind="stable").reset_index(drop=True)
    return normalise_dtypes(df)


def normalise_dtypes(df: pd.DataFrame) -> pd.DataFrame:
    """Give every column the same dtype whatever chunks its values came from.

    Failed rows carry no outcome values, so a column can arrive as bool in one chunk and missing in
    another; dtypes are settled from the values alone: booleans with gaps become pandas' nullable
    ``boolean``, numbers with gaps ``float64``.
    """
    for col in df.columns:
        s = df[col]
        if col in ("condition_id", "trial"):
            df[col] = s.astype("int64")
        elif col == "failed":
            df[col] = s.astype(bool)
        elif s.dtype == object or pd.api.types.is_string_dtype(s):
            inferred = pd.api.types.infer_dtype(s, skipna=True)
            if inferred == "boolean":
                df[col] = s.astype("boolean")
            elif inferred in ("integer", "floating", "mixed-integer-float", "decimal"):
                df[col] = pd.to_numeric(s, errors="coerce").astype("float64")
            elif inferred == "empty" and col != "error":
                df[col] = s.astype("float64")
            else:  # text: object dtype, None where missing
                df[col] = s.astype(object).where(s.notna(), None)
    return df


def new_run_id(config_hash: str) -> str:
    return dt.datetime.now().strftime("%Y%m%d-%H%M%S") + f"-{config_hash[:6]}"
