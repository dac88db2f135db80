"""QRX response table, monotone inverse and FoV mask (PHYSICS.md 3)."""

import numpy as np
import pytest

from vvlp_sumo.config import QrxConfig
from vvlp_sumo.errors import VvlpError
from vvlp_sumo.optics.qrx import make_qrx_response
from vvlp_sumo.reasons import Reason


@pytest.mark.parametrize("interp", ["pchip", "linear"])
def test_inverse_of_forward_is_identity_inside_fov(interp):
    qrx = make_qrx_response(QrxConfig(response_interpolation=interp))
    theta = np.radians(np.linspace(-53.0, 53.0, 2001))
    back, reason = qrx.angle_of(qrx.imbalance_of(theta))
    assert np.all(reason == Reason.OK)
    assert np.max(np.abs(back - theta)) < 1e-6


def test_table_values_are_reproduced_at_nodes():
    qrx = make_qrx_response(QrxConfig())
    assert qrx.imbalance_of(np.radians(30.0)) == pytest.approx(0.4500, abs=1e-12)
    assert qrx.imbalance_of(np.radians(-45.0)) == pytest.approx(-0.7524, abs=1e-12)


def test_outside_usable_fov_is_nan_with_reason():
    qrx = make_qrx_response(QrxConfig())
    theta, reason = qrx.angle_of(np.array([1.0, -1.0, 0.99, 0.9818 + 1e-3]))
    assert np.all(np.isnan(theta))
    assert np.all(reason == Reason.OUT_OF_FOV)
    assert not qrx.in_fov(np.radians(54.0)) and qrx.in_fov(np.radians(52.9))


def test_quadrant_shares_sum_to_one_and_encode_imbalance():
    qrx = make_qrx_response(QrxConfig())
    theta = np.radians(np.array([-40.0, 0.0, 25.0]))
    s = qrx.quadrant_shares(theta)
    np.testing.assert_allclose(s.sum(axis=-1), 1.0, rtol=1e-12)
    phi = (s[:, 2] + s[:, 3]) - (s[:, 0] + s[:, 1])
    np.testing.assert_allclose(phi, qrx.imbalance_of(theta), rtol=1e-12)


def test_user_table_must_be_monotone_inside_fov(tmp_path):
    p = tmp_path / "resp.csv"
    p.write_text("angle_deg,imbalance\n-60,-1\n-10,-0.5\n0,0.1\n10,0.0\n60,1\n")
    with pytest.raises(VvlpError, match="strictly increasing"):
        make_qrx_response(QrxConfig(response_table=str(p)))
    p.write_text("angle,phi\n0,0\n")
    with pytest.raises(VvlpError, match="header"):
        make_qrx_response(QrxConfig(response_table=str(p)))


def test_non_uniform_user_table_is_interpolated_and_inverted_like_scipy_pchip(tmp_path):
    """A user table with uneven angle steps: response, slope and inverse agree with scipy's
    PCHIP (the kernels find the interval from a uniform-spacing guess, then move to it)."""
    from scipy.interpolate import PchipInterpolator

    angle = np.array([-70.0, -55.0, -50.0, -30.0, -29.0, -10.0, 0.0, 3.0, 20.0, 45.0, 52.0, 55.0, 80.0])
    phi = np.tanh(angle / 35.0)
    p = tmp_path / "uneven.csv"
    p.write_text("angle_deg,imbalance\n" + "".join(f"{a},{f}\n" for a, f in zip(angle, phi)))
    qrx = make_qrx_response(QrxConfig(response_table=str(p)))
    ref = PchipInterpolator(np.radians(angle), phi)
    theta = np.radians(np.concatenate([np.linspace(-70.0, 80.0, 3001), angle]))
    np.testing.assert_allclose(qrx.imbalance_of(theta), ref(theta), atol=1e-14)
    np.testing.assert_allclose(qrx.slope_per_rad(theta), ref.derivative()(theta), atol=1e-12)
    inside = (theta >= np.radians(-50.0)) & (theta <= np.radians(52.0))  # knots inside the +-53 deg FoV
    back, reason = qrx.angle_of(ref(theta[inside]))
    assert np.all(reason == Reason.OK)
    np.testing.assert_allclose(back, theta[inside], atol=1e-12)
