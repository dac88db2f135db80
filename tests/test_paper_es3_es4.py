"""ES3 (CRLB validation) and ES4 (operational range) reproductions."""

import numpy as np
import pandas as pd
import pytest

from vvlp_sumo.cli import main
from vvlp_sumo.config import preset
from vvlp_sumo.optics.qrx import make_qrx_response
from vvlp_sumo.paper.es3 import es3_points, run_es3
from vvlp_sumo.paper.es4 import EGO_RX_SEPARATION_M, run_es4


@pytest.fixture(scope="module")
def es3_survey():
    return run_es3(preset("survey2023"), iterations=1000, seed=0)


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
    pts = es3_points()
    np.testing.assert_allclose(pts[0], [0.0, 7.0], atol=1e-12)
    # (-3, 10) lies on the track: the ellipse equation holds there
    assert ((-3.0 / 3.098) ** 2 + ((10.0 - 11.0) / 4.0) ** 2) == pytest.approx(1.0, abs=1e-3)
    assert pts[1, 0] < 0  # clockwise from the bottom: to the left first


@pytest.fixture(scope="module")
def es4_physics():
    return run_es4(preset("physics"), iterations=50, seed=0)


@pytest.mark.parametrize("method", ["direct_bearing", "direct_range", "hybrid", "fused"])
def test_es4_mask_matches_the_receivers_fov(es4_physics, method):
    """No fix where a receiver cannot see TX 1; bearings exist wherever both can (with a 3 deg
    margin for noise at the FoV edge). Ranges may still fail near the edge at short range, where
    the parallel tail light points 40-50 deg away and trilateration turns degenerate."""
    qrx = make_qrx_response(preset("physics").qrx)
    g = es4_physics[es4_physics.method == method]
    th1 = np.arctan2(g.x_m, g.y_m)
    th2 = np.arctan2(g.x_m - EGO_RX_SEPARATION_M, g.y_m)
    outside = ~qrx.in_fov(th1) | ~qrx.in_fov(th2)
    assert outside.any()
    assert (g.valid_share[outside] == 0).all() and g.std_m[outside].isna().all()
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
