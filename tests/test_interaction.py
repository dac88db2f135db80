"""INTERACTION import: reader validation, Lanelet2 map -> SUMO network, exact replays in SUMO,
pairs of interest, and a VLP run on a recorded closing pair (real SUMO throughout)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from interaction_import import import_interaction
from interaction_import.threats import following_ttc, threat_pairs
from vvlp_sumo.cli import main
from vvlp_sumo.config import resolve
from vvlp_sumo.cosim.replay import heading_rad
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.interaction_tracks import read_tracks
from vvlp_sumo.positioning import get_methods
from vvlp_sumo.recorder import read_run

DATA = Path(__file__).parent / "data" / "interaction"
SYN = DATA / "synthetic" / "vehicle_tracks_000.csv"
PED = DATA / "synthetic" / "pedestrian_tracks_000.csv"
CASES = DATA / "synthetic" / "DR_SYN_Pair_train.csv"
DEVKIT = DATA / "devkit" / "vehicle_tracks_000.csv"
DEVKIT_MAP = DATA / "devkit" / "TestScenarioForScripts.osm"


def replay_poses(sumocfg: Path, methods: str = "hybrid", sumo_args: tuple = ()) -> pd.DataFrame:
    """Every vehicle's box centre, heading, speed and lane as SUMO has them after each step of a
    run of ``sumocfg`` (front bumper and SUMO angle converted back), from SUMO's first step
    (``begin_s=0``: not the recorded span's first sample, which a replay's VLP starts at)."""
    rows = []
    cfg, methods = resolve(None, None, {}), get_methods(methods)
    with SumoRun(sumocfg, cfg, methods, duration_s=1000.0, sumo_args=sumo_args, begin_s=0.0) as run:
        while not run.finished:
            run.step()
            snap = run.history.snaps[-1]
            for i, k in enumerate(snap.idx):
                vid, half, a = run.registry.ids[k], 0.5 * run.registry.length_m[k], snap.angle_rad[i]
                rows.append(
                    (
                        vid,
                        round(run.t_s, 6),
                        snap.x_m[i] - half * np.sin(a),  # SUMO angle: clockwise from north
                        snap.y_m[i] - half * np.cos(a),
                        float(heading_rad(np.degrees(a))),
                        snap.speed_m_s[i],
                        run.sumo.vehicle.getLaneID(vid),
                    )
                )
    return pd.DataFrame(rows, columns=["vehicle", "t_s", "x", "y", "psi", "speed", "lane"])


def compare_with_recording(poses: pd.DataFrame, table: pd.DataFrame) -> pd.DataFrame:
    rec = table.assign(vehicle=table["agent"].astype(str), t_s=table["t_s"].round(6))
    m = rec.merge(poses, on=["vehicle", "t_s"], how="outer", indicator=True)
    assert (m["_merge"] == "both").all(), m.loc[m["_merge"] != "both", ["vehicle", "t_s", "_merge"]]
    return m


def wrapped(a):
    return np.abs(np.angle(np.exp(1j * a)))


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    out = tmp_path_factory.mktemp("syn")
    (scenario,), _ = import_interaction([SYN], out)
    return scenario, read_tracks([SYN]).table


def test_round_trip_every_sample(synthetic):
    scenario, table = synthetic
    m = compare_with_recording(replay_poses(scenario.files["sumocfg"]), table)
    assert np.hypot(m["x"] - m["x_m"], m["y"] - m["y_m"]).max() < 1e-3  # [m]
    assert wrapped(m["psi"] - m["psi_rad"]).max() < 1e-6  # [rad]
    assert np.abs(m["speed"] - m["speed_m_s"]).max() < 1e-9  # the recorded speed, not SUMO's
    # the cases the round trip is for: track 1's heading crosses +-pi; the truck is there only
    # in frames 120..130 (present at exactly those samples: the outer merge above)
    psi1 = table.loc[table["agent"] == "1", "psi_rad"].to_numpy()
    assert (psi1 > 3).any() and (psi1 < -3).any()
    truck = m[m["vehicle"] == "3"]
    assert truck["t_s"].min() == 12.0 and truck["t_s"].max() == 13.0 and len(truck) == 11
    # SUMO never had a vehicle off the network (the plain network covers the tracks)
    assert (m["lane"] != "").all()


def test_interpolated_between_samples(synthetic):
    """At a 0.05 s SUMO step every other pose lies between two samples: the box centre halfway
    between them, the heading halfway along the shorter arc (also where psi wraps across +-pi)."""
    scenario, table = synthetic
    poses = replay_poses(scenario.files["sumocfg"], sumo_args=("--step-length", "0.05"))
    for agent, rec in table.groupby("agent"):
        p = poses[poses["vehicle"] == agent].set_index("t_s")
        t, x, psi = rec["t_s"].to_numpy(), rec["x_m"].to_numpy(), rec["psi_rad"].to_numpy()
        mid = np.round(0.5 * (t[1:] + t[:-1]), 6)
        assert np.abs(p.loc[mid, "x"].to_numpy() - 0.5 * (x[1:] + x[:-1])).max() < 1e-6
        half = psi[:-1] + 0.5 * np.angle(np.exp(1j * (psi[1:] - psi[:-1])))
        assert wrapped(p.loc[mid, "psi"].to_numpy() - half).max() < 1e-6, agent


def test_devkit_map_network_and_replay(tmp_path):
    import sumolib

    (scenario,), _ = import_interaction([DEVKIT], tmp_path, map_file=DEVKIT_MAP)
    net = sumolib.net.readNet(str(scenario.files["network"]))
    ys = sorted(np.asarray(lane.getShape())[:, 1].mean() for e in net.getEdges() for lane in e.getLanes())
    assert len(ys) == 2
    for lane_y, want in zip(ys, (2.5, 5.5)):
        assert abs(lane_y - want) < 0.05
    for e in net.getEdges():
        for lane in e.getLanes():
            assert np.ptp(np.asarray(lane.getShape())[:, 1]) < 0.05  # straight along x
    # driving directions: lanelet 20 eastward, lanelet 21 (its 'left' bound at y = 4 m, below it)
    # westward, although the map draws both lanelets' bounds from west to east
    east, west = (np.asarray(net.getLane(lane).getShape()) for lane in ("l20_0", "l21_0"))
    assert east[-1, 0] - east[0, 0] > 90 and west[0, 0] - west[-1, 0] > 90
    table = read_tracks([DEVKIT]).table
    m = compare_with_recording(replay_poses(scenario.files["sumocfg"]), table)
    assert np.hypot(m["x"] - m["x_m"], m["y"] - m["y_m"]).max() < 1e-3
    assert wrapped(m["psi"] - m["psi_rad"]).max() < 1e-6
    # each track on its own lanelet's lane (track 1 east at y = 2.5, track 2 west at y = 5.5)
    on = m[m["lane"] != ""].groupby("vehicle")["lane"].agg(lambda s: set(s))
    assert on["1"] == {"l20_0"} and on["2"] == {"l21_0"}


def test_v12_cases_and_pedestrians(tmp_path):
    done, _ = import_interaction([CASES], tmp_path)
    assert [s.name for s in done] == ["DR_SYN_Pair_train_case1", "DR_SYN_Pair_train_case2"]
    for s in done:
        assert s.t_s == (0.1, 4.0) and s.agents == 3 and s.light_less == 1  # each case its own clock
        types = s.files["types"].read_text()
        assert 'id="t_3"' in types and '<param key="vlp.equipped" value="false"/>' in types
    (only,), _ = import_interaction([CASES], tmp_path / "c2", case=2.0)
    assert only.name == "DR_SYN_Pair_train_case2"
    rec = pd.read_parquet(only.files["replay"])
    assert rec.loc[rec["vehicle"] == "1", "x_m"].iloc[0] == 1000.0  # case 2's own start
    # the pedestrian of a case replays as an occluder without lights
    poses = replay_poses(only.files["sumocfg"])
    assert set(poses["vehicle"]) == {"1", "2", "3"}


def test_pedestrian_file_read():
    t = read_tracks([PED]).table
    assert set(t["agent"]) == {"P1", "P2"} and not t["lights"].any()
    assert (t["length_m"] == 0.5).all() and (t["width_m"] == 0.5).all()
    p1 = t[t["agent"] == "P1"]
    assert np.allclose(p1["psi_rad"], -np.pi / 2)  # walking south (vy < 0): heading from velocity


def test_vlp_on_recorded_closing_pair(synthetic, tmp_path):
    scenario, _ = synthetic
    out = tmp_path / "run"
    assert main(["run", str(scenario.files["sumocfg"]), "--out", str(out), "--quiet"]) == 0
    est = read_run(out).table("estimates")
    lead = est[(est["ego"] == "2") & (est["target"] == "1") & (est["ego_face"] == "front")]
    assert len(lead) > 100  # 10 ms instants over the ~4.4 s the follower sees the leader
    for method in ("hybrid", "fused"):
        rows = lead[lead["method"] == method]
        ok = rows["max_error_m"].notna()
        assert ok.mean() > 0.5, method
        # 12-16 m behind at night: cm-level fixes most of the time
        assert rows.loc[ok, "error_m"].median() < 0.1, method


def test_ttc_by_hand():
    # ego at x = 0 at 10 m/s, target 20 m ahead at 5 m/s, both 4 m long: gap 16 m, closing
    # 5 m/s -> TTC 3.2 s; a third car 3 m to the side is in the corridor (|y| < 1.75 + 0.9),
    # a fourth 4 m to the side is not
    rows = []
    for agent, x, y, vx in (("e", 0.0, 0.0, 10.0), ("t", 20.0, 0.0, 5.0), ("s", 20.0, 2.5, 5.0), ("f", 20.0, 4.0, 5.0)):
        rows.append(
            dict(
                timestamp_ms=100,
                agent=agent,
                x_m=x,
                y_m=y,
                psi_rad=0.0,
                vx_m_s=vx,
                vy_m_s=0.0,
                length_m=4.0,
                width_m=1.8,
                lights=True,
            )
        )
    table = pd.DataFrame(rows)
    ttc = following_ttc(table).set_index(["ego", "target"])["ttc_s"]
    assert ttc[("e", "t")] == pytest.approx(3.2, abs=1e-12)
    assert ("e", "s") in ttc.index and ("e", "f") not in ttc.index
    assert ("t", "e") not in ttc.index  # e is behind t
    assert set(threat_pairs(table, 3.3)["target"]) == {"t", "s"}
    assert threat_pairs(table, 3.1).empty


def test_pairs_of_interest_restrict_the_run(tmp_path):
    (scenario,), _ = import_interaction([SYN], tmp_path / "imp", pairs="ttc:10")
    listed = pd.read_csv(scenario.files["pairs"], dtype={"ego": str, "target": str})
    assert set(zip(listed["ego"], listed["target"])) == {("2", "1")}  # the closing pair only
    out = tmp_path / "run"
    assert main(["run", str(scenario.files["sumocfg"]), "--out", str(out), "--quiet", "--methods", "hybrid"]) == 0
    est = read_run(out).table("estimates", ["ego", "target"])
    assert len(est) > 0 and set(zip(est["ego"], est["target"])) == {("2", "1")}
    # a user's list: one frame of the reverse pair only (1 sees 2 with its rear receivers)
    user = tmp_path / "mine.csv"
    user.write_text("timestamp_ms,ego,target\n12000,1,2\n")
    (mine,), _ = import_interaction([SYN], tmp_path / "imp2", pairs=str(user))
    out2 = tmp_path / "run2"
    assert main(["run", str(mine.files["sumocfg"]), "--out", str(out2), "--quiet", "--methods", "hybrid"]) == 0
    est2 = read_run(out2).table("estimates", ["time_s", "ego", "target"])
    assert set(zip(est2["ego"], est2["target"])) == {("1", "2")}
    assert est2["time_s"].min() > 11.9 - 1e-9 and est2["time_s"].max() <= 12.0 + 1e-9  # that frame's step
    # importing again into the same folder without --pairs drops the earlier pairs file
    (again,), _ = import_interaction([SYN], tmp_path / "imp2")
    assert "pairs" not in again.files and not (tmp_path / "imp2" / "vehicle_tracks_000.pairs.csv").exists()


def test_background_traffic(tmp_path):
    (scenario,), _ = import_interaction([DEVKIT], tmp_path, map_file=DEVKIT_MAP, background_veh_h=1800)
    assert "background" in scenario.files
    poses = replay_poses(scenario.files["sumocfg"])
    assert poses["vehicle"].str.startswith("bg_").any()  # SUMO-driven vehicles beside the recorded ones
    m = compare_with_recording(poses[~poses["vehicle"].str.startswith("bg_")], read_tracks([DEVKIT]).table)
    assert np.hypot(m["x"] - m["x_m"], m["y"] - m["y_m"]).max() < 1e-3


def test_cli_flow(tmp_path):
    from cli_helpers import cli

    r = cli("import-interaction", str(SYN), str(PED), "--out", str(tmp_path / "imp"))
    assert r.returncode == 0, r.stderr
    assert "vehicle_tracks_000.sumocfg" in r.stdout and "2 pedestrians/bicycles" in r.stdout
    r = cli(
        "run",
        str(tmp_path / "imp" / "vehicle_tracks_000.sumocfg"),
        "--out",
        str(tmp_path / "run"),
        "--quiet",
        "--methods",
        "hybrid,fused",
    )
    assert r.returncode == 0, r.stderr
    assert "replayed exactly" in r.stdout and (tmp_path / "run" / "error_cdf.png").is_file()


# ---------------------------------------------------------------------------- broken input
GOOD = SYN.read_text().splitlines()


def broken(tmp_path, lines, name="vehicle_tracks_000.csv"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def edit(line_no, column, value):
    """GOOD with one cell replaced (line numbers as in the file, 1 = header)."""
    lines = list(GOOD)
    cells = lines[line_no - 1].split(",")
    cells[GOOD[0].split(",").index(column)] = value
    lines[line_no - 1] = ",".join(cells)
    return lines


BROKEN = {
    "missing column": (
        [",".join(GOOD[0].split(",")[:-1])] + [",".join(ln.split(",")[:-1]) for ln in GOOD[1:]],
        "line 1: missing column(s) width",
    ),
    "field count": (GOOD[:5] + [GOOD[5] + ",7"] + GOOD[6:], "line 6: 12 fields, expected 11"),
    "non-numeric": (edit(4, "x", "abc"), "line 4, column x: 'abc' is not a finite number"),
    "empty cell": (edit(7, "length", ""), "line 7, column length: '(empty)' is not a finite number"),
    "duplicate frame": (GOOD[:4] + [GOOD[3]] + GOOD[4:], "line 5, column frame_id: track 1 has frame 102 twice"),
    "timestamp": (edit(3, "timestamp_ms", "10150"), "line 3, column timestamp_ms: 10150 is not 100 * frame_id"),
    "time order": (
        GOOD[:3] + [GOOD[4], GOOD[3]] + GOOD[5:],
        "line 5, column timestamp_ms: track 1: time 10200 ms does not increase after 10300 ms",
    ),
    "psi range": (edit(9, "psi_rad", "3.5"), "line 9, column psi_rad: 3.5 is outside (-pi, pi]"),
    "psi below -pi": (edit(9, "psi_rad", "-3.15"), "line 9, column psi_rad: -3.15 is outside (-pi, pi]"),
    "size": (edit(10, "width", "0"), "line 10, column width: 0 m: expected a positive size"),
    "fractional frame": (edit(2, "frame_id", "100.5"), "line 2, column frame_id: '100.5' is not a whole number"),
    "empty file": ([""], "line 1: empty file"),
    "header only": (GOOD[:1], "line 2: no data rows"),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_broken_track_file_is_one_line_error(tmp_path, capsys, case):
    lines, needle = BROKEN[case]
    path = broken(tmp_path, lines)
    assert main(["import-interaction", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{path}: {needle}" in err[0], err


def test_psi_rounded_at_minus_pi_is_accepted():
    # the synthetic file writes -pi as -3.142 (3 decimals): within half a unit of its last digit
    t = read_tracks([SYN]).table
    assert (t["psi_rad"] > -np.pi).all() and (t["psi_rad"] <= np.pi).all()


def test_binary_file_and_jump_warning(tmp_path, capsys):
    binary = tmp_path / "vehicle_tracks_001.csv"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00")
    assert main(["import-interaction", str(binary), "--out", str(tmp_path / "o")]) == 2
    assert "not a text CSV file" in capsys.readouterr().err
    jump = broken(tmp_path, edit(20, "x", "900.0"))
    assert main(["import-interaction", str(jump), "--out", str(tmp_path / "o2")]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and "line 20: track 1 moves" in err and "a jump in the recording?" in err


@pytest.mark.parametrize(
    "text, needle",
    [
        ("<osm><node id='1' lat='0' lon='0'/>", "not a readable OSM XML map"),
        ("<map/>", "root element <map>, expected <osm>"),
        ("<osm><node id='1' lat='x' lon='0'/></osm>", "node 1: expected numeric"),
        ("<osm><node id='1' x='0' y='0'/><way id='5'><nd ref='9'/></way></osm>", "way 5 refers to missing node 9"),
        ("<osm><node id='1' x='0' y='0'/></osm>", "no road lanelets"),
        (
            "<osm><node id='1' x='0' y='0'/><node id='2' x='9' y='0'/><way id='5'><nd ref='1'/><nd ref='2'/></way>"
            "<relation id='7'><member type='way' ref='5' role='left'/><tag k='type' v='lanelet'/></relation></osm>",
            "lanelet 7 has no 'right' way member",
        ),
    ],
)
def test_broken_map_is_one_line_error(tmp_path, capsys, text, needle):
    path = tmp_path / "map.osm"
    path.write_text(text)
    assert main(["import-interaction", str(SYN), "--map", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and str(path) in err[0], err


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--case", "7"], "no case 7; the file has cases 1, 2"),
        (["--pairs", "ttc:-1"], "--pairs ttc:-1: expected ttc:SECONDS"),
        (["--pairs", "nofile.csv"], "--pairs nofile.csv: expected ttc:SECONDS or an existing"),
        (["--start-ms", "900000"], "no samples in the selected case/time interval"),
        (["--start-ms", "500", "--end-ms", "100"], "--end-ms 100 is before --start-ms 500"),
        (["--background", "0"], "--background 0: expected a positive demand"),
    ],
)
def test_bad_import_options(tmp_path, capsys, args, needle):
    assert main(["import-interaction", str(CASES), "--out", str(tmp_path / "o"), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


@pytest.mark.parametrize(
    "text, needle",
    [
        ("time,ego,target\n1,2,1\n", "line 1: header time,ego,target; expected timestamp_ms,ego,target"),
        ("timestamp_ms,ego,target\n12000.5,2,1\n", "line 2, column timestamp_ms: '12000.5' is not a whole number"),
        ("timestamp_ms,ego,target\n12000,2\n", "line 2: 2 fields, expected 3"),
        ("timestamp_ms,ego,target\n12000,2,2\n", "line 2: expected two different vehicle ids"),
        ("timestamp_ms,ego,target\n12000,2,99\n", "vehicle id(s) 99 are not in the imported tracks"),
    ],
)
def test_broken_pairs_file(tmp_path, capsys, text, needle):
    path = tmp_path / "pairs.csv"
    path.write_text(text)
    assert main(["import-interaction", str(SYN), "--pairs", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


def test_interrupted_replay_resumes_to_the_same_table(synthetic, tmp_path):
    scenario, _ = synthetic
    cfg, methods = resolve(None, None, {}), get_methods("hybrid,fused")
    whole = tmp_path / "whole"
    with SumoRun(scenario.files["sumocfg"], cfg, methods, out_dir=whole, duration_s=100.0, chunk_rows=200) as run:
        run.run()
    cut = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        with SumoRun(scenario.files["sumocfg"], cfg, methods, out_dir=cut, duration_s=100.0, chunk_rows=200) as run:
            while run.t_s < 12.0:
                run.step()
            raise KeyboardInterrupt
    assert read_run(cut).manifest["status"] == "interrupted"
    with SumoRun.resume(cut) as run:
        run.run()
    a, b = (read_run(d).table("estimates").sort_values(["time_s", "ego", "target", "method"]) for d in (whole, cut))
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True))
