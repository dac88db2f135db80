"""ES2 (lane change, all seven methods) under both presets."""

import numpy as np
import pandas as pd
import pytest

from vvlp_sumo.cli import main
from vvlp_sumo.config import preset
from vvlp_sumo.paper.es2 import compare_with_published, es2_trajectory, run_es2
from vvlp_sumo.positioning import SURVEY_METHODS


@pytest.fixture(scope="module")
def survey():
    return run_es2(preset("survey2023"), iterations=1000, seed=0)


#: Iterations of the physics ES2 run in the tests (the survey's and `paper es2`'s: 1000). Its
#: checks compare sampled stds with the CRLB per estimate (~100 estimates x 4 methods x 2
#: sides): a std ratio's sampling sd is ~1 / sqrt(2 n) (measured 0.028 at n = 1000 across 40
#: seeds, 0.014 at 4000), so the 10 % bound is then 7 sd from the true ratios (0.99-1.01):
#: family-wise false alarm << 1e-3 (at 1000 iterations it is ~3e-3).
PHYSICS_ITERATIONS = 4000


@pytest.fixture(scope="module")
def physics():
    return run_es2(preset("physics"), iterations=PHYSICS_ITERATIONS, seed=0)


def _series(table, method, column="std_m"):
    g = table[table.method == method]
    return g.t_window_start_s.to_numpy(), g[column].to_numpy()


def test_survey_es2_matches_published_within_1_3(survey):
    cmp = compare_with_published(survey)
    assert len(cmp) == 15
    bad = cmp[(cmp.ratio > 1.3) | (cmp.ratio < 1 / 1.3)]
    assert bad.empty, bad


def test_es2_makes_the_surveys_100_estimates(survey, physics):
    """The survey's figure has 100 estimates over its 1 s path, the last in the window starting
    at 0.99 s (1 ms window: it ends inside the path), with a fix; physics' 10 ms windows fit 99
    (one starting at 0.99 s would end after the path's last sample at 0.999 s)."""
    for table, n in ((survey, 100), (physics, 99)):
        for _, g in table.groupby("method"):
            assert len(g) == n and g.t_window_start_s.iloc[-1] == pytest.approx((n - 1) * 0.01)
    last = survey[(survey.method == "hybrid") & (survey.estimate == 99)].iloc[0]
    assert last.valid_share == 1.0 and np.isfinite(last.std_m)


def test_survey_es2_hybrid_has_the_lowest_std_at_every_estimate(survey):
    piv = survey.pivot_table(index="estimate", columns="method", values="std_m")[list(SURVEY_METHODS)]
    others = piv.drop(columns="hybrid")
    assert (piv["hybrid"] < others.min(axis=1, skipna=True)).all()


def test_survey_running_fixes_jump_after_half_a_second(survey):
    """The survey's running fixes jump at 0.5 s (its heading convention, SURVEY_PRESET.md). Over
    40 seeds the jump factor is 108 +- 15 (bearing) and 11.2 +- 0.9 (range), so > 5x is 6.9 sd
    from the nearest; their std never falls below 0.1475 +- 0.0027 m (bearing; range 0.47):
    > 0.13 m is 6.5 sd away."""
    for method in ("running_bearing", "running_range"):
        t, mean = _series(survey, method, "mean_m")
        before = np.nanmean(mean[(t > 0.45) & (t < 0.5)])
        after = np.nanmean(mean[(t > 0.5) & (t < 0.55)])
        assert after > 5 * before, method
        t, std = _series(survey, method)
        assert np.nanmin(std) > 0.13, method


def test_physics_running_fixes_do_not_jump(physics):
    """Same statistic as the survey's jump (> 10x there): with the right angle convention and
    displacement the mean error only grows smoothly as the motion turns toward the line of sight."""
    for method in ("running_bearing", "running_range"):
        t, mean = _series(physics, method, "mean_m")
        before = np.nanmean(mean[(t > 0.45) & (t < 0.5)])
        after = np.nanmean(mean[(t > 0.5) & (t < 0.55)])
        assert after < 2 * before, (method, before, after)


