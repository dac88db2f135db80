"""VLP in the loop (vvlp_sumo.control): our ACC on true inputs against SUMO's own CC-model ACC,
an oracle VLP source against the truth, degradation with noise, latency and outages, the braking
case with and without a fallback, bad input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from cli_helpers import cli, one_line_error

from vvlp_sumo.config import preset
from vvlp_sumo.control.loop import build_loop
from vvlp_sumo.control.plexe_reference import cc_acc_speeds
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.cosim.scenarios import resolve_scenario
from vvlp_sumo.positioning import get_methods


def _drive(scenario="platoon_sine", control="acc:h=1.2", source="truth", methods="hybrid", duration_s=20.0, **kw):
    loop = build_loop(control, methods.split(","), 0, source=source, **kw)
    with SumoRun(resolve_scenario(scenario), preset("physics"), get_methods(methods), duration_s=duration_s,
                 control=loop) as run:  # fmt: skip
        run.run()
    return loop


def _speeds(loop) -> pd.Series:
    t = loop.table()
    return t.set_index([np.round(t["time_s"], 9), "vehicle"])["speed_m_s"]


def test_our_acc_on_true_inputs_equals_sumos_own_cc_acc():
    """Plexe's sinusoid case (8 cars, 60 s, step 0.01 s): our ACC (h = 1.2 s) fed SUMO's true gap
    and speeds, through our engine lag, drives every car at SUMO's CC-model ACC's speed within
    1e-6 m/s at every step (the same discrete forms: measured equal to the last bit)."""
    ours = _speeds(_drive_from_start(60.0))
    sumo = cc_acc_speeds(resolve_scenario("platoon_sine"), 1.2, 60.0).set_index(["time_s", "vehicle"])["speed_m_s"]
    both = pd.concat([ours.rename("ours"), sumo.rename("sumo")], axis=1, join="inner")
    assert len(both) >= 8 * 5990 and both.index.get_level_values("vehicle").nunique() == 8
    assert np.abs(both["ours"] - both["sumo"]).max() <= 1e-6


def _drive_from_start(duration_s: float):
    """Our ACC on the truth following from the first step (as SUMO's CC does)."""
    loop = build_loop("acc:h=1.2", ["hybrid"], 0)
    loop.begin_s = 0.0
    with SumoRun(resolve_scenario("platoon_sine"), preset("physics"), get_methods("hybrid"), duration_s=duration_s,
                 control=loop) as run:  # fmt: skip
        run.run()
    return loop


@pytest.fixture(scope="module")
def truth_run():
    return _drive(duration_s=15.0)


def test_an_oracle_vlp_source_reproduces_the_truth_run(truth_run):
    """vlp:oracle (the true TX 1 of the pairs in view, through the VLP pipeline, no noise, no
    latency): every speed as in the truth run within 1e-9 m/s (the face-frame geometry's
    round-off against SUMO's lane gap: 4e-12 m measured)."""
    oracle = _drive(source="vlp:oracle", duration_s=15.0)
    a, b = _speeds(truth_run), _speeds(oracle)
    assert a.index.equals(b.index)
    assert np.abs(a - b).max() <= 1e-9
    assert (oracle.table()["mode"].astype(str).isin(["leader", "normal", "start"])).all()


def _departure(loop, truth) -> float:
    """RMS over the followers and steps of the speed's departure from the truth run [m/s]."""
    d = _speeds(loop) - _speeds(truth)
    return float(np.sqrt(np.mean(d.to_numpy() ** 2)))


@pytest.mark.parametrize(
    "kind,levels",
    [
        ("noise", (0.0, 0.1, 0.4, 1.6)),  # radar range std [m], a new value every step
        ("latency", (0.0, 0.05, 0.2, 0.5)),  # [s]
        ("outage", (0.0, 0.3, 1.2, 3.0)),  # a blackout from 6 s on [s], coasting
    ],
)
def test_degradation_grows_with_noise_latency_and_outage_length(truth_run, kind, levels):
    """The speeds' RMS departure from the truth run grows with each level (levels 4x apart: the
    departure of independent noise grows about in proportion to its std, far beyond the
    variation between noise draws); the first level of each is the truth itself (departure 0)."""
    out = []
    for level in levels:
        if kind == "noise":
            loop = _drive(source=f"radar:std={level},speed_std=0,period=0.01", duration_s=15.0)
        elif kind == "latency":
            loop = _drive(latency_s=level, duration_s=15.0)
        else:
            loop = _drive(blackout=f"6-{6 + level}" if level else None, duration_s=15.0)
        out.append(_departure(loop, truth_run))
    assert out[0] <= 1e-9
    assert all(b > a for a, b in zip(out, out[1:])), out


def test_braking_through_an_outage_collides_without_a_fallback_and_not_with_it():
    """Plexe's braking case (the leader brakes at 8 m/s^2 to a stop at 10 s) with no VLP
    measurement from 9.5 s to 14 s: holding the last one, the first follower runs into the
    leader (SUMO's collision); braking once the measurement is 0.2 s old, nobody collides."""
    kw = dict(scenario="platoon_brake", source="vlp:fused_tracked", methods="fused_tracked", duration_s=16.0)
    hold = _drive(outage="hold", blackout="9.5-14", **kw)
    assert len(hold.collisions) >= 1 and hold.collisions[0][1] == "c1"
    brake = _drive(outage="brake", blackout="9.5-14", **kw)
    assert brake.collisions == []
    t = brake.table()
    assert (t.loc[(t["time_s"] > 9.75) & (t["time_s"] < 14) & (t["position"] > 0), "mode"].astype(str) == "brake").all()


def test_an_acc_follower_brakes_for_a_car_cutting_in_from_the_on_ramp():
    """platoon_merge: SUMO's merger changes into the ACC follower's lane at a fraction of its
    time gap. From the step its predecessor changes, the follower never drives on the leader's
    gap again: what it measures is the merger's (within 0.1 m of the truth: fused_tracked is
    cm-level at 10 m, the leader's gap is 15 m longer), the first fix of it within two steps;
    the ACC brakes and opens the gap again without a collision."""
    loop = _drive("platoon_merge", "acc:h=1.2", "vlp:fused_tracked", methods="fused_tracked", duration_s=25.0)
    f = loop.table().query("position == 1")
    cut = f.loc[f["predecessor"] == "merger", "time_s"].min()
    assert 11.0 < cut < 14.0 and (f.loc[f["time_s"] < cut, "predecessor"] == "c0").all()
    after = f[f["time_s"] >= cut]
    measured = after.dropna(subset=["gap_meas_m"])
    assert np.abs(measured["gap_meas_m"] - measured["gap_true_m"]).max() < 0.1
    assert measured["time_s"].iloc[0] - cut < 0.025 and len(measured) > 0.95 * len(after)
    first = after.head(10)
    assert first["gap_true_m"].max() < 0.6 * 26.0  # the cut-in leaves well under the 26 m the ACC keeps
    assert f["accel_m_s2"].min() < -2.0 and not loop.collisions
    assert f["gap_true_m"].min() > 4.0 and f["gap_true_m"].iloc[-1] > first["gap_true_m"].iloc[0] + 5.0


def test_the_leader_drives_its_profile_through_the_engine_lag():
    """platoon_brake: the profile steps to -8 m/s^2 at 10 s; the leader's deceleration builds up
    over the lag (tau = 0.5 s: 1 - exp(-0.1 / 0.5) = 18 % of the command after 0.1 s, the
    cruise term adding a little as the speed falls behind) instead of jumping to 8 m/s^2."""
    t = _drive("platoon_brake", duration_s=10.3).table().query("position == 0").set_index("time_s")["accel_m_s2"]
    a = t[np.isclose(t.index, 10.1)].iloc[0]
    assert -0.35 * 8.0 < a < -0.1 * 8.0


URBAN_RUN = ("platoon_urban", "--duration", "16", "--methods", "fused_tracked", "--control", "ploeg",
             "--source", "vlp:fused_tracked")  # fmt: skip


@pytest.fixture(scope="module")
def urban_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("control") / "run"
    r = cli("run", *URBAN_RUN, "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr[-2000:]
    return out


def test_a_controlled_run_writes_its_tables_and_figures(urban_run):
    out = urban_run
    cars = pd.read_parquet(out / "control_summary.parquet")
    assert list(cars["position"]) == list(range(8)) and np.isfinite(cars.loc[1:, "gamma"]).all()
    for name in ("control_speeds.png", "control_spacing_error.png", "control_gamma.png", "control.parquet"):
        assert (out / name).is_file()
    assert "VLP in the loop: ploeg on vlp:fused_tracked" in (out / "summary.md").read_text()
    one_line_error(cli("resume", str(out)), "a controlled run does not resume")


def test_a_study_sweeps_the_control_loop_and_its_runs_equal_a_single_run(urban_run, tmp_path):
    """A study with the control loop as axes (controller fixed, the source varied) runs each
    setting as ``vvlp-sumo run`` does: the per-car metrics of its vlp:fused_tracked run equal the
    single run's exactly (same seed, same loop), and the report has a row per setting."""
    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nscenario = "platoon_urban"\nduration_s = 16.0\nmethods = "fused_tracked"\ncontrol = "ploeg"\n'
        '[grid]\nsource = ["vlp:fused_tracked", "truth"]\n'
    )
    r = cli("study", "run", str(study), "--out", str(tmp_path / "o"), "--processes", "2", "--quiet")
    assert r.returncode == 0, r.stderr[-2000:]
    table = pd.read_parquet(tmp_path / "o" / "control_summary.parquet")
    assert table.groupby("source").size().to_dict() == {"truth": 8, "vlp:fused_tracked": 8}
    assert set(table["control"]) == {"ploeg"} and set(table["outage"]) == {"coast"}
    ours = table[table["source"] == "vlp:fused_tracked"].reset_index(drop=True)
    single = pd.read_parquet(urban_run / "control_summary.parquet")
    pd.testing.assert_frame_equal(ours[list(single.columns)], single)
    r = cli("study", "report", str(tmp_path / "o"))
    assert r.returncode == 0, r.stderr[-2000:]
    text = (tmp_path / "o" / "summary.md").read_text()
    assert "VLP in the loop per setting" in text and text.count("ploeg") >= 2
    assert (tmp_path / "o" / "control_gamma_max.png").is_file()


@pytest.mark.parametrize(
    "args,needle",
    [
        (("platoon_sine", "--control", "foo"), "unknown controller 'foo'"),
        (("platoon_sine", "--control", "acc:h=0"), "the time gap h must be positive"),
        (("platoon_sine", "--control", "acc:h=-1"), "not a non-negative number"),
        (("platoon_sine", "--control", "acc", "--source", "lidar"), "unknown source 'lidar'"),
        (("platoon_sine", "--control", "acc", "--source", "vlp:nope"), "expected vlp:METHOD"),
        (("platoon_sine", "--source", "truth"), "--source needs --control"),
        (("platoon_sine", "--control", "acc", "--blackout", "5"), "expected START-END"),
        (("platoon", "--control", "acc"), "needs one vehicle with control.role=leader"),
    ],
)
def test_bad_control_input_is_a_one_line_error(tmp_path, args, needle):
    one_line_error(cli("run", *args, "--duration", "1", "--out", str(tmp_path / "r"), "--quiet"), needle)


def test_a_step_too_long_for_the_controllers_is_a_one_line_error(tmp_path):
    cfg = resolve_scenario("platoon_sine")
    text = cfg.read_text().replace('step-length value="0.01"', 'step-length value="0.1"')
    text = text.replace("../networks/", f"{cfg.parent.parent / 'networks'}/").replace(
        'value="platoon_sine.rou.xml"', f'value="{cfg.parent / "platoon_sine.rou.xml"}"'
    )
    coarse = tmp_path / "coarse.sumocfg"
    coarse.write_text(text)
    one_line_error(cli("run", str(coarse), "--control", "acc", "--duration", "1", "--out", str(tmp_path / "r")),
                   "too long for the controllers")  # fmt: skip


def test_gamma_and_the_broadband_rms_from_known_sinusoids():
    """A leader at 1 m/s amplitude, a follower at 0.6 m/s lagging by 0.7 rad plus white noise of
    0.05 m/s: gamma = 0.6 within the fit's noise (std 0.05 / sqrt(n / 2) of the amplitude, n the
    fitted steps: 2e-3 here; 5 sigma allowed) and the broadband RMS is the noise's std within
    the same 5 sigma of a sample std (0.05 / sqrt(2 n))."""
    from vvlp_sumo.control.metrics import car_metrics

    dt, f0 = 0.01, 0.2
    t = np.round(np.arange(0, 40, dt), 9)
    rng = np.random.default_rng(1)
    w = 2 * np.pi * f0 * (t - 5)
    lead = 27.0 + np.where(t >= 5, np.sin(w), 0.0)
    follow = 27.0 + np.where(t >= 5, 0.6 * np.sin(w - 0.7), 0.0) + 0.05 * rng.standard_normal(t.size)
    rows = []
    for pos, (name, v) in enumerate((("a", lead), ("b", follow))):
        rows.append(pd.DataFrame({"time_s": t, "vehicle": name, "position": pos, "speed_m_s": v, "accel_m_s2": 0.0,
                                  "gap_true_m": 30.0, "v_pred_true_m_s": np.nan, "age_s": 0.0,
                                  "mode": "leader" if pos == 0 else "normal"}))  # fmt: skip
    cars = car_metrics(pd.concat(rows), lambda v: 2 + 1.2 * np.asarray(v), 1.0, dt, f0, 5.0)
    n = int(((t >= 10) & (t < 40)).sum())
    assert abs(cars.loc[1, "gamma"] - 0.6) <= 5 * 0.05 / np.sqrt(n / 2)
    assert abs(cars.loc[1, "speed_noise_rms_m_s"] - 0.05) <= 5 * 0.05 / np.sqrt(2 * n)
    assert cars.loc[0, "speed_noise_rms_m_s"] < 1e-9 and cars.loc[1, "outage_share"] == 0.0


def test_a_collision_counts_once_however_many_steps_the_two_overlap():
    """SUMO lists a collision at every step two vehicles overlap; a car's count is the vehicles
    it ran into."""
    from vvlp_sumo.control.metrics import _collisions

    listed = pd.DataFrame({"time_s": [1.0, 1.01, 1.02, 2.0], "collider": ["b", "b", "b", "b"],
                           "victim": ["a", "a", "a", "c"], "type": "collision"})  # fmt: skip
    assert _collisions(listed, "b") == 2 and _collisions(listed, "a") == 0 and _collisions(None, "b") == 0
