"""Integration tests: the real SUMO (libsumo from PyPI) on the shipped scenarios.

Thresholds from the physics: at its bound a 2-D Gaussian error has median |e| <= 0.83 sqrt(CRLB)
(Rayleigh median sqrt(2 ln 2) sigma with sigma^2 = CRLB / 2; less with unequal axes); we allow
1.5 sqrt(CRLB) for the estimator's small excess (ES2: within 10 %) and the lag of a fix that
describes its window's middle, compared at the window's end.
"""

import json
import signal

import numpy as np
import pandas as pd
import pytest
from cli_helpers import cli, one_line_error, spawn, wait_for_parts

from vvlp_sumo.config import preset
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.cosim.scenarios import SCENARIOS, resolve_scenario
from vvlp_sumo.positioning import get_methods
from vvlp_sumo.reasons import Reason
from vvlp_sumo.recorder import read_table

CFG = preset("physics").replace({"daylight.condition": "indirect_sun"})
MEDIAN_ERROR_OVER_SQRT_CRLB = 1.5


def run_scenario(tmp_path, name, duration, methods="direct_bearing,direct_range,hybrid,fused", seed=0, **kw):
    out = tmp_path / f"{name}-{seed}"
    with SumoRun(
        resolve_scenario(name), CFG, get_methods(methods), seed=seed, duration_s=duration, out_dir=out, **kw
    ) as run:
        run.run()
    return read_table(out, "estimates"), out


@pytest.fixture(scope="module")
def lane_change(tmp_path_factory):
    return run_scenario(tmp_path_factory.mktemp("lc"), "lane_change", 6.0)[0]


@pytest.fixture(scope="module")
def platoon(tmp_path_factory):
    return run_scenario(tmp_path_factory.mktemp("pl"), "platoon", 8.0, methods="direct_bearing,hybrid")[0]


def pair(est, ego, target, method, ego_face="front", target_face="rear"):
    return est[
        (est.ego == ego)
        & (est.target == target)
        & (est.method == method)
        & (est.ego_face == ego_face)
        & (est.target_face == target_face)
    ]


def test_lane_change_hybrid_fixes_meet_the_physics(lane_change):
    h = pair(lane_change, "ego", "target", "hybrid")
    assert len(h) > 550 and (h.reason == Reason.OK).mean() > 0.95
    ok = h[h.reason == Reason.OK]
    assert np.median(ok.error_m / ok.sqrt_crlb_m) < MEDIAN_ERROR_OVER_SQRT_CRLB
    # the target moves across into the ego's lane, continuously (SUMO lane-change duration 3 s)
    x = h.sort_values("time_s").x_true_m.to_numpy()
    assert x[0] > 2.5 and x[-1] < 0.5
    assert np.max(np.abs(np.diff(x))) < 0.05
    # the target sees the ego with its rear receivers too
    assert (pair(lane_change, "target", "ego", "hybrid", "rear", "front").reason == Reason.OK).mean() > 0.9


def test_merge_braking_hybrid_fixes(tmp_path):
    est, _ = run_scenario(tmp_path, "merge_braking", 14.0, methods="hybrid")
    h = pair(est, "ego", "merger", "hybrid")
    ok = h[h.reason == Reason.OK]
    assert len(ok) > 100
    assert np.median(ok.error_m / ok.sqrt_crlb_m) < MEDIAN_ERROR_OVER_SQRT_CRLB
    # the merger brakes hard in front: the gap closes while it is in view
    first, last = ok.sort_values("time_s").iloc[[0, -1]].distance_m
    assert last < first


