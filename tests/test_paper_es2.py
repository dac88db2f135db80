"""ES2 (lane change, all seven methods) under both presets."""

import numpy as np
import pandas as pd
import pytest

from vvlp_sumo.cli import main
from vvlp_sumo.config import preset
from vvlp_sumo.paper.es2 import compare_with_published, run_es2
from vvlp_sumo.positioning import SURVEY_METHODS


@pytest.fixture(scope="module")
def survey():
    return run_es2(preset("survey2023"), iterations=1000, seed=0)[0]


@pytest.fixture(scope="module")
def physics():
    return run_es2(preset("physics"), iterations=1000, seed=0)[0]


def _series(table, method, column="std_m"):
    g = table[table.method == method]
    return g.t_window_start_s.to_numpy(), g[column].to_numpy()


def test_survey_es2_matches_published_within_1_3(survey):
    cmp = compare_with_published(survey)
    assert len(cmp) == 15
    bad = cmp[(cmp.ratio > 1.3) | (cmp.ratio < 1 / 1.3)]
    assert bad.empty, bad


def test_survey_es2_hybrid_has_the_lowest_std_at_every_estimate(survey):
    piv = survey.pivot_table(index="estimate", columns="method", values="std_m")[list(SURVEY_METHODS)]
    others = piv.drop(columns="hybrid")
    assert (piv["hybrid"] < others.min(axis=1, skipna=True)).all()


def test_survey_running_fixes_jump_after_half_a_second(survey):
    for method in ("running_bearing", "running_range"):
        t, mean = _series(survey, method, "mean_m")
        before = np.nanmean(mean[(t > 0.45) & (t < 0.5)])
        after = np.nanmean(mean[(t > 0.5) & (t < 0.55)])
        assert after > 10 * before, method
        t, std = _series(survey, method)
        assert np.nanmin(std) > 0.14, method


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
    """Both presets measure the window's middle: the mean error is the ~5 ms lag (2.8-3.6 cm)."""
    for table in (physics, survey):
        for method in ("direct_bearing", "direct_range", "hybrid"):
            _, mean = _series(table, method, "mean_m")
            assert np.all((mean > 0.02) & (mean < 0.045)), method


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
