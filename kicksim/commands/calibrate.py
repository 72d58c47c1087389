"""``kicksim calibrate``: refit the kick law t = a ln(d) + b for a surface, or verify it."""

from __future__ import annotations

import argparse
import json
import math
import sys

from kicksim.commands._args import check_output_file, float_list, int_at_least, json_safe, seed

NAME = "calibrate"
HELP = "refit the kick law t = a ln(d) + b (physics sweep or measured CSV) or verify it"
DESCRIPTION = """\
Refit the kick law t = a*ln(d) + b (t in s, d in mm, natural log; paper Section II).

  kicksim calibrate --surface thick_carpet          physics sweep over interpolation times,
                                                    writes configs/calibration/thick_carpet.toml
  kicksim calibrate --from-csv kicks.csv [--surface NAME] [--drop-invalid] [--json]
                                                    fit measured pairs (columns
                                                    interpolation_time_s, distance_m)
  kicksim calibrate --from-run results/calibration/RUN_ID
                                                    fit the kicks of `kicksim run
                                                    experiments/calibration.toml`
  kicksim calibrate --verify --surface thick_carpet command 0.5-3.5 m with the refit and with the
                                                    paper's constants; report achieved vs commanded
  kicksim calibrate --surface thick_carpet --kick side
                                                    the +-80 deg side kick's sweep
                                                    (experiments/calibration_side.toml): its law
                                                    and heading bias per leg, written as the
                                                    file's kick_type = "side" laws
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    src = p.add_mutually_exclusive_group()
    src.add_argument(
        "--from-csv", metavar="FILE", help="fit measured pairs from this CSV instead of physics"
    )
    src.add_argument(
        "--from-run",
        metavar="RUN_DIR",
        help="fit the kicks of a stored `kicksim run` of experiments/calibration.toml",
    )
    src.add_argument(
        "--verify",
        action="store_true",
        help="command distances with the surface's calibration and the paper's; compare",
    )
    p.add_argument(
        "--surface",
        metavar="NAME",
        help="surface preset (configs/surfaces); required except with --from-csv",
    )
    p.add_argument(
        "--kick",
        choices=("forward", "side"),
        default="forward",
        help="the kick to calibrate (physics sweep or --from-run): forward (default) or "
        "the +-80 deg side kick, whose laws replace only the file's side laws",
    )
    p.add_argument(
        "--config",
        metavar="FILE",
        default=None,
        help="experiment file of kind 'calibration' (default: experiments/calibration.toml)",
    )
    p.add_argument(
        "--times-s",
        type=float_list,
        metavar="T1,T2,...",
        help="interpolation times to sweep, in [0.05, 0.5] s (default: the config's grid)",
    )
    p.add_argument(
        "--repeats",
        type=int_at_least(1),
        metavar="N",
        help="kicks per interpolation time / commanded distance (default 3)",
    )
    p.add_argument(
        "--distances-m",
        type=float_list,
        metavar="D1,D2,...",
        help="--verify: commanded distances (default 0.5,1.0,...,3.5)",
    )
    p.add_argument(
        "--perception-noise-m",
        type=float,
        default=None,
        metavar="M",
        help="Check Ball noise of the kicks (sweep default: the config's, 0.01 m; "
        "--verify default: 0, so the check measures the calibration, not the spread)",
    )
    p.add_argument("--seed", type=seed, default=None, help="root seed (default: the config's)")
    p.add_argument(
        "--jobs",
        type=int_at_least(1),
        default=1,
        help="worker processes for the physics (default 1)",
    )
    p.add_argument(
        "--drop-invalid",
        action="store_true",
        help="--from-csv: drop invalid rows (and count them) instead of stopping",
    )
    p.add_argument("--confidence", type=float, default=0.95, help="interval level (default 0.95)")
    p.add_argument(
        "--out",
        metavar="FILE",
        help="calibration file to write "
        "(default calibration/<surface>.toml in the user data directory, "
        "$KICKSIM_DATA_DIR or ~/.local/share/kicksim)",
    )
    p.add_argument(
        "--no-write", action="store_true", help="fit and report, but write no calibration file"
    )
    p.add_argument(
        "--plot", metavar="FILE", help="plot file (default results/calibration/<surface>_fit.png)"
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")


def _err(msg: str) -> None:
    print(msg, file=sys.stderr)


def _fit_json(fit, **extra) -> dict:
    s = fit.summary()
    out = {
        k: s[k]
        for k in (
            "a",
            "b",
            "se_a",
            "se_b",
            "ci_a",
            "ci_b",
            "r2",
            "n",
            "confidence",
            "residual_sd_s",
            "method",
        )
    }
    out.update(extra)
    return out


def _print_fit(fit, label: str) -> None:
    c = int(round(fit.confidence * 100))
    print(f"{label}: t = a ln(d) + b   (t in s, d in mm, natural log)")
    print(
        f"  a = {fit.a:.4f} ± {fit.se_a:.4f} (SE)   {c}% interval [{fit.ci_a[0]:.4f}, {fit.ci_a[1]:.4f}]"
    )
    print(
        f"  b = {fit.b:.4f} ± {fit.se_b:.4f} (SE)   {c}% interval [{fit.ci_b[0]:.4f}, {fit.ci_b[1]:.4f}]"
    )
    print(f"  R² = {fit.r2:.4f}   n = {fit.n}   residual sd = {fit.residual_sd_s:.4f} s")
    print(f"  method: {fit.method}")
    ts = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5]
    print(
        "  inverse, distance for a time: "
        + ", ".join(f"{t:.2f} s -> {float(fit.distance_for(t)):.2f} m" for t in ts)
    )


def _print_nodes(nodes) -> None:
    """The per-leg, per-heading laws with their intervals and lack-of-fit tests."""
    f0 = nodes[0].fit
    if f0.command_range_m is None:
        how = (
            f"least squares on per-time means; {f0.confidence:.0%} intervals from the scatter "
            "of those means"
        )
    else:
        lo, hi = f0.command_range_m
        how = (
            f"fitted to the commands {lo:g}-{hi:g} m on per-time means; {f0.confidence:.0%} "
            f"percentile bootstrap intervals, {len(f0.bootstrap_ab)} refits; error: mean "
            "|ln(achieved / commanded)| over those commands read off the response, of this "
            "law and of least squares"
        )
    print(
        f"laws per leg and heading ({how}; lack of fit of the log-linear form: F test "
        "against the kicks at each time):"
    )
    errs = f0.command_range_m is not None
    print(
        f"  {'leg':<5} {'outside':>7}  {'a':>16}  {'b':>15}  {'fastest s':>9}  {'reach m':>7}  "
        f"{'times':>5}  {'kicks':>5}  {'lack-of-fit p':>13}"
        + (f"  {'error':>5}  {'(OLS)':>5}" if errs else "")
    )
    for n in nodes:
        f = n.fit
        print(
            f"  {n.leg:<5} {n.heading_outside_deg:6.0f}°  {f.a:7.4f} [{f.ci_a[0]:.3f},{f.ci_a[1]:.3f}]"
            f"  {f.b:6.3f} [{f.ci_b[0]:.2f},{f.ci_b[1]:.2f}]  {n.t_fastest_s:9.3f}  "
            f"{f.distance_for(n.t_fastest_s):7.2f}  {n.n_times:5d}  {n.n_kicks:5d}  "
            f"{n.lack_of_fit_p:13.3g}"
            + (f"  {n.command_error:5.1%}  {n.regression_command_error:5.1%}" if errs else "")
        )


def _print_smoothness(smooth) -> None:
    """The distance response's smoothness over the nodes (:func:`response_smoothness`)."""
    import numpy as np

    from kicksim.calibration.fit import JUMP_LEVEL

    if not smooth:
        return
    pairs = sum(x.n_pairs for x in smooth)
    beyond = sum(x.n_pairs_beyond_spread for x in smooth)
    interior = sum(x.n_interior for x in smooth)
    jumps = sum(x.n_jumps for x in smooth)
    steps = sum(x.n_steps for x in smooth)
    rises = sum(x.n_rises for x in smooth)
    step = np.nanmedian([x.median_step_rel for x in smooth])
    cv = np.nanmedian([x.median_cv for x in smooth])
    zmax = np.nanmax([x.max_abs_z for x in smooth]) if interior else float("nan")
    print(
        f"distance response over the times above each node's fastest ({len(smooth)} nodes):\n"
        f"  neighbouring times: means differ by more than the kicks' sd in {beyond} of {pairs} "
        f"pairs (median step {step:.1%}, median sd {cv:.1%} of the distance; the law's own step "
        f"is 1 - exp(-dt/|a|))\n"
        f"  jumps: second difference of the mean ln d beyond its {JUMP_LEVEL:.0%} t interval at "
        f"{jumps} of {interior} interior times (about {1 - JUMP_LEVEL:.0%} of a smooth "
        f"response), largest {zmax:.1f} standard errors; the mean rises at {rises} of "
        f"{steps} steps"
    )


