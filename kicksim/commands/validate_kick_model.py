"""``kicksim validate-kick-model``: compare the surrogate with held-out physics kicks."""

from __future__ import annotations

import argparse
import json
import sys

NAME = "validate-kick-model"
HELP = "compare a surface's surrogate kick model with held-out physics kicks (KS, means)"
DESCRIPTION = """\
Run held-out physics kicks (a seed of their own, so independent of the model's kicks) at the
model's grid conditions (--at grid, the default) or at the midpoints between its grid nodes
(--at midpoints, informative), or read them with --from-kicks, and compare them with the surrogate
condition by condition: two-sample KS tests on distance and heading (kicks that moved the ball),
mean distance, miss and fall rates. Passes when KS is not rejected at the 1% level (both tests) in
at least 90% of conditions and every mean distance is within 5%. Each mean difference also gets
a 95% interval, which says whether the kicks show it within 5%, beyond 5%, or cannot tell yet.
With perception noise a kick's distance scatters by 10-40%, so showing 5% needs hundreds of kicks
per condition: --precision 0.02 adds kicks where they are needed.

  kicksim validate-kick-model --surface competition_carpet --jobs 2 --precision 0.02

The table goes to results/kick_models/<surface>_validation.csv (_validation_midpoints.csv for
--at midpoints).
"""

DEFAULT_REPEATS = 24
DEFAULT_MIDPOINT_REPEATS = 10
DEFAULT_SAMPLES = 20000


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("--surface", required=True, metavar="NAME", help="surface preset")
    p.add_argument("--model", metavar="FILE", help="model file (default configs/kick_models/<surface>.json)")
    p.add_argument("--from-kicks", metavar="CSV", help="held-out kicks from this CSV instead of physics")
    p.add_argument("--at", choices=("grid", "midpoints"), default="grid",
                   help="conditions of the held-out kicks: the model's grid nodes (default) or the "
                        "midpoints between them")
    p.add_argument("--repeats", type=int, default=None,
                   help="held-out kicks per condition (default 24 at the grid, 10 at midpoints)")
    p.add_argument("--samples", type=int, default=DEFAULT_SAMPLES, help="surrogate draws per condition")
    p.add_argument("--seed", type=int, default=2011, help="root seed of the held-out kicks (default 2011)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes for the physics")
    from kicksim.commands.fit_kick_model import add_precision_arguments

    add_precision_arguments(p, "held-out")
    p.add_argument("--record", action="store_true", help="store the validation summary in the model file")
    p.add_argument("--json", action="store_true", help="print the summary and table as JSON")


def validate(args, *, quiet: bool = False) -> dict:
    from pathlib import Path

    import numpy as np

    from kicksim.calibration.kickmodel import midpoints, validate_kick_model, validation_summary
    from kicksim.calibration.store import write_text_atomic
    from kicksim.commands.fit_kick_model import (
        DEFAULT_MAX_REPEATS,
        check_precision_arguments,
        physics_kicks,
        read_kicks,
    )
    from kicksim.errors import UserError
    from kicksim.outcome.surrogate import SurrogateKickModel, model_path_for

    model = SurrogateKickModel(surface=args.surface, model_path=args.model)
    out_dir = Path("results") / "kick_models"
    out_dir.mkdir(parents=True, exist_ok=True)
    at = getattr(args, "at", "grid")
    suffix = "" if at == "grid" else "_midpoints"
    if args.from_kicks:
        held = read_kicks(args.from_kicks)
    else:
        if at == "grid":
            dists, heads, noises = model.distances_m, model.headings_deg, model.noises_m
        else:
            dists, heads, noises = (midpoints(a) or list(a) for a in
                                    (model.distances_m, model.headings_deg, model.noises_m))
        reps = args.repeats or (DEFAULT_REPEATS if at == "grid" else DEFAULT_MIDPOINT_REPEATS)
        if reps < 2:
            raise UserError("--repeats must be at least 2")
        check_precision_arguments(args, reps)
        held = physics_kicks(args.surface, dists, heads, noises, reps, args.seed, args.jobs,
                             f"kick_model_holdout{suffix}_{args.surface}",
                             out_dir / f"{args.surface}_holdout{suffix}.csv",
                             precision=getattr(args, "precision", None),
                             max_repeats=getattr(args, "max_repeats", DEFAULT_MAX_REPEATS))
        held = held[held["error"] == ""]
    table = validate_kick_model(model, held, n_samples=args.samples,
                                rng=np.random.default_rng(args.seed))
    summ = validation_summary(table)
    summ["at"] = at
    csv = out_dir / f"{args.surface}_validation{suffix}.csv"
    write_text_atomic(csv, table.to_csv(index=False))
    if getattr(args, "record", False):
        path = Path(args.model) if args.model else model_path_for(args.surface)
        doc = json.loads(path.read_text())
        key = "validation" if at == "grid" else "validation_midpoints"
        doc[key] = {**summ, "held_out_kicks": int(len(held)), "seed": int(args.seed), "table": str(csv)}
        write_text_atomic(path, json.dumps(doc, separators=(",", ":")) + "\n")
    if args.json:
        print(json.dumps({**summ, "table": table.to_dict(orient="records")}, indent=2, default=float))
    elif not quiet:
        print(f"surrogate vs held-out physics on {args.surface} at the {at} ({len(held)} kicks, "
              f"{args.samples} surrogate draws per condition)")
        print(f"{'d m':>5} {'h deg':>6} {'noise m':>7} {'n':>3} {'KS p dist':>9} {'KS p head':>9} "
              f"{'mean phys':>9} {'(se)':>6} {'mean surr':>9} {'n surr':>6} {'diff':>7} "
              f"{'95% interval':>15} {'verdict':>12} {'miss p/s':>11} {'fall p/s':>11}")
        for r in table.itertuples():
            print(f"{r.cmd_distance_m:5.2f} {r.cmd_heading_deg:6.1f} {r.perception_noise_m:7.3f} "
                  f"{r.n_physics:3d} {r.ks_distance_p:9.3f} {r.ks_heading_p:9.3f} "
                  f"{r.mean_distance_physics_m:9.3f} {100 * r.mean_physics_se_rel:5.1f}% "
                  f"{r.mean_distance_surrogate_m:9.3f} {r.n_model:6d} {100 * r.mean_rel_diff:+6.1f}% "
                  f"[{100 * r.mean_rel_diff_lo:+5.1f}, {100 * r.mean_rel_diff_hi:+5.1f}]% "
                  f"{r.mean_verdict:>12} {r.miss_rate_physics:5.2f}/{r.miss_rate_surrogate:5.2f} "
                  f"{r.fall_rate_physics:5.2f}/{r.fall_rate_surrogate:5.2f}")
        if summ["conditions"]:
            print(f"KS not rejected at 1% in {100 * summ['ks_not_rejected_share']:.0f}% of "
                  f"{summ['conditions']} conditions (need 90%); worst mean distance error "
                  f"{100 * summ['max_mean_rel_err']:.1f}% (need <= 5%): "
                  f"{'PASS' if summ['passed'] else 'FAIL'}")
            print(f"mean distance by its 95% interval: within 5% shown in "
                  f"{summ['mean_within_established']}, beyond 5% shown in "
                  f"{summ['mean_outside_established']}, too few kicks to tell in "
                  f"{summ['mean_undetermined']} of {summ['conditions']} conditions")
    print(f"wrote {csv}", file=sys.stderr)
    return summ


def run(args) -> int:
    summ = validate(args)
    return 0 if summ["passed"] else 1
