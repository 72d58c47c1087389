"""``kicksim fit-kick-model``: sample physics kicks over a grid of conditions, fit the surrogate."""

from __future__ import annotations

import argparse
import json
import sys

NAME = "fit-kick-model"
HELP = "fit the fast surrogate kick outcome model of a surface from physics kicks"
DESCRIPTION = """\
Sample the physics kick engine over commanded distance x heading x perception noise on a surface
and store the fitted surrogate in configs/kick_models/<surface>.json (see docs/calibration.md).
The kicks form a Latin hypercube over the box (--kicks points, one kick each: every kick sees a
condition of its own, which tells the regression more than repeats do), or with --design grid the
Cartesian grid of --distances-m x --headings-deg x --noise-m with --repeats kicks each.

  kicksim fit-kick-model --surface competition_carpet --jobs 2 --validate
  kicksim fit-kick-model --surface thick_carpet --from-kicks results/kick_models/thick_carpet_train.csv

The kicks go to results/kick_models/<surface>_train.csv. --validate then runs held-out physics
kicks at other conditions and compares (as `kicksim validate-kick-model`).
"""

DEFAULT_KICKS = 400
DEFAULT_DISTANCE_RANGE_M = (0.5, 3.5)
DEFAULT_HEADING_RANGE_DEG = (-30.0, 30.0)
DEFAULT_NOISE_RANGE_M = (0.0, 0.02)
DEFAULT_DISTANCES_M = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
DEFAULT_HEADINGS_DEG = (-30.0, -15.0, 0.0, 15.0, 30.0)
DEFAULT_NOISE_M = (0.0, 0.02, 0.04)
DEFAULT_REPEATS = 3
DEFAULT_SEED = 2010