def _check_surface(name: str | None, flag: str) -> str:
    from kicksim.errors import UserError
    from kicksim.paths import check_name, load_preset

    if not name:
        raise UserError(f"{flag} needs --surface NAME")
    check_name(name, what="surface name", key="--surface")
    load_preset("surfaces", name)  # a ConfigError listing the known surfaces if absent
    return name


def _from_csv(args) -> int:
    from kicksim.calibration.csvdata import check_fit, read_pairs
    from kicksim.calibration.fit import MIN_POINTS, fit_kick_law
    from kicksim.calibration.store import write_calibration
    from kicksim.errors import DataError

    pairs = read_pairs(args.from_csv, drop_invalid=args.drop_invalid)
    for d in pairs.dropped:
        _err(f"dropped {args.from_csv}: line {d.line}: {d.reason}")
    if pairs.dropped:
        _err(f"dropped {len(pairs.dropped)} invalid row(s)")
    if len(pairs) < MIN_POINTS:
        raise DataError(
            f"{args.from_csv}: {len(pairs)} valid row(s); a fit needs at least {MIN_POINTS}"
        )
    try:
        fit = fit_kick_law(pairs.interpolation_time_s, pairs.distance_m, confidence=args.confidence)
    except ValueError as e:
        raise DataError(f"{args.from_csv}: {e}") from None
    check_fit(fit, args.from_csv)
    written = None
    if args.surface and not args.no_write:
        _check_surface(args.surface, "--from-csv")
        written = write_calibration(
            args.surface,
            fit,
            source=f"csv:{args.from_csv}",
            details={"n_dropped": len(pairs.dropped)},
            path=_path(args.out),
        )
    plot = None
    if args.plot or args.surface:
        from kicksim.calibration.plot import plot_calibration

        plot = plot_calibration(
            fit,
            pairs.interpolation_time_s,
            pairs.distance_m,
            args.plot or f"results/calibration/{args.surface}_fit.png",
            title=f"Kick law from {args.from_csv}",
        )
    if args.json:
        print(
            json.dumps(
                json_safe(
                    _fit_json(
                        fit,
                        n_dropped=len(pairs.dropped),
                        source=args.from_csv,
                        written=str(written) if written else None,
                    )
                ),
                indent=2,
                allow_nan=False,
            )
        )
    else:
        _print_fit(fit, f"fit of {args.from_csv}")
        if pairs.dropped:
            print(f"  {len(pairs.dropped)} invalid row(s) dropped")
    if written:
        _err(f"wrote {written}")
    if plot:
        _err(f"wrote {plot}")
    return 0


