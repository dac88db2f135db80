"""Closed-form checks of the TX radiation patterns (PHYSICS.md 2)."""

import numpy as np
import pytest
from scipy import integrate

from vvlp_sumo.errors import VvlpError
from vvlp_sumo.optics.tx_patterns import (
    LambertianPattern,
    asymmetric_example_pattern,
    lambertian_order,
    load_pattern_file,
    tabulated_pattern,
)


def sphere_integral(pattern, n_h: int = 2400, n_v: int = 1200) -> float:
    """Integral of I over the sphere, dOmega = cos v dh dv, by the midpoint rule on a fine grid
    (independent of the exact cell weights the package uses to normalise tables). A table is
    zero outside its rectangle, so the grid spans that rectangle (no edge discontinuity)."""
    if hasattr(pattern, "horizontal_angle_rad"):
        (h0, h1), (v0, v1) = pattern.horizontal_angle_rad[[0, -1]], pattern.vertical_angle_rad[[0, -1]]
    else:
        (h0, h1), (v0, v1) = (-np.pi, np.pi), (-np.pi / 2, np.pi / 2)
    dh, dv = (h1 - h0) / n_h, (v1 - v0) / n_v
    hh, vv = np.meshgrid(h0 + (np.arange(n_h) + 0.5) * dh, v0 + (np.arange(n_v) + 0.5) * dv)
    return float(np.sum(pattern.intensity_w_per_sr(hh, vv) * np.cos(vv)) * dh * dv)


def sphere_integral_quad(pattern) -> float:
    """Adaptive quadrature (for smooth patterns only)."""
    f = lambda v, h: pattern.intensity_w_per_sr(np.array(h), np.array(v)) * np.cos(v)
    val, _ = integrate.dblquad(f, -np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, epsabs=1e-10, epsrel=1e-8)
    return val


def test_lambertian_order_is_not_rounded_and_survey_truncates():
    m = lambertian_order(np.radians(20.0))
    assert m == pytest.approx(-np.log(2) / np.log(np.cos(np.radians(20.0))), rel=1e-12)
    assert 11.0 < m < 11.3
    assert lambertian_order(np.radians(20.0), "truncate") == 11.0
    assert lambertian_order(np.radians(50.0), "truncate") == 1.0


def test_lambertian_half_power_angle():
    pat = LambertianPattern(2.0, lambertian_order(np.radians(35.0)))
    ratio = pat.intensity_w_per_sr(np.radians(35.0), 0.0) / pat.intensity_w_per_sr(0.0, 0.0)
    assert ratio == pytest.approx(0.5, rel=1e-12)


@pytest.mark.parametrize("half_deg", [20.0, 50.0])
def test_lambertian_sphere_integral_is_tx_power(half_deg):
    pat = LambertianPattern(2.0, lambertian_order(np.radians(half_deg)))
    assert sphere_integral_quad(pat) == pytest.approx(2.0, rel=1e-7)
    assert sphere_integral(pat) == pytest.approx(2.0, rel=1e-5)


def test_lambertian_zero_behind_lamp():
    pat = LambertianPattern(2.0, 11.1)
    assert pat.intensity_w_per_sr(np.radians(120.0), 0.0) == 0.0
    assert pat.intensity_w_per_sr(np.radians(180.0), np.radians(10.0)) == 0.0


def test_tabulated_pattern_normalised_to_tx_power_and_zero_outside():
    h = np.linspace(-40, 40, 17)
    v = np.linspace(-20, 10, 7)
    rel = np.outer(np.cos(np.radians(v)) ** 2, 1 + 0.5 * np.sin(np.radians(h)))  # asymmetric
    pat = tabulated_pattern(1.5, h, v, rel)
    # midpoint error with kinks at the table nodes: O(grid step^2), ~1e-5 here
    assert sphere_integral(pat) == pytest.approx(1.5, rel=1e-4)
    assert pat.intensity_w_per_sr(np.radians(45.0), 0.0) == 0.0
    assert pat.intensity_w_per_sr(0.0, np.radians(-25.0)) == 0.0
    # asymmetric left/right as the table says
    assert pat.intensity_w_per_sr(np.radians(30.0), 0.0) > pat.intensity_w_per_sr(np.radians(-30.0), 0.0)


def test_asymmetric_example_normalised_and_asymmetric():
    pat = asymmetric_example_pattern(2.0)
    assert sphere_integral(pat, 4800, 2400) == pytest.approx(2.0, rel=1e-4)
    wide = pat.intensity_w_per_sr(np.radians(20.0), np.radians(-1.5))
    tall = pat.intensity_w_per_sr(0.0, np.radians(18.5))
    assert wide > 2 * tall  # wider horizontally than vertically


def test_pattern_csv_and_npz_round_trip(tmp_path):
    h = np.array([-30.0, 0.0, 30.0])
    v = np.array([-10.0, 0.0, 10.0])
    rel = np.array([[0.2, 0.5, 0.1], [0.4, 1.0, 0.3], [0.1, 0.3, 0.05]])
    csv = tmp_path / "lamp.csv"
    csv.write_text(
        "# test lamp\nv_deg\\h_deg,-30,0,30\n"
        + "\n".join(f"{vv:g}," + ",".join(f"{x:g}" for x in row) for vv, row in zip(v, rel))
        + "\n"
    )
    npz = tmp_path / "lamp.npz"
    np.savez(npz, horizontal_angle_deg=h, vertical_angle_deg=v, relative_intensity=rel)
    a, b = load_pattern_file(csv, 2.0), load_pattern_file(npz, 2.0)
    np.testing.assert_allclose(a.intensity_table_w_per_sr, b.intensity_table_w_per_sr, rtol=1e-12)
    assert sphere_integral(a) == pytest.approx(2.0, rel=1e-4)


def test_malformed_pattern_files_name_the_problem(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("v_deg\\h_deg,-30,0,30\n0,1,2\n")
    with pytest.raises(VvlpError, match="bad.csv"):
        load_pattern_file(bad, 2.0)
    npz = tmp_path / "miss.npz"
    np.savez(npz, horizontal_angle_deg=np.array([0.0, 1.0]))
    with pytest.raises(VvlpError, match="relative_intensity"):
        load_pattern_file(npz, 2.0)
    with pytest.raises(VvlpError, match="strictly increasing"):
        tabulated_pattern(1.0, [0.0, -1.0], [0.0, 1.0], np.ones((2, 2)))
