"""Position estimators on exact synthetic measurements, degenerate inputs and CRLBs."""

import numpy as np
import pytest

from vvlp_sumo.errors import VvlpError
from vvlp_sumo.positioning import METHODS, PairMeasurements, get_methods
from vvlp_sumo.reasons import Reason

L = 1.6


def exact_measurements(tx1_xy, tx2_xy, prev_tx1_xy=None, std=1e-3):
    """Exact bearings/ranges of TX 1, TX 2 at RX 1 (0, 0) and RX 2 (L, 0); (n, 2, 2) [rx, tx]."""
    tx = np.stack([tx1_xy, tx2_xy], axis=1)                     # (n, tx, 2)
    rx = np.array([[0.0, 0.0], [L, 0.0]])
    rel = tx[:, None, :, :] - rx[None, :, None, :]               # (n, rx, tx, 2)
    bearing = np.arctan2(rel[..., 0], rel[..., 1])
    rng = np.hypot(rel[..., 0], rel[..., 1])
    n = tx.shape[0]
    if prev_tx1_xy is None:
        prev_b = prev_r = np.full_like(bearing, np.nan)
        disp = np.full((n, 2), np.nan)
    else:
        prev = exact_measurements(prev_tx1_xy, tx2_xy)
        prev_b, prev_r = prev.bearing_rad, prev.range_m
        disp = tx1_xy - prev_tx1_xy
    return PairMeasurements(bearing, np.full_like(bearing, std), rng, np.full_like(rng, std),
                            np.full(n, L), prev_b, prev_r, np.hypot(disp[:, 0], disp[:, 1]),
                            np.arctan2(disp[:, 1], disp[:, 0]))


TX1 = np.array([[-1.0, 5.0], [0.3, 8.0], [2.5, 12.0], [-3.0, 10.0]])


@pytest.mark.parametrize("name", ["direct_bearing", "direct_range", "hybrid",
                                  "differential_bearing", "differential_range"])
def test_classical_methods_are_exact_on_exact_parallel_measurements(name):
    m = exact_measurements(TX1, TX1 + [L, 0.0])  # parallel, TX separation = L
    fix = METHODS[name].estimate(m)
    assert np.all(fix.reason == Reason.OK)
    np.testing.assert_allclose(np.column_stack([fix.x_m, fix.y_m]), TX1, atol=1e-9)


@pytest.mark.parametrize("name", ["running_bearing", "running_range"])
def test_running_fixes_are_exact_with_exact_displacement(name):
    prev = TX1 - np.array([[0.05, 0.02], [0.04, 0.0], [-0.03, 0.03], [0.06, -0.01]])
    m = exact_measurements(TX1, TX1 + [1.5, 0.0], prev_tx1_xy=prev)
    fix = METHODS[name].estimate(m)
    assert np.all(fix.reason == Reason.OK)
    np.testing.assert_allclose(np.column_stack([fix.x_m, fix.y_m]), TX1, atol=1e-6)


def test_direct_methods_do_not_need_parallel_vehicles():
    h = np.radians(12.0)
    tx2 = TX1 + 1.5 * np.array([np.cos(h), -np.sin(h)])
    m = exact_measurements(TX1, tx2)
    for name in ("direct_bearing", "direct_range", "hybrid"):
        fix = METHODS[name].estimate(m)
        np.testing.assert_allclose(np.column_stack([fix.x_m, fix.y_m]), TX1, atol=1e-9)
    biased = METHODS["differential_range"].estimate(m)
    assert np.nanmax(np.abs(biased.y_m - TX1[:, 1])) > 0.05  # the parallel assumption bites


def test_missing_and_degenerate_inputs_give_nan_with_reason():
    m = exact_measurements(TX1, TX1 + [L, 0.0])
    b = m.bearing_rad.copy()
    b[0, 1, 0] = np.nan                       # RX 2 does not see TX 1
    b[1, 1, 0] = b[1, 0, 0]                   # parallel bearings
    r = m.range_m.copy()
    r[2, 1, 0] = r[2, 0, 0] + 2 * L           # no circle intersection
    bad = PairMeasurements(b, m.bearing_std_rad, r, m.range_std_m, m.rx_separation_m,
                           m.prev_bearing_rad, m.prev_range_m, m.displacement_m, m.displacement_angle_rad)
    fb, fr = METHODS["direct_bearing"].estimate(bad), METHODS["direct_range"].estimate(bad)
    assert fb.reason[0] == Reason.NO_SECOND_LINK and np.isnan(fb.x_m[0])
    assert fb.reason[1] == Reason.DEGENERATE_GEOMETRY and np.isnan(fb.y_m[1])
    assert fr.reason[2] == Reason.DEGENERATE_GEOMETRY and np.isnan(fr.y_m[2])
    assert np.all(METHODS["running_bearing"].estimate(m).reason == Reason.NO_SECOND_LINK)


def first_pair(m: PairMeasurements) -> PairMeasurements:
    return PairMeasurements(*(a[:1] if np.ndim(a) else a for a in (getattr(m, f) for f in m.__dataclass_fields__)))


def test_crlb_matches_sampled_spread_of_linearised_estimators():
    """Small Gaussian noise on exact measurements: each classical method's spread meets its bound."""
    rng = np.random.default_rng(3)
    n = 20000
    tx1 = np.tile([0.4, 7.0], (n, 1))
    base = exact_measurements(tx1, tx1 + [L, 0.0], std=2e-4)
    noisy = PairMeasurements(base.bearing_rad + 2e-4 * rng.standard_normal(base.bearing_rad.shape),
                             base.bearing_std_rad, base.range_m + 2e-4 * rng.standard_normal(base.range_m.shape),
                             base.range_std_m, base.rx_separation_m, base.prev_bearing_rad,
                             base.prev_range_m, base.displacement_m, base.displacement_angle_rad)
    tol = 4 * np.sqrt(1 / (2 * n))
    for name in ("direct_bearing", "direct_range", "hybrid", "differential_bearing", "differential_range"):
        est = METHODS[name]
        fix = est.estimate(noisy)
        cx, cy = est.crlb_xy_m2(tx1[:1], first_pair(base))
        assert abs(np.std(fix.x_m) / np.sqrt(cx[0]) - 1) < tol, name
        assert abs(np.std(fix.y_m) / np.sqrt(cy[0]) - 1) < tol, name


def test_running_fix_without_baseline_is_degenerate():
    m = exact_measurements(TX1, TX1 + [1.5, 0.0], prev_tx1_xy=TX1 - [0.05, 0.0])
    still = PairMeasurements(*(getattr(m, f) for f in list(m.__dataclass_fields__)[:-1]), displacement_std_m=0.02)
    assert np.all(METHODS["running_bearing"].estimate(still).reason == Reason.DEGENERATE_GEOMETRY)


def test_registry_and_unknown_names():
    assert len(METHODS) == 8 and [e.name for e in get_methods("hybrid,direct_range")] == ["hybrid", "direct_range"]
    with pytest.raises(VvlpError, match="triangulation"):
        get_methods("triangulation")
