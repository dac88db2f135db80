"""Collision warnings (vvlp_sumo.safety): the truth side equals SUMO's SSM device, episodes and
their missed / false warnings on series whose answers are known, bad input."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from cli_helpers import cli, one_line_error
from sumo_cases import crossing_scenario

from vvlp_sumo.config import preset
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.cosim.scenarios import resolve_scenario
from vvlp_sumo.positioning import get_methods
from vvlp_sumo.recorder import read_run
from vvlp_sumo.safety import episodes as ep
from vvlp_sumo.safety.measures import all_measures, box_measures
from vvlp_sumo.safety.run_safety import TRUTH, by_condition, by_distance, safety_table, warning_tables

#: SSM's output is printed with --precision 6: a value read back is within half a unit of its
#: last digit of the double SUMO computed; ours is that double (same state, same formula)
PRINTED_TOL = 0.5e-6 + 1e-9


def _ssm_spans(path):
    """(ego, foe, SSM time [s], TTC, DRAC) of every instant SSM logged as following (type 2: the
    ego follows the foe), and each conflict's (ego, foe, minTTC time, value, maxDRAC time, value)."""
    rows, extremes = [], []
    for c in ET.parse(path).getroot().iter("conflict"):
        span = {e.tag: e.get("values").split() for e in c if e.get("values") is not None}
        for t, typ, ttc, drac in zip(span["timeSpan"], span["typeSpan"], span["TTCSpan"], span["DRACSpan"]):
            if typ == "2":
                rows.append((c.get("ego"), c.get("foe"), float(t), _number(ttc), _number(drac)))
        m, d = c.find("minTTC"), c.find("maxDRAC")
        if m is not None and m.get("type") == "2" and m.get("value") != "NA":
            extremes.append((c.get("ego"), c.get("foe"), float(m.get("time")), float(m.get("value")), "ttc"))
        if d is not None and d.get("type") == "2" and d.get("value") != "NA":
            extremes.append((c.get("ego"), c.get("foe"), float(d.get("time")), float(d.get("value")), "drac"))
    return pd.DataFrame(rows, columns=["ego", "target", "ssm_time_s", "ssm_ttc", "ssm_drac"]), extremes


def _number(text: str) -> float:
    """SSM's value, NaN for its NA (no value: not closing in)."""
    return np.nan if text == "NA" else float(text)


@pytest.mark.parametrize(
    "scenario,begin_s,duration_s,min_instants",
    [("merge_braking", 0.0, 25.0, 60), ("highway", 60.0, 10.0, 1000)],  # (73 and 1231 measured)
)
def test_truth_side_equals_sumos_ssm_device(tmp_path, scenario, begin_s, duration_s, min_instants):
    """Run with SSM on every vehicle (thresholds wide enough that every following encounter is
    logged): at every instant SSM logged as following that is a leader relation of ours, our
    TTC and DRAC equal SSM's; SSM stamps the state after a step with the step's start, so ours
    at t + dt is SSM's at t (one step). Each conflict's minTTC and maxDRAC inside the span
    equal ours at that instant."""
    ssm = tmp_path / "ssm.xml"
    args = ("--device.ssm.probability", "1", "--device.ssm.measures", "TTC DRAC", "--device.ssm.thresholds")
    args += ("30 0.01", "--device.ssm.trajectories", "true", "--device.ssm.file", str(ssm), "--precision", "6")
    out = tmp_path / "run"
    with SumoRun(resolve_scenario(scenario), preset("physics"), get_methods("hybrid"), begin_s=begin_s,
                 duration_s=duration_s, out_dir=out, availability=True, sumo_args=args) as run:  # fmt: skip
        run.run()
        step_s = run.sumo.simulation.getDeltaT()
    truth = safety_table(read_run(out).table("relations"), pd.DataFrame(), [], 0.01)
    truth["key"] = np.round(truth["time_s"] / step_s).astype(int)
    spans, extremes = _ssm_spans(ssm)
    spans["key"] = np.round(spans["ssm_time_s"] / step_s).astype(int) + 1
    both = spans.merge(truth, on=["ego", "target", "key"])
    assert len(both) >= min_instants, len(both)
    for ours, theirs in (("ttc", "ssm_ttc"), ("drac", "ssm_drac")):
        np.testing.assert_array_equal(np.isnan(both[ours]), np.isnan(both[theirs]))
        np.testing.assert_allclose(both[ours], both[theirs], rtol=0, atol=PRINTED_TOL, equal_nan=True)
    index = truth.set_index(["ego", "target", "key"])
    checked = 0
    for ego, foe, t_s, value, measure in extremes:
        key = (ego, foe, round(t_s / step_s) + 1)
        if key in index.index:
            assert abs(index.loc[key, measure] - value) <= PRINTED_TOL
            checked += 1
    assert checked >= 2


