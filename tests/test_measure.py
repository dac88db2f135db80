"""Measurement techniques at both fidelities (PHYSICS.md 4, SURVEY_PRESET.md 'Per link').

Tolerances are Monte-Carlo ones, sized for a false alarm below 1e-3 per test. For n draws per
fidelity of a measurement with std s, the difference of sample means has std s sqrt(2/n), and
the log of a ratio of two sample stds has std ~ sqrt(2/(n-1)) ~ sqrt(2/n) (normal theory). The
equivalence test makes 4 comparisons per grid cell over 45 cells: z from Bonferroni over 180
two-sided comparisons (4.54). Single comparisons use z = 4 (two-sided 6.3e-5 each).
"""

import numpy as np
import pytest
from scipy.stats import norm

from vvlp_sumo.channel import ChannelModel, LinkGeometry, facing_geometry, link_budget
from vvlp_sumo.config import DAYLIGHTS, preset
from vvlp_sumo.measure import differential_bearing, differential_range, link_signals, measure_links
from vvlp_sumo.reasons import Reason

Z_FAMILY = norm.isf(1e-3 / (2 * 180))


def aimed_geometry(distance_m, bearing_deg, n):
    """n copies of a TX at (distance, bearing) aimed at the receiver (so the TX pattern does not
    confound the comparison), 0.2 m above it."""
    b = np.radians(bearing_deg)
    xy = distance_m * np.array([np.sin(b), np.cos(b)])
    tx = np.tile([xy[0], xy[1], 0.2], (n, 1))
    aim = np.tile(-xy / np.linalg.norm(xy), (n, 1))
    return LinkGeometry(tx, aim)


@pytest.mark.parametrize("daylight", DAYLIGHTS)
def test_waveform_and_analytic_agree_statistically(daylight):
    n = 200
    cfg = preset("physics").replace(
        {"timing.window_mode": "fixed", "timing.window_s": 1e-3, "daylight.condition": daylight}
    )
    model = ChannelModel.from_config(cfg)
    failures = []
    for d in (1.5, 4.0, 8.0, 14.0, 20.0):
        for bearing in (0.0, 20.0, 45.0):
            sig = link_signals(aimed_geometry(d, bearing, n), None, model)
            out = {
                f: measure_links(sig, model, np.random.default_rng(7 + i), f)
                for i, f in enumerate(("analytic", "waveform"))
            }
            for name, truth in (("bearing_rad", np.radians(bearing)), ("range_m", sig.distance_true_m[0])):
                a, w = (getattr(out[f], name) for f in ("analytic", "waveform"))
                assert np.all(np.isfinite(a)) and np.all(np.isfinite(w))
                sa, sw = np.std(a - truth, ddof=1), np.std(w - truth, ddof=1)
                if abs(np.mean(a) - np.mean(w)) > Z_FAMILY * np.hypot(sa, sw) / np.sqrt(n):
                    failures.append((d, bearing, name, "mean", np.mean(a) - truth, np.mean(w) - truth))
                if abs(np.log(sw / sa)) > Z_FAMILY * np.sqrt(2 / (n - 1)):
                    failures.append((d, bearing, name, "std", sa, sw))
    assert not failures, failures


def per_link_stds(daylight, fidelity, n):
    """TX L on the axis of RX L; TX R 1.5 m to its right adds its shot noise (own band, A4).
    Rows y = 5, 10, 20 m; columns sampled range std [m], bearing std [deg], and their predictions."""
    cfg = preset("survey2023").replace({"daylight.condition": daylight})
    model = ChannelModel.from_config(cfg)
    out = []
    for y in (5.0, 10.0, 20.0):
        tx_r = link_budget(facing_geometry(np.tile([1.5, y, 0.0], (n, 1))), model)
        sig = link_signals(
            facing_geometry(np.tile([0.0, y, 0.0], (n, 1))), None, model, other_quadrant_power_w=tx_r.quadrant_power_w
        )
        m = measure_links(sig, model, np.random.default_rng(11), fidelity)
        out.append(
            (
                np.std(m.range_m, ddof=1),
                np.degrees(np.std(m.bearing_rad, ddof=1)),
                m.range_std_m[0],
                np.degrees(m.bearing_std_rad[0]),
            )
        )
    return np.array(out)


PER_LINK_CASES = [
    ("indirect_sun", (1.86, 6.98, 27.1), (0.0054, 0.0216, 0.0796)),
    ("night", (1.05, 2.74, 8.40), (0.0030, 0.0083, 0.0263)),
]


@pytest.mark.parametrize("daylight,range_mm,bearing_deg", PER_LINK_CASES)
def test_survey_per_link_predicted_stds_match_published(daylight, range_mm, bearing_deg):
    """The survey's per-link stds (survey2023) against our predicted ones, within x1.2
    (measured 0.96-1.08): a comparison without our sampling noise."""
    got = per_link_stds(daylight, "analytic", 2)
    np.testing.assert_array_less(np.abs(np.log(got[:, 2] * 1e3 / np.array(range_mm))), np.log(1.2))
    np.testing.assert_array_less(np.abs(np.log(got[:, 3] / np.array(bearing_deg))), np.log(1.2))


