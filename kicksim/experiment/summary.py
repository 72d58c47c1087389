"""Per-condition statistics of a run, and paired differences for paired designs.

``summary.csv`` (long format: one row per condition and metric): the estimate, its 95% interval,
the interval method, the Monte Carlo standard error (MCSE), n and the denominator, per metric
kind (docs/statistics.md): rates (modified Wilson), means (Student t or BCa bootstrap), counts
(dispersion-scaled exact Poisson), ratios of totals (jackknife). ``paired.csv``: for each pair
of conditions that share trial seeds (they differ only in the paired axes), the difference b - a
over the trials both completed, with its interval (rates: Tango's score interval or Newcombe's
method 10; means: t or bootstrap; counts: MOVER; ratios: jackknife), a p-value (rates: exact
McNemar; counts: the MOVER interval inverted; means: paired t; ratios: jackknife t) and the p-value
adjusted over every p-value in the file (Holm by default, or Benjamini-Hochberg).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from kicksim.core import stats
from kicksim.experiment.store import (
    ENGINE_COLUMNS,
    PAIRED,
    SUMMARY,
    TRIALS_DIR,
    RunStore,
    atomic_write_frame,
    read_part_table,
    read_trials,
)
from kicksim.kinds import get_kind
from kicksim.toolkit.schema import Metric
from kicksim.toolkit.seeding import key_words

PAIRED_RATE_CI = ("tango", "newcombe")
P_ADJUST_NAMES = {"holm": "Holm", "bh": "Benjamini-Hochberg", "none": "no adjustment"}


def infer_metrics(df: pd.DataFrame, skip: set[str]) -> dict[str, Metric]:
    out = {}
    for col in df.columns:
        if col in skip or col in ENGINE_COLUMNS:
            continue
        s = df[col]
        if s.dtype == bool or str(s.dtype) == "boolean":
            out[col] = Metric("rate")
        elif pd.api.types.is_numeric_dtype(s):
            out[col] = Metric("mean")
    return out


def _label(values: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in values.items()) or "(single condition)"


@dataclass
class ConditionData:
    """One condition's trials, sorted by trial: failure flags and each column as float (NaN = none)."""

    trial: np.ndarray
    failed: np.ndarray
    values: dict[str, np.ndarray]

    def ok(self, column: str) -> np.ndarray:
        """The column's finite values over the trials that did not fail."""
        v = self.values[column][~self.failed]
        return v[np.isfinite(v)]


def _sorted_cat(chunks: list[np.ndarray], order: np.ndarray, dtype) -> np.ndarray:
    return np.concatenate(chunks)[order] if chunks else np.zeros(0, dtype)


def metric_columns(metrics: dict[str, Metric]) -> list[str]:
    """Every trial column the metrics are computed from, each once."""
    return list(dict.fromkeys(c for name, m in metrics.items() for c in m.columns(name)))


def collect(
    run_dir: Path, conditions: list[dict], metrics: dict[str, Metric]
) -> dict[int, ConditionData]:
    """Read the metrics' columns part by part into per-condition arrays (no full table in memory).

    Columns go from Arrow straight to float64 numpy arrays (booleans as 1/0, missing as NaN).
    """
    import pyarrow as pa
    import pyarrow.compute as pc

    cols = metric_columns(metrics)
    acc: dict[int, dict[str, list]] = {
        c["id"]: {"trial": [], "failed": [], **{m: [] for m in cols}} for c in conditions
    }
    for part in sorted((Path(run_dir) / TRIALS_DIR).glob("part-*.parquet")):
        table = read_part_table(part, ["condition_id", "trial", "failed", *cols])
        names = set(table.column_names)
        cids = np.unique(table.column("condition_id").to_numpy())
        for c in cids:  # a part holds one chunk, of one condition
            sub = (
                table if len(cids) == 1 else table.filter(pc.equal(table.column("condition_id"), c))
            )
            a = acc[int(c)]
            a["trial"].append(sub.column("trial").to_numpy().astype(np.int64))
            a["failed"].append(sub.column("failed").to_numpy(zero_copy_only=False).astype(bool))
            for m in cols:
                a[m].append(
                    pc.cast(sub.column(m), pa.float64()).to_numpy(zero_copy_only=False)
                    if m in names
                    else np.full(sub.num_rows, np.nan)
                )
    out = {}
    for cid, a in acc.items():
        trial = np.concatenate(a.pop("trial")) if a["trial"] else np.zeros(0, np.int64)
        order = np.argsort(trial, kind="stable")
        out[cid] = ConditionData(
            trial[order],
            _sorted_cat(a.pop("failed"), order, bool),
            {m: _sorted_cat(a.pop(m), order, float) for m in cols},
        )
    return out