def _closing_pair(b_m=0.0, dt_s=7.0, step_s=0.1, period_s=0.01):
    """An ego at 20 m/s closing in on a leader at 15 m/s from a 40 m gap (TTC = 8 - t [s], below
    3 s after 5 s): its relations at every step and one method's fixes at every VLP instant, the
    fixes' along-axis coordinate biased by ``b_m``."""
    t = np.round(np.arange(0, dt_s + 1e-9, step_s), 6)
    relations = pd.DataFrame(
        {
            "time_s": t,
            "ego": "ego",
            "target": "lead",
            "relation": "leader",
            "gap_m": 40.0 - 5.0 * t,
            "ego_speed_m_s": 20.0,
            "target_speed_m_s": 15.0,
        }  # fmt: skip
    )
    tv = np.round(np.arange(0, dt_s + 1e-9, period_s), 6)
    y_true = 40.0 - 5.0 * tv + 1.3  # TX 1 sits 1.3 m beyond the bumper gap
    estimates = pd.DataFrame(
        {
            "time_s": tv,
            "ego": "ego",
            "target": "lead",
            "ego_face": "front",
            "target_face": "rear",
            "method": "m",
            "y_true_m": y_true,
            "y_est_m": y_true + b_m,
            "reason": 0,
        }  # fmt: skip
    )
    return relations, estimates


def _warnings(relations, estimates, latency_s=0.0, spec="ttc<3"):
    safety = safety_table(relations, estimates, ["m"], 0.01, latency_s)
    episodes, summary = warning_tables(safety, ep.parse_thresholds(spec), 0.1)
    return safety, episodes, summary.iloc[0]


def test_an_oracle_estimate_warns_exactly_with_the_truth():
    """Fixes equal to the truth: the same measures at every instant, 0 missed, 0 false, lead-time
    error 0."""
    safety, episodes, s = _warnings(*_closing_pair())
    mine, truth = safety[safety["source"] == "m"], safety[safety["source"] == TRUTH]
    for m in ("ttc", "drac", "mdrac", "tgap"):
        np.testing.assert_allclose(mine[m].to_numpy()[1:], truth[m].to_numpy()[1:], rtol=1e-9)
    assert (s.true_episodes, s.missed, s.false_warnings, s.lead_time_median_s) == (1, 0, 0, 0.0)
    # the threat begins at 5.1 s, 14.5 m behind the leader: the 10-20 m bin
    rows = by_distance(episodes)[["threshold", "method", "relation", "gap_lo_m", "gap_hi_m", "true_episodes",
                                  "missed", "false_warnings"]].to_dict("records")  # fmt: skip
    assert rows == [{"threshold": "ttc<3", "method": "m", "relation": "leader", "gap_lo_m": 10.0, "gap_hi_m": 20.0,
                     "true_episodes": 1, "missed": 0, "false_warnings": 0}]  # fmt: skip


@pytest.mark.parametrize("b_m", [-1.0, -0.4, 0.5, 1.5])
def test_a_gap_bias_shifts_the_onset_by_bias_over_closing_speed(b_m):
    """A bias b in the gap moves the TTC = 3 s crossing by b / dv (dv = 5 m/s here): the
    lead-time error is b / dv within one sampling step (0.1 s)."""
    *_, s = _warnings(*_closing_pair(b_m))
    assert s.missed == 0 and s.false_warnings == 0
    assert abs(s.lead_time_median_s - b_m / 5.0) <= 0.1 + 1e-9


