"""ES5-ES7: the recorded collision threat's condition ordering, ES6's speed scaling, ES7's height
bias and pattern trade-off, and the paper command's inputs."""

from pathlib import Path

import numpy as np
import pytest
from cli_helpers import cli, one_line_error

from vvlp_sumo.config import preset
from vvlp_sumo.paper.es5 import condition_summary, recorded_trajectory, run_es5
from vvlp_sumo.paper.es6 import run_es6, scaled, speed_summary
from vvlp_sumo.paper.es7 import case_summary, run_es7, with_height
from vvlp_sumo.positioning import get_methods
from vvlp_sumo.relative import RelativeTrajectory, replay

SYN = Path(__file__).parent / "data" / "interaction" / "synthetic" / "vehicle_tracks_000.csv"
SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "survey_trajectories"
PLATOONING = SHARED / "generated_platooning.npz"
needs_shared = pytest.mark.skipif(not PLATOONING.is_file(), reason="../shared/data (survey trajectories) not present")


def test_recorded_pair_in_the_ego_frame():
    """The synthetic pair (follower 2 ~12 m behind leader 1, 1.9 m to its side, both heading
    west with psi wrapping across pi): the leader's left tail light in 2's front receiver frame,
    checked against the rigid transform written out here (translation to 2's left front light,
    rotation by 2's heading) at the first sample and at a sample between two recorded frames."""
    from vvlp_sumo.interaction_tracks import read_tracks

    t = read_tracks([SYN]).table
    # the survey's window: the first 1.5 s of the 4.4 s both tracks have, unless --end-ms says
    assert recorded_trajectory(str(SYN), "2", "1", end_ms=14400).duration_s == pytest.approx(4.4)
    assert recorded_trajectory(str(SYN), "2", "1", start_ms=11000).duration_s == pytest.approx(1.5)
    traj = recorded_trajectory(str(SYN), "2", "1")
    survey = recorded_trajectory(str(SYN), "2", "1", frame="survey_world_axes")
    assert traj.sample_rate_hz == 1000.0 and traj.duration_s == pytest.approx(1.5)
    assert traj.rx_separation_m == pytest.approx(1.75 - 0.3)  # 2's lights 0.15 m in from its sides
    for k in (0, 1234):  # t = 10.0 s and 11.234 s (between frames: interpolated)
        when = 10.0 + k / 1000.0

        def pose(agent):
            g = t[t.agent == agent]
            psi = np.interp(when, g.t_s, np.unwrap(g.psi_rad))
            c = np.array([np.interp(when, g.t_s, g.x_m), np.interp(when, g.t_s, g.y_m)])
            h, left = np.array([np.cos(psi), np.sin(psi)]), np.array([-np.sin(psi), np.cos(psi)])
            return c, h, left, float(g.length_m.iloc[0]), float(g.width_m.iloc[0])

        ce, he, le, Le, We = pose("2")
        ct, ht, lt, Lt, Wt = pose("1")
        rx1 = ce + Le / 2 * he + (We / 2 - 0.15) * le  # the ego's left front light
        tx1 = ct - Lt / 2 * ht + (Wt / 2 - 0.15) * lt  # the target's left tail light
        rel = tx1 - rx1
        want = np.array([rel @ -le, rel @ he])  # x toward the ego's right, y forward
        assert np.allclose(traj.tx_xyz_m[k, 0, :2], want, atol=1e-9), (k, traj.tx_xyz_m[k, 0], want)
        assert traj.heading_rad[k] == pytest.approx(np.arctan2(ht @ -le, ht @ he), abs=1e-12)
        # the survey's conversion: the same world differences on the world axes nearest the ego's
        # heading (west: forward -x, right +y), the ego's yaw off west not removed
        west, north = np.array([-1.0, 0.0]), np.array([0.0, 1.0])
        assert np.allclose(survey.tx_xyz_m[k, 0, :2], [rel @ north, rel @ west], atol=1e-9)
        assert survey.heading_rad[k] == pytest.approx(np.arctan2(ht @ north, ht @ west), abs=1e-12)
        yaw = np.arctan2(he @ -north, he @ west)  # the ego's heading off west [rad]
        assert abs(yaw) > 0.01 and not np.allclose(survey.tx_xyz_m[k, 0, :2], want, atol=0.01)


