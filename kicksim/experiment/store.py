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
import re
import socket
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

import pandas as pd

from kicksim.errors import ConfigError, DataError

MANIFEST = "manifest.json"
DAMAGED_DIR = "damaged"
TRIALS_DIR = "trials"
SUMMARY = "summary.csv"
PAIRED = "paired.csv"
PART_FMT = "part-{:05d}.parquet"
_PART_RE = re.compile(r"part-(\d+)\.parquet")
ENGINE_COLUMNS = ("condition_id", "trial", "failed", "error")

_VERSION_PACKAGES = (
    "kicksim",
    "numpy",
    "scipy",
    "pandas",
    "pyarrow",
    "joblib",
    "filterpy",
    "pybullet",
    "matplotlib",
    "dask",
    "distributed",
)


def now_iso() -> str:
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _fsync_path(path: Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (os.O_DIRECTORY if directory else 0))
    try:
        os.fsync(fd)
    except OSError:  # some file systems cannot fsync a directory; the data itself was synced
        if not directory:
            raise
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: Path, sync: bool = True):
    """Yield a temporary path next to ``path``; on success fsync it, rename it into place and fsync
    the folder, else remove it. The file gets the mode any new file would (0666 less the umask),
    not mkstemp's private 0600."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        os.chmod(tmp, 0o666 & ~_umask())
        yield Path(tmp)
        if sync:
            _fsync_path(Path(tmp))
        os.replace(tmp, path)
        if sync:
            _fsync_path(path.parent, directory=True)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: Path, data: bytes, sync: bool = True) -> None:
    with atomic_path(path, sync=sync) as tmp, open(tmp, "wb") as f:
        f.write(data)


def atomic_write_text(path: Path, text: str, sync: bool = True) -> None:
    atomic_write_bytes(path, text.encode("utf-8"), sync=sync)


def atomic_write_json(path: Path, obj: Any, sync: bool = True) -> None:
    atomic_write_text(
        path, json.dumps(obj, indent=2, sort_keys=False, default=str) + "\n", sync=sync
    )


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
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=repo,
            capture_output=True,
            text=True,
            timeout=10,
        )
        return {"commit": commit.stdout.strip(), "dirty": bool(status.stdout.strip())}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}


def _tree_sha256(root: Path, patterns: tuple[str, ...]) -> str | None:
    """SHA-256 over the relative names and contents of the files under ``root`` matching
    ``patterns`` (sorted, so the order of the file system does not matter)."""
    import hashlib

    root = Path(root)
    if not root.is_dir():
        return None
    h = hashlib.sha256()
    files = sorted({p for pat in patterns for p in root.rglob(pat) if p.is_file()})
    for p in files:
        rel = p.relative_to(root).as_posix()
        if "__pycache__" in rel:
            continue
        h.update(rel.encode("utf-8", "surrogateescape") + b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def code_version() -> dict[str, Any]:
    """What decides a trial's result besides its config: the git commit and dirty flag of the
    checkout, a hash of the package source (``kicksim/**/*.py``, the truth when there is no git or
    the tree is dirty), a hash of the shared config files the trials load (``configs/``) and,
    when the user data directory holds calibrations or kick models (which load before the shipped
    ones), a hash of those."""
    from kicksim.paths import REPO_ROOT, USER_CATEGORIES, config_dir, data_dir

    pkg = Path(__file__).resolve().parents[1]
    out = {
        **git_state(REPO_ROOT),
        "source_sha256": _tree_sha256(pkg, ("*.py",)),
        "configs_sha256": _tree_sha256(config_dir(), ("*.toml", "*.json")),
    }
    user = [d for d in (data_dir() / c for c in USER_CATEGORIES) if d.is_dir()]
    if any(p.is_file() for d in user for p in d.iterdir()):
        out["user_data_sha256"] = _tree_sha256(
            data_dir(), tuple(f"{c}/*.{e}" for c in USER_CATEGORIES for e in ("toml", "json"))
        )
    return out


def _version_label(v: dict[str, Any]) -> str:
    if v.get("commit"):
        return f"commit {v['commit'][:12]}{' with local changes' if v.get('dirty') else ''}"
    return f"source {str(v.get('source_sha256'))[:12]} (no git)"


def code_changes(recorded: dict[str, Any] | None, now: dict[str, Any]) -> list[str]:
    """Why the code now differs from the code a run recorded ([] when it is the same)."""
    if not isinstance(recorded, dict) or not recorded.get("source_sha256"):
        return ["the run recorded no code version"]
    out = []
    if recorded.get("source_sha256") != now.get("source_sha256"):
        out.append(
            f"the kicksim source changed ({_version_label(recorded)} then, "
            f"{_version_label(now)} now)"
        )
    if recorded.get("configs_sha256") != now.get("configs_sha256"):
        out.append(
            "the shared config files (configs/: surfaces, calibrations, kick models, "
            "noise presets) changed"
        )
    if recorded.get("user_data_sha256") != now.get("user_data_sha256"):
        out.append(
            "the calibrations or kick models in the user data directory "
            "(kicksim.paths.data_dir) changed"
        )
    return out


class RunLock:
    """An exclusive lock on a run directory (flock on the directory itself), held while a process
    runs it.

    Nothing is written for it, and the operating system drops it when the process ends, however it
    ends, so a killed run never leaves a stale lock. The holder's pid is in the manifest
    (``execution.pid``), for the message.
    """

    def __init__(self, root: Path):
        self.root = Path(root)
        self._fd: int | None = None

    def acquire(self) -> RunLock:
        import fcntl

        fd = os.open(self.root, os.O_RDONLY | os.O_DIRECTORY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            holder = "?"
            with contextlib.suppress(Exception):
                holder = str(json.loads((self.root / MANIFEST).read_text())["execution"]["pid"])
            raise ConfigError(
                f"another kicksim process (pid {holder}) is running this run directory; wait for "
                "it to end (or stop it) before resuming",
                source=str(self.root),
            ) from None
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is not None:
            import fcntl

            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


def host_info() -> dict[str, Any]:
    """Where the run's client ran, and whether its game loop ran compiled (kicksim/compiled.py:
    the rows are the same either way, the run time is not)."""
    from kicksim.compiled import compiled_status

    return {
        "hostname": socket.gethostname(),
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
        "game_loop": compiled_status(),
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
    def create(cls, root: Path, manifest: dict[str, Any], lock: RunLock | None = None) -> RunStore:
        """Make the run directory and write its first manifest. With ``lock``, the lock is taken
        before the directory is checked, so two processes given the same ``--out`` cannot both
        start in it."""
        root = Path(root)
        if root.exists() and not root.is_dir():
            raise ConfigError("exists and is not a directory", source=str(root), key="--out")
        root.mkdir(parents=True, exist_ok=True)
        if lock is not None:
            lock.acquire()
        if any(root.iterdir()):
            if lock is not None:
                lock.release()
            raise ConfigError(
                "the output directory exists and is not empty (use --resume to continue a run)",
                source=str(root),
                key="--out",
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
        """The manifest, checked for the keys every reader needs; a damaged one is a ConfigError
        naming the file and the key."""
        src = str(self.manifest_path)
        try:
            doc = json.loads(self.manifest_path.read_bytes().decode("utf-8"))
        except json.JSONDecodeError as e:
            raise ConfigError(f"manifest.json is not valid JSON: {e}", source=src) from None
        except UnicodeDecodeError as e:
            raise ConfigError(f"manifest.json is not UTF-8 text: {e}", source=src) from None
        except OSError as e:
            raise ConfigError(f"cannot read: {e.strerror or e}", source=src) from None
        check_manifest(doc, src)
        return doc

    def write_manifest(self, manifest: dict[str, Any], sync: bool = True) -> None:
        """Atomic always; ``sync=False`` for the per-chunk progress updates (the parts, which are
        fsync-ed, are the truth about what is done; a crash can at worst leave an older count)."""
        atomic_write_json(self.manifest_path, manifest, sync=sync)

    def check_parts(self) -> None:
        """Refuse a run with a part that cannot be read (truncated, garbage): a DataError naming
        the part, so that no command reports numbers from a damaged run."""
        for i in sorted(self.done_chunks()):
            part_metadata(self.part_path(i))

    def move_aside(self, chunk_index: int, reason: str) -> Path:
        """Move a damaged part to ``<run>/damaged/`` (kept, not deleted) so the chunk runs again."""
        src = self.part_path(chunk_index)
        dest_dir = self.root / DAMAGED_DIR
        dest_dir.mkdir(exist_ok=True)
        dest = dest_dir / f"{src.name}.{dt.datetime.now().strftime('%Y%m%d-%H%M%S')}"
        k = 1
        while dest.exists():
            k += 1
            dest = dest.with_name(f"{dest.name}-{k}")
        os.replace(src, dest)
        atomic_write_text(dest.with_name(dest.name + ".why.txt"), reason + "\n")
        return dest

    def done_chunks(self) -> set[int]:
        """Chunk indices whose part file is complete; stray temporary files are removed."""
        done: set[int] = set()
        if not self.trials_dir.is_dir():
            return done
        for p in self.trials_dir.iterdir():
            if p.name.endswith(".tmp"):
                p.unlink(missing_ok=True)
            else:
                m = _PART_RE.fullmatch(p.name)
                if m:
                    done.add(int(m.group(1)))
        return done

    def stored_trials(self) -> int:
        """Rows in the finished part files (from their metadata, without reading them); a part that
        cannot be read counts none."""
        n = 0
        for i in self.done_chunks():
            try:
                n += part_metadata(self.part_path(i)).num_rows
            except DataError:
                pass
        return n

    def write_part(self, chunk_index: int, df: pd.DataFrame, schema=None) -> None:
        """Write one chunk; with ``schema`` (the run's fixed Arrow schema) every part has the same
        columns and types, so ``pd.read_parquet("<run>/trials")`` reads them as one table."""
        if schema is None:
            atomic_write_frame(self.part_path(chunk_index), df)
            return
        import pyarrow.parquet as pq

        table = frame_to_table(df, schema)
        with atomic_path(self.part_path(chunk_index)) as tmp:
            pq.write_table(table, tmp)

    def read_trials(self) -> pd.DataFrame:
        return read_trials(self.root)


_MANIFEST_KEYS = {
    "kind": str,
    "config": dict,
    "config_hash": str,
    "conditions": list,
    "chunk_size": int,
}


def check_manifest(doc: Any, source: str) -> None:
    """The keys every reader of a manifest relies on, with their types."""
    if not isinstance(doc, dict):
        raise ConfigError("expected a JSON object", source=source)
    for key, typ in _MANIFEST_KEYS.items():
        if key not in doc:
            raise ConfigError(
                "missing (the manifest is damaged or not kicksim's)", source=source, key=key
            )
        if not isinstance(doc[key], typ) or isinstance(doc[key], bool):
            raise ConfigError(
                f"expected {typ.__name__}, got {type(doc[key]).__name__}", source=source, key=key
            )
    exp = doc["config"].get("experiment")
    if not isinstance(exp, dict):
        raise ConfigError("expected a table", source=source, key="config.experiment")
    for i, c in enumerate(doc["conditions"]):
        if not (
            isinstance(c, dict)
            and isinstance(c.get("id"), int)
            and isinstance(c.get("values"), dict)
            and isinstance(c.get("seed_key"), str)
        ):
            raise ConfigError(
                "expected an object with id, values, key and seed_key",
                source=source,
                key=f"conditions[{i}]",
            )
        if c["id"] != i:
            raise ConfigError(
                f"expected id {i}, got {c['id']!r}", source=source, key=f"conditions[{i}].id"
            )


def _part_error(part: Path, e: BaseException) -> DataError:
    return DataError(
        f"{part}: damaged trials part ({type(e).__name__}: {e}); "
        "`kicksim run --resume RUN_DIR` moves it aside and runs its chunk again"
    )


def part_metadata(part: Path):
    """The Parquet metadata of a part, or a DataError naming the file when it cannot be read."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        return pq.read_metadata(part)
    except (OSError, pa.ArrowException, ValueError) as e:
        raise _part_error(part, e) from None


def read_part_table(part: Path, columns=None):
    """A part as an Arrow table (only ``columns`` it has, if given); a DataError names a damaged one."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        if columns is not None:
            names = set(pq.read_schema(part).names)
            columns = [c for c in columns if c in names]
        return pq.read_table(part, columns=columns)
    except (OSError, pa.ArrowException, ValueError) as e:
        raise _part_error(part, e) from None


def present_columns(part: Path, wanted) -> list[str]:
    """Those of ``wanted`` that a part file has (older runs: a chunk of failed trials lacks the
    outcomes)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        names = set(pq.read_schema(part).names)
    except (OSError, pa.ArrowException, ValueError) as e:
        raise _part_error(part, e) from None
    return [c for c in wanted if c in names]


def read_part_columns(part: Path, columns) -> pd.DataFrame:
    return read_part_table(part, list(columns)).to_pandas()


def frame_to_table(df: pd.DataFrame, schema):
    """A chunk's rows as an Arrow table with the run's fixed ``schema``: every column of the schema
    (null where a row has no value: failed trials), in its order, with its type; a column the
    schema does not know is appended with the type Arrow infers."""
    import pyarrow as pa

    arrays, fields = [], []
    n = len(df)
    for f in schema:
        if f.name in df.columns:
            values = df[f.name]
            try:
                arr = pa.array(values, type=f.type, from_pandas=True)
            except (pa.ArrowException, TypeError, ValueError):
                arr = (
                    pa.array([None if _missing(v) else str(v) for v in values], type=pa.string())
                    if pa.types.is_string(f.type)
                    else pa.array(values, from_pandas=True)
                )
                f = pa.field(f.name, arr.type)
        else:
            arr = pa.nulls(n, type=f.type)
        arrays.append(arr)
        fields.append(f)
    for col in df.columns:
        if col not in schema.names:
            arr = pa.array(df[col], from_pandas=True)
            arrays.append(arr)
            fields.append(pa.field(col, arr.type))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


def _missing(v) -> bool:
    try:
        return v is None or bool(pd.isna(v))
    except (TypeError, ValueError):
        return False


def read_trials(run_dir: str | Path, columns: list[str] | None = None) -> pd.DataFrame:
    """All trial rows of a run, sorted by condition and trial: the run's trials table.

    ``columns`` reads only those (where a part has them): summaries of millions of trials read
    just their metric columns.
    """

    tdir = Path(run_dir) / TRIALS_DIR
    parts = sorted(tdir.glob("part-*.parquet")) if tdir.is_dir() else []
    if not parts:
        return pd.DataFrame(columns=list(ENGINE_COLUMNS))
    frames = [read_part_table(p, columns).to_pandas() for p in parts]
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