@pytest.mark.parametrize("latency_s", [0.1, 0.3, 0.7])
def test_a_latency_shifts_the_onset_by_itself(latency_s):
    *_, s = _warnings(*_closing_pair(), latency_s=latency_s)
    assert s.missed == 0 and s.false_warnings == 0
    assert abs(s.lead_time_median_s - latency_s) <= 0.1 + 1e-9


def test_the_closing_speed_comes_from_successive_fixes():
    """Fixes whose error grows by k m/s (the leader seems to pull away): the estimate-based
    closing speed is dv - k, and the TTC follows it."""
    relations, estimates = _closing_pair()
    drift = estimates.copy()
    drift["y_est_m"] += 1.5 * drift["time_s"]  # k = 1.5 m/s
    safety, *_ = _warnings(relations, drift)
    mine = safety[(safety["source"] == "m") & (safety["time_s"] > 0)]
    np.testing.assert_allclose(mine["closing_m_s"], 5.0 - 1.5, rtol=0, atol=1e-9)
    np.testing.assert_allclose(mine["ttc"], (mine["gap_m"] / 3.5), rtol=1e-12)


def test_a_tracked_method_closes_in_at_its_tracks_velocity(tmp_path):
    """A tracked method's closing speed is its track's (-vy_est_m_s), not a difference of its
    fixes; a SUMO run writes that velocity for tracked methods' fixes only."""
    relations, estimates = _closing_pair()
    tracked = estimates.assign(vy_est_m_s=-3.0)  # the track says 3 m/s, the fixes 5 m/s
    safety, *_ = _warnings(relations, tracked)
    mine = safety[(safety["source"] == "m")]
    np.testing.assert_allclose(mine["closing_m_s"], 3.0, rtol=0, atol=1e-12)
    out = tmp_path / "run"
    with SumoRun(resolve_scenario("platoon"), preset("physics"), get_methods("hybrid,hybrid_tracked"),
                 duration_s=1.0, out_dir=out) as run:  # fmt: skip
        run.run()
    est = read_run(out).table("estimates")
    ok = est["reason"] == 0
    track = est["method"].astype(str) == "hybrid_tracked"
    assert np.isfinite(est.loc[track & ok, "vy_est_m_s"]).all() and (track & ok).sum() >= 50
    assert est.loc[~track, "vy_est_m_s"].isna().all() and est.loc[~ok, "vy_est_m_s"].isna().all()


def test_no_fix_breaks_an_episode_and_an_outage_misses_the_warning():
    """Instants without a fix (reason not OK) have no measures: an outage over the whole threat
    misses it; one in its middle splits the estimate-based episode in two (both overlap the
    true episode: no false warning)."""
    relations, estimates = _closing_pair()
    out = estimates.copy()
    out.loc[out["time_s"] >= 4.0, "reason"] = 2  # OCCLUDED from 4 s on
    *_, s = _warnings(relations, out)
    assert (s.missed, s.false_warnings) == (1, 0)
    mid = estimates.copy()
    mid.loc[(mid["time_s"] > 5.95) & (mid["time_s"] < 6.25), "reason"] = 2
    _, episodes, s = _warnings(relations, mid)
    mine = episodes[(episodes["method"] == "m") & (episodes["source"] == "m")]
    assert len(mine) == 2 and (s.missed, s.false_warnings) == (0, 0)