def test_es5_condition_ordering():
    """The survey's ordering of the hybrid's accuracy: night < indirect sun < direct sun, and
    clear < rain < fog. Each median is over ~300 estimates of a std from 100 draws (each ~7 %
    off, independent): the median is good to ~1 %, and the steps are >= 14 %."""
    table = run_es5(preset("physics"), 100, 0, tracks=str(SYN), ego="2", target="1")
    s = condition_summary(table).query("method == 'hybrid'").set_index("condition").median_std_m
    for w in ("clear", "rain"):
        assert s[f"{w}, night"] < s[f"{w}, indirect sun"] < s[f"{w}, direct sun"]
    assert s["fog, night"] < s["fog, indirect sun"]
    for d in ("night", "indirect sun"):
        assert s[f"clear, {d}"] < s[f"rain, {d}"] < s[f"fog, {d}"]
    assert set(table.condition) == set(s.index) and len(s) == 8


def test_es5_under_survey2023_converts_the_pair_as_the_survey_did():
    """survey2023 replays the pair in the survey's frame (no rotation by the ego's yaw), physics
    in the rigid one: the bounds along the track, deterministic, are those of the matching
    trajectory and differ between the two."""
    from vvlp_sumo.paper import replay_table

    assert preset("survey2023").positioning.recorded_pair_frame == "survey_world_axes"
    assert preset("physics").positioning.recorded_pair_frame == "rigid"
    for name, frame in (("survey2023", "survey_world_axes"), ("physics", "rigid")):
        cfg = preset(name)
        table = run_es5(cfg, 2, 0, tracks=str(SYN), ego="2", target="1")
        got = table[(table.condition == "clear, night") & (table.method == "hybrid")].sqrt_crlb_m.to_numpy()
        night = cfg.replace({"weather.condition": "clear", "daylight.condition": "night"})
        for f, same in ((frame, True), ({"rigid": "survey_world_axes"}.get(frame, "rigid"), False)):
            traj = recorded_trajectory(str(SYN), "2", "1", frame=f)
            want = replay_table(traj, night, ["hybrid"], 2, 0).sqrt_crlb_m.to_numpy()
            assert np.allclose(got, want, rtol=1e-12, equal_nan=True) == same, (name, f)


def test_es5_counts_the_trilaterations_without_intersection():
    """physics in direct sun on the synthetic pair's whole recorded span (it closes to ~7 m,
    near the FoV edge): hybrid fixes without a range intersection (NO_INTERSECTION, counted in
    no_intersection_share, which with the valid share adds to at most 1: the std is over the
    valid fixes). Measured: 190 of 440 estimates have some at 50 draws, their mean share 0.11
    (each share's sd at 50 draws is at most 0.07)."""
    table = run_es5(preset("physics"), 50, 0, tracks=str(SYN), ego="2", target="1", end_ms=14400)
    h = table[(table.method == "hybrid") & (table.condition == "clear, direct sun")]
    assert h.no_intersection_share.mean() > 0.05 and (h.no_intersection_share > 0).sum() > 50
    assert np.all(h.valid_share + h.no_intersection_share <= 1 + 1e-12)
    assert table[table.method == "fused"].no_intersection_share.max() == 0  # no trilateration