def _path(p):
    from pathlib import Path

    return Path(p) if p else None


def _sweep_config(args, surface: str):
    from pathlib import Path

    from kicksim.errors import UserError
    from kicksim.experiment.config import apply_overrides, load_merged, validate_config
    from kicksim.paths import shipped_experiment

    default = "calibration_side.toml" if args.kick == "side" else "calibration.toml"
    path = Path(args.config) if args.config else Path("experiments") / default
    if not path.is_file() and not args.config:  # the shipped sweep (a checkout's or installed)
        path = shipped_experiment(default)
    if not path.is_file():
        raise UserError(f"{path}: no such experiment file")
    data, sources = load_merged(path)
    over = [f"kick.surface={json.dumps(surface)}"]
    if args.repeats is not None:
        over.append(f"experiment.trials={args.repeats}")
    if args.seed is not None:
        over.append(f"experiment.seed={args.seed}")
    if args.perception_noise_m is not None:
        over.append(f"kick.perception_noise_m={args.perception_noise_m}")
    apply_overrides(data, sources, over)
    if args.times_s:
        data.setdefault("sweep", {})["kick.interpolation_time_s"] = list(args.times_s)
        sources["sweep.kick.interpolation_time_s"] = "--times-s"
    cfg = validate_config(data, sources, str(path))
    if cfg.kind.name != "calibration":
        raise UserError(
            f"{path}: kind is {cfg.kind.name!r}; kicksim calibrate needs kind 'calibration'"
        )
    if "kick.interpolation_time_s" not in cfg.resolved["sweep"]:
        raise UserError(
            f"{path}: the [sweep] must list kick.interpolation_time_s (or pass --times-s)"
        )
    kinds = set(cfg.resolved["sweep"].get("kick.kick_type", [cfg.resolved["kick"]["kick_type"]]))
    if kinds != {args.kick}:
        raise UserError(
            f"{path}: its kicks are {', '.join(sorted(kinds))}; --kick {args.kick} "
            f"needs {args.kick} kicks only"
        )
    return cfg, path


