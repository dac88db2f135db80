"""Closed-form checks of the optical channel and noise (paper Eqs. 3-5, PHYSICS.md 2 and 4)."""

import numpy as np
import pytest

from vvlp_sumo.channel import (
    ChannelModel, LinkGeometry, attenuation_factor, facing_geometry, link_budget,
    noise_psd_a2_per_hz, per_sample_noise_variance_a2, propagation_delay_s,
    quadrant_noise_variance_a2, received_power_w)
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
    assert p[1] / p[0] == pytest.approx(0.25, rel=1e-12)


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
    assert propagation_delay_s(geom, PHYS.cfg)[0] == pytest.approx(
        np.sqrt(1 + 100 + 0.36) / SPEED_OF_LIGHT_VACUUM_M_PER_S, rel=1e-14)
    assert propagation_delay_s(geom, SURVEY.cfg)[0] == pytest.approx(np.sqrt(101) / 299_702_547.0, rel=1e-14)


def test_eq5_noise_and_psd_conventions():
    cfg = PHYS.cfg
    n = cfg.noise
    p_q, i_bg, b = 1e-6, 750e-6, 100e3
    q, k = ELEMENTARY_CHARGE_C, BOLTZMANN_J_PER_K
    expected = (2 * q * 0.5 * p_q * b + 2 * q * i_bg * 0.562 * b
                + 4 * k * 298 * (0.562 * b / 2840 + (2 * np.pi * 45e-12) ** 2 * 1.5 * 0.0868 * b**3 / 30e-3))
    assert quadrant_noise_variance_a2(p_q, i_bg, cfg) == pytest.approx(expected, rel=1e-12)
    n0 = noise_psd_a2_per_hz(p_q, i_bg, cfg)
    assert n0 == pytest.approx(expected / b, rel=1e-12)
    assert per_sample_noise_variance_a2(p_q, i_bg, cfg) == pytest.approx(n0 * n.adc_rate_hz / 2, rel=1e-12)


@pytest.mark.parametrize("d_m,expected_uw", [(5.0, 5.89), (10.0, 1.47), (20.0, 0.368)])
def test_survey_on_axis_power(d_m, expected_uw):
    p, _ = received_power_w(facing_geometry([[0.0, d_m, 0.0]]), SURVEY)
    assert p[0] * 1e6 == pytest.approx(expected_uw, rel=0.01)


@pytest.mark.parametrize("daylight,sigma_na", [("night", 1.115), ("indirect_sun", 3.691),
                                               ("direct_sun", 9.594)])
def test_survey_per_sample_noise_sigma_without_signal(daylight, sigma_na):
    var = per_sample_noise_variance_a2(0.0, SURVEY.cfg.daylight.background_a(daylight), SURVEY.cfg)
    assert np.sqrt(var) * 1e9 == pytest.approx(sigma_na, rel=0.01)


def test_link_budget_fov_mask_and_snr_falls_with_distance():
    lb = link_budget(facing_geometry([[0.0, 5.0, 0.0], [0.0, 10.0, 0.0], [20.0, 5.0, 0.0]]), PHYS)
    assert list(lb.reason) == [Reason.OK, Reason.OK, Reason.OUT_OF_FOV]
    assert lb.snr_band_db[0] > lb.snr_band_db[1] and np.isnan(lb.snr_band_db[2])
    np.testing.assert_allclose(lb.quadrant_power_w.sum(axis=-1), lb.power_w, rtol=1e-12)
