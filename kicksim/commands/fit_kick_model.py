"""``kicksim fit-kick-model``: run physics kicks on a grid of conditions, store them as the surrogate."""

from __future__ import annotations

import argparse
import json
import sys

from kicksim.commands._args import float_list

NAME = "fit-kick-model"
HELP = "fit the fast surrogate kick outcome model of a surface from physics kicks"
DESCRIPTION = """\
Run the physics kick engine on a grid of conditions (commanded distance x heading x perception
noise) of a surface, --repeats kicks each, and store them as the surrogate kick model in
configs/kick_models/<surface>.json (see docs/calibration.md): at a grid node the surrogate
resamples these kicks, between nodes it interpolates their distributions quantile-wise.

  kicksim fit-kick-model --surface competition_carpet --jobs 2 --validate
  kicksim fit-kick-model --surface thick_carpet --from-kicks results/kick_models/thick_carpet_train.csv

The kicks go to results/kick_models/<surface>_train.csv. --validate then runs held-out physics
kicks (another seed) at the grid conditions and compares (as `kicksim validate-kick-model`), and
with --midpoints also at the midpoints between grid nodes (informative).
"""

DEFAULT_DISTANCES_M = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
DEFAULT_HEADINGS_DEG = (-30.0, -15.0, 0.0, 15.0, 30.0)
DEFAULT_NOISE_M = (0.0, 0.01, 0.02)
DEFAULT_REPEATS = 24
DEFAULT_SEED = 2010


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("--surface", required=True, metavar="NAME", help="surface preset (configs/surfaces)")
    p.add_argument("--distances-m", type=float_list, default=list(DEFAULT_DISTANCES_M),
                   metavar="D1,D2,...", help="grid: commanded distances (default 0.5,1.0,...,3.5)")
    p.add_argument("--headings-deg", type=float_list, default=list(DEFAULT_HEADINGS_DEG),
                   metavar="H1,H2,...", help="grid: commanded headings, left positive (default -30,-15,0,15,30)")
    p.add_argument("--noise-m", type=float_list, default=list(DEFAULT_NOISE_M), metavar="N1,N2,...",
                   help="grid: perception noise std. devs. (default 0,0.01,0.02)")
    p.add_argument("--repeats", type=int, default=DEFAULT_REPEATS,
                   help="physics kicks per grid condition (default 24)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="root seed (default 2010)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes for the physics (default 1)")
    p.add_argument("--from-kicks", metavar="CSV", help="store these kicks instead of running physics")
    p.add_argument("--out", metavar="FILE", help="model file (default configs/kick_models/<surface>.json)")
    p.add_argument("--validate", action="store_true",
                   help="then validate against held-out physics kicks (seed + 1) at the grid conditions")
    p.add_argument("--midpoints", action="store_true",
                   help="--validate: also compare at the midpoints between grid nodes (informative)")
    p.add_argument("--holdout-repeats", type=int, default=None,
                   help="--validate: held-out kicks per condition (default: --repeats)")
    add_precision_arguments(p, "grid (and with --validate, held-out)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


PRECISION_METRIC = "distance_per_command"
"""With --precision, a condition gets kicks until the 95% interval of this row metric (achieved
over commanded distance) is at most --precision wide on either side."""
DEFAULT_MAX_REPEATS = 600


def kick_config(surface: str, distances, headings, noises, repeats: int, seed: int, name: str,
                precision: float | None = None, max_repeats: int = DEFAULT_MAX_REPEATS) -> dict:
    """The ``calibration``-kind config of a grid of kicks; with ``precision``, sequential
    stopping: ``repeats`` kicks per condition at least, then rounds of ``repeats`` more to every
    condition whose mean distance (relative to the command) is not yet known to +-``precision``,
    up to ``max_repeats``."""
    cfg = {
        "experiment": {"kind": "calibration", "name": name, "trials": int(repeats), "seed": int(seed)},
        "sweep": {
            "kick.distance_m": [float(v) for v in distances],
            "kick.heading_deg": [float(v) for v in headings],
            "kick.perception_noise_m": [float(v) for v in noises],
        },
        "kick": {"surface": surface},
    }
    if precision is not None:
        cfg["experiment"]["chunk_size"] = int(repeats)
        cfg["stop"] = {"metric": PRECISION_METRIC, "ci_halfwidth": float(precision),
                       "max_trials": int(max_repeats)}
    return cfg


def add_precision_arguments(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--precision", type=float, default=None, metavar="REL",
                   help=f"sequential: give each {what} condition more kicks (rounds of --repeats) "
                        "until the 95%% interval of its mean distance over the command is within "
                        "+-REL (e.g. 0.025), at most --max-repeats")
    p.add_argument("--max-repeats", type=int, default=DEFAULT_MAX_REPEATS, metavar="N",
                   help=f"--precision: at most N kicks per condition (default {DEFAULT_MAX_REPEATS})")


def check_precision_arguments(args, repeats: int) -> None:
    """--precision in (0, 1) and a --max-repeats of at least the ``repeats`` kicks per round."""
    from kicksim.errors import UserError

    prec = getattr(args, "precision", None)
    if prec is None:
        return
    if not 0 < prec < 1:
        raise UserError(f"--precision must be in (0, 1), got {prec:g}")
    if args.max_repeats < repeats:
        raise UserError(f"--max-repeats ({args.max_repeats}) must be at least --repeats ({repeats})")


def physics_kicks(surface: str, distances, headings, noises, repeats: int, seed: int, jobs: int,
                  name: str, csv_path, *, precision: float | None = None,
                  max_repeats: int = DEFAULT_MAX_REPEATS):
    """Run the grid in physics with the surface's calibration; write the kicks CSV; return them."""
    from kicksim.calibration.store import write_text_atomic
    from kicksim.calibration.sweep import build_config, run_kicks

    cfg = build_config(kick_config(surface, distances, headings, noises, repeats, seed, name,
                                   precision, max_repeats),
                       source="--distances-m/--headings-deg/--noise-m")
    n = len(cfg.conditions) * repeats
    more = (f" at least, more where the mean distance is not yet known to +-{precision:g} of the "
            f"command (at most {max_repeats} per condition)" if precision is not None else "")
    print(f"{name}: {len(cfg.conditions)} conditions x {repeats} kicks = {n} physics kicks on {surface}"
          f"{more}, {jobs} worker(s)", file=sys.stderr)
    kicks = run_kicks(cfg, n_jobs=jobs)
    write_text_atomic(csv_path, kicks.to_csv(index=False))
    print(f"wrote {csv_path}", file=sys.stderr)
    return kicks


def read_kicks(path):
    import pandas as pd

    from kicksim.calibration.kickmodel import REQUIRED_COLUMNS
    from kicksim.errors import DataError

    try:
        df = pd.read_csv(path, dtype={"error": str, "leg": str})
    except FileNotFoundError:
        raise DataError(f"{path}: no such file") from None
    except (pd.errors.ParserError, UnicodeDecodeError, pd.errors.EmptyDataError) as e:
        raise DataError(f"{path}: not a readable CSV ({e})") from None
    missing = [c for c in REQUIRED_COLUMNS if c not in df.columns]
    if missing:
        raise DataError(f"{path}: missing column(s) {', '.join(missing)}")
    if "error" in df.columns:
        df["error"] = df["error"].fillna("")
        df = df[df["error"] == ""]
    for c in ("contact", "moved", "fell"):
        df[c] = df[c].astype(str).str.lower().isin(["true", "1"])
    return df


def run(args) -> int:
    from pathlib import Path

    from kicksim.calibration.kickmodel import fit_kick_model
    from kicksim.calibration.store import stored_constants, write_text_atomic
    from kicksim.commands import validate_kick_model as vkm
    from kicksim.errors import DataError, UserError
    from kicksim.experiment.store import now_iso
    from kicksim.outcome.surrogate import model_path_for
    from kicksim.paths import load_preset

    load_preset("surfaces", args.surface)
    if args.repeats < 2:
        raise UserError("--repeats must be at least 2")
    check_precision_arguments(args, args.repeats)
    out_dir = Path("results") / "kick_models"
    out_dir.mkdir(parents=True, exist_ok=True)
    cal = stored_constants(args.surface)
    cal_source = "configs/calibration" if cal else "paper (no calibration file)"
    if cal is None:
        from kicksim.calibration.fit import PAPER_A, PAPER_B

        cal = (PAPER_A, PAPER_B)
    if args.from_kicks:
        kicks = read_kicks(args.from_kicks)
        source = f"kicks:{args.from_kicks}"
    else:
        csv_path = out_dir / f"{args.surface}_train.csv"
        kicks = physics_kicks(args.surface, args.distances_m, args.headings_deg, args.noise_m,
                              args.repeats, args.seed, args.jobs, f"kick_model_{args.surface}", csv_path,
                              precision=args.precision, max_repeats=args.max_repeats)
        source = "physics"
        failed = int((kicks["error"] != "").sum())
        if failed:
            print(f"{failed} kick(s) failed and are left out", file=sys.stderr)
        kicks = kicks[kicks["error"] == ""]
    prov = {"date": now_iso(), "source": source, "seed": args.seed, "design": "grid",
            "repeats": args.repeats, "precision": args.precision,
            "max_repeats": args.max_repeats if args.precision is not None else None,
            "calibration_source": cal_source,
            "command": "kicksim fit-kick-model --surface " + args.surface + (
                f" --precision {args.precision:g} --max-repeats {args.max_repeats}"
                if args.precision is not None else "")}
    if not args.from_kicks:
        prov.update(distances_m=list(args.distances_m), headings_deg=list(args.headings_deg),
                    noise_m=list(args.noise_m))
    try:
        doc = fit_kick_model(kicks, surface=args.surface, calibration=cal, provenance=prov)
    except ValueError as e:
        raise DataError(f"cannot build the kick model: {e}") from None
    path = Path(args.out) if args.out else model_path_for(args.surface)
    write_text_atomic(path, json.dumps(doc, separators=(",", ":")) + "\n")
    print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KB; {doc['n_kicks']} kicks at "
          f"{len(doc['nodes'])} grid conditions, {doc['n_moved']} moved the ball, {doc['n_fell']} falls)",
          file=sys.stderr)
    summary = {"surface": args.surface, "model": str(path), "n_kicks": doc["n_kicks"],
               "n_moved": doc["n_moved"], "n_fell": doc["n_fell"],
               "model_bytes": path.stat().st_size}
    if args.validate:
        reps = args.holdout_repeats or args.repeats
        vargs = argparse.Namespace(
            surface=args.surface, model=str(path), from_kicks=None, seed=args.seed + 1,
            repeats=reps, jobs=args.jobs, at="grid", samples=vkm.DEFAULT_SAMPLES, json=False,
            record=True, precision=args.precision, max_repeats=args.max_repeats,
        )
        summary["validation"] = vkm.validate(vargs, quiet=args.json)
        if args.midpoints:
            margs = argparse.Namespace(**{**vars(vargs), "at": "midpoints", "seed": args.seed + 2,
                                          "repeats": vkm.DEFAULT_MIDPOINT_REPEATS,
                                          "precision": None})
            summary["validation_midpoints"] = vkm.validate(margs, quiet=args.json)
    if args.json:
        print(json.dumps(summary, indent=2))
    return 0