def _physics(args) -> int:
    from kicksim.calibration.sweep import run_kicks

    surface = _check_surface(args.surface, "kicksim calibrate")
    cfg, path = _sweep_config(args, surface)
    n = len(cfg.conditions) * cfg.engine["trials"]
    axes = " x ".join(f"{len(v)} {k.split('.')[-1]}" for k, v in cfg.resolved["sweep"].items())
    _err(
        f"calibration sweep on {surface}: {len(cfg.conditions)} conditions ({axes}) x "
        f"{cfg.engine['trials']} kicks = {n} physics kicks, {args.jobs} worker(s)"
    )
    kicks = run_kicks(cfg, n_jobs=args.jobs)
    details = {
        "experiment_file": str(path),
        "seed": cfg.engine["seed"],
        "repeats": cfg.engine["trials"],
        "interpolation_times_s": [
            float(v) for v in cfg.resolved["sweep"]["kick.interpolation_time_s"]
        ],
        "robot_variant": cfg.resolved["kick"]["robot_variant"],
        "perception_noise_m": cfg.resolved["kick"]["perception_noise_m"],
        "moved_min_m": cfg.resolved["kick"]["moved_min_m"],
    }
    if args.kick == "side":
        return _fit_side_kicks(args, surface, kicks, details, write_kicks=True)
    return _fit_kicks(args, surface, kicks, details, write_kicks=True)


def _from_run(args) -> int:
    """Fit the kicks of a stored `kicksim run` of kind calibration (results/<name>/<run-id>/)."""
    from pathlib import Path

    import pandas as pd

    from kicksim.errors import UserError

    run_dir = Path(args.from_run)
    manifest = run_dir / "manifest.json"
    parts = sorted((run_dir / "trials").glob("part-*.parquet"))
    if not manifest.is_file() or not parts:
        raise UserError(
            f"{run_dir}: not a run directory (needs manifest.json and trials/part-*.parquet)"
        )
    from kicksim.experiment.store import RunStore

    RunStore(run_dir).check_parts()  # a damaged part: exit 2 naming it
    doc = json.loads(manifest.read_text())
    resolved = doc.get("config") or doc.get("resolved") or {}
    kind = doc.get("kind") or resolved.get("experiment", {}).get("kind")
    if kind != "calibration":
        raise UserError(
            f"{run_dir}: a run of kind {kind!r}; kicksim calibrate needs kind 'calibration'"
        )
    surface = resolved.get("kick", {}).get("surface")
    if args.surface and args.surface != surface:
        raise UserError(f"{run_dir}: the kicks are on surface {surface!r}, not {args.surface!r}")
    surface = _check_surface(surface, "--from-run")
    kicks = pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True)
    kicks["error"] = kicks["error"].fillna("").astype(str) if "error" in kicks else ""
    if "failed" in kicks:
        kicks.loc[kicks["failed"].astype(bool) & (kicks["error"] == ""), "error"] = "failed"
    details = {
        "run_dir": str(run_dir),
        "seed": resolved.get("experiment", {}).get("seed"),
        "repeats": resolved.get("experiment", {}).get("trials"),
    }
    types = set(kicks["kick_type"].astype(str)) if "kick_type" in kicks else {"forward"}
    if types != {args.kick}:
        raise UserError(
            f"{run_dir}: its kicks are {', '.join(sorted(types))}; --kick {args.kick} "
            f"needs {args.kick} kicks only"
        )
    if args.kick == "side":
        return _fit_side_kicks(args, surface, kicks, details, write_kicks=False)
    return _fit_kicks(args, surface, kicks, details, write_kicks=False, source=f"run:{run_dir}")


