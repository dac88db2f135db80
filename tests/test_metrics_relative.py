"""Error metrics (PHYSICS.md 5) and the relative-trajectory source with the survey's files."""

from pathlib import Path

import numpy as np
import pytest

from vvlp_sumo.config import preset
from vvlp_sumo.errors import VvlpError
from vvlp_sumo.metrics import is_cm_level, survey_metric
from vvlp_sumo.pair_stage import errors_m
from vvlp_sumo.positioning import get_methods
from vvlp_sumo.relative import RelativeTrajectory, replay

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "survey_trajectories"


def test_max_error_over_the_following_period():
    """A fix of a target moving at 5 m/s along y, exact at the error reference: held, its error
    grows to v T at the period's end (the mobility-induced error); a track moving with the
    target stays exact. Rows (iterations) x estimates, as the replays pass them."""
    v = 5.0  # m/s along y, one 10 ms period sampled at 11 instants
    follow_dt = np.linspace(0.0, 0.01, 11)[None, :]
    follow_xy = np.stack([np.zeros_like(follow_dt), 6.0 + v * follow_dt], -1)
    truth = np.array([[0.0, 6.0]])
    err, held = errors_m(np.zeros((1, 1)), np.full((1, 1), 6.0), truth, follow_xy)
    assert err[0, 0] == 0.0 and held[0, 0] == pytest.approx(v * 0.01, rel=1e-12)
    moving = errors_m(
        np.zeros((1, 1)), np.full((1, 1), 6.0), truth, follow_xy, (np.zeros((1, 1)), np.full((1, 1), v)), follow_dt
    )[1]
    assert moving[0, 0] == pytest.approx(0.0, abs=1e-12)


def test_cm_level_and_survey_metric():
    rng = np.random.default_rng(0)
    e_good = np.abs(0.05 + 0.02 * rng.standard_normal((5000, 1)))
    e_bad = np.abs(0.08 + 0.04 * rng.standard_normal((5000, 1)))
    assert is_cm_level(e_good)[0] and not is_cm_level(e_bad)[0]
    ex = np.array([[0.01], [0.03]])
    ey = np.array([[0.0], [0.0]])
    std, mean = survey_metric(ex, ey)
    assert std[0] == pytest.approx(np.std([0.01, 0.03], ddof=1)) and mean[0] == pytest.approx(0.02)


def test_bad_trajectory_file_is_a_clear_error(tmp_path):
    p = tmp_path / "t.npz"
    np.savez(p, x_RL=np.zeros(3), y_RL=np.ones(3))
    with pytest.raises(VvlpError, match="x_RR"):
        RelativeTrajectory.from_npz(p)
    p.write_text("not a zip")
    with pytest.raises(VvlpError, match="t.npz"):
        RelativeTrajectory.from_npz(p)


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/data (survey trajectories) not present")
def test_replay_of_the_survey_platooning_trajectory():
    traj = RelativeTrajectory.from_npz(SHARED / "generated_platooning.npz")
    d = traj.tx_xyz_m[:, 1] - traj.tx_xyz_m[:, 0]
    np.testing.assert_allclose(np.hypot(d[:, 0], d[:, 1]), 1.6, rtol=1e-9)
    # the file's convention RR = RL + W (cos h, -sin h)
    np.testing.assert_allclose(np.arctan2(-d[:, 1], d[:, 0]), traj.heading_rad, atol=1e-9)
    cfg = preset("physics").replace({"daylight.condition": "indirect_sun"})
    res = replay(traj, cfg, get_methods("hybrid,fused"), iterations=50, seed=1)
    valid = np.isfinite(res.fixes["hybrid"][0]).mean(axis=0)
    # ES6: no estimate where the TX leaves the FoV at the start or the end of the trajectory
    assert valid.max() == 1.0 and valid.min() == 0.0
    err = np.hypot(res.fixes["hybrid"][0] - res.truth_xy_m[:, 0], res.fixes["hybrid"][1] - res.truth_xy_m[:, 1])
    assert np.nanmedian(err) < 0.1


def test_iteration_moments_in_chunks():
    """One chunk gives numpy's nanmean / nanstd(ddof=1) exactly; chunks of any size merge to
    them within round-off, also where a column is empty or has one value in some chunks."""
    from vvlp_sumo.metrics import IterationMoments, nan_quiet

    rng = np.random.default_rng(4)
    a = rng.normal(3.0, 0.01, (250, 6))
    a[rng.random(a.shape) < 0.2] = np.nan
    a[:, 0] = np.nan  # never a value
    a[:-1, 1] = np.nan  # one value, in the last chunk
    a[:120, 2] = np.nan  # values in the later chunks only
    mean, std = nan_quiet(np.nanmean, a, 0), nan_quiet(np.nanstd, a, 0, ddof=1)
    one = IterationMoments()
    one.add(a)
    assert np.array_equal(one.mean, mean, equal_nan=True) and np.array_equal(one.std(), std, equal_nan=True)
    for size in (1, 37, 100):
        m = IterationMoments()
        for i in range(0, len(a), size):
            m.add(a[i : i + size])
        assert np.array_equal(m.count, np.sum(np.isfinite(a), 0))
        assert np.allclose(m.mean, mean, rtol=1e-13, atol=0, equal_nan=True)
        assert np.allclose(m.std(), std, rtol=1e-9, atol=0, equal_nan=True)


def test_chunk_seeds():
    from vvlp_sumo.paper import CHUNK_ITERATIONS, chunk_seeds

    assert chunk_seeds(CHUNK_ITERATIONS, 7) == [(CHUNK_ITERATIONS, 7)]  # one chunk: the seed itself
    chunks = chunk_seeds(2 * CHUNK_ITERATIONS + 5, 7)
    assert [n for n, _ in chunks] == [CHUNK_ITERATIONS, CHUNK_ITERATIONS, 5] and chunks[0][1] == 7
    assert len({s for _, s in chunks}) == 3 and chunk_seeds(250, 8)[1][1] != chunks[1][1]


def test_every_replay_and_es4_take_the_pair_stages_fixes(monkeypatch):
    """The paper's replays and ES4's static grid get their fixes from the pair stage, gate
    included: with a gate that marks every fix IMPLAUSIBLE none counts (valid share 0), and a
    tracked method runs in a replay (its track extrapolates: no fix, no track)."""
    import vvlp_sumo.pair_stage as stage
    from vvlp_sumo.paper.es4 import run_es4
    from vvlp_sumo.positioning import Fix

    n = 40
    xyz = np.zeros((n, 2, 3))
    xyz[:, 0, :2], xyz[:, 1, :2] = (0.3, 8.0), (1.8, 8.0)
    traj = RelativeTrajectory(xyz, np.zeros(n), 1000.0, 1.6)
    cfg = preset("physics").replace({"daylight.condition": "night"})
    res = replay(traj, cfg, get_methods("hybrid,hybrid_tracked"), 5, 0)
    assert np.isfinite(res.fixes["hybrid_tracked"][0]).all() and np.isfinite(res.max_error_m["hybrid_tracked"]).all()
    monkeypatch.setattr(
        stage, "gate_implausible", lambda cfg, fix, L: Fix(fix.x_m, fix.y_m, np.where(fix.reason == 0, 9, fix.reason))
    )
    gated = replay(traj, cfg, get_methods("hybrid,hybrid_tracked"), 5, 0)
    assert np.isnan(gated.fixes["hybrid"][0]).all() and np.isnan(gated.fixes["hybrid_tracked"][0]).all()
    assert (run_es4(preset("physics"), 2, 0).valid_share == 0).all()
