"""Closed-form checks of the optical channel and noise (paper Eqs. 3-5, PHYSICS.md 2 and 4)."""

import numpy as np
import pytest

from vvlp_sumo.channel import (
    ChannelModel,
    LinkGeometry,
    attenuation_factor,
    facing_geometry,
    link_budget,
    noise_psd_a2_per_hz,
    per_sample_noise_variance_a2,
    propagation_delay_s,
    quadrant_noise_variance_a2,
    received_power_w,
)
from vvlp_sumo.config import preset
from vvlp_sumo.constants import BOLTZMANN_J_PER_K, ELEMENTARY_CHARGE_C, SPEED_OF_LIGHT_VACUUM_M_PER_S
from vvlp_sumo.reasons import Reason

PHYS = ChannelModel.from_config(preset("physics"))
SURVEY = ChannelModel.from_config(preset("survey2023"))


def on_axis_closed_form_w(d_m, cfg=PHYS.cfg):
    m = -np.log(2) / np.log(np.cos(np.radians(cfg.tx.half_power_angle_deg)))
    return cfg.tx.power_w * (m + 1) / (2 * np.pi) * cfg.qrx.aperture_area_m2 / d_m**2


def test_on_axis_lambertian_power_closed_form():
    d = np.array([1.0, 5.0, 10.0, 20.0, 37.5])
    p, reason = received_power_w(facing_geometry(np.stack([0 * d, d, 0 * d], -1)), PHYS)
    np.testing.assert_allclose(p, on_axis_closed_form_w(d), rtol=1e-9)
    assert np.all(reason == Reason.OK)


def test_inverse_square_law():
    p, _ = received_power_w(facing_geometry([[0.3, 4.0, 0.2], [0.6, 8.0, 0.4]]), PHYS)
    assert p[1] / p[0] == pytest.approx(0.25, rel=1e-12, abs=0)


def test_incidence_cosine_off_axis():
    """TX boresight aimed at the receiver: the pattern gives I(0); what remains is cos(psi)."""
    xy = np.array([[3.0, 4.0], [-6.0, 2.5], [1.0, 9.0]])
    tx = np.column_stack([xy, np.zeros(3)])
    aim = -xy / np.linalg.norm(xy, axis=1, keepdims=True)
    geom = LinkGeometry(tx, aim)
    p, _ = received_power_w(geom, PHYS)
    d = np.linalg.norm(xy, axis=1)
    i0 = PHYS.pattern.intensity_w_per_sr(0.0, 0.0)
    np.testing.assert_allclose(p * d**2 / (i0 * PHYS.cfg.qrx.aperture_area_m2), xy[:, 1] / d, rtol=1e-12)


def test_behind_receiver_and_behind_lamp_have_reasons():
    geom = LinkGeometry(np.array([[0.0, -5.0, 0.0], [0.0, 5.0, 0.0]]), np.array([[0.0, -1.0], [0.0, 1.0]]))
    p, reason = received_power_w(geom, PHYS)
    assert np.all(p == 0)
    assert list(reason) == [Reason.BEHIND_RECEIVER, Reason.PATTERN_ZERO]


@pytest.mark.parametrize("weather,a_db_per_m", [("clear", 0.0), ("rain", 0.1), ("fog", 0.3)])
def test_weather_attenuation_factor(weather, a_db_per_m):
    geom = facing_geometry([[0.5, 12.0, 0.6]])
    d = geom.distance_m
    clear = link_budget(geom, PHYS, "clear", "night").power_w
    other = link_budget(geom, PHYS, weather, "night").power_w
    np.testing.assert_allclose(other / clear, 10 ** (-a_db_per_m * d / 10), rtol=1e-12)
    np.testing.assert_allclose(attenuation_factor(d, a_db_per_m), 10 ** (-a_db_per_m * d / 10))


def test_delay_uses_3d_distance_and_survey_uses_horizontal():
    geom = facing_geometry([[1.0, 10.0, 0.6]])
    # delays are ~3e-8 s: approx's default abs=1e-12 would hide a 3e-5 relative error, so abs=0
    assert propagation_delay_s(geom, PHYS.cfg)[0] == pytest.approx(
        np.sqrt(1 + 100 + 0.36) / SPEED_OF_LIGHT_VACUUM_M_PER_S, rel=1e-14, abs=0
    )
    assert propagation_delay_s(geom, SURVEY.cfg)[0] == pytest.approx(np.sqrt(101) / 299_702_547.0, rel=1e-14, abs=0)