@pytest.mark.parametrize("fidelity,n", [("analytic", 4000), ("waveform", 300)])
@pytest.mark.parametrize("daylight", [c[0] for c in PER_LINK_CASES])
def test_survey_per_link_sampled_stds_meet_the_prediction(daylight, fidelity, n):
    """Sampled stds of n draws against the predicted ones: ln(s / sigma) ~ N(0, 1 / (2 (n - 1)));
    24 comparisons (2 daylights x 2 fidelities x 3 ranges x 2 kinds), Bonferroni z for a
    family-wise false alarm below 1e-3."""
    got = per_link_stds(daylight, fidelity, n)
    tol = norm.isf(1e-3 / (2 * 24)) / np.sqrt(2 * (n - 1))
    np.testing.assert_array_less(np.abs(np.log(got[:, 0] / got[:, 2])), tol)
    np.testing.assert_array_less(np.abs(np.log(got[:, 1] / got[:, 3])), tol)


def test_predicted_std_matches_sampled_std():
    n = 20000
    model = ChannelModel.from_config(preset("physics").replace({"daylight.condition": "indirect_sun"}))
    sig = link_signals(aimed_geometry(9.0, 25.0, n), None, model)
    m = measure_links(sig, model, np.random.default_rng(5))
    tol = 1 + 4 * np.sqrt(1 / (2 * n))
    assert 1 / tol < np.std(m.range_m) / m.range_std_m[0] < tol
    assert 1 / tol < np.std(m.bearing_rad) / m.bearing_std_rad[0] < tol


def test_range_std_grows_like_distance_squared_when_background_limited():
    """Direct sun, clear: noise is background-dominated, amplitude ~ 1/d^2, so std ~ d^2."""
    n = 4000
    model = ChannelModel.from_config(preset("physics").replace({"daylight.condition": "direct_sun"}))
    stds = []
    for y in (4.0, 8.0, 16.0):
        sig = link_signals(facing_geometry(np.tile([0.0, y, 0.0], (n, 1))), None, model)
        stds.append(np.std(measure_links(sig, model, np.random.default_rng(2)).range_m))
    slope = np.polyfit(np.log([4.0, 8.0, 16.0]), np.log(stds), 1)[0]
    # each log-std has sd ~ 1/sqrt(2n); the fitted slope over a log-span of ln 4 has sd ~ that / 1.4
    assert abs(slope - 2.0) < 4 * np.sqrt(1 / (2 * n)) / 1.4 + 0.02  # 0.02: residual shot term


def test_stds_scale_as_inverse_sqrt_window():
    n = 4000
    ratios = []
    for field in ("range_m", "bearing_rad"):
        s = []
        for window in (1e-3, 4e-3):
            cfg = preset("physics").replace(
                {"timing.window_mode": "fixed", "timing.window_s": window, "daylight.condition": "indirect_sun"}
            )
            model = ChannelModel.from_config(cfg)
            sig = link_signals(aimed_geometry(10.0, 15.0, n), None, model)
            s.append(np.std(getattr(measure_links(sig, model, np.random.default_rng(9)), field)))
        ratios.append(s[0] / s[1])
    np.testing.assert_allclose(ratios, 2.0, rtol=4 * np.sqrt(2 / (2 * n)))


def test_no_measurement_is_nan_with_reason():
    model = ChannelModel.from_config(
        preset("physics").replace({"daylight.condition": "direct_sun", "weather.condition": "fog"})
    )
    geom = facing_geometry([[30.0, 10.0, 0.0], [0.0, 49.0, 0.0], [0.0, 5.0, 0.0]])
    sig = link_signals(geom, None, model)
    m = measure_links(sig, model, np.random.default_rng(0))
    assert m.bearing_reason[0] == Reason.OUT_OF_FOV and np.isnan(m.bearing_rad[0])
    assert m.range_reason[1] == Reason.BELOW_THRESHOLD and np.isnan(m.range_m[1])
    assert m.range_reason[2] == Reason.OK and np.isfinite(m.range_m[2])


def test_differential_measurements():
    model = ChannelModel.from_config(preset("physics"))
    n = 2000
    rx_sep = 1.6
    tx = np.tile([0.3, 8.0, 0.0], (n, 1))
    sig_1 = link_signals(facing_geometry(tx), None, model)
    sig_2 = link_signals(facing_geometry(tx - [rx_sep, 0, 0]), None, model)
    m1 = measure_links(sig_1, model, np.random.default_rng(1))
    m2 = measure_links(sig_2, model, np.random.default_rng(2))
    dr, db = differential_range(m1, m2), differential_bearing(m1, m2)
    true_dr = sig_1.distance_true_m[0] - sig_2.distance_true_m[0]
    true_db = sig_1.bearing_true_rad[0] - sig_2.bearing_true_rad[0]
    assert abs(np.mean(dr.value) - true_dr) < 4 * dr.std[0] / np.sqrt(n)
    assert abs(np.mean(db.value) - true_db) < 4 * db.std[0] / np.sqrt(n)
    tol = 1 + 4 * np.sqrt(1 / (2 * n))
    assert 1 / tol < np.std(dr.value) / dr.std[0] < tol
    # a missing partner link is NO_SECOND_LINK
    far = link_signals(facing_geometry(np.tile([40.0, 8.0, 0.0], (n, 1))), None, model)
    assert np.all(
        differential_bearing(m1, measure_links(far, model, np.random.default_rng(3))).reason == Reason.NO_SECOND_LINK
    )