def test_es6_and_es7_run_at_the_survey_conditions_and_counts(monkeypatch):
    """survey2023: clear by day with indirect sun (the survey's runs), ES7 at its 2000 iterations
    by default; physics keeps clear night."""
    import vvlp_sumo.paper.es6 as es6
    import vvlp_sumo.paper.es7 as es7
    from vvlp_sumo.paper import get_experiment

    for name, daylight in (("survey2023", "indirect_sun"), ("physics", "night")):
        cfg = es6.es6_config(preset(name).replace({"daylight.condition": "direct_sun", "weather.condition": "fog"}))
        assert (cfg.weather.condition, cfg.daylight.condition) == ("clear", daylight)
    assert get_experiment("es7").default_iterations == 2000
    # a short static path instead of the default one: only the conditions matter here
    short = RelativeTrajectory(np.tile([[[0.5, 8.0, 0.0], [2.0, 8.0, 0.0]]], (400, 1, 1)), np.zeros(400), 1000.0, 1.5)
    for module in (es6, es7):
        monkeypatch.setattr(module, "load_trajectory", lambda path: short)
    for name, daylight in (("survey2023", "indirect_sun"), ("physics", "night")):
        for table in (run_es6(preset(name), 2, 0), run_es7(preset(name), 2, 0)):
            assert set(zip(table.weather, table.daylight)) == {("clear", daylight)}


@needs_shared
def test_es6_mean_error_proportional_to_speed_std_not():
    """survey2023 on the survey's platooning trajectory: the lag (the mean error) and the max
    error over the interval double with each doubling of speed (2.0 +- 0.1), the std stays
    (within 25 %): medians along the stretch every speed covers."""
    table = run_es6(preset("survey2023"), 100, 0, trajectory=str(PLATOONING))
    s = speed_summary(table).query("method == 'hybrid'")
    for col in ("mean_m_ratio", "mean_max_error_m_ratio"):
        assert np.all(np.abs(s[col].dropna() - 2.0) < 0.1), s[["speed_factor", col]]
    assert s.std_m.max() / s.std_m.min() < 1.25


def test_speed_factor_keeps_the_path():
    traj = RelativeTrajectory(np.zeros((11, 2, 3)), np.zeros(11), 1000.0, 1.6)
    fast = scaled(traj, 4.0)
    assert fast.duration_s == pytest.approx(traj.duration_s / 4) and fast.tx_xyz_m is traj.tx_xyz_m


def test_es7_height_bias_is_z2_over_2y():
    """A static TX at (0.3, 5) m, z above the receivers: direct range (3-D ranges, 2-D fix) sees
    y' = sqrt(y^2 + z^2), a bias of ~ z^2 / (2 y) = 3.6 cm at z = 0.6 m, x unbiased (the z^2 of
    both ranges cancels). 2000 draws: the mean's std is range std / sqrt(2000) ~ 0.1 mm."""
    n = 50
    xyz = np.zeros((n, 2, 3))
    xyz[:, 0, :2], xyz[:, 1, :2] = (0.3, 5.0), (1.8, 5.0)
    traj = RelativeTrajectory(xyz, np.zeros(n), 1000.0, 1.6)
    cfg = preset("physics").replace({"daylight.condition": "night"})
    for z in (0.0, 0.3, 0.6):
        res = replay(with_height(traj, z), cfg, get_methods("direct_range"), 2000, 1)
        x, y, _ = res.fixes["direct_range"]
        bias_y = np.nanmean(y[:, 0]) - 5.0
        sem = np.nanstd(y[:, 0]) / np.sqrt(np.isfinite(y[:, 0]).sum())
        assert abs(bias_y - (np.hypot(5.0, z) - 5.0)) < 5 * sem + 1e-6, (z, bias_y)
        assert abs(bias_y - z**2 / (2 * 5.0)) < 0.002 + 5 * sem
        assert abs(np.nanmean(x[:, 0]) - 0.3) < 5 * np.nanstd(x[:, 0]) / np.sqrt(2000) + 1e-6


@needs_shared
def test_es7_wider_lambertian_trades_peak_accuracy_for_coverage():
    """physics on the survey's platooning trajectory: the narrow 20 deg beam gives the best
    accuracy where it shines on the receiver, the wider beams keep it where it does not (the
    worst std along the path falls from metres to ~10 cm); stds from 100 draws, the steps are
    x1.5 or more."""
    table = run_es7(preset("physics"), 100, 0, trajectory=str(PLATOONING))
    s = case_summary(table).query("method == 'hybrid' and height_m == 0").set_index("pattern")
    lam = [f"Lambertian {a} deg" for a in (20, 35, 50)]
    peak, worst = s.loc[lam, "peak_std_m"].to_numpy(), s.loc[lam, "worst_std_m"].to_numpy()
    assert np.all(np.diff(peak) > 0) and np.all(np.diff(worst) < 0), s[["peak_std_m", "worst_std_m"]]
    assert {"asymmetric example (built-in)"} <= set(s.index)
    assert sorted(table.height_m.unique()) == [0.0, 0.15, 0.3, 0.45, 0.6]