# ------------------------------------------------------------------ per metric kind

STATISTIC = {"rate": "rate", "mean": "mean", "count": "mean count", "ratio": "ratio of totals"}


def denominator(m: Metric) -> str:
    """What a metric is a share, mean or ratio of (docs/statistics.md); n counts the trials."""
    if m.kind == "ratio":
        return f"total {m.den} over the trials"
    if m.given:
        return f"trials {m.given}"
    return "trials" if m.kind == "rate" else "trials with a value"


def _seed(*parts) -> int:
    return key_words("|".join(str(p) for p in parts), 1)[0]


def estimate_metric(
    name: str, m: Metric, d: ConditionData, bootstrap_seed: int | None = None
) -> stats.Estimate:
    """The per-condition estimate of one metric over the trials that did not fail."""
    if m.kind == "ratio":
        return stats.ratio_interval(
            d.values[m.num][~d.failed],
            d.values[m.den][~d.failed],
            scale=m.scale,
            lo=m.low,
            hi=m.high,
        )
    vals = d.ok(name)
    if m.kind == "rate":
        return stats.wilson_interval(int(vals.sum()), int(vals.size))
    if m.kind == "count":
        return stats.count_interval(vals)
    if bootstrap_seed is not None:
        return stats.bootstrap_mean_interval(vals, bootstrap_seed, lo=m.low, hi=m.high)
    return stats.mean_interval(vals, lo=m.low, hi=m.high)


SUMMARY_COLUMNS = (
    "trials",
    "failed",
    "metric",
    "statistic",
    "given",
    "denominator",
    "n",
    "estimate",
    "ci_low",
    "ci_high",
    "method",
    "mcse",
    "note",
)


def _summary_row(base: dict, name: str, m: Metric, est: stats.Estimate) -> dict:
    return {
        **base,
        "metric": name,
        "statistic": STATISTIC[m.kind],
        "given": m.given,
        "denominator": denominator(m),
        "n": est.n,
        "estimate": est.estimate,
        "ci_low": est.low,
        "ci_high": est.high,
        "method": est.method,
        "mcse": est.mcse,
        "note": est.note,
    }


def _summary_frame(rows: list[dict], conditions: list[dict]) -> pd.DataFrame:
    sweep_keys = list(conditions[0]["values"]) if conditions else []
    return pd.DataFrame(rows, columns=["condition_id", *sweep_keys, *SUMMARY_COLUMNS])


def summarize_conditions(
    data: dict[int, ConditionData],
    conditions: list[dict],
    metrics: dict[str, Metric],
    bootstrap: bool = False,
) -> pd.DataFrame:
    rows = []
    for cond in conditions:
        d = data[cond["id"]]
        base = {
            "condition_id": cond["id"],
            **cond["values"],
            "trials": int(d.trial.size),
            "failed": int(d.failed.sum()),
        }
        for name, m in metrics.items():
            seed = _seed("summary", cond.get("key", cond["id"]), name) if bootstrap else None
            rows.append(_summary_row(base, name, m, estimate_metric(name, m, d, seed)))
    return _summary_frame(rows, conditions)