def test_eq5_noise_and_psd_conventions():
    cfg = PHYS.cfg
    n = cfg.noise
    p_q, i_bg, b = 1e-6, 750e-6, 100e3  # p_q: the tone's peak power; its mean is p_q / 2
    q, k = ELEMENTARY_CHARGE_C, BOLTZMANN_J_PER_K
    expected = (
        2 * q * 0.5 * (p_q / 2) * b
        + 2 * q * i_bg * 0.562 * b
        + 4 * k * 298 * (0.562 * b / 2840 + (2 * np.pi * 45e-12) ** 2 * 1.5 * 0.0868 * b**3 / 30e-3)
    )
    # the values are ~1e-17 A^2 and ~1e-22 A^2/Hz: abs=0, else approx's default abs=1e-12 passes 0
    assert quadrant_noise_variance_a2(p_q, i_bg, cfg) == pytest.approx(expected, rel=1e-12, abs=0)
    n0 = noise_psd_a2_per_hz(p_q, i_bg, cfg)
    assert n0 == pytest.approx(expected / b, rel=1e-12, abs=0)
    assert per_sample_noise_variance_a2(p_q, i_bg, cfg) == pytest.approx(n0 * n.adc_rate_hz / 2, rel=1e-12, abs=0)


@pytest.mark.parametrize("d_m,expected_uw", [(5.0, 5.89), (10.0, 1.47), (20.0, 0.368)])
def test_survey_on_axis_power(d_m, expected_uw):
    p, _ = received_power_w(facing_geometry([[0.0, d_m, 0.0]]), SURVEY)
    assert p[0] * 1e6 == pytest.approx(expected_uw, rel=0.01, abs=0)


@pytest.mark.parametrize("daylight,sigma_na", [("night", 1.115), ("indirect_sun", 3.691), ("direct_sun", 9.594)])
def test_survey_per_sample_noise_sigma_without_signal(daylight, sigma_na):
    var = per_sample_noise_variance_a2(0.0, SURVEY.cfg.daylight.background_a(daylight), SURVEY.cfg)
    assert np.sqrt(var) * 1e9 == pytest.approx(sigma_na, rel=0.01, abs=0)


def test_link_budget_fov_mask_and_snr_falls_with_distance():
    lb = link_budget(facing_geometry([[0.0, 5.0, 0.0], [0.0, 10.0, 0.0], [20.0, 5.0, 0.0]]), PHYS)
    assert list(lb.reason) == [Reason.OK, Reason.OK, Reason.OUT_OF_FOV]
    assert lb.snr_band_db[0] > lb.snr_band_db[1] and np.isnan(lb.snr_band_db[2])
    np.testing.assert_allclose(lb.quadrant_power_w.sum(axis=-1), lb.power_w, rtol=1e-12)


def test_physics_noise_level_anchored_to_hand_derived_numbers():
    """The physics preset's absolute noise level at one reference link, derived by hand from
    PHYSICS.md 2-4 with the parameter table's values (every literal below was computed from these
    formulas alone, not from the package):

    Link: a 2 W, 20 deg Lambertian tail light 10 m straight ahead on the receiver axis, facing it
    (boresight -y, phi = psi = 0, theta_h = 0), clear weather (no attenuation), indirect sun
    (I_bg = 750 uA), one TX alone, 10 ms window (the 100 Hz VLP period), 10 MSPS.

    1. m = -ln 2 / ln cos 20 deg = 11.143405279234123;
       I(0) = P_tx (m + 1) / (2 pi) = 3.865365952316657 W/sr.
    2. P_r = I(0) A_rx cos(psi) / d^2 = 3.865... * 31.2e-6 / 100 = 1.2059941771227968e-06 W;
       at theta_h = 0 the QRX imbalance is 0 (table value 0.0000), so each quadrant gets
       P_q = P_r / 4 = 3.014985442806992e-07 W.
    3. Eq. (5) per quadrant in B = B_eff = 100 kHz (q, k exact SI, T = 298 K, gamma = 0.5 A/W):
       signal shot 2 q gamma (P_q / 2) B = 2.4152696e-21 (the mean power: the tone swings between
       0 and its peak P_q), background shot 2 q I_bg I_B2 B = 1.35063e-17, thermal R
       4 k T I_B2 B / R = 3.2567e-19, thermal C 4 k T (2 pi C)^2 Gamma I_B3 B^3 / g = 5.71e-24;
       sigma^2 = 1.3834439823818126e-17 A^2.
    4. N0 = sigma^2 / B_eff = 1.3834439823818125e-22 A^2/Hz (one-sided, PHYSICS.md 4).
    5. Lock-in variance per I/Q component of one quadrant over T = 10 ms: N0 / T =
       1.3834439823818126e-20 A^2 (= 2 sigma_s^2 / N with sigma_s^2 = N0 f_s / 2, N = 1e5).
    6. Summed-quadrant tone amplitude A = gamma P_r / 2 = 3.014985442806992e-07 A. Range: the
       summed signal's per-component variance is 4 N0 / T, its phase std sqrt(4 N0 / T) / A,
       d = c phi / (4 pi f_e): sigma_d = c / (4 pi 1 MHz) * 2 sqrt(N0 / T) / A = 0.018613858335280765 m.
    7. Bearing: phi_h = ((C + D) - (A + B)) / sum; with equal quadrant amplitudes A / 4 its
       first-order variance is 4 (N0 / T) / A^2; the PCHIP slope of the table at 0 is the
       harmonic mean of the neighbouring secants (0.0142 and 0.0140 per deg) = 0.8078298558298416
       per rad; sigma_theta = 2 sqrt(N0 / T) / A / slope = 0.0009658410629361366 rad (0.0553 deg).
    """
    from vvlp_sumo.measure import link_signals
    from vvlp_sumo.measure.techniques import predicted_stds

    model = ChannelModel.from_config(preset("physics").replace({"daylight.condition": "indirect_sun"}))
    geom = facing_geometry([[0.0, 10.0, 0.0]])
    lb = link_budget(geom, model)
    sig = link_signals(geom, None, model)
    bearing_std, range_std = predicted_stds(sig, model)
    got = {
        "P_r": lb.power_w[0],
        "P_q": lb.quadrant_power_w[0, 0],
        "N0": lb.noise_psd_a2_per_hz[0, 0],
        "lockin": sig.lockin_var_per_component_a2[0, 0],
        "A": sig.amplitude_total_a[0],
        "slope": model.qrx.slope_per_rad(0.0),
        "range_std": range_std[0],
        "bearing_std": bearing_std[0],
    }
    expected = {
        "P_r": 1.2059941771227968e-06,
        "P_q": 3.014985442806992e-07,
        "N0": 1.3834439823818125e-22,
        "lockin": 1.3834439823818126e-20,
        "A": 3.014985442806992e-07,
        "slope": 0.8078298558298416,
        "range_std": 0.018613858335280765,
        "bearing_std": 0.0009658410629361366,
    }
    for key, value in expected.items():
        assert got[key] == pytest.approx(value, rel=1e-6, abs=0), key
    np.testing.assert_allclose(lb.quadrant_power_w[0], lb.power_w[0] / 4, rtol=1e-12)