def test_a_warning_far_from_any_threat_is_false_and_an_early_one_is_not():
    """An estimate-based episode that starts within EARLY_S before the true onset is the threat's
    warning; one that ends earlier than that is false (and the threat then missed)."""
    relations, estimates = _closing_pair()
    early = estimates.copy()  # 4.55-4.95 s the fixes say the gap is 2 m shorter; then no fix
    early.loc[early["time_s"] >= 4.55, "y_est_m"] -= 2.0
    early.loc[early["time_s"] > 4.95, "reason"] = 2
    *_, s = _warnings(relations, early)  # warning 4.7-4.9 s, the true onset at 5.1 s
    assert (s.missed, s.false_warnings) == (0, 0) and abs(s.lead_time_median_s + 0.4) < 1e-9
    far = estimates.copy()  # 1-2 s: the fixes put the leader 25 m nearer; later none
    far.loc[(far["time_s"] >= 1.0) & (far["time_s"] <= 2.0), "y_est_m"] -= 25.0
    far.loc[far["time_s"] > 2.0, "reason"] = 2
    *_, s = _warnings(relations, far)
    assert (s.missed, s.false_warnings) == (1, 1)


def test_counts_per_condition_take_the_onsets_condition():
    """A daylight schedule inside one run: night until 3 s, then direct sun. A false warning at
    1-2 s counts under night, the threat (onset 5.1 s, missed: no fix after 2 s) under direct sun."""
    relations, estimates = _closing_pair()
    relations["daylight"] = np.where(relations["time_s"] < 3.0, "night", "direct_sun")
    relations["weather"] = "clear"
    far = estimates.copy()
    far.loc[(far["time_s"] >= 1.0) & (far["time_s"] <= 2.0), "y_est_m"] -= 25.0
    far.loc[far["time_s"] > 2.0, "reason"] = 2
    _, episodes, _ = _warnings(relations, far)
    rows = by_condition(episodes).set_index("daylight")
    assert (rows.loc["night", "false_warnings"], rows.loc["night", "true_episodes"]) == (1, 0)
    assert (rows.loc["direct_sun", "missed"], rows.loc["direct_sun", "false_warnings"]) == (1, 0)


def test_box_measures_of_two_in_line_are_ssms():
    """A target straight ahead in the ego's lane (heading 0): the separating-axis gap is the
    bumper gap, the relative speed the closing speed, and TTC, DRAC, MDRAC SSM's formulas."""
    rng = np.random.default_rng(5)
    n = 200
    gap, dv = rng.uniform(0.5, 50, n), rng.uniform(0.1, 20, n)
    size = np.column_stack([rng.uniform(3, 12, n), rng.uniform(1.5, 2.6, n)])
    other = np.column_stack([rng.uniform(3, 12, n), rng.uniform(1.5, 2.6, n)])
    centre = np.column_stack([np.zeros(n), gap + (size[:, 0] + other[:, 0]) / 2])
    box = box_measures(centre, np.column_stack([np.zeros(n), -dv]), np.zeros(n), size, other)
    ssm = all_measures(gap, dv, np.full(n, 10.0))
    np.testing.assert_allclose(box["gap_m"], gap, rtol=1e-12)
    for m in ("ttc", "drac", "mdrac"):
        np.testing.assert_allclose(box[m], ssm[m], rtol=1e-9)


def test_box_measures_of_crossing_and_parallel_paths():
    """Known answers: a car from the right at 90 deg whose path meets the ego's (contact when
    both rectangles' projections overlap on all four axes: t in [1.685, 2.315] s on the one,
    [1.685, 2.315] on the other), one that passes 10 m ahead (no contact), a neighbour on the
    next lane at the same speed (never), and two that already overlap (0 while closing in)."""
    car = [[4.5, 1.8]]
    hit = box_measures([[20, 20]], [[-10, -10]], [-np.pi / 2], car, car)
    assert hit["ttc"][0] == pytest.approx(1.685, abs=1e-12)
    assert hit["drac"][0] == pytest.approx(0.5 * np.hypot(10, 10) / 1.685, rel=1e-12)
    assert np.isnan(box_measures([[10, 20]], [[-10, -10]], [-np.pi / 2], car, car)["ttc"][0])
    assert np.isnan(box_measures([[3.5, 5]], [[0, -1]], [0], car, car)["ttc"][0])
    assert box_measures([[1, 1]], [[0, -1]], [0.3], car, car)["ttc"][0] == 0
    assert np.isnan(box_measures([[1, 1]], [[0, 1]], [0.3], car, car)["ttc"][0])