@dataclass
class Moments:
    """Count, total, mean, sum of squared deviations and largest |value| of a metric's finite
    values, merged chunk by chunk (Chan, Golub and LeVeque's pairwise update), so a summary of
    10^7 trials holds a few numbers per condition and metric, not arrays."""

    n: int = 0
    total: float = 0.0
    mean: float = 0.0
    m2: float = 0.0
    max_abs: float = 0.0
    negative: bool = False

    def add(self, x: np.ndarray) -> None:
        k = int(x.size)
        if k == 0:
            return
        mb = float(x.mean())
        m2b = float(np.square(x - mb).sum())
        tot = self.n + k
        delta = mb - self.mean
        self.mean += delta * k / tot
        self.m2 += m2b + delta * delta * self.n * k / tot
        self.n = tot
        self.total += float(x.sum())
        self.max_abs = max(self.max_abs, float(np.max(np.abs(x))))
        self.negative = self.negative or bool(np.any(x < 0))

    def variance(self) -> float:
        return max(self.m2, 0.0) / (self.n - 1) if self.n > 1 else math.nan

    def estimate(self, m: Metric) -> stats.Estimate:
        """The estimate :func:`estimate_metric` gives (rates, means, counts; without bootstrap)."""
        if m.kind == "rate":
            return stats.wilson_interval(int(round(self.total)), self.n)
        if m.kind == "count":
            if self.negative:
                raise ValueError("count_interval: negative counts")
            return stats.count_interval_from_moments(
                self.n, self.total, self.variance() if self.n > 1 else 0.0
            )
        return stats.mean_interval_from_moments(
            self.n,
            self.mean if self.n else math.nan,
            math.sqrt(self.variance()) if self.n > 1 else math.nan,
            self.max_abs if self.n else math.nan,
            lo=m.low,
            hi=m.high,
        )