def test_lambertian_intensity_from_the_boresight_cosine_equals_the_angles_formula():
    """Eq. 3 from cos phi along the boresight (the channel's path) equals cos h cos v of the
    lamp-frame angles, for TXs ahead of, beside and behind the lamp, above and below."""
    rng = np.random.default_rng(3)
    tx = rng.uniform([-30, 0.5, -2], [30, 80, 2], (500, 3))
    angle = rng.uniform(-np.pi, np.pi, 500)
    geom = LinkGeometry(tx, np.column_stack([np.sin(angle), -np.cos(angle)]))
    h, v = geom.tx_frame_angles_rad()
    fast, slow = PHYS.pattern.intensity_toward(geom), PHYS.pattern.intensity_w_per_sr(h, v)
    assert (slow == 0).sum() > 50 and (slow > 0).sum() > 50  # both sides of the lamp
    np.testing.assert_allclose(fast, slow, rtol=1e-12, atol=0)


def test_a_tilted_boresight_gives_the_lamp_frame_angles_of_its_pitch():
    """A lamp 10 m ahead of the receiver, its boresight pitched up by p = 7 deg (a target on a
    steeper grade than the ego): the receiver lies p below the boresight (v = -p, h = 0, cos
    phi = cos p); 2 m to the side as well, h and v follow from the lamp's own axes (lateral b x z
    / |b x z|, up = lateral x b), and a 3-D boresight with no tilt gives the 2-D one's angles."""
    from vvlp_sumo.channel import LinkGeometry

    p = np.radians(7.0)
    tilted = np.array([[0.0, -np.cos(p), np.sin(p)]])
    ahead = LinkGeometry(np.array([[0.0, 10.0, 0.0]]), tilted)
    h, v = ahead.tx_frame_angles_rad()
    np.testing.assert_allclose([h[0], v[0], ahead.boresight_cos[0]], [0.0, -p, np.cos(p)], atol=1e-15)
    side = LinkGeometry(np.array([[2.0, 10.0, 0.3]]), tilted)
    d = -side.tx_xyz_m[0]  # TX -> RX
    b = tilted[0]
    lateral = np.cross(b, [0.0, 0.0, 1.0]) / np.hypot(b[0], b[1])
    up = np.cross(lateral, b)
    h, v = side.tx_frame_angles_rad()
    np.testing.assert_allclose(h[0], np.arctan2(d @ lateral, d @ b), atol=1e-15)
    np.testing.assert_allclose(v[0], np.arctan2(d @ up, np.hypot(d @ lateral, d @ b)), atol=1e-15)
    np.testing.assert_allclose(side.boresight_cos[0], d @ b / np.linalg.norm(d), atol=1e-15)
    flat = np.array([[0.3, -0.9539392014169457, 0.0]])
    pos = np.array([[2.0, 10.0, 0.3]])
    three, two = LinkGeometry(pos, flat), LinkGeometry(pos, flat[:, :2])
    for got, want in zip(three.tx_frame_angles_rad(), two.tx_frame_angles_rad()):
        np.testing.assert_allclose(got, want, atol=1e-15)