def _fit_kicks(
    args, surface: str, kicks, details: dict, *, write_kicks: bool, source: str = "physics"
) -> int:
    from pathlib import Path

    from kicksim.calibration.csvdata import check_fit
    from kicksim.calibration.fit import (
        MIN_POINTS,
        effective_times,
        fit_kick_law,
        fit_nodes,
        fit_to_commands,
        fitted_times,
        response_smoothness,
    )
    from kicksim.calibration.plot import plot_calibration, plot_node_calibration
    from kicksim.calibration.store import write_calibration, write_text_atomic
    from kicksim.errors import DataError, RunError

    failed = kicks[kicks["error"] != ""]
    ok = kicks[kicks["error"] == ""]
    moved = ok["moved"].astype(bool)
    edge_col = ok["at_carpet_edge"].astype(bool) if "at_carpet_edge" in ok else moved & False
    still = ok[~moved]
    edge = ok[moved & edge_col]
    used = ok[moved & ~edge_col]
    for r in failed.itertuples():
        _err(f"kick at t = {r.interpolation_time_s} s, trial {r.trial} failed: {r.error}")
    out_dir = Path("results") / "calibration"
    out_dir.mkdir(parents=True, exist_ok=True)
    kicks_csv = None
    if write_kicks:
        kicks_csv = out_dir / f"{surface}_kicks.csv"
        write_text_atomic(kicks_csv, kicks.to_csv(index=False))
        details["kicks_file"] = str(kicks_csv)
    if len(used) < MIN_POINTS:
        raise RunError(
            f"only {len(used)} of {len(kicks)} kicks moved the ball and stayed on the "
            f"carpet; cannot fit" + (f" (kicks in {kicks_csv})" if kicks_csv else "")
        )
    nodes = []
    boot_seed = int(details.get("seed") or 0)  # the bootstrap of the laws' intervals
    try:
        if "leg" in used and "cmd_heading_deg" in used:
            nodes = fit_nodes(used, confidence=args.confidence, seed=boot_seed)
        straight = used
        if "cmd_heading_deg" in used and (used["cmd_heading_deg"].abs() < 1e-9).sum() >= MIN_POINTS:
            straight = used[used["cmd_heading_deg"].abs() < 1e-9]
        t_fast = min((n.t_fastest_s for n in nodes if n.heading_outside_deg == 0.0), default=0.05)
        fit = (
            fit_to_commands(
                effective_times(straight),
                straight["distance_m"],
                t_fastest_s=t_fast,
                confidence=args.confidence,
                seed=boot_seed * 1000 + 999,
            )
            if nodes
            else fit_kick_law(
                used["interpolation_time_s"], used["distance_m"], confidence=args.confidence
            )
        )
    except ValueError as e:
        raise RunError(
            f"cannot fit the kicks on {surface}: {e}"
            + (f" (kicks in {kicks_csv})" if kicks_csv else "")
        ) from None
    details.update(n_failed=int(len(failed)), n_at_carpet_edge=int(len(edge)))
    where = f"the kicks on {surface}" + (f" ({kicks_csv})" if kicks_csv else "")
    check_fit(fit, where)  # a non-finite law is an error before the calibration file is written
    for n in nodes:
        if not all(math.isfinite(float(v)) for v in (n.fit.a, n.fit.b)):
            raise DataError(
                f"{where}: the law of the {n.leg} leg at {n.heading_outside_deg:g} deg is "
                f"not finite (a = {n.fit.a}, b = {n.fit.b}); nothing written"
            )
    smooth = response_smoothness(used, nodes) if nodes else []
    written = None
    if not args.no_write:
        written = write_calibration(
            surface,
            fit,
            source=source,
            n_excluded=len(still),
            details=details,
            path=_path(args.out),
            laws=nodes,
        )
    plot_path = Path(args.plot or out_dir / f"{surface}_fit.png")
    if nodes:  # the straight kicks the default law was fitted to, at the times it used
        plot = plot_calibration(
            fit,
            fitted_times(straight, t_fast),
            straight["distance_m"],
            plot_path,
            title=f"Default kick law on {surface} (0 deg, both legs)",
            n_excluded=len(still),
            fit_on_means=True,
        )
        node_plot = plot_node_calibration(
            nodes,
            used,
            plot_path.with_name(f"{plot_path.stem}_nodes.png"),
            title=f"Kick laws per leg and heading on {surface} (physics)",
            n_excluded=len(still),
        )
    else:
        plot = plot_calibration(
            fit,
            used["interpolation_time_s"],
            used["distance_m"],
            plot_path,
            title=f"Kick law on {surface} (physics)",
            n_excluded=len(still),
        )
        node_plot = None
    if args.json:
        print(
            json.dumps(
                json_safe(
                    _fit_json(
                        fit,
                        surface=surface,
                        n_excluded=int(len(still)),
                        n_failed=int(len(failed)),
                        n_at_carpet_edge=int(len(edge)),
                        written=str(written) if written else None,
                        laws=[n.document() for n in nodes],
                        smoothness=[x.document() for x in smooth],
                    )
                ),
                indent=2,
                allow_nan=False,
            )
        )
    else:
        _print_fit(
            fit, f"kick law on {surface}" + (" (0 deg, both legs: the default)" if nodes else "")
        )
        if nodes:
            _print_nodes(nodes)
            _print_smoothness(smooth)
        print(
            f"  {len(still)} kick(s) did not move the ball and {len(edge)} stopped at the carpet's "
            f"edge (recorded, left out of the fit); {len(failed)} failed"
        )
    for p in (written, plot, node_plot, kicks_csv):
        if p:
            _err(f"wrote {p}")
    return 0