def test_moving_target_waveform_tracks_mid_window_truth():
    """Amplitude and delay vary across the window: both fidelities measure the mid-window value."""
    n = 300
    model = ChannelModel.from_config(
        preset("physics").replace(
            {"timing.window_mode": "fixed", "timing.window_s": 2e-3, "daylight.condition": "night"}
        )
    )
    g0 = facing_geometry(np.tile([0.5, 6.0, 0.0], (n, 1)))
    g1 = facing_geometry(np.tile([0.5, 6.06, 0.0], (n, 1)))  # 30 m/s relative speed
    sig = link_signals(g0, g1, model)
    for i, fid in enumerate(("analytic", "waveform")):
        m = measure_links(sig, model, np.random.default_rng(20 + i), fid)
        err = m.range_m - sig.distance_true_m
        assert abs(np.mean(err)) < 4 * m.range_std_m[0] / np.sqrt(n) + 1e-4


def test_range_follows_the_lens_fov_bearing_the_usable_fov():
    """Between the usable bearing FoV (53 deg: the QRX table saturates) and the lens FoV (60 deg)
    the detector still gets the light: the range is measured, the bearing is NaN. Beyond 60 deg
    neither. survey2023 keeps no link beyond 53 deg (its verified behaviour)."""
    for fidelity in ("analytic", "waveform"):
        cfg = preset("physics").replace({"daylight.condition": "night", "measure.fidelity": fidelity})
        model = ChannelModel.from_config(cfg)
        geom = LinkGeometry(
            np.concatenate([aimed_geometry(5.0, b, 1).tx_xyz_m for b in (50.0, 56.0, 62.0)]),
            np.concatenate([aimed_geometry(5.0, b, 1).tx_boresight for b in (50.0, 56.0, 62.0)]),
        )
        m = measure_links(link_signals(geom, None, model), model, np.random.default_rng(1))
        assert list(m.range_reason) == [Reason.OK, Reason.OK, Reason.OUT_OF_FOV], fidelity
        assert list(m.bearing_reason) == [Reason.OK, Reason.OUT_OF_FOV, Reason.OUT_OF_FOV], fidelity
        assert abs(m.range_m[1] - np.hypot(5.0, 0.2)) < 0.05
    survey = ChannelModel.from_config(preset("survey2023"))
    assert link_budget(geom, survey).reason[1] == Reason.OUT_OF_FOV


@pytest.mark.parametrize("fidelity", ["bound", "analytic"])
def test_the_survey_lockin_threshold_drops_weak_bearings(fidelity):
    """SURVEY_PRESET.md 8: no bearing where either half of the QRX (Q_A + Q_B or Q_C + Q_D,
    Q = half the quadrant's tone amplitude times R_F) is below 1e-5 V. A link at 20 m, 40 deg
    off axis (the weaker half's noise-free Q_half at ~2.3e-5 V under survey2023, indirect sun):
    thresholds just above and just below that half's Q_half flip its bearing to
    BELOW_THRESHOLD and back (noise-free: bound; drawn: analytic, where the lock-in noise is
    0.45 % of that half's sum, so 5 % either side is 11 sigma for each of the 200 links); the
    range is kept either way."""
    base = preset("survey2023").replace({"daylight.condition": "indirect_sun"})
    geom = aimed_geometry(20.0, 40.0, 200)
    sig = link_signals(geom, None, ChannelModel.from_config(base))
    r_f = base.noise.feedback_resistance_ohm
    halves = np.stack([sig.amplitude_mid_a[:, :2].sum(1), sig.amplitude_mid_a[:, 2:].sum(1)], -1) * r_f / 2
    weak = float(halves.min())
    assert 1e-5 < weak < 1e-4  # the survey's own threshold keeps this link (its value: the preset's)
    assert base.measure.bearing_min_lockin_v == 1e-5 and preset("physics").measure.bearing_min_lockin_v == 0
    for factor, dropped in ((1.05, True), (0.95, False)):
        cfg = base.replace({"measure.bearing_min_lockin_v": factor * weak, "measure.fidelity": fidelity})
        model = ChannelModel.from_config(cfg)
        m = measure_links(link_signals(geom, None, model), model, np.random.default_rng(1))
        assert (m.bearing_reason == (Reason.BELOW_THRESHOLD if dropped else Reason.OK)).all(), factor
        assert (m.range_reason == Reason.OK).all()
