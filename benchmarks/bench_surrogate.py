"""Surrogate kick samples per second on one core (batch and one-at-a-time).

    .venv/bin/python benchmarks/bench_surrogate.py [--surface NAME]

Uses configs/kick_models/<surface>.json when it exists; otherwise builds a model from kicks of the
parametric model on the default grid (same size and shape as a physics-built one), so the figure does not depend on
the physics being available. Pins BLAS to one thread.
"""

from __future__ import annotations

import argparse
import math
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from kicksim.outcome.base import KickCommand, KickContext  # noqa: E402


def _parametric_model():
    from kicksim.calibration.kickmodel import fit_kick_model
    from kicksim.outcome.parametric import ParametricKickModel
    from kicksim.outcome.surrogate import SurrogateKickModel

    pm, rng, rows = ParametricKickModel(), np.random.default_rng(0), []
    for d in (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5):
        for h in (-30, -15, 0, 15, 30):
            for n in (0.0, 0.01, 0.02):
                for _ in range(24):
                    r = pm.sample(KickCommand(d, math.radians(h)), KickContext(perception_noise_m=max(n, 0.005)), rng)
                    rows.append(dict(cmd_distance_m=d, cmd_heading_deg=h, perception_noise_m=n,
                                     distance_m=r.distance_m, heading_deg=math.degrees(r.heading_rad),
                                     rest_dx_m=r.rest_dx_m, rest_dy_m=r.rest_dy_m, contact=r.contact,
                                     moved=r.distance_m >= 0.05, fell=r.fell, elapsed_s=r.elapsed_s))
    doc = fit_kick_model(pd.DataFrame(rows), surface="bench", calibration=(-0.215, 1.824))
    return SurrogateKickModel.from_document(doc), "parametric stand-in (no fitted model file)"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--surface", default="competition_carpet")
    args = ap.parse_args()
    from kicksim.errors import ConfigError
    from kicksim.outcome.surrogate import SurrogateKickModel

    try:
        model, what = SurrogateKickModel(surface=args.surface), f"configs/kick_models/{args.surface}.json"
    except ConfigError:
        model, what = _parametric_model()
    rng = np.random.default_rng(1)
    print(f"model: {what}")
    for n in (10_000, 100_000, 1_000_000):
        d = rng.uniform(0.5, 3.5, n)
        h = np.radians(rng.uniform(-30, 30, n))
        nm = rng.uniform(0.0, 0.02, n)
        best = math.inf
        for _ in range(5):
            t0 = time.perf_counter()
            model.sample_batch(d, h, nm, rng)
            best = min(best, time.perf_counter() - t0)
        print(f"sample_batch, {n:>9,} kicks per call: {n / best:14,.0f} samples/s")
    ctx = KickContext(surface=model.surface, perception_noise_m=0.02)
    cmd = KickCommand(2.0, 0.1)
    n = 20_000
    t0 = time.perf_counter()
    for _ in range(n):
        model.sample(cmd, ctx, rng)
    print(f"sample (one KickResult per call):  {n / (time.perf_counter() - t0):14,.0f} samples/s")


if __name__ == "__main__":
    main()