def _fit_side_kicks(args, surface: str, kicks, details: dict, *, write_kicks: bool) -> int:
    """The side kick's laws (distance and heading bias per leg) into the calibration file."""
    from pathlib import Path

    from kicksim.calibration.fit import fit_side_nodes
    from kicksim.calibration.store import write_side_laws, write_text_atomic
    from kicksim.errors import RunError

    failed = kicks[kicks["error"] != ""]
    ok = kicks[kicks["error"] == ""]
    moved = ok["moved"].astype(bool)
    edge = ok["at_carpet_edge"].astype(bool)
    used = ok[moved & ~edge]
    for r in failed.itertuples():
        _err(f"kick at t = {r.interpolation_time_s} s, trial {r.trial} failed: {r.error}")
    kicks_csv = None
    if write_kicks:
        out_dir = Path("results") / "calibration"
        out_dir.mkdir(parents=True, exist_ok=True)
        kicks_csv = out_dir / f"{surface}_side_kicks.csv"
        write_text_atomic(kicks_csv, kicks.to_csv(index=False))
        details["kicks_file"] = str(kicks_csv)
    try:
        nodes = fit_side_nodes(used, confidence=args.confidence)
    except ValueError as e:
        raise RunError(
            f"cannot fit the side kicks on {surface}: {e}"
            + (f" (kicks in {kicks_csv})" if kicks_csv else "")
        ) from None
    details.update(
        n_failed=int(len(failed)),
        n_not_moved=int((~moved).sum()),
        n_at_carpet_edge=int((moved & edge).sum()),
        n_fell=int(ok["fell"].sum()),
        n_no_contact=int((~ok["contact"].astype(bool)).sum()),
    )
    written = (
        None
        if args.no_write
        else write_side_laws(surface, nodes, details=details, path=_path(args.out))
    )
    if args.json:
        print(
            json.dumps(
                json_safe(
                    {
                        "surface": surface,
                        "kick": "side",
                        "laws": [n.document() for n in nodes],
                        **details,
                        "written": str(written) if written else None,
                    }
                ),
                indent=2,
                allow_nan=False,
            )
        )
    else:
        print(
            f"side kick laws on {surface} (t = a ln(d) + b, t in s, d in mm; heading bias = "
            f"mean achieved - commanded heading to the leg's outside, +- its SE):"
        )
        for n in nodes:
            f = n.node.fit
            print(
                f"  {n.node.leg:<5} a = {f.a:.4f} [{f.ci_a[0]:.3f},{f.ci_a[1]:.3f}]  b = {f.b:.3f}  "
                f"fastest {n.node.t_fastest_s:.3f} s  reach {f.distance_for(n.node.t_fastest_s):.2f} m  "
                f"at 0.5 s {f.distance_for(0.5):.2f} m  heading bias {n.heading_bias_deg:+.2f} "
                f"+- {n.heading_bias_se_deg:.2f} deg  sd {n.heading_sd_deg:.2f} deg  "
                f"({n.node.n_kicks} kicks, lack-of-fit p {n.node.lack_of_fit_p:.3g})"
            )
        print(
            f"  {details['n_not_moved']} kick(s) did not move the ball, "
            f"{details['n_at_carpet_edge']} stopped at the carpet's edge, {details['n_fell']} "
            f"fell, {details['n_no_contact']} missed; {len(failed)} failed"
        )
    for p in (written, kicks_csv):
        if p:
            _err(f"wrote {p}")
    return 0


