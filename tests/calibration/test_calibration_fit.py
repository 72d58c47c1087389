"""The kick-law fit: exact recovery, interval coverage, inverse, bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kicksim.calibration.fit import PAPER_A, PAPER_B, fit_kick_law, mean_band
from kicksim.outcome.base import distance_for, interpolation_time_for


def _synthetic(rng, a, b, n_per, sigma_ln_d, times=(0.08, 0.15, 0.22, 0.3, 0.38, 0.46)):
    """Kicks at set times whose distance scatters log-normally around the law (as on a robot)."""
    t = np.repeat(np.asarray(times), n_per)
    d = np.exp((t - b) / a + rng.normal(0, sigma_ln_d, t.size)) / 1000.0
    return t, d


def test_exact_data_gives_exact_constants():
    d = np.array([0.5, 1.0, 2.0, 3.5])
    t = PAPER_A * np.log(d * 1000) + PAPER_B
    fit = fit_kick_law(t, d)
    assert fit.a == pytest.approx(PAPER_A, abs=1e-12)
    assert fit.b == pytest.approx(PAPER_B, abs=1e-10)
    assert fit.r2 == pytest.approx(1.0)
    assert max(abs(r) for r in fit.residuals_s) < 1e-12


@pytest.mark.parametrize("n_per, sigma", [(5, 0.10), (1, 0.08)])
def test_intervals_cover_true_values_about_95_percent(n_per, sigma):
    """400 synthetic data sets per setting (distance noise 8-10%, as repeated kicks show); with 6
    points (4 dof) a normal-quantile interval would cover only about 88%, so this checks the t
    quantile too."""
    rng = np.random.default_rng(2010)
    a_true, b_true = -0.19, 1.70
    repeats = 400
    cover_a = cover_b = 0
    for _ in range(repeats):
        t, d = _synthetic(rng, a_true, b_true, n_per, sigma)
        fit = fit_kick_law(t, d)
        cover_a += fit.ci_a[0] <= a_true <= fit.ci_a[1]
        cover_b += fit.ci_b[0] <= b_true <= fit.ci_b[1]
    # binomial sd at 400 repeats is 1.1 points: accept 95% +- 3.3 points
    assert 0.917 <= cover_a / repeats <= 0.983
    assert 0.917 <= cover_b / repeats <= 0.983


def test_standard_errors_match_their_sampling_spread():
    rng = np.random.default_rng(7)
    fits = [fit_kick_law(*_synthetic(rng, -0.2, 1.8, 3, 0.08)) for _ in range(300)]
    for key in ("a", "b"):
        est = np.array([getattr(f, key) for f in fits])
        se = np.array([getattr(f, "se_" + key) for f in fits])
        assert np.std(est) == pytest.approx(np.sqrt(np.mean(se**2)), rel=0.15)
        assert abs(np.mean(est) - {"a": -0.2, "b": 1.8}[key]) < 3 * np.std(est) / np.sqrt(300)


def test_regressing_time_on_distance_would_be_biased():
    """Why the fit regresses ln d on t: with the noise in the distance, the paper-direction
    regression shrinks |a|; the calibration direction does not."""
    from scipy import stats

    rng = np.random.default_rng(11)
    t, d = _synthetic(rng, -0.2, 1.8, 40, 0.3)
    fit = fit_kick_law(t, d)
    naive = stats.linregress(np.log(d * 1000), t).slope
    assert fit.ci_a[0] <= -0.2 <= fit.ci_a[1]
    assert abs(naive) < 0.9 * 0.2


@settings(max_examples=40, deadline=None)
@given(a=st.floats(-0.4, -0.05), b=st.floats(0.8, 3.0), t=st.floats(0.05, 0.5))
def test_inverse_round_trips(a, b, t):
    d = np.array([0.3, 1.0, 3.0])
    fit = fit_kick_law(a * np.log(d * 1000) + b, d)
    assert float(fit.time_for(fit.distance_for(t))) == pytest.approx(t, abs=1e-9)
    assert float(fit.distance_for(t)) == pytest.approx(distance_for(t, a, b), rel=1e-6)


def test_paper_law_matches_base_helpers():
    fit = fit_kick_law(
        [interpolation_time_for(d) for d in (0.6, 1.2, 2.4, 3.4)], [0.6, 1.2, 2.4, 3.4]
    )
    assert fit.a == pytest.approx(-0.215) and fit.b == pytest.approx(1.824)
    assert math.isclose(float(fit.distance_for(0.3)), distance_for(0.3), rel_tol=1e-9)


def test_band_contains_fit_and_widens_away_from_data():
    rng = np.random.default_rng(3)
    t, d = _synthetic(rng, -0.2, 1.8, 3, 0.05, times=(0.2, 0.25, 0.3))
    fit = fit_kick_law(t, d)
    lo, hi = mean_band(fit, np.array([1.4, 4.0]))
    mid = fit.time_for(np.array([1.4, 4.0]))
    assert np.all(lo < mid) and np.all(mid < hi)
    assert (hi - lo)[1] > (hi - lo)[0]


@pytest.mark.parametrize(
    "t, d, msg",
    [
        ([0.1, 0.2], [1.0, 2.0], "at least 3"),
        ([0.1, 0.2, 0.3], [1.0, 0.0, 2.0], "positive"),
        ([0.1, 0.2, 0.3], [1.0, 1.0, 1.0], "all distances are equal"),
        ([0.2, 0.2, 0.2], [1.0, 2.0, 3.0], "all interpolation times are equal"),
        ([0.1, 0.2, 0.3, 0.4], [1.0, 2.0, 1.0, 2.0], "no detectable dependence"),
        ([0.1, 0.2, float("nan")], [1.0, 2.0, 3.0], "finite"),
    ],
)
def test_bad_input_is_refused(t, d, msg):
    with pytest.raises(ValueError, match=msg):
        fit_kick_law(t, d)


def _node_kicks(rng):
    """Kicks of two legs at two headings each, from a known law per node; times below 0.15 s
    give the 0.15 s kick (the joints' plateau: ``kick_motion_s`` 0.15)."""
    import pandas as pd

    laws = {("left", -10.0): (-0.17, 1.55), ("left", 20.0): (-0.2, 1.75)}
    laws.update({("right", -10.0): (-0.18, 1.6), ("right", 20.0): (-0.19, 1.7)})
    rows = []
    for (leg, h_out), (a, b) in laws.items():
        heading = h_out if leg == "left" else -h_out
        for t in np.round(np.arange(0.05, 0.51, 0.05), 3):
            swing = max(t, 0.15)
            for _ in range(4):
                d = math.exp((swing - b) / a) / 1000 * math.exp(rng.normal(0, 0.03))
                rows.append((leg, heading, t, swing, d))
    cols = ["leg", "cmd_heading_deg", "interpolation_time_s", "kick_motion_s", "distance_m"]
    return laws, pd.DataFrame(rows, columns=cols)


def test_node_figure_draws_each_node_law_at_the_times_it_was_fitted_to():
    """`kicksim calibrate`'s per-node figure: one panel per leg and heading, each with that
    node's stored law, and the kicks the joints slowed drawn at the node's fastest time (where
    the fit counts them), not at their commanded time."""
    from kicksim.calibration.fit import fit_nodes
    from kicksim.calibration.plot import node_calibration_figure, node_times

    laws, kicks = _node_kicks(np.random.default_rng(4))
    nodes = fit_nodes(kicks)
    fig = node_calibration_figure(nodes, kicks, title="t")
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == len(nodes) == 4
    ordered = sorted(nodes, key=lambda n: (n.leg, n.heading_outside_deg))
    for ax, n in zip(panels, ordered, strict=True):
        assert n.leg in ax.get_title() and f"{n.heading_outside_deg:+g}" in ax.get_title()
        (law,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("fit:")]
        x, y = law.get_data()
        assert np.allclose(y, n.fit.a * np.log(np.asarray(x) * 1000) + n.fit.b)
        a_true, _ = laws[(n.leg, n.heading_outside_deg)]
        assert abs(n.fit.a - a_true) < 0.02
        t, d = node_times(n, kicks)
        assert len(d) == 40 and t.min() == pytest.approx(n.t_fastest_s)
        assert n.t_fastest_s == pytest.approx(0.15, abs=0.011)
        (kick_dots,) = [c for c in ax.collections if c.get_label() == "kicks"]
        assert kick_dots.get_offsets()[:, 1].min() == pytest.approx(n.t_fastest_s)


def _law_kicks(times, a=-0.17, b=1.6, cv=0.05, kicks=4, bump=None, seed=5):
    """Kicks of one node (left leg, 0 deg) from an exact law with lognormal scatter; ``bump``:
    (time, factor) multiplies that time's distances."""
    import pandas as pd

    rng = np.random.default_rng(seed)
    rows = []
    for t in times:
        f = bump[1] if bump is not None and abs(t - bump[0]) < 1e-9 else 1.0
        for d in np.exp((t - b) / a) / 1000 * np.exp(rng.normal(0, cv, kicks)) * f:
            rows.append(("left", 0.0, float(t), float(t), float(d)))
    cols = ["leg", "cmd_heading_deg", "interpolation_time_s", "kick_motion_s", "distance_m"]
    return pd.DataFrame(rows, columns=cols)


def test_smoothness_of_an_exact_law_shows_the_law_step_and_few_jumps():
    """A response that follows the law exactly: every neighbouring pair differs by the law's own
    step (1 - exp(-dt / |a|)), more than the 5 % scatter, and about 5 % of the interior times
    count as jumps (the Welch t quantile; the normal's 1.96 would count about 9 % with 4 kicks
    per time)."""
    from kicksim.calibration.fit import fit_nodes, response_smoothness

    times = np.round(np.arange(0.05, 0.5, 0.002), 4)
    kicks = _law_kicks(times, cv=0.05)
    (sm,) = response_smoothness(kicks, fit_nodes(kicks))
    # the times above the node's fastest (the plateau test may take the first few)
    assert sm.n_pairs == sm.n_steps == sm.n_interior + 1 >= len(times) - 10
    assert sm.median_cv == pytest.approx(0.05, rel=0.2)
    assert 0.02 * sm.n_interior <= sm.n_jumps <= 0.075 * sm.n_interior
    # 0.02 s apart (the calibration sweep's grid), the law's 11 % step beats the 5 % scatter
    coarse = _law_kicks(np.round(np.arange(0.18, 0.51, 0.02), 3), cv=0.05)
    (sm,) = response_smoothness(coarse, fit_nodes(coarse))
    assert sm.median_step_rel == pytest.approx(1 - math.exp(-0.02 / 0.17), rel=0.25)
    assert sm.n_pairs_beyond_spread >= 0.8 * sm.n_pairs and sm.n_rises == 0


def test_smoothness_finds_a_jump_and_a_rise():
    from kicksim.calibration.fit import fit_nodes, response_smoothness

    times = np.round(np.arange(0.18, 0.51, 0.02), 3)
    smooth = _law_kicks(times, cv=0.03)
    bumped = _law_kicks(times, cv=0.03, bump=(0.3, 1.4))  # the 0.30 s kick rolls 40 % further
    (a,) = response_smoothness(smooth, fit_nodes(smooth))
    (b,) = response_smoothness(bumped, fit_nodes(bumped))
    assert b.n_jumps >= a.n_jumps + 1 and b.max_abs_z > 5 > a.max_abs_z
    assert b.n_rises == a.n_rises + 1  # 0.28 -> 0.30 s: the mean rises with the time


def test_the_law_fitted_to_the_commands_recovers_an_exact_law_with_covering_intervals():
    """Kicks that follow t = a ln d + b with 5 % scatter: the law fitted to the commands is that
    law (within a few of its standard errors), and its bootstrap intervals cover a and b."""
    from kicksim.calibration.fit import fit_to_commands

    times = np.round(np.arange(0.18, 0.5001, 0.02), 3)
    k = _law_kicks(times, a=-0.17, b=1.6, cv=0.05, kicks=4, seed=11)
    f = fit_to_commands(k["interpolation_time_s"], k["distance_m"], t_fastest_s=0.18, seed=3)
    assert f.command_range_m == pytest.approx((0.5, 3.5))
    assert f.ci_a[0] <= -0.17 <= f.ci_a[1] and f.ci_b[0] <= 1.6 <= f.ci_b[1]
    assert abs(f.a + 0.17) < 4 * f.se_a and f.se_a < 0.01
    assert len(f.bootstrap_ab) == 200 and f.r2 > 0.99
    again = fit_to_commands(k["interpolation_time_s"], k["distance_m"], t_fastest_s=0.18, seed=3)
    assert (again.a, again.b, again.ci_a) == (f.a, f.b, f.ci_a)  # seeded: the same intervals


def test_on_a_curved_response_the_law_fitted_to_the_commands_lands_them_nearer_than_ols():
    """The physics' shape: distance about 1/t² (rolling distance with the square of a speed set
    by the time). Least squares through the swept times errs in an S; the law fitted to the
    commands has a smaller mean error over 0.5-3.5 m, read off the response, and a smaller
    median error at the commands a verification would send."""
    import pandas as pd

    from kicksim.calibration.fit import command_error, fit_on_time_means, fit_to_commands

    times = np.round(np.arange(0.18, 0.5001, 0.02), 3)
    rng = np.random.default_rng(2)
    t = np.repeat(times, 4)
    d = 0.16 / t**2 * np.exp(rng.normal(0, 0.03, t.size))  # 4.9 m at 0.18 s, 0.64 m at 0.5 s
    law = fit_to_commands(t, d, t_fastest_s=0.18, seed=1)
    ols = fit_on_time_means(t, d, t_fastest_s=0.18)[0]
    mean_ln = pd.Series(np.log(d * 1000)).groupby(t).mean()
    e_law = command_error(law.a, law.b, mean_ln.index, mean_ln.to_numpy())
    e_ols = command_error(ols.a, ols.b, mean_ln.index, mean_ln.to_numpy())
    assert e_law < 0.95 * e_ols

    def achieved(f, cmd):  # the noiseless response at the law's (clamped) time
        return 0.16 / np.clip(f.time_for(cmd), 0.18, 0.5) ** 2

    cmd = np.arange(0.5, 3.51, 0.5)
    med = {
        n: np.median(np.abs(achieved(f, cmd) / cmd - 1)) for n, f in (("law", law), ("ols", ols))
    }
    assert med["law"] < med["ols"]
