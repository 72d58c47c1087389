"""The calibration files ``calibration/<surface>.toml`` (written to the user data directory, loaded
from there or the shipped ``configs/``: :mod:`kicksim.paths`).

Layout (the kick engine reads ``[calibration]`` ``a`` and ``b``; the rest is for people)::

    [calibration]            a, b, law, time_unit = "s", distance_unit = "mm", log = "natural"
    [fit]                    se_a, se_b, ci_a, ci_b, confidence, r2, n, residual_sd_s,
                             residual_sd_ln_d, method, n_excluded
    [provenance]             surface, source, date (UTC, ISO 8601), kicksim_version, details...
    [[law]]                  the forward kick's law per leg and heading (``NodeFit.document``)
    [[side_law]]             the side kick's law per leg, kick_type = "side", with its heading
                             bias (``SideNodeFit.document``); [side_kick] their provenance

Written to a temporary file in the same folder, then renamed over the target, so a reader never
sees a half-written file and an error leaves the old calibration in place.
"""

from __future__ import annotations

import datetime as _dt
import tomllib
from pathlib import Path

from kicksim import __version__
from kicksim.calibration.fit import CalibrationFit
from kicksim.errors import ConfigError
from kicksim.paths import config_file, user_file
from kicksim.toolkit.files import write_text_atomic

LAW = "t = a * ln(d) + b"


def calibration_path(surface: str) -> Path:
    """The calibration file loaded for ``surface``: the user data directory's, else the shipped
    one (:func:`kicksim.paths.config_file`)."""
    return config_file("calibration", f"{surface}.toml")


def user_calibration_path(surface: str) -> Path:
    """Where ``kicksim calibrate`` writes the calibration of ``surface`` by default: the user
    data directory (never the shipped file)."""
    return user_file("calibration", f"{surface}.toml")


def calibration_document(
    surface: str,
    fit: CalibrationFit,
    *,
    source: str,
    n_excluded: int = 0,
    details: dict | None = None,
    date: str | None = None,
) -> dict:
    """The TOML document (as a dict) for a fit."""
    prov = {
        "surface": surface,
        "source": source,
        "date": date or _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
        "kicksim_version": __version__,
    }
    prov.update(details or {})
    return {
        "calibration": {
            "a": float(fit.a),
            "b": float(fit.b),
            "law": LAW,
            "time_unit": "s",
            "distance_unit": "mm",
            "log": "natural",
        },
        "fit": {
            "se_a": fit.se_a,
            "se_b": fit.se_b,
            "ci_a": list(fit.ci_a),
            "ci_b": list(fit.ci_b),
            "confidence": fit.confidence,
            "r2": fit.r2,
            "n": fit.n,
            "residual_sd_s": fit.residual_sd_s,
            "residual_sd_ln_d": fit.residual_sd_ln_d,
            "method": fit.method,
            "n_excluded": int(n_excluded),
        },
        "provenance": prov,
    }


def write_toml_atomic(path: Path, doc: dict, header: str = "") -> Path:
    import tomli_w

    return write_text_atomic(path, header + tomli_w.dumps(doc))


def write_calibration(
    surface: str,
    fit: CalibrationFit,
    *,
    source: str,
    n_excluded: int = 0,
    details: dict | None = None,
    path: Path | None = None,
    laws=(),
) -> Path:
    """Write the calibration of ``surface`` (default :func:`user_calibration_path`, the user data
    directory): ``[calibration]`` the default law, ``[[law]]`` one per leg and heading
    (``NodeFit``). The side kick's laws are kept from the file written over, or, for a first file
    at the default place, from the calibration loaded until now (the shipped one)."""
    doc = calibration_document(surface, fit, source=source, n_excluded=n_excluded, details=details)
    target = path or user_calibration_path(surface)
    if laws:
        doc["law"] = [n.document() for n in laws]
        doc = {k: _drop_none(v) for k, v in doc.items()}
    # the side kick's laws are refitted on their own
    first_user_copy = path is None and not Path(target).is_file()
    doc.update(_side_tables(calibration_path(surface) if first_user_copy else target))
    header = (
        f"# Kick law calibration for surface '{surface}': {LAW}, t in s, d in mm, natural log.\n"
        "# Written by `kicksim calibrate`; the kick engine uses the [[law]] of the kick's leg,\n"
        "# interpolated in its heading, and [calibration] a and b when there is none.\n\n"
    )
    return write_toml_atomic(target, doc, header)


