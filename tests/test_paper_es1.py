"""ES1 reproduction under survey2023 and the `vvlp-sumo paper es1` command."""

import numpy as np
import pandas as pd
import pytest

from vvlp_sumo.cli import main
from vvlp_sumo.config import preset
from vvlp_sumo.measure.autodigital import AutoDigitalParams
from vvlp_sumo.paper.es1 import compare_with_published, es1_config, run_es1


@pytest.fixture(scope="module")
def survey_es1():
    return run_es1(preset("survey2023"), iterations=100, seed=0)


#: Largest |ln(sampled std / predicted std)| averaged over 60 seeds, either technique: the
#: first-order predictions' own accuracy (measured: 0.031 DFT, 0.025 auto-digital).
MODEL_LOG_BIAS = 0.04


def test_es1_predicted_stds_match_published(survey_es1):
    """The published ES1 stds are themselves 100-sample estimates (sampling std ~7 %), so ours are
    compared through the predicted std (no sampling noise): DFT within x1.25, auto-digital
    within x1.5 at each of the survey's 16 cells (measured: DFT 0.90-1.08, auto-digital
    0.93-1.22). Doubling the noise PSD moves every DFT cell past x1.25."""
    cmp = compare_with_published(survey_es1.assign(std_m=survey_es1.predicted_std_m))
    for tech, factor in (("dft", 1.25), ("autodigital", 1.5)):
        sel = cmp[cmp.technique == tech]
        assert len(sel) == 8
        bad = sel[(sel.ratio > factor) | (sel.ratio < 1 / factor)]
        assert bad.empty, bad


def test_es1_sampled_stds_meet_their_prediction(survey_es1):
    """Sampled std over n = 100 iterations against the predicted std, at every track point.

    Statistic: ln(s / sigma) ~ N(0, 1 / (2 (n - 1))) (normal theory; measured over 60 seeds the
    spread is that within its own sampling error for DFT and for auto-digital points whose
    predicted std spans at least one lattice step, 7.5 mm; below that the output takes two or
    three lattice values and the std hinges on rare flips: those points are checked by the
    quiet-night test). Family: every checked cell; z from Bonferroni for a false alarm below
    1e-3, plus the predictions' own accuracy ``MODEL_LOG_BIAS``."""
    from scipy.stats import norm

    lattice = AutoDigitalParams.from_config(es1_config(preset("survey2023"))).sample_lattice_m
    t = survey_es1
    checked = t[(t.technique == "dft") | (t.predicted_std_m >= lattice)]
    assert len(checked) > 80 and (checked.valid == checked.iterations).all()
    n = checked.iterations.to_numpy()
    z = norm.isf(1e-3 / (2 * len(checked)))
    tol = z / np.sqrt(2 * (n - 1)) + MODEL_LOG_BIAS
    log_ratio = np.log(checked.std_m / checked.predicted_std_m)
    bad = checked[np.abs(log_ratio) > tol]
    assert bad.empty, bad


def test_es1_master_clock_latency_decides_the_quiet_night_point(survey_es1):
    """At 2.577 m, clear night, only the flip-flop sample nearest each crossing can flip, so the
    std hinges on its distance to the crossing: 0.125 of a sample step when the flip-flop samples
    on the clock edges (continuous time) -> ~6.4 mm; 0.375 when it registers one 10 GHz master
    tick later (survey2023) -> ~2.1 mm (published 2.0 mm). Exactly on a lattice point at ~1 m no
    sample can flip: std 0, as the survey reports (docs/validation.md, ES1)."""
    from vvlp_sumo.channel import ChannelModel, facing_geometry
    from vvlp_sumo.measure import link_signals
    from vvlp_sumo.measure.autodigital import predicted_std_m

    cfg = es1_config(preset("survey2023")).replace({"weather.condition": "clear", "daylight.condition": "night"})
    d = float(survey_es1.range_m[(survey_es1.range_m - 2.577).abs() < 0.01].iloc[0])
    sig = link_signals(facing_geometry(np.array([[0.0, d, 0.0]])), None, ChannelModel.from_config(cfg))
    on_edge = cfg.replace({"measure.autodigital_master_clock_hz": 0.0})
    assert predicted_std_m(sig, cfg)[0] == pytest.approx(2.08e-3, rel=0.05)
    assert predicted_std_m(sig, on_edge)[0] == pytest.approx(6.45e-3, rel=0.05)
    night = survey_es1[(survey_es1.technique == "autodigital") & (survey_es1.daylight == "night")]
    assert night.std_m.iloc[0] == 0.0 and night.range_m.iloc[0] < 1.0


def test_es1_dft_is_more_accurate_than_autodigital(survey_es1):
    """The survey's conclusion: DFT-based ranging is more accurate at every point, except where
    the target sits exactly on an auto-digital lattice point and no noise sample is big enough to
    move the output (std 0: the survey's 1 m clear-night mark), which happens only at short range
    on the quiet clear night."""
    piv = survey_es1.pivot_table(index=["weather", "range_m"], columns="technique", values="std_m")
    perfect = piv.autodigital == 0
    assert (piv.dft < piv.autodigital)[~perfect].all()
    quiet = piv[perfect].reset_index()
    assert set(quiet.weather) == {"clear"} and quiet.range_m.max() < 2.5


def test_autodigital_outputs_lie_on_the_lattice():
    from vvlp_sumo.channel import ChannelModel, facing_geometry
    from vvlp_sumo.measure import link_signals
    from vvlp_sumo.measure.autodigital import autodigital_range

    cfg = es1_config(preset("survey2023")).replace({"weather.condition": "rain", "daylight.condition": "direct_sun"})
    p = AutoDigitalParams.from_config(cfg)
    assert p.sample_lattice_m == pytest.approx(7.49e-3, abs=0.01e-3)
    sig = link_signals(facing_geometry(np.tile([0.0, 10.49, 0.0], (200, 1))), None, ChannelModel.from_config(cfg))
    d, _, _ = autodigital_range(sig, cfg, np.random.default_rng(1), "waveform")
    steps = (d - d.min()) / p.sample_lattice_m
    assert np.unique(np.round(steps)).size > 3  # the noise moves it over several steps
    # one flip-flop sample holds f_clock / f_h = 100.02 counter ticks, i.e. 100 or 101: an output
    # sits on the sample lattice to within a few ticks (0.01 step each) of those odd 101s
    np.testing.assert_allclose(steps, np.round(steps), atol=0.05)


def test_paper_es1_command_writes_table_and_figure(tmp_path, capsys):
    assert main(["paper", "es1", "--out", str(tmp_path), "--iterations", "10", "--quiet"]) == 0
    table = pd.read_csv(tmp_path / "es1.csv")
    assert set(table.technique) == {"autodigital", "dft"}
    assert table.range_m.min() < 1.5 and table.range_m.max() > 19.5
    assert (tmp_path / "es1.png").stat().st_size > 10_000
    assert "physics" in capsys.readouterr().out
    assert main(["paper", "es1", "--out", str(tmp_path), "--iterations", "1"]) == 2