def test_paper_inputs_are_checked(tmp_path):
    one_line_error(cli("paper", "es5", "--out", str(tmp_path / "a")), "es5 needs a recorded collision threat")
    one_line_error(
        cli("paper", "es2", "--out", str(tmp_path / "b"), "--tracks", str(SYN)), "--tracks is not an input of es2"
    )
    one_line_error(
        cli("paper", "es5", "--out", str(tmp_path / "c"), "--tracks", str(SYN), "--ego", "2", "--target", "9"),
        "no track '9'",
    )
    one_line_error(
        cli("paper", "es5", "--out", str(tmp_path / "d"), "--tracks", str(SYN), "--ego", "1", "--target", "2"),
        "track 2 is never ahead of track 1",
    )


def test_the_paper_help_states_each_experiments_default_iterations():
    """The help text is written out (importing every experiment would slow every command by
    ~1.6 s): it must say what the experiments default to."""
    import re

    from vvlp_sumo.cli import build_parser
    from vvlp_sumo.paper import EXPERIMENTS, get_experiment

    paper = next(a for a in build_parser()._subparsers._group_actions[0].choices.values() if a.prog.endswith("paper"))
    text = " ".join(next(a.help for a in paper._actions if "--iterations" in a.option_strings).split())
    stated = dict(re.findall(r"(es\d) (\d+)", text))
    assert stated == {n: str(get_experiment(n).default_iterations) for n in EXPERIMENTS}


def test_es5_as_a_warning_case_an_oracle_warns_of_every_threat_and_nothing_else():
    """The recorded pair's truth TTC falls below 4 s (3.52 s at its lowest): fixes equal to the
    truth warn of that threat in every iteration, on time, with no false warning; the run's
    table carries the truth TTC and each method's warning columns."""
    import dataclasses

    from vvlp_sumo.safety.episodes import parse_thresholds
    from vvlp_sumo.safety.replay_warnings import replay_warnings

    cfg = preset("physics")
    traj = recorded_trajectory(str(SYN), "2", "1", None, None, cfg.positioning.recorded_pair_frame)
    result = replay(traj, cfg, get_methods("hybrid"), 3, 0)
    truth = result.truth_xy_m
    oracle = (np.tile(truth[:, 0], (3, 1)), np.tile(truth[:, 1], (3, 1)), np.zeros((3, len(truth)), np.int8))
    w = replay_warnings(dataclasses.replace(result, fixes={"oracle": oracle}), parse_thresholds("ttc<4")[0])
    assert 3.5 < np.nanmin(w["truth"]) < 3.53
    o = w["oracle"]
    assert (o["true_episodes"], o["detected"], o["false_warnings"]) == (3, 3, 0)
    np.testing.assert_array_equal(o["lead_times_s"], 0.0)
    tracked = replay(traj, cfg, get_methods("hybrid_tracked"), 3, 0)
    vx, vy = tracked.velocity_xy_m_s["hybrid_tracked"]  # the track's velocity where it has a fix
    fix = np.isfinite(tracked.fixes["hybrid_tracked"][1])
    assert fix.sum() > 100 and np.isfinite(vy[fix]).all() and np.isnan(vy[~fix]).all()
    table = run_es5(preset("physics"), 2, 0, tracks=str(SYN), ego="2", target="1")
    for col in ("ttc_true_s", "warning_share", "threat_detected_share", "false_warnings_per_iteration"):
        assert col in table
    assert np.nanmin(table["ttc_true_s"]) == pytest.approx(np.nanmin(w["truth"]), abs=1e-9)
