"""ES3 (CRLB validation) and ES4 (operational range) reproductions."""

import numpy as np
import pandas as pd
import pytest

from vvlp_sumo.cli import main
from vvlp_sumo.config import preset
from vvlp_sumo.optics.qrx import make_qrx_response
from vvlp_sumo.paper.es3 import ELLIPSE, es3_points, run_es3
from vvlp_sumo.paper.es4 import EGO_RX_SEPARATION_M, run_es4

#: ES3 iterations in the tests (the survey and `vvlp-sumo paper es3`: 1000). The check is the
#: survey's claim, sampled std / sqrt(CRLB) in [0.85, 1.2] at each of 20 points x 2 axes x 3
#: methods (120 comparisons). The true ratio nearest a bound is differential bearing's y at the
#: top of the track (point 10, 15 m): 1.168 (mean of 20 seeds at 20 000 iterations), where its
#: fixes are heavier-tailed than normal. A std ratio's sampling sd is sqrt((kappa - 1) / (4 n)):
#: 0.0050 for normal errors at n = 20 000, measured 0.0062 there. The margin 0.032 is then 5.1 sd
#: (one-sided p ~ 2e-7), every other comparison has more: family-wise false alarm << 1e-3.
#: At 1000 iterations (sd 0.033 there) the same check failed for 17 % of seeds.
ES3_TEST_ITERATIONS = 20_000


@pytest.fixture(scope="module")
def es3_survey():
    return run_es3(preset("survey2023"), iterations=ES3_TEST_ITERATIONS, seed=0)


@pytest.mark.parametrize("method", ["direct_bearing", "direct_range", "differential_bearing"])
def test_es3_sampled_std_meets_crlb_at_all_20_points(es3_survey, method):
    g = es3_survey[es3_survey.method == method]
    assert len(g) == 20
    for axis in ("x", "y"):
        assert g[f"ratio_{axis}"].between(0.85, 1.2).all(), g[["point", f"ratio_{axis}"]]


def test_es3_differential_range_is_biased_and_above_its_bound(es3_survey):
    g = es3_survey[es3_survey.method == "differential_range"]
    assert (g.ratio_y > 1.0).all() and (g.bias_y_m.abs() > 0.2).all()


def test_es3_points_pass_through_the_quoted_locations():
    """The survey quotes (0, 7) m (point 0, the bottom) and (-3, 10) m on its track. The 20
    points lie on the track (the ellipse of ELLIPSE), which passes through both quoted points; the
    points run clockwise from the bottom (to the left first) at equal parameter steps."""
    pts = es3_points()
    (cx, cy), ax, ay = ELLIPSE["centre_m"], ELLIPSE["semi_x_m"], ELLIPSE["semi_y_m"]

    def on_track(xy):
        return ((xy[..., 0] - cx) / ax) ** 2 + ((xy[..., 1] - cy) / ay) ** 2

    np.testing.assert_allclose(on_track(pts), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pts[0], [0.0, 7.0], atol=1e-12)
    assert on_track(np.array([-3.0, 10.0])) == pytest.approx(1.0, abs=1e-3)
    # the track's left half (x < 0) between the bottom and the top holds (-3, 10): the points
    # on either side of it bracket it along the ellipse
    phi = np.unwrap(np.arctan2((pts[:, 1] - cy) / ay, (pts[:, 0] - cx) / ax))
    assert np.all(np.diff(phi) < 0) and pts[1, 0] < 0  # clockwise: to the left first
    phi_q = np.arctan2((10.0 - cy) / ay, (-3.0 - cx) / ax)  # in (-pi, -pi / 2): lower left
    assert phi[0] > phi_q > phi[10]


@pytest.fixture(scope="module")
def es4_physics():
    return run_es4(preset("physics"), iterations=50, seed=0)


@pytest.mark.parametrize("method", ["direct_bearing", "direct_range", "hybrid", "fused"])
def test_es4_mask_matches_the_receivers_fov(es4_physics, method):
    """No fix where a receiver cannot see TX 1 (fused: where neither can): bearings need the
    usable FoV (53 deg), ranges only the lens's (60 deg); bearings exist wherever both receivers
    see TX 1 (with a 3 deg margin for noise at the FoV edge). Ranges may still fail near the edge
    at short range, where the parallel tail light points 40-50 deg away and trilateration turns
    degenerate."""
    qrx = make_qrx_response(preset("physics").qrx)
    lens = np.radians(preset("physics").qrx.lens_fov_deg)
    g = es4_physics[es4_physics.method == method]
    th1 = np.arctan2(g.x_m, g.y_m)
    th2 = np.arctan2(g.x_m - EGO_RX_SEPARATION_M, g.y_m)
    seen = (lambda t: np.abs(t) <= lens) if method == "direct_range" else qrx.in_fov
    one_rx = qrx.in_fov(th1) ^ qrx.in_fov(th2)
    # the closed forms need TX 1 at both receivers; fused fixes it from one (a range suffices
    # there with a bearing at the other), so only where neither receiver's lens sees it is it blind
    if method == "fused":
        outside = ~((np.abs(th1) <= lens) | (np.abs(th2) <= lens))
    else:
        outside = ~seen(th1) | ~seen(th2)
    assert outside.any() and one_rx.any()
    assert (g.valid_share[outside] == 0).all() and g.std_m[outside].isna().all()
    if method == "fused":  # away from the FoV edge (3 deg for noise), one receiver is enough
        margin = np.radians(3.0)
        clear_one = one_rx & (
            np.minimum(np.abs(np.abs(th1) - qrx.usable_fov_rad), np.abs(np.abs(th2) - qrx.usable_fov_rad)) > margin
        )
        assert clear_one.any() and (g.valid_share[clear_one] > 0.9).all()
    if method == "direct_bearing":
        well_inside = (np.abs(th1) < np.radians(50)) & (np.abs(th2) < np.radians(50))
        assert (g.valid_share[well_inside] > 0.9).all()


def test_es4_hybrid_covers_more_cm_level_area_and_fused_more_still(es4_physics):
    share = es4_physics.groupby("method").std_m.apply(lambda s: (s < 0.1).mean())
    assert share.hybrid > max(share.direct_bearing, share.direct_range)
    assert share.fused >= share.hybrid
    median = es4_physics.groupby("method").std_m.median()
    assert median.fused < median.hybrid


def test_paper_es3_es4_commands(tmp_path, capsys):
    assert main(["paper", "es3", "--out", str(tmp_path), "--iterations", "50", "--quiet"]) == 0
    assert main(["paper", "es4", "--out", str(tmp_path), "--iterations", "5", "--quiet"]) == 0
    assert set(pd.read_csv(tmp_path / "es4.csv").method) == {"direct_bearing", "direct_range", "hybrid", "fused"}
    assert (tmp_path / "es3.png").stat().st_size > 20_000 and (tmp_path / "es4.png").stat().st_size > 20_000
    assert "cm_level_share" in capsys.readouterr().out