def _verify(args) -> int:
    from pathlib import Path

    from kicksim.calibration.store import calibration_path, stored_constants, write_text_atomic
    from kicksim.calibration.verify import (
        DEFAULT_DISTANCES_M,
        DEFAULT_NOISE_M,
        verify_summary,
        verify_surface,
    )
    from kicksim.errors import ConfigError

    surface = _check_surface(args.surface, "--verify")
    if stored_constants(surface) is None:
        raise ConfigError(
            f"surface {surface!r} has no calibration; make it with "
            f"`kicksim calibrate --surface {surface}`",
            source=str(calibration_path(surface)),
        )
    noise = DEFAULT_NOISE_M if args.perception_noise_m is None else args.perception_noise_m
    table, kicks = verify_surface(
        surface,
        distances_m=args.distances_m or DEFAULT_DISTANCES_M,
        repeats=args.repeats or 3,
        seed=2010 if args.seed is None else args.seed,
        n_jobs=args.jobs,
        perception_noise_m=noise,
    )
    summary = verify_summary(kicks)
    out_dir = Path("results") / "calibration"
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / f"{surface}_verify.csv"
    write_text_atomic(csv_path, kicks.to_csv(index=False))
    if args.json:
        print(
            json.dumps(
                json_safe(
                    {
                        "surface": surface,
                        "perception_noise_m": noise,
                        **summary,
                        "table": table.to_dict(orient="records"),
                    }
                ),
                indent=2,
                default=float,
                allow_nan=False,
            )
        )
    else:
        n_cond = len(table[table["calibration"] == "refit"])
        print(
            f"closing the loop on {surface}: {n_cond} commands (leg x heading to its outside x "
            f"distance), {summary['n_kicks'].get('refit', 0)} kicks per calibration, Check Ball "
            f"noise {noise} m, the same noise for both calibrations"
        )
        med, ci = summary["median_abs_rel_err"], summary["median_abs_rel_err_ci95"]
        for label in med:
            print(
                f"  median |achieved - commanded| / commanded, {label:>5} constants: "
                f"{100 * med[label]:5.1f}%  [{100 * ci[label][0]:.1f}, {100 * ci[label][1]:.1f}]"
                f"  (n = {summary['n_kicks'][label]} kicks)"
            )
        if "refit_minus_paper" in summary:
            d = summary["refit_minus_paper"]
            print(
                f"  refit - paper: {100 * d['median_abs_rel_err']:+.1f} points "
                f"[{100 * d['ci95'][0]:+.1f}, {100 * d['ci95'][1]:+.1f}]"
            )
        print(
            f"  floor (the kick's own scatter, median |achieved - mean at the command| / "
            f"commanded): {100 * summary['floor_abs_rel_dev']:.1f}%"
        )
        print(f"  intervals: {summary['interval']}")
        legs = summary["mean_achieved_over_commanded_by_leg"]
        if legs:
            print(
                "  mean achieved / commanded by leg (refit): "
                + ", ".join(f"{leg} {v:.3f}" for leg, v in legs.items())
                + (
                    f"; legs differ by {100 * summary['legs_relative_difference']:.1f}%"
                    if "legs_relative_difference" in summary
                    else ""
                )
            )
        print(
            "  median error by heading to the leg's outside (refit): "
            + ", ".join(
                f"{h} deg {100 * v:.1f}%"
                for h, v in summary["median_abs_rel_err_by_heading_outside"].items()
            )
        )
    _err(f"wrote {csv_path}")
    return 0


def run(args) -> int:
    check_output_file(args.out, "--out")
    check_output_file(args.plot, "--plot")
    if args.surface:
        _check_surface(args.surface, "--surface")
    if args.kick == "side" and (args.from_csv or args.verify):
        from kicksim.errors import UserError

        raise UserError("--kick side goes with the physics sweep or --from-run")
    if args.from_csv:
        return _from_csv(args)
    if args.from_run:
        return _from_run(args)
    if args.verify:
        return _verify(args)
    return _physics(args)