def _side_tables(path: Path) -> dict:
    """The side kick's ``[[side_law]]`` entries and ``[side_kick]`` provenance of an existing
    file (none: {})."""
    if not Path(path).is_file():
        return {}
    with Path(path).open("rb") as f:
        old = tomllib.load(f)
    return {k: old[k] for k in ("side_kick", "side_law") if k in old}


def write_side_laws(surface: str, side_nodes, *, details: dict, path: Path | None = None) -> Path:
    """Put the side kick's laws (``SideNodeFit``) into the calibration file of ``surface``: its
    ``[[side_law]]`` entries (``kick_type = "side"``) are replaced, ``[side_kick]`` holds their
    provenance; ``[calibration]``, ``[fit]``, ``[provenance]`` and the forward ``[[law]]``
    entries stay as they are (values unchanged: TOML floats round-trip exactly). Written to
    ``path``, default :func:`user_calibration_path`; a first file at the default place takes the
    other tables from the calibration loaded until now. The file read must exist (the forward
    calibration makes it)."""
    target = Path(path or user_calibration_path(surface))
    first_user_copy = path is None and not target.is_file()
    doc = read_calibration(surface, path=calibration_path(surface) if first_user_copy else target)
    if doc is None:
        raise ConfigError(
            f"no calibration file; make the forward kick's first with `kicksim "
            f"calibrate --surface {surface}`",
            source=str(target),
        )
    doc.pop("side_law", None)
    doc.pop("side_kick", None)
    doc["side_law"] = [_drop_none(n.document()) for n in side_nodes]
    doc["side_kick"] = _drop_none(
        {
            "date": _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
            "kicksim_version": __version__,
            **details,
        }
    )
    header = (
        f"# Kick law calibration for surface '{surface}': {LAW}, t in s, d in mm, natural log.\n"
        "# Written by `kicksim calibrate`; the kick engine uses the [[law]] of the kick's leg,\n"
        "# interpolated in its heading, and [calibration] a and b when there is none. The side\n"
        "# kick's laws are the [[side_law]] entries (`kicksim calibrate --kick side`).\n\n"
    )
    return write_toml_atomic(target, doc, header)


def _drop_none(v):
    """TOML has no null: leave out keys whose value is None (not computable)."""
    if isinstance(v, dict):
        return {k: _drop_none(x) for k, x in v.items() if x is not None}
    if isinstance(v, list):
        return [_drop_none(x) for x in v]
    return v


def read_calibration(surface: str, *, path: Path | None = None) -> dict | None:
    """The stored document for ``surface``, or None when there is no calibration file."""
    p = path or calibration_path(surface)
    if not p.is_file():
        return None
    try:
        with p.open("rb") as f:
            doc = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"not valid TOML: {e}", source=str(p)) from None
    cal = doc.get("calibration")
    if not isinstance(cal, dict):
        raise ConfigError("missing table [calibration]", source=str(p))
    for k in ("a", "b"):
        v = cal.get(k)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ConfigError(
                f"expected a number, got {v!r}", source=str(p), key=f"calibration.{k}"
            )
    if float(cal["a"]) >= 0:
        raise ConfigError(
            "expected a negative slope (longer interpolation time, shorter kick)",
            source=str(p),
            key="calibration.a",
        )
    return doc


def stored_constants(surface: str) -> tuple[float, float] | None:
    doc = read_calibration(surface)
    if doc is None:
        return None
    return float(doc["calibration"]["a"]), float(doc["calibration"]["b"])