def summarize_streaming(
    run_dir: Path, conditions: list[dict], metrics: dict[str, Metric]
) -> pd.DataFrame:
    """:func:`summarize_conditions` (without bootstrap) computed part by part, reading only the
    metrics' columns: rates, means and counts keep merged :class:`Moments`, so memory does not grow
    with the number of trials; ratios of totals (a jackknife over the trials) keep their two
    columns. Used when no paired differences are needed (those align trials across conditions)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    ratio_cols = list(
        dict.fromkeys(
            c for name, m in metrics.items() if m.kind == "ratio" for c in m.columns(name)
        )
    )
    moment_names = [name for name, m in metrics.items() if m.kind != "ratio"]
    acc: dict[int, dict[str, Any]] = {
        c["id"]: {
            "trials": 0,
            "failed": 0,
            "moments": {name: Moments() for name in moment_names},
            "ratio": {col: [] for col in ["trial", *ratio_cols]} if ratio_cols else {},
        }
        for c in conditions
    }
    for part in sorted((Path(run_dir) / TRIALS_DIR).glob("part-*.parquet")):
        table = read_part_table(
            part,
            list(dict.fromkeys(["condition_id", "trial", "failed", *moment_names, *ratio_cols])),
        )
        names = set(table.column_names)
        cids = np.unique(table.column("condition_id").to_numpy())
        for c in cids:  # a part holds one chunk, of one condition
            sub = (
                table if len(cids) == 1 else table.filter(pc.equal(table.column("condition_id"), c))
            )
            a = acc[int(c)]
            failed = sub.column("failed").to_numpy(zero_copy_only=False).astype(bool)
            a["trials"] += int(failed.size)
            a["failed"] += int(failed.sum())
            for name in moment_names:
                if name in names:
                    v = pc.cast(sub.column(name), pa.float64()).to_numpy(zero_copy_only=False)[
                        ~failed
                    ]
                    a["moments"][name].add(v[np.isfinite(v)])
            if ratio_cols:
                a["ratio"]["trial"].append(sub.column("trial").to_numpy().astype(np.int64)[~failed])
                for col in ratio_cols:
                    v = (
                        pc.cast(sub.column(col), pa.float64()).to_numpy(zero_copy_only=False)
                        if col in names
                        else np.full(sub.num_rows, np.nan)
                    )
                    a["ratio"][col].append(v[~failed])
    rows = []
    for cond in conditions:
        a = acc[cond["id"]]
        base = {
            "condition_id": cond["id"],
            **cond["values"],
            "trials": a["trials"],
            "failed": a["failed"],
        }
        ratio = {}
        if ratio_cols:
            trial = (
                np.concatenate(a["ratio"]["trial"])
                if a["ratio"]["trial"]
                else np.zeros(0, np.int64)
            )
            order = np.argsort(trial, kind="stable")
            ratio = {col: _sorted_cat(a["ratio"][col], order, float) for col in ratio_cols}
        for name, m in metrics.items():
            if m.kind == "ratio":
                est = stats.ratio_interval(
                    ratio[m.num], ratio[m.den], scale=m.scale, lo=m.low, hi=m.high
                )
            else:
                est = a["moments"][name].estimate(m)
            rows.append(_summary_row(base, name, m, est))
    return _summary_frame(rows, conditions)


def paired_metric(
    name: str,
    m: Metric,
    va: dict[str, np.ndarray],
    vb: dict[str, np.ndarray],
    paired_rate_ci: str = "tango",
    bootstrap_seed: int | None = None,
):
    """(estimate, mean_a, mean_b, p, p method, exact McNemar p, McNemar score p) of b - a over
    aligned trials (the last two NaN but for rates)."""
    if m.kind == "ratio":
        na, da, nb, db = va[m.num], va[m.den], vb[m.num], vb[m.den]
        est = stats.paired_ratio_difference(na, da, nb, db, scale=m.scale)
        fin = np.isfinite(na) & np.isfinite(da) & np.isfinite(nb) & np.isfinite(db)
        ra = m.scale * na[fin].sum() / da[fin].sum() if da[fin].sum() else np.nan
        rb = m.scale * nb[fin].sum() / db[fin].sum() if db[fin].sum() else np.nan
        return est, ra, rb, stats.ratio_p_value(est), "jackknife t", np.nan, np.nan
    xa, xb = va[name], vb[name]
    fin = np.isfinite(xa) & np.isfinite(xb)
    xa, xb = xa[fin], xb[fin]
    mean_a = float(xa.mean()) if xa.size else np.nan
    mean_b = float(xb.mean()) if xb.size else np.nan
    if m.kind == "rate":
        n10 = int(np.sum((xa == 1) & (xb == 0)))
        n01 = int(np.sum((xa == 0) & (xb == 1)))
        n11 = int(np.sum((xa == 1) & (xb == 1)))
        if paired_rate_ci == "newcombe":
            est = stats.newcombe_paired_interval(n11, n10, n01, int(xa.size) - n10 - n01 - n11)
        else:
            est = stats.tango_interval(n10, n01, int(xa.size))
        p = stats.mcnemar_exact(n10, n01)
        return est, mean_a, mean_b, p, "exact McNemar", p, stats.mcnemar_score_p(n10, n01)
    if m.kind == "count":
        est = stats.paired_count_difference(xa, xb)
        return (
            est,
            mean_a,
            mean_b,
            stats.paired_count_p_value(xa, xb),
            "MOVER inverted",
            np.nan,
            np.nan,
        )
    est = stats.paired_mean_difference(xa, xb, bootstrap_seed=bootstrap_seed)
    return est, mean_a, mean_b, stats.paired_t_p_value(xa, xb), "paired t", np.nan, np.nan


def paired_differences(
    data: dict[int, ConditionData],
    conditions: list[dict],
    metrics: dict[str, Metric],
    paired_axes: list[str],
    p_adjust: str = "holm",
    paired_rate_ci: str = "tango",
    bootstrap: bool = False,
) -> pd.DataFrame:
    if not paired_axes:
        return pd.DataFrame()
    if paired_rate_ci not in PAIRED_RATE_CI:
        raise ValueError(
            f"unknown paired-rate interval {paired_rate_ci!r}; known: {', '.join(PAIRED_RATE_CI)}"
        )
    groups: dict[str, list[dict]] = {}
    for cond in conditions:
        groups.setdefault(cond["seed_key"], []).append(cond)
    cols = metric_columns(metrics)
    rows = []
    for members in groups.values():
        for a, b in itertools.combinations(members, 2):
            da, db = data[a["id"]], data[b["id"]]
            _, ia, ib = np.intersect1d(
                da.trial[~da.failed], db.trial[~db.failed], return_indices=True
            )
            va = {c: da.values[c][~da.failed][ia] for c in cols}
            vb = {c: db.values[c][~db.failed][ib] for c in cols}
            shared = {k: v for k, v in a["values"].items() if k not in paired_axes}
            for name, m in metrics.items():
                seed = (
                    _seed("paired", a.get("key", a["id"]), b.get("key", b["id"]), name)
                    if bootstrap
                    else None
                )
                est, mean_a, mean_b, p, p_method, mcn, score_p = paired_metric(
                    name, m, va, vb, paired_rate_ci, seed
                )
                rows.append(
                    {
                        "shared": _label(shared) if shared else "",
                        **shared,
                        "a": _label({k: a["values"][k] for k in paired_axes}),
                        "b": _label({k: b["values"][k] for k in paired_axes}),
                        "a_condition_id": a["id"],
                        "b_condition_id": b["id"],
                        "metric": name,
                        "statistic": STATISTIC[m.kind],
                        "given": f"{m.given} in both" if m.given else "",
                        "n_pairs": est.n,
                        "mean_a": mean_a,
                        "mean_b": mean_b,
                        "diff_b_minus_a": est.estimate,
                        "ci_low": est.low,
                        "ci_high": est.high,
                        "method": est.method,
                        "mcse": est.mcse,
                        "note": est.note,
                        "p_value": p,
                        "p_method": p_method,
                        "mcnemar_p": mcn,
                        "mcnemar_score_p": score_p,
                    }
                )
    out = pd.DataFrame(rows)
    if len(out):
        pv = out["p_value"].to_numpy(float)
        out["p_adjusted"] = stats.adjust_p(pv, p_adjust)
        out["p_adjust"] = P_ADJUST_NAMES[p_adjust]
        out["family_size"] = int(np.isfinite(pv).sum())
    return out


def summarize_run(
    run_dir: str | Path,
    write: bool = True,
    p_adjust: str = "holm",
    paired_rate_ci: str = "tango",
    bootstrap: bool = False,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Compute (summary, paired) for a run and, with ``write``, store summary.csv and paired.csv.

    ``p_adjust``: 'holm' (default), 'bh' or 'none', over every p-value of paired.csv;
    ``paired_rate_ci``: 'tango' (default) or 'newcombe'; ``bootstrap``: BCa bootstrap intervals
    for means and paired means (seeded from the condition keys) instead of Student t.
    """
    store = RunStore.open(Path(run_dir))
    manifest = store.read_manifest()
    try:
        metrics = dict(get_kind(manifest["kind"]).metrics)
    except Exception:
        metrics = {}
    if not metrics:  # a kind that declares none: every bool and number column
        sweep_keys = {k for c in manifest["conditions"] for k in c["values"]}
        metrics = infer_metrics(read_trials(store.root), sweep_keys)
    exp = manifest["config"]["experiment"]
    axes = exp["paired_axes"] if exp["paired"] else []
    if not axes and not bootstrap:  # nothing to align or resample: stream, memory flat in trials
        summary = summarize_streaming(store.root, manifest["conditions"], metrics)
        paired = paired_differences(
            {},
            manifest["conditions"],
            metrics,
            [],
            p_adjust=p_adjust,
            paired_rate_ci=paired_rate_ci,
        )
    else:
        data = collect(store.root, manifest["conditions"], metrics)
        summary = summarize_conditions(data, manifest["conditions"], metrics, bootstrap=bootstrap)
        paired = paired_differences(
            data,
            manifest["conditions"],
            metrics,
            axes,
            p_adjust=p_adjust,
            paired_rate_ci=paired_rate_ci,
            bootstrap=bootstrap,
        )
    if write:
        atomic_write_frame(store.root / SUMMARY, summary, fmt="csv")
        if len(paired):
            atomic_write_frame(store.root / PAIRED, paired, fmt="csv")
    return summary, paired