def test_platoon_followers_fix_their_leaders_continuously(platoon):
    for leader, follower in (("p0", "p1"), ("p1", "p2"), ("p2", "p3"), ("p3", "p4")):
        h = pair(platoon, follower, leader, "hybrid").sort_values("time_s")
        assert (h.reason == Reason.OK).mean() > 0.99, (follower, leader)
        assert np.max(np.diff(h.time_s)) < 0.011  # every 10 ms estimate is there
        # SUMO context: same edge, and SUMO's bumper gap to the leader is the tail-light range
        # (lights at the bumpers; the gap is of the latest SUMO step, 0.1 s at the platoon's
        # few m/s of relative speed moves it by well under 0.5 m)
        assert (h.edge.astype(str) == h.target_edge.astype(str)).all()
        assert np.abs(h.gap_m - h.distance_m).max() < 0.5


def test_occlusion_hides_the_vehicle_behind_the_next(tmp_path, platoon):
    """In the single-lane platoon p1 blocks p2's view of p0. With the receivers' range raised to
    120 m, p0's tail lights are in range of p2 (two gaps and a car length, ~57 m) and bright
    enough at night to be measured, so only the occlusion can hide them: p2 has fixes of p1 and
    none of p0, while p0, the leader, has none of p2 either (p1's body is in the way both ways).
    (The receivers' FoV edge is tested on synthetic poses in test_plugin_geometry.py.)"""
    cfg = preset("physics").replace({"daylight.condition": "night", "qrx.max_range_m": 120.0})
    out = tmp_path / "occ"
    with SumoRun(resolve_scenario("platoon"), cfg, get_methods("direct_range"), duration_s=2.0, out_dir=out) as run:
        run.run()
    est = read_table(out, "estimates")
    near = pair(est, "p2", "p1", "direct_range")
    assert (near.reason == Reason.OK).mean() > 0.99
    # the distance p2 -> p0 is p2 -> p1 plus p1's length and p1 -> p0 (same lane): in range
    p1p0 = pair(platoon, "p1", "p0", "hybrid").distance_m.median()
    assert near.distance_m.median() + 5.0 + p1p0 < 100.0
    assert pair(est, "p2", "p0", "direct_range").empty
    assert pair(est, "p0", "p2", "direct_range", "rear", "front").empty


def test_same_seed_same_tables_other_seed_other_noise(tmp_path, lane_change):
    a, _ = run_scenario(tmp_path, "lane_change", 6.0)
    pd.testing.assert_frame_equal(a, lane_change)
    b, _ = run_scenario(tmp_path, "lane_change", 6.0, seed=1)
    assert len(b) == len(a)
    assert not np.allclose(b.x_est_m.to_numpy(), a.x_est_m.to_numpy(), equal_nan=True)


def test_run_time_api(tmp_path):
    with SumoRun(resolve_scenario("lane_change"), CFG, get_methods("hybrid"), duration_s=1.0) as run:
        run.step()
        run.step()
        cur = run.plugin.current
        names = [run.registry.ids[i] for i in cur["pairs"].ego]
        assert "ego" in names and np.isfinite(cur["fixes"]["hybrid"].x_m).any()
        assert cur["measurements"].bearing_rad.shape[1:] == (2, 2)
        # without output files no rows wait for a table: memory does not grow with the run
        assert run.plugin.pending == []


def test_cli_run_report_and_scenarios(tmp_path):
    out = tmp_path / "run"
    r = cli(
        "run", "platoon", "--duration", "2", "--methods", "hybrid,fused", "--out", str(out), "--quiet", "--measurements"
    )
    assert r.returncode == 0, r.stderr
    links = read_table(out, "links")
    est = read_table(out, "estimates")
    assert len(links) == 4 * len(est) / 2  # four links per pair-instant, two methods per pair-instant
    ok = links[links.range_reason == Reason.OK]
    assert ok.snr_window_db.min() >= 13.0 and (ok.range_m > 0).all()
    assert "hybrid" in r.stdout and (out / "summary.md").is_file() and (out / "error_cdf.png").is_file()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "complete" and "1.28" in manifest["sumo_version"]
    assert pd.read_parquet(out / "episodes.parquet").n_fixes.min() >= 1
    r = cli("report", str(out))
    assert r.returncode == 0 and "fused" in r.stdout
    r = cli("scenarios")
    assert all(name in r.stdout for name in SCENARIOS)


