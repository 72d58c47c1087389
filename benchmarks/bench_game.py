"""Benchmark the game strategy: kick decisions per second and game episodes per second (one core).

    .venv/bin/python benchmarks/bench_game.py [--decisions N] [--episodes N]

Decisions: Algorithm 1 on random situations (ball, believed pose, sigma, 0-3 opponents), as the
robot runs it each cycle at the ball (stops at the first valid kick) and fully evaluated (all 11
kicks, as `kicksim decide` shows them). Targets: 20,000 decisions/s.
decide() at the ball checks the list without building candidates and builds the Decision only
when it kicks (so a situation with a valid kick is evaluated twice; while circling, once).
Episodes: what `kicksim.scenarios.game.run_trial` does (`episode_for(...).run()`, the worker's
episode cache included) with the surrogate kick model (the main experiment's) in several
configurations, and once with the parametric model, after one untimed warm-up episode per
configuration (the per-worker cost of lazy imports is not a cost per episode). Targets: 200
episodes/s with the fixed-noise belief, 50 with the UKF. The first line says whether the game loop
runs compiled (kicksim/compiled.py); KICKSIM_PURE_PYTHON=1 measures its source. Rates are per second of this process's CPU time (steadier than wall time on a shared
machine); wall-time rates in brackets.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from kicksim.compiled import compiled_status
from kicksim.core.belief import OpponentEstimate, PoseBelief
from kicksim.kinds.game import KIND
from kicksim.scenarios.game import episode_for, worker_init
from kicksim.strategies.base import Observation
from kicksim.strategies.game import BestValidKick, FirstValidKick, SamplingKick
from kicksim.toolkit.seeding import streams_for


def situations(n: int, seed: int = 1) -> list[Observation]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        bx, by = rng.uniform(-2.8, 2.8), rng.uniform(-1.9, 1.9)
        th = rng.uniform(-math.pi, math.pi)
        s = math.radians(rng.uniform(0.0, 15.0))
        belief = PoseBelief(
            bx - 0.18 * math.cos(th), by - 0.18 * math.sin(th), th, np.diag([0.01, 0.01, s * s])
        )
        opps = tuple(
            OpponentEstimate(rng.uniform(-3, 3), rng.uniform(-2, 2), 0.0)
            for _ in range(int(rng.integers(0, 4)))
        )
        out.append(Observation(0.0, belief, (float(bx), float(by)), opps))
    return out


def rate(fn, items) -> float:
    """Items per second of this process's CPU time (steadier than wall time on a shared machine)."""
    t0 = time.process_time()
    for it in items:
        fn(it)
    return len(items) / max(1e-9, time.process_time() - t0)


def bench_decisions(n: int) -> None:
    obs = situations(n)
    fv = FirstValidKick()
    two = FirstValidKick(heading_check="two_point")
    best = BestValidKick()
    print(f"decisions per second (one core, {n} random situations):")
    print(
        f"  first_valid, at the ball (stops at first valid)  {rate(lambda o: fv.evaluate(o, all_candidates=False), obs):10.0f}"
    )
    print(f"  first_valid, decide() at the ball                {rate(fv.decide, obs):10.0f}")
    print(
        f"  first_valid, two-point check only                {rate(lambda o: two.evaluate(o, all_candidates=False), obs):10.0f}"
    )
    print(
        f"  first_valid, all 11 candidates (kicksim decide)  {rate(lambda o: fv.evaluate(o), obs):10.0f}"
    )
    print(
        f"  best_valid (all 11)                              {rate(lambda o: best.evaluate(o), obs):10.0f}"
    )
    smp = SamplingKick(samples=16)
    smp.reset(np.random.default_rng(0))
    few = obs[: max(1, n // 20)]
    print(
        f"  sampling, 16 draws per kick                      {rate(lambda o: smp.evaluate(o), few):10.0f}"
    )


def _params(**over) -> dict:
    return KIND.default_params(over)


def bench_episodes(n: int) -> None:
    sur = {"kick_model.name": "surrogate"}
    fixed = {"localization.mode": "fixed", **sur}
    configs = [
        ("first_valid, oracle localization", _params(**{"localization.mode": "oracle", **sur})),
        ("first_valid, fixed noise (10 deg)", _params(**fixed)),
        ("  the same, parametric kick model", _params(**{"localization.mode": "fixed"})),
        ("first_valid, fixed noise, dt 0.2 s", _params(**{**fixed, "game.dt_s": 0.2})),
        ("first_valid, fixed, 2 chasers", _params(**{**fixed, "game.field_opponents": 2})),
        ("best_valid, fixed noise", _params(**{**fixed, "strategy.name": "best_valid"})),
        ("aligned, fixed noise", _params(**{**fixed, "strategy.name": "aligned"})),
        ("sampling, fixed noise", _params(**{**fixed, "strategy.name": "sampling"})),
        ("first_valid, UKF localization", _params(**{"localization.mode": "ukf", **sur})),
    ]
    print(
        f"game episodes per second (one core, surrogate kick model unless said, {n} episodes each;"
    )
    print("  CPU time of this process, wall time in brackets; frames = camera frames = decisions):")
    for label, p in configs:
        m = n if "UKF" not in label and "sampling" not in label else max(1, n // 5)
        state = worker_init(p)
        # one episode first, untimed: lazy imports and caches are paid once per worker, not per
        # episode (seed 10**6 lies outside the timed seeds)
        episode_for(p, streams_for(10**6), state).run()
        t0, w0 = time.process_time(), time.perf_counter()
        game_s = 0.0
        nf = 0
        for i in range(m):  # what run_trial does, keeping the result for its frame count
            res = episode_for(p, streams_for(i), state).run()
            game_s += res.row()["duration_s"]
            nf += res.frames
        el, wall = time.process_time() - t0, time.perf_counter() - w0
        print(
            f"  {label:<36} {m / el:7.1f} episodes/s ({m / wall:6.1f})  {game_s / el:6.0f} s of game/s"
            f"  {nf / m:5.0f} frames/episode  {1e6 * el / nf:5.1f} us/frame"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--decisions", type=int, default=20000)
    ap.add_argument("--episodes", type=int, default=100)
    a = ap.parse_args()
    print(f"game loop: {compiled_status()}")
    bench_decisions(a.decisions)
    bench_episodes(a.episodes)


if __name__ == "__main__":
    main()