@pytest.fixture(scope="module")
def crossing_collision(tmp_path_factory):
    """A SUMO run of tests/sumo_cases.crossing_scenario with relations (both cars held at
    10 m/s, no braking) and the SUMO time of the first step whose state has them collide."""
    folder = tmp_path_factory.mktemp("crossing")
    out, collided = folder / "run", []
    with SumoRun(crossing_scenario(folder), preset("physics"), get_methods("hybrid"), duration_s=16.0,
                 out_dir=out, availability=True) as run:  # fmt: skip
        api = run.sumo
        while not run.finished:
            for v in api.vehicle.getIDList():
                api.vehicle.setSpeedMode(v, 0)  # no safety checks: constant speed into the crash
                api.vehicle.setSpeed(v, 10.0)
            run.step()
            collided += [api.simulation.getTime() for c in api.simulation.getCollisions()]
        step_s = api.simulation.getDeltaT()
    return read_run(out), min(collided), step_s


def test_a_crossing_cars_truth_ttc_predicts_sumos_junction_collision(crossing_collision):
    """Two cars at constant speed on crossing roads: at every instant before the crash, each
    one's crossing relation to the other has t + TTC(t) = the instant their rectangles touch,
    which lies within the step before SUMO's first collision state (SUMO tests for overlap after
    each step)."""
    run, t_collision_s, step_s = crossing_collision
    truth = safety_table(run.table("relations"), pd.DataFrame(), [], 0.01)
    before = truth[(truth["relation"] == "crossing") & (truth["time_s"] < t_collision_s - step_s)]
    assert set(before["ego"]) == {"main", "side"} and len(before) >= 40
    assert np.isfinite(before["ttc"]).all()
    contact = (before["time_s"] + before["ttc"]).to_numpy()
    assert (contact > t_collision_s - step_s - 1e-9).all() and (contact <= t_collision_s + 1e-9).all()


@pytest.mark.parametrize("b_m", [0.0, -1.0, 2.0])
def test_a_crossing_fix_biased_along_the_approach_shifts_the_warning(crossing_collision, b_m):
    """The run's fixes replaced by the truth moved by b along the target's relative velocity
    (b > 0: the target seems further along its path to the ego): 0 missed, 0 false, and the
    onset moves by -b / |v| (|v| = 14.1 m/s here) within one step; b = 0 is the oracle."""
    run, _, step_s = crossing_collision
    relations = run.table("relations")
    est = run.table("estimates")
    est = est[(est["method"].astype(str) == "hybrid") & (est["ego_face"].astype(str) == "front")].copy()
    h = {"main": -np.pi / 2, "side": np.pi / 2}  # the other's heading relative to each ego's
    v = np.array([[10 * np.sin(h[e]), 10 * np.cos(h[e]) - 10] for e in est["ego"].astype(str)])
    unit = v / np.linalg.norm(v, axis=1, keepdims=True)
    est["reason"] = np.where(np.isfinite(est["x_true_m"]), 0, est["reason"])
    est["x_est_m"], est["y_est_m"] = est["x_true_m"] + b_m * unit[:, 0], est["y_true_m"] + b_m * unit[:, 1]
    safety = safety_table(relations, est, ["hybrid"], 0.01)
    _, summary = warning_tables(safety, ep.parse_thresholds("ttc<1.5"), step_s)
    s = summary.set_index("relation").loc["crossing"]
    assert (s.true_episodes, s.missed, s.false_warnings) == (2, 0, 0)
    assert abs(s.lead_time_median_s + b_m / np.hypot(10, 10)) <= step_s + 1e-9


@pytest.mark.parametrize(
    "spec,needle",
    [
        ("foo<3", "unknown measure 'foo'"),
        ("ttc<0", "expected a positive threshold"),
        ("ttc=3", "expected MEASURE<VALUE"),
        ("drac>x", "expected a positive threshold"),
    ],  # fmt: skip
)
def test_bad_thresholds_are_one_line_errors(tmp_path, spec, needle):
    one_line_error(cli("run", "platoon", "--duration", "1", "--warnings", spec, "--out", str(tmp_path / "r")), needle)