@pytest.mark.parametrize(
    "args,needle",
    [
        (["run", "nowhere", "--out", "{tmp}/a"], "unknown scenario 'nowhere'"),
        (["run", "{tmp}/missing.sumocfg", "--out", "{tmp}/b"], "missing.sumocfg"),
        (["run", "{tmp}/broken.sumocfg", "--out", "{tmp}/c"], "SUMO failed to start"),
        (["run", "platoon", "--methods", "magic", "--out", "{tmp}/d"], "magic"),
        (["run", "platoon", "--vlp-rate", "-5", "--out", "{tmp}/e"], "--vlp-rate"),
        (["run", "platoon", "--weather", "snow", "--out", "{tmp}/f"], "snow"),
        (["report", "{tmp}"], "not a vvlp-sumo run folder"),
    ],
)
def test_bad_input_gives_one_line_errors(tmp_path, args, needle):
    (tmp_path / "broken.sumocfg").write_text("<configuration><input><net-file value='x.net.xml'/></input")
    one_line_error(cli(*[a.format(tmp=tmp_path) for a in args]), needle)


def test_killed_run_keeps_finished_chunks(tmp_path):
    out = tmp_path / "killed"
    proc = spawn(
        "run",
        "highway",
        "--begin",
        "60",
        "--duration",
        "60",
        "--methods",
        "hybrid",
        "--chunk-rows",
        "2000",
        "--out",
        str(out),
        "--quiet",
    )
    wait_for_parts(out, 2, poll_s=0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    parts = list((out / "estimates").glob("part-*.parquet"))
    assert len(parts) >= 2
    est = read_table(out, "estimates")
    assert len(est) >= 2000 and set(est.method) == {"hybrid"}
    assert json.loads((out / "manifest.json").read_text())["status"] == "running"  # i.e. incomplete
    r = cli("run", "highway", "--out", str(out))
    assert r.returncode == 2 and "--overwrite" in r.stderr


def _sorted(frame: pd.DataFrame) -> pd.DataFrame:
    keys = [c for c in ("time_s", "ego", "target", "ego_face", "target_face", "method", "rx", "tx") if c in frame]
    return frame.sort_values(keys).reset_index(drop=True)


def test_resumed_run_equals_the_uninterrupted_one(tmp_path):
    """Kill a run (SIGKILL) once every table has parts on disk, resume it: all three tables are
    identical, row for row, to the same run done in one go (noise depends only on seed and step;
    the last written step is recomputed to restore the running fixes' state). The relations
    table ends one part earlier than the others (as when the kill hits while it writes a part):
    the resume must continue after the earliest table's last instant."""
    args = [
        "run",
        "platoon",
        "--duration",
        "4",
        "--methods",
        "all",
        "--chunk-rows",
        "60",
        "--measurements",
        "--availability",
        "--quiet",
    ]
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    assert cli(*args, "--out", str(whole)).returncode == 0
    proc = spawn(*args, "--out", str(killed))
    wait_for_parts(killed, 2, poll_s=0.02, table="relations")
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert json.loads((killed / "manifest.json").read_text())["status"] == "running"
    written = read_table(killed, "estimates")
    assert 0 < len(written) < len(read_table(whole, "estimates"))  # killed part-way
    # the kill may land where every table has just flushed; a crash while the relations part was
    # being written leaves it one part short (its .tmp is dropped): make that the case
    sorted((killed / "relations").glob("part-*.parquet"))[-1].unlink()
    lasts = {t: read_table(killed, t)["time_s"].max() for t in ("estimates", "links", "relations")}
    assert lasts["relations"] < lasts["estimates"], lasts  # what makes the earliest one matter
    r = cli("resume", str(killed), "--quiet")
    assert r.returncode == 0, r.stderr
    assert f"resuming {killed} after t = {min(lasts.values()):.2f} s" in r.stderr, (lasts, r.stderr)
    manifest = json.loads((killed / "manifest.json").read_text())
    assert manifest["status"] == "complete" and len(manifest["resumed_unix_s"]) == 1
    for table in ("estimates", "links", "relations"):
        a, b = _sorted(read_table(whole, table)), _sorted(read_table(killed, table))
        pd.testing.assert_frame_equal(a, b)
    again = cli("resume", str(killed))
    assert again.returncode == 2 and "complete" in again.stderr and len(again.stderr.strip().splitlines()) == 1
    missing = cli("resume", str(tmp_path / "nothing"))
    assert missing.returncode == 2 and "manifest.json" in missing.stderr


def test_shared_window_edges_give_the_same_fixes():
    """With back-to-back windows the plugin evaluates each window edge once (a window's start is
    the previous window's end); the fixes equal those of evaluating both ends of every window."""
    fixes = []
    for abut in (True, False):
        run = SumoRun(resolve_scenario("lane_change"), preset("physics"), get_methods("hybrid,fused"), duration_s=2.0)
        run.start()
        assert run.plugin._windows_abut  # the default configuration has back-to-back windows
        run.plugin._windows_abut = abut
        got = []
        while not run.finished:
            run.step()
            if run.plugin.current["fixes"]:
                got.append(run.plugin.current["fixes"]["fused"].x_m.copy())
        run.close()
        fixes.append(np.concatenate(got))
    assert fixes[0].size > 10
    np.testing.assert_allclose(fixes[0], fixes[1], rtol=0, atol=1e-12)


def test_a_teleporting_vehicle_takes_no_part_in_that_step(monkeypatch):
    """A vehicle that jumps 1 km between two SUMO snapshots (a SUMO teleport) is in no pair for
    that step, although its interpolated pose passes right next to the others, and it does not
    widen the search margin of the real pairs (2 km would make every pair in range a candidate)."""
    from vvlp_sumo.cosim.history import PoseHistory, Registry, Snapshot
    from vvlp_sumo.cosim.plugin import VlpPlugin

    reg = Registry()
    idx = np.array([reg.add(v, 5.0, 1.8, 1.1, 0.15, True) for v in ("ego", "lead", "jumper")])
    hist = PoseHistory(reg, keep=8)
    for t, y_jump in ((0.0, -470.0), (0.1, 530.0)):  # ego and lead at 30 m/s, 20 m apart
        hist.push(
            Snapshot(
                t,
                idx,
                np.array([0.0, 0.0, 3.5]),
                np.array([30 * t, 20 + 30 * t, y_jump]),
                np.zeros(3),
                np.array([30.0, 30.0, 0.0]),
            )
        )
    plugin = VlpPlugin(preset("physics"), get_methods("hybrid"), hist, seed=0)
    margins = []
    import vvlp_sumo.cosim.plugin as plugin_module

    search = plugin_module.candidate_face_pairs
    monkeypatch.setattr(plugin_module, "candidate_face_pairs", lambda *a: (margins.append(a[4]), search(*a))[1])
    counts = plugin.estimate(np.array([0.05, 0.06, 0.07]), idx, np.ones(3, bool))
    assert margins[0] < 2 * 30 * 0.08 + 1.5  # twice the real motion over the step + slack
    assert counts == [2, 2, 2]  # ego front <-> lead rear, both ways; nothing with the jumper
    assert not np.isin(idx[2], np.concatenate([plugin.current["pairs"].ego, plugin.current["pairs"].target]))


def test_lane_change_under_survey2023_follows_the_survey_conventions(tmp_path):
    """`run --preset survey2023` honours the survey's positioning settings as ES2 does (one pair
    stage for both): running fixes only at odd interval indices, and every error taken against
    the truth at the interval's middle, 4 ms after the instant (1 ms window, 10 ms period)
    instead of at the window's end. The same run with the error reference set back to the
    window's end gives the truth 4 ms earlier: along SUMO's piecewise-linear motion, 0.4 of the
    way from one instant's truth to the next (exact within a SUMO step)."""
    methods = "running_bearing,running_range,hybrid"

    def run(overrides):
        cfg = preset("survey2023").replace(overrides)
        out = tmp_path / f"svy{len(overrides)}"
        with SumoRun(resolve_scenario("lane_change"), cfg, get_methods(methods), duration_s=3.0, out_dir=out) as r:
            r.run()
        est = read_table(out, "estimates")
        return est[(est.ego == "ego") & (est.target == "target")].sort_values(["method", "time_s"])

    survey = run({})
    running = survey[survey.method.isin(["running_bearing", "running_range"])]
    interval = np.rint((running.time_s - 1e-3) * 100).astype(int)  # window [t - 1 ms, t]
    assert (running.reason[interval % 2 == 0] == Reason.NO_SECOND_LINK).all()
    # fixes (some of them IMPLAUSIBLE: the survey's angle convention throws them far off)
    fixed = running.reason.isin([Reason.OK, Reason.IMPLAUSIBLE])
    assert fixed[interval % 2 == 1].sum() > 50  # 94 of 290 (others degenerate)

    end = run({"positioning.error_reference": "window_end"})
    hs, he = survey[survey.method == "hybrid"], end[end.method == "hybrid"]
    np.testing.assert_array_equal(hs.time_s, he.time_s)
    np.testing.assert_array_equal(hs.x_est_m, he.x_est_m)  # same fixes, other truth
    t = he.time_s.to_numpy()
    nxt = np.flatnonzero(np.isclose(np.diff(t), 0.01))  # instant followed by the next one
    same_step = np.floor(t[nxt] * 10 + 1e-9) == np.floor((t[nxt] + 0.004) * 10 + 1e-9)
    rows = nxt[same_step]
    assert rows.size > 200
    for axis in ("x_true_m", "y_true_m"):
        a = he[axis].to_numpy()
        expected = a[rows] + 0.4 * (a[rows + 1] - a[rows])
        np.testing.assert_allclose(hs[axis].to_numpy()[rows], expected, rtol=0, atol=1e-4)
    assert np.abs(hs.y_true_m.to_numpy()[rows] - he.y_true_m.to_numpy()[rows]).max() > 1e-3  # it moved


def test_run_flags_seed_and_weather_reach_the_run(tmp_path):
    """`run --seed` changes the noise draws (same rows, other estimates; the same seed again gives
    the same table) and `run --weather fog` the channel (every bound of the same rows larger:
    fog attenuates, so each link's SNR falls)."""
    base = ["run", "platoon", "--duration", "1", "--methods", "hybrid", "--quiet"]
    tables = {}
    for name, extra in {
        "s0": ["--seed", "0"],
        "s0b": ["--seed", "0"],
        "s1": ["--seed", "1"],
        "fog": ["--seed", "0", "--weather", "fog"],
    }.items():
        r = cli(*base, *extra, "--out", str(tmp_path / name))
        assert r.returncode == 0, r.stderr
        tables[name] = _sorted(read_table(tmp_path / name, "estimates"))
    s0, s1, fog = tables["s0"], tables["s1"], tables["fog"]
    pd.testing.assert_frame_equal(s0, tables["s0b"])
    keys = ["time_s", "ego", "target", "ego_face", "target_face", "method"]
    pd.testing.assert_frame_equal(s0[keys], s1[keys])
    ok = (s0.reason == Reason.OK) & (s1.reason == Reason.OK)
    assert ok.sum() > 50 and (s0.x_est_m[ok] != s1.x_est_m[ok]).all()
    pd.testing.assert_series_equal(s0.sqrt_crlb_m, s1.sqrt_crlb_m)  # the bound is the geometry's
    pd.testing.assert_frame_equal(s0[keys], fog[keys])
    both = np.isfinite(s0.sqrt_crlb_m) & np.isfinite(fog.sqrt_crlb_m)
    assert both.sum() > 50 and (fog.sqrt_crlb_m[both] > s0.sqrt_crlb_m[both]).all()