def headline_metrics(kind_name: str) -> list[str] | None:
    """The metrics a kind marks for the terminal summary (None: show all)."""
    try:
        metrics = get_kind(kind_name).metrics
    except Exception:
        return None
    return [m for m, meta in metrics.items() if meta.headline] or None


def _one(values) -> str:
    vals = [v for v in dict.fromkeys(values) if isinstance(v, str) and v]
    return "; ".join(vals)


def format_summary(
    summary: pd.DataFrame, paired: pd.DataFrame, headline: list[str] | None = None
) -> str:
    """The terminal summary: one block per headline metric, one line per condition.

    Each block names the metric, what it is a share/mean/ratio of (its denominator and what it
    is conditional on) and the interval method; each line gives n, the estimate, its 95%
    interval and its Monte Carlo standard error. Paired differences against the first condition
    of each paired group follow, with the p-value and the adjusted p-value (the family it was
    adjusted over is named).
    """
    if summary.empty:
        return "no completed trials"
    metrics = list(dict.fromkeys(summary["metric"]))
    if headline:
        metrics = [m for m in metrics if m in headline] or metrics
    fixed = {"condition_id", *SUMMARY_COLUMNS}  # everything but the swept keys
    sweep_cols = [c for c in summary.columns if c not in fixed]
    first = summary.groupby("condition_id", sort=True).first()
    failed = int(first["failed"].sum())
    lines = [
        f"per condition: estimate [95% interval], MCSE = Monte Carlo standard error; n = what the "
        f"figure rests on ({int(first['trials'].sum())} trials, {failed} failed)"
    ]
    for m in metrics:
        grp = summary[summary["metric"] == m].sort_values("condition_id")
        if grp.empty:
            continue
        head = grp.iloc[0]
        given = f", {head['given']}" if isinstance(head["given"], str) and head["given"] else ""
        lines += [
            "",
            f"{m}: {head['statistic']}{given}; denominator: {head['denominator']}; "
            f"{_one(grp['method'])}",
        ]
        table = []
        for _, r in grp.iterrows():
            row = {"cond": str(r["condition_id"])}
            for c in sweep_cols:
                row[c.split(".")[-1]] = str(r[c])
            row["n"] = str(r["n"])
            row["estimate [95%]"] = (
                f"{fmt_number(r['estimate'])} [{fmt_number(r['ci_low'])}, {fmt_number(r['ci_high'])}]"
            )
            row["MCSE"] = fmt_number(r["mcse"])
            if isinstance(r["note"], str) and r["note"]:
                row["note"] = r["note"]
            table.append(row)
        lines += _text_table(table)
    if len(paired):
        sub = paired[paired["metric"].isin(metrics)]
        # against the baseline: the first value of the paired axes in each group (all pairs: paired.csv)
        baseline = sub.groupby("shared")["a_condition_id"].transform("min")
        sub = sub[sub["a_condition_id"] == baseline]
        fam = int(paired["family_size"].iloc[0])
        adj = str(paired["p_adjust"].iloc[0])
        lines += [
            "",
            f"paired differences b - a against the first listed, on the same trial seeds "
            f"(n = pairs both completed); p adjusted ({adj}) over all {fam} p-values of paired.csv "
            f"(every pair of conditions sharing seeds x every metric):",
        ]
        for m in metrics:
            grp = sub[sub["metric"] == m]
            if grp.empty:
                continue
            head = grp.iloc[0]
            given = f", {head['given']}" if isinstance(head["given"], str) and head["given"] else ""
            test = (
                "; the interval inverts McNemar's score test, the exact p is more conservative"
                if head["statistic"] == "rate" and str(head["method"]).startswith("Tango")
                else ""
            )
            lines += [
                "",
                f"{m} (b - a{given}): {_one(grp['method'])}; p: {_one(grp['p_method'])}{test}",
            ]
            prows = []
            for _, r in grp.iterrows():
                row = {
                    "b": short_label(r["b"]),
                    "a": short_label(r["a"]),
                    "at": short_label(r.get("shared", "")),
                    "pairs": str(r["n_pairs"]),
                    "b - a [95%]": f"{fmt_number(r['diff_b_minus_a'])} [{fmt_number(r['ci_low'])}, {fmt_number(r['ci_high'])}]",
                    "MCSE": fmt_number(r["mcse"]),
                    "p": _fmt_p(r["p_value"]),
                    "p adj": _fmt_p(r["p_adjusted"]),
                }
                if isinstance(r["note"], str) and r["note"]:
                    row["note"] = r["note"]
                prows.append(row)
            lines += _text_table(prows)
    return "\n".join(lines)


def _fmt_p(p) -> str:
    try:
        p = float(p)
    except (TypeError, ValueError):
        return ""
    return "" if not np.isfinite(p) else f"{p:.3g}"


def short_label(label) -> str:
    """'strategy.name=first_valid, game.x=1' -> 'name=first_valid, x=1'."""
    if not isinstance(label, str) or not label:
        return ""
    parts = []
    for item in label.split(", "):
        k, _, v = item.partition("=")
        parts.append(f"{k.split('.')[-1]}={v}" if v else item)
    return ", ".join(parts)


def _text_table(rows: list[dict]) -> list[str]:
    if not rows:
        return []
    cols = list(dict.fromkeys(k for r in rows for k in r))
    width = {c: max(len(c), *(len(r.get(c, "")) for r in rows)) for c in cols}
    out = ["  " + "  ".join(c.ljust(width[c]) for c in cols)]
    for r in rows:
        out.append("  " + "  ".join(r.get(c, "").ljust(width[c]) for c in cols))
    return out


def fmt_number(x) -> str:
    """A number as the summary tables print it (3 significant digits; ``nan``; else ``str``)."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not np.isfinite(x):
        return "nan"
    return f"{x:.3g}"