def float_list(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise argparse.ArgumentTypeError("expected at least one number")
    return vals


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("--surface", required=True, metavar="NAME", help="surface preset (configs/surfaces)")
    p.add_argument("--design", choices=("lhs", "grid"), default="lhs",
                   help="Latin hypercube over the box (default) or a Cartesian grid")
    p.add_argument("--kicks", type=int, default=DEFAULT_KICKS, help="lhs: number of kicks (default 400)")
    p.add_argument("--distance-range-m", type=float_list, default=list(DEFAULT_DISTANCE_RANGE_M),
                   metavar="LO,HI", help="lhs: commanded distances (default 0.5,3.5)")
    p.add_argument("--heading-range-deg", type=float_list, default=list(DEFAULT_HEADING_RANGE_DEG),
                   metavar="LO,HI", help="lhs: commanded headings, left positive (default -30,30)")
    p.add_argument("--noise-range-m", type=float_list, default=list(DEFAULT_NOISE_RANGE_M),
                   metavar="LO,HI", help="lhs: perception noise std. devs. (default 0,0.02)")
    p.add_argument("--distances-m", type=float_list, default=list(DEFAULT_DISTANCES_M),
                   metavar="D1,D2,...", help="grid: commanded distances (default 0.5,1.0,...,3.5)")
    p.add_argument("--headings-deg", type=float_list, default=list(DEFAULT_HEADINGS_DEG),
                   metavar="H1,H2,...", help="grid: commanded headings (default -30,-15,0,15,30)")
    p.add_argument("--noise-m", type=float_list, default=list(DEFAULT_NOISE_M), metavar="N1,N2,...",
                   help="grid: perception noise std. devs. (default 0,0.02,0.04)")
    p.add_argument("--repeats", type=int, default=DEFAULT_REPEATS, help="grid: kicks per condition (default 3)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="root seed (default 2010)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes for the physics (default 1)")
    p.add_argument("--from-kicks", metavar="CSV", help="fit these stored kicks instead of running physics")
    p.add_argument("--out", metavar="FILE", help="model file (default configs/kick_models/<surface>.json)")
    p.add_argument("--validate", action="store_true", help="then validate against held-out physics kicks")
    p.add_argument("--holdout-repeats", type=int, default=None,
                   help="--validate: held-out kicks per condition (default 40)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


def kick_config(surface: str, distances, headings, noises, repeats: int, seed: int, name: str) -> dict:
    return {
        "experiment": {"kind": "calibration", "name": name, "trials": int(repeats), "seed": int(seed)},
        "sweep": {
            "kick.distance_m": [float(v) for v in distances],
            "kick.heading_deg": [float(v) for v in headings],
            "kick.perception_noise_m": [float(v) for v in noises],
        },
        "kick": {"surface": surface},
    }


def physics_kicks(surface: str, distances, headings, noises, repeats: int, seed: int, jobs: int,
                  name: str, csv_path):
    """Run the grid in physics with the surface's calibration; write the kicks CSV; return them."""
    from kicksim.calibration.store import write_text_atomic
    from kicksim.calibration.sweep import build_config, run_kicks

    cfg = build_config(kick_config(surface, distances, headings, noises, repeats, seed, name),
                       source="--distances-m/--headings-deg/--noise-m")
    n = len(cfg.conditions) * repeats
    print(f"{name}: {len(cfg.conditions)} conditions x {repeats} kicks = {n} physics kicks on {surface}, "
          f"{jobs} worker(s)", file=sys.stderr)
    kicks = run_kicks(cfg, n_jobs=jobs)
    write_text_atomic(csv_path, kicks.to_csv(index=False))
    print(f"wrote {csv_path}", file=sys.stderr)
    return kicks


def lhs_design(surface: str, n: int, distance_range, heading_range, noise_range, seed: int) -> list[dict]:
    """``n`` kick sections forming a Latin hypercube over the box (scipy.stats.qmc, seeded)."""
    from scipy.stats import qmc

    from kicksim.errors import UserError

    box = {"--distance-range-m": distance_range, "--heading-range-deg": heading_range,
           "--noise-range-m": noise_range}
    for flag, r in box.items():
        if len(r) != 2 or not r[0] <= r[1]:
            raise UserError(f"{flag} expects LO,HI with LO <= HI, got {r}")
    if n < 50:
        raise UserError(f"--kicks must be at least 50, got {n}")
    pts = qmc.LatinHypercube(d=3, seed=np_rng(seed)).random(n)
    lo = np_array([r[0] for r in box.values()])
    hi = np_array([r[1] for r in box.values()])
    pts = lo + pts * (hi - lo)
    return [{"surface": surface, "distance_m": round(float(p[0]), 4), "heading_deg": round(float(p[1]), 3),
             "perception_noise_m": round(float(p[2]), 5)} for p in pts]


def np_array(values):
    import numpy as np

    return np.asarray(values, dtype=float)


def np_rng(seed: int):
    import numpy as np

    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(0x6C6873,)))


def design_kicks(surface: str, design: list[dict], seed: int, jobs: int, name: str, csv_path):
    from kicksim.calibration.store import write_text_atomic
    from kicksim.calibration.sweep import run_design

    print(f"{name}: Latin hypercube of {len(design)} physics kicks on {surface}, {jobs} worker(s)",
          file=sys.stderr)
    kicks = run_design(design, seed=seed, n_jobs=jobs)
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
    if args.repeats < 1:
        raise UserError("--repeats must be at least 1")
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
        name = f"kick_model_{args.surface}"
        if args.design == "lhs":
            design = lhs_design(args.surface, args.kicks, args.distance_range_m, args.heading_range_deg,
                                args.noise_range_m, args.seed)
            kicks = design_kicks(args.surface, design, args.seed, args.jobs, name, csv_path)
        else:
            kicks = physics_kicks(args.surface, args.distances_m, args.headings_deg, args.noise_m,
                                  args.repeats, args.seed, args.jobs, name, csv_path)
        source = "physics"
        failed = int((kicks["error"] != "").sum())
        if failed:
            print(f"{failed} kick(s) failed and are left out", file=sys.stderr)
        kicks = kicks[kicks["error"] == ""]
    prov = {"date": now_iso(), "source": source, "seed": args.seed, "design": args.design,
            "calibration_source": cal_source,
            "command": "kicksim fit-kick-model --surface " + args.surface}
    if args.design == "lhs":
        prov.update(kicks=args.kicks, distance_range_m=list(args.distance_range_m),
                    heading_range_deg=list(args.heading_range_deg),
                    noise_range_m=list(args.noise_range_m))
    else:
        prov.update(repeats=args.repeats, distances_m=list(args.distances_m),
                    headings_deg=list(args.headings_deg), noise_m=list(args.noise_m))
    try:
        doc = fit_kick_model(kicks, surface=args.surface, calibration=cal, provenance=prov)
    except ValueError as e:
        raise DataError(f"cannot fit the kick model: {e}") from None
    path = Path(args.out) if args.out else model_path_for(args.surface)
    write_text_atomic(path, json.dumps(doc, separators=(",", ":")) + "\n")
    print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KB; {doc['n_kicks']} kicks, "
          f"{doc['n_moved']} moved the ball, {doc['n_fell']} falls)", file=sys.stderr)
    summary = {"surface": args.surface, "model": str(path), "n_kicks": doc["n_kicks"],
               "n_moved": doc["n_moved"], "n_fell": doc["n_fell"]}
    if args.validate:
        vargs = argparse.Namespace(
            surface=args.surface, model=str(path), from_kicks=None, seed=args.seed + 1,
            repeats=args.holdout_repeats or vkm.DEFAULT_REPEATS, jobs=args.jobs,
            distances_m=list(vkm.DEFAULT_DISTANCES_M), headings_deg=list(vkm.DEFAULT_HEADINGS_DEG),
            noise_m=list(vkm.DEFAULT_NOISE_M), samples=vkm.DEFAULT_SAMPLES, json=False,
            record=True,
        )
        summary["validation"] = vkm.validate(vargs, quiet=args.json)
    if args.json:
        print(json.dumps(summary, indent=2))
    return 0