def test_physics_hybrid_beats_both_direct_methods(physics):
    piv = physics.pivot_table(index="estimate", columns="method", values="std_m")
    both = piv[["direct_bearing", "direct_range"]].notna().all(axis=1)
    assert both.sum() > 90
    assert (piv.hybrid[both] < piv.direct_bearing[both]).all()
    assert (piv.hybrid[both] < piv.direct_range[both]).all()


@pytest.mark.parametrize("method", ["direct_bearing", "direct_range", "hybrid"])
def test_physics_direct_methods_meet_their_crlb_within_10_percent(physics, method):
    g = physics[physics.method == method]
    ratio = g.std_m / g.sqrt_crlb_m
    assert ratio.between(0.9, 1.1).all(), ratio.describe()


def test_means_are_the_half_window_lag(physics, survey):
    """Both presets measure the window's middle: the mean error is the distance TX 1 moves
    between the window's middle and the error's reference instant (2.3-3.6 cm along ES2).

    Per estimate, |mean - lag| <= z std / sqrt(n) + 5 mm: the noise of a 2-D sample mean of
    total variance std^2 / n exceeds z std / sqrt(n) with probability at most 2 (1 - Phi(z))
    (the chi-square-1 tail bounds any split between the axes); z from Bonferroni over every
    estimate of the three methods in both presets (false alarm < 1e-3); 5 mm for the estimators'
    own small biases (measured at most 3.0 mm beyond the noise over 40 seeds)."""
    from scipy.stats import norm

    traj = es2_trajectory()
    tx1, ts = traj.tx_xyz_m[:, 0, :2], np.arange(len(traj.tx_xyz_m)) / traj.sample_rate_hz

    def at(t):
        return np.stack([np.interp(t, ts, tx1[:, 0]), np.interp(t, ts, tx1[:, 1])], -1)

    methods = ("direct_bearing", "direct_range", "hybrid")
    comparisons = sum(table.method.isin(methods).sum() for table in (physics, survey))
    z = norm.isf(1e-3 / (2 * comparisons))
    for table in (physics, survey):
        half_window = 0.5 * preset(table.preset.iloc[0]).timing.window_length_s()
        for method in methods:
            g = table[table.method == method]
            lag = np.linalg.norm(
                at(g.t_reference_s.to_numpy()) - at(g.t_window_start_s.to_numpy() + half_window), axis=1
            )
            assert lag.min() > 0.02 and lag.max() < 0.04
            tol = z * g.std_m / np.sqrt(g.iterations) + 0.005
            assert (np.abs(g.mean_m - lag) <= tol).all(), (table.preset.iloc[0], method)


def test_physics_fused_is_more_accurate_than_hybrid_and_meets_its_bound(physics):
    piv = physics.pivot_table(index="estimate", columns="method", values="std_m")
    assert piv.fused.median() < piv.hybrid.median()
    g = physics[physics.method == "fused"]
    assert (g.std_m / g.sqrt_crlb_m).between(0.9, 1.1).all()


@pytest.mark.parametrize("method", ["hybrid", "fused"])
def test_physics_tracker_lowers_the_mobility_error(physics, method):
    """The paper's error (max over the following period) averaged over ES2: a held fix lags the
    moving target by up to 1.5 periods; the tracker's extrapolation removes most of it."""
    raw = physics[physics.method == method].mean_max_error_m.mean()
    trk = physics[physics.method == f"{method}_tracked"].mean_max_error_m.mean()
    assert raw > 0.05 and trk < raw / 3, (raw, trk)


def test_paper_es2_command(tmp_path, capsys):
    assert main(["paper", "es2", "--out", str(tmp_path), "--iterations", "20", "--quiet"]) == 0
    table = pd.read_csv(tmp_path / "es2.csv")
    assert table.method.nunique() == 10  # the survey's seven, our fused one, two tracked
    assert (tmp_path / "es2.png").stat().st_size > 20_000
    assert "hybrid" in capsys.readouterr().out