def test_warnings_need_relations_and_fixes(tmp_path):
    out = tmp_path / "plain"
    assert (
        cli("run", "platoon", "--duration", "0.5", "--methods", "hybrid", "--out", str(out), "--quiet").returncode == 0
    )
    one_line_error(cli("warnings", str(out)), "no relations table")
    one_line_error(
        cli("run", "platoon", "--fidelity", "bound", "--warnings", "--out", str(tmp_path / "b")), "bound fidelity"
    )
    one_line_error(cli("warnings", str(out), "--thresholds", "ttc<3", "--latency", "-1"), "no relations table")


def test_an_interaction_replay_shows_its_recorded_threat(tmp_path):
    """A recorded rear-end near miss (tests/data/interaction/synthetic/rear_end_tracks_000.csv:
    the follower brakes late behind a braking leader, lowest TTC 1.77 s) imported and replayed
    with --warnings: the truth's TTC equals the recording's gap / closing speed at every frame
    (the replay is exact), one true TTC < 3 s episode from 3.2 s, and the run's figures."""
    tracks = Path(__file__).parent / "data" / "interaction" / "synthetic" / "rear_end_tracks_000.csv"
    imp, out = tmp_path / "imp", tmp_path / "run"
    assert cli("import-interaction", str(tracks), "--out", str(imp)).returncode == 0
    r = cli("run", str(imp / "rear_end_tracks_000.sumocfg"), "--warnings", "ttc<3", "--methods", "fused_tracked",
            "--out", str(out), "--quiet")  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    rec = pd.read_csv(tracks).pivot(index="timestamp_ms", columns="track_id", values=["x", "vx"])
    gap, dv = rec["x"][1] - rec["x"][2] - 4.5, rec["vx"][2] - rec["vx"][1]
    recorded = pd.Series(np.where(dv > 0, gap / dv.where(dv > 0), np.nan), index=np.round(rec.index / 100).astype(int))
    safety = pd.read_parquet(out / "safety.parquet")
    truth = safety[safety["source"] == TRUTH].set_index(
        np.round(safety.loc[safety["source"] == TRUTH, "time_s"] * 10).astype(int)
    )
    both = truth.join(recorded.rename("recorded"), how="inner")
    assert len(both) >= 55
    np.testing.assert_allclose(both["ttc"], both["recorded"], rtol=1e-9, equal_nan=True)
    summary = pd.read_parquet(out / "warnings.parquet").iloc[0]
    episodes = pd.read_parquet(out / "warning_episodes.parquet")
    true_eps = episodes[(episodes["source"] == TRUTH) & (episodes["method"] == TRUTH)]
    assert summary.true_episodes == 1 and true_eps["onset_s"].tolist() == pytest.approx([3.2])
    assert (out / "warnings_ttc.png").is_file()


def test_overlapping_vehicles_closing_in_have_no_time_left():
    """g <= 0 while closing in (a collision, or SUMO's overlap at a junction): TTC 0, DRAC and
    MDRAC +inf; pulling away: none; a gap of 10 m at 5 m/s: TTC 2 s, DRAC 1.25 m/s^2, MDRAC
    2.5 m/s^2 (after SSM's 1 s reaction), TGAP 0.5 s at 20 m/s."""
    from vvlp_sumo.safety.measures import all_measures

    m = all_measures(
        np.array([-1.0, 0.0, -1.0, 10.0]), np.array([2.0, 2.0, -2.0, 5.0]), np.array([20.0, 20.0, 20.0, 20.0])
    )
    np.testing.assert_array_equal(m["ttc"], [0.0, 0.0, np.nan, 2.0])
    np.testing.assert_array_equal(m["drac"], [np.inf, np.inf, np.nan, 1.25])
    np.testing.assert_array_equal(m["mdrac"], [np.inf, np.inf, np.nan, 2.5])
    np.testing.assert_array_equal(m["tgap"], [-0.05, 0.0, -0.05, 0.5])
