"""Fleet availability on a constructed case with known geometry: a platoon of four
cars on a straight one-lane road (tests/data/straight), 10 m bumper gaps, all at 10 m/s, at
night. Its relations are known by hand: v1, v2, v3 each have the car ahead as SUMO leader, v0,
v1, v2 the car behind as follower; nobody is on an adjacent lane or oncoming. At 10 m and
night every link is in view and the hybrid's predicted error is millimetres (checked below
from its CRLB), so each relation has a cm-level fix unless equipment or lights remove it.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from vvlp_sumo import relations
from vvlp_sumo.config import preset
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.cosim.scenarios import resolve_scenario
from vvlp_sumo.positioning import get_methods
from vvlp_sumo.reasons import Reason
from vvlp_sumo.recorder import read_table
from vvlp_sumo.relation_names import RELATIONS
from vvlp_sumo.study import availability as av

NET = Path(__file__).parent / "data" / "straight" / "straight.net.xml"
#: front bumper positions [m] of v0 (head) .. v3 on the road; 5 m cars: 10 m gaps
DEPART_POS_M = (65.0, 50.0, 35.0, 20.0)


def platoon(tmp_path: Path, params: dict[str, dict[str, str]] | None = None) -> Path:
    """The platoon scenario in tmp_path, with per-vehicle ``<param>`` (vehicle -> key -> value)."""
    params = params or {}
    vehicles = []
    for i, pos in enumerate(DEPART_POS_M):
        vid = f"v{i}"
        extra = "".join(f'<param key="{k}" value="{v}"/>' for k, v in params.get(vid, {}).items())
        vehicles.append(
            f'<vehicle id="{vid}" type="car" route="r" depart="0" departPos="{pos}" departSpeed="10">{extra}</vehicle>'
        )
    # sigma 0, speedFactor 1 and maxSpeed 10: everybody keeps 10 m/s; tau 0.5 s keeps a 10 m gap
    # above Krauss's safe gap at 10 m/s, so nobody brakes
    (tmp_path / "p.rou.xml").write_text(
        '<routes><vType id="car" length="5" width="1.8" maxSpeed="10" speedFactor="1" sigma="0" tau="0.5"/>'
        '<route id="r" edges="road"/>' + "".join(vehicles) + "</routes>"
    )
    (tmp_path / "p.sumocfg").write_text(
        f'<configuration><input><net-file value="{NET}"/><route-files value="p.rou.xml"/></input>'
        '<time><begin value="0"/><end value="60"/><step-length value="0.1"/></time></configuration>'
    )
    return tmp_path / "p.sumocfg"


def run_platoon(
    tmp_path, params=None, penetration=1.0, overrides=None, methods="hybrid", measurements=False, out="run", **kwargs
):
    cfg = preset("physics").replace(overrides or {})
    out = tmp_path / out
    with SumoRun(
        platoon(tmp_path, params),
        cfg,
        get_methods(methods),
        penetration=penetration,
        duration_s=3.0,
        out_dir=out,
        availability=True,
        measurements=measurements,
        **kwargs,
    ) as run:
        run.run()
    table, sample_s = av.run_availability(out)
    return table, sample_s, out


def shares_of(table, method="hybrid"):
    s = av.fleet_summary(table)
    return s[s["method"] == method].set_index("relation")


def test_relations_of_the_platoon_are_the_hand_computed_ones(tmp_path):
    table, sample_s, _ = run_platoon(tmp_path)
    assert sample_s == pytest.approx(0.1)
    n_instants = table["time_s"].nunique()
    assert n_instants >= 25  # 3 s sampled every SUMO step
    pairs = set(zip(table["ego"].astype(str), table["target"].astype(str), table["relation"].astype(str)))
    assert pairs == {
        ("v1", "v0", "leader"), ("v2", "v1", "leader"), ("v3", "v2", "leader"),
        ("v0", "v1", "follower"), ("v1", "v2", "follower"), ("v2", "v3", "follower"),
    }  # fmt: skip
    assert len(table) == 6 * n_instants  # each relation at every instant
    lead = table[table["relation"] == "leader"]
    # SUMO's bumper-to-bumper gap, 10 m, constant (nobody brakes)
    np.testing.assert_allclose(lead["gap_m"], 10.0, atol=1e-6)
    # the leader's centre 15 m straight ahead in the ego's frame
    np.testing.assert_allclose(lead["dy_m"], 15.0, atol=1e-6)
    np.testing.assert_allclose(lead["dx_m"], 0.0, atol=1e-6)
    s = shares_of(table)
    assert (s["in_view"] == 1.0).all() and (s["fix"] == 1.0).all() and (s["cm_level"] == 1.0).all()


@pytest.mark.parametrize("fidelity", ["bound", "analytic"])
def test_a_run_evaluating_its_relations_only_has_their_rows_and_the_same_availability(tmp_path, fidelity):
    """``relation_pairs_only``: at the bound fidelity (one sampled instant per 0.1 s step, no
    pair's result depending on another instant) the run evaluates only its relations' face
    pairs: v0's receivers facing v2 (20 m behind it, in range by its budget, no relation: v1
    is between them) are not evaluated, the relations' estimates rows are those of the run
    evaluating every pair, and so is the availability. At the analytic fidelity it evaluates
    every pair (its noise is drawn over the step's links, its running fixes read the previous
    instant), and says so."""
    import json

    kwargs = {"overrides": {"measure.fidelity": fidelity}, "methods": "hybrid,fused"}
    every, _, every_out = run_platoon(tmp_path, out="every", **kwargs)
    only, _, only_out = run_platoon(tmp_path, out="only", relation_pairs_only=True, **kwargs)
    pd.testing.assert_frame_equal(only, every)
    manifest = lambda out: json.loads((out / "manifest.json").read_text())
    keys = ["time_s", "ego", "target", "ego_face", "target_face", "method"]
    est = [read_table(out, "estimates").sort_values(keys, ignore_index=True) for out in (every_out, only_out)]
    pd.testing.assert_frame_equal(est[1], est[0], check_categorical=False)  # (in view: the relations only)
    assert manifest(only_out)["evaluated_pairs"] == ("all" if fidelity == "analytic" else "relations")


def test_a_highway_run_evaluating_its_relations_only_sees_fewer_pairs_and_the_same_availability(tmp_path):
    """On the shipped highway (three lanes, on-ramps) many face pairs in view are no relation
    (two lanes over, diagonally behind): the run evaluating its relations only has fewer pairs
    in view per instant, and the same availability table."""
    import json

    cfg = preset("physics").replace({"measure.fidelity": "bound"})
    tables, pairs = [], []
    for name, only in (("every", False), ("only", True)):
        with SumoRun(resolve_scenario("highway"), cfg, get_methods("all"), begin_s=60.0, duration_s=1.0,
                     out_dir=tmp_path / name, availability=True, relation_pairs_only=only) as run:  # fmt: skip
            run.run()
        tables.append(av.run_availability(tmp_path / name)[0])
        pairs.append(json.loads((tmp_path / name / "manifest.json").read_text())["mean_pairs_per_instant"])
    pd.testing.assert_frame_equal(tables[1], tables[0])
    assert len(tables[0]) > 1000 and pairs[1] < 0.8 * pairs[0], pairs


def test_a_run_evaluating_its_relations_only_resumes_as_it_began(tmp_path):
    """A run evaluating its relations only, interrupted after half its steps and resumed, goes
    on evaluating its relations only (the manifest's ``evaluated_pairs``): its estimates equal
    the run done in one go (on the highway, where other pairs would be in view)."""
    cfg = preset("physics").replace({"measure.fidelity": "bound"})
    kwargs = dict(begin_s=60.0, duration_s=1.0, availability=True, relation_pairs_only=True)
    methods = get_methods("hybrid,fused")
    with SumoRun(resolve_scenario("highway"), cfg, methods, out_dir=tmp_path / "whole", **kwargs) as run:
        run.run()
    cut = SumoRun(resolve_scenario("highway"), cfg, methods, out_dir=tmp_path / "cut", chunk_rows=500, **kwargs)
    cut.start()
    for _ in range(5):
        cut.step()
    cut.close("interrupted")
    resumed = SumoRun.resume(tmp_path / "cut")
    assert resumed.relation_pairs_only
    with resumed:
        resumed.run()
    keys = ["time_s", "ego", "target", "ego_face", "target_face", "method"]
    whole, again = (
        read_table(tmp_path / n, "estimates").sort_values(keys, ignore_index=True) for n in ("whole", "cut")
    )
    pd.testing.assert_frame_equal(again, whole)


def test_the_hybrid_prediction_at_the_platoon_gap_is_cm_level(tmp_path):
    """The premise of the hand computation: at 10 m, straight behind, night, the hybrid's
    predicted std (from its CRLB in the run) is far below 10 cm, and the mobility error 0.

    The std is checked both ways against the bound written out here: TX 1 at (0, 10 m) from RX 1
    (the cars are identical and aligned), RX 2 at (L, 0) with L = 1.8 - 2 x 0.15 m (width, light
    inset); x from the two bearings (gradient (y, -x) / r^2 each, the link's bearing std), y from
    the two ranges (gradient (x, y) / r each, its range std), each the inverse Fisher matrix's
    entry; sqrt(var x + var y) against the run's sqrt_crlb_m to 1e-6 (SUMO's poses of the aligned
    cars, exact far below that)."""
    _, _, out = run_platoon(tmp_path, measurements=True)
    est = read_table(out, "estimates")
    lead = est[(est["ego_face"] == "front") & (est["target_face"] == "rear") & (est["method"] == "hybrid")]
    assert lead["sqrt_crlb_m"].max() < 0.01
    assert lead["mobility_error_m"].max() < 1e-6
    links = read_table(out, "links")
    links = links[(links["ego_face"] == "front") & (links["target_face"] == "rear") & (links["tx"] == 1)]
    by = links.pivot_table(index=["time_s", "ego"], columns="rx", values=["bearing_std_rad", "range_std_m"])
    L = 1.8 - 2 * 0.15
    rel = np.array([[0.0, 10.0], [0.0 - L, 10.0]])  # TX 1 from RX 1 and RX 2
    r = np.hypot(rel[:, 0], rel[:, 1])
    g_bearing = np.column_stack([rel[:, 1], -rel[:, 0]]) / r[:, None] ** 2
    g_range = rel / r[:, None]

    def inverse_fisher(grad, stds):
        fisher = sum(np.outer(grad[k], grad[k]) / stds[k] ** 2 for k in range(2))
        return np.linalg.inv(fisher)

    want = {
        key: np.sqrt(
            inverse_fisher(g_bearing, [row[("bearing_std_rad", 1)], row[("bearing_std_rad", 2)]])[0, 0]
            + inverse_fisher(g_range, [row[("range_std_m", 1)], row[("range_std_m", 2)]])[1, 1]
        )
        for key, row in by.iterrows()
    }
    got = lead.set_index(["time_s", "ego"])["sqrt_crlb_m"]
    assert len(got) > 50 and set(got.index) <= set(want)
    np.testing.assert_allclose(got.to_numpy(), [want[k] for k in got.index], rtol=1e-6)


def test_a_car_with_its_lights_off_removes_the_links_to_it(tmp_path):
    """v2 drives dark: v3 has no link to its leader v2, v1 none to its follower v2; the other
    relations keep theirs. Hand-computed shares: 2 of 3 leaders, 2 of 3 followers."""
    table, _, out = run_platoon(tmp_path, {"v2": {"vlp.lights": "off"}})
    s = shares_of(table)
    for rel in ("leader", "follower"):
        assert s.loc[rel, "in_view"] == pytest.approx(2 / 3)
        assert s.loc[rel, "cm_level"] == pytest.approx(2 / 3)
    dark = table[table["target"] == "v2"]
    assert (dark["reason"] == Reason.LIGHTS_OFF).all() and len(dark) > 0
    est = pd.read_parquet(out / "estimates")
    assert not (est["target"] == "v2").any()  # no link at all with v2 as the target
    ego = av.per_ego(table).set_index(["ego", "relation"])
    assert ego.loc[("v3", "leader"), "in_view"] == 0.0
    assert ego.loc[("v2", "leader"), "in_view"] == 1.0  # v2's own receivers still work


def test_an_unequipped_car_breaks_both_of_its_relations(tmp_path):
    table, _, _ = run_platoon(tmp_path, {"v1": {"vlp.equipped": "false"}})
    s = shares_of(table)
    for rel in ("leader", "follower"):
        assert s.loc[rel, "cm_level"] == pytest.approx(1 / 3)
    involved = (table["ego"] == "v1") | (table["target"] == "v1")
    assert (table.loc[involved, "reason"] == Reason.NOT_EQUIPPED).all()


def test_penetration_zero_gives_availability_zero(tmp_path):
    table, _, _ = run_platoon(tmp_path, penetration=0.0)
    s = shares_of(table)
    assert len(s) == 2 and (s[["in_view", "fix", "cm_level"]] == 0.0).all().all()
    assert (table["reason"] == Reason.NOT_EQUIPPED).all()


def test_daylight_lights_policy(tmp_path):
    """By day with nobody's lights on: tail lights dark (no leader link), the daytime running
    lights at the front still link followers; without running lights, no link at all."""
    day = {"daylight.condition": "indirect_sun", "lights.day_on_share": 0.0}
    table, _, _ = run_platoon(tmp_path, overrides=day)
    s = shares_of(table)
    assert s.loc["leader", "in_view"] == 0.0 and s.loc["follower", "in_view"] == 1.0
    dark = tmp_path / "no_running_lights"
    dark.mkdir()
    table, _, out = run_platoon(dark, overrides=day | {"lights.daytime_running_lights": "none"})
    assert (shares_of(table)["in_view"] == 0.0).all()
    assert len(read_table(out, "estimates")) == 0


def test_outages_are_runs_of_instants_without_a_cm_level_fix():
    """Synthetic table: one relation sampled every 0.1 s, cm-level at instants 0-2, 5 and 9,
    so outages are instants 3-4 (0.2 s) and 6-8 (0.3 s); a second relation without any fix is
    one censored outage."""
    t = np.round(np.arange(10) * 0.1, 6)
    cm = np.zeros(10, bool)
    cm[[0, 1, 2, 5, 9]] = True
    reason = np.where(cm, 0, Reason.OCCLUDED)
    reason[6] = Reason.OUT_OF_FOV
    rows = pd.DataFrame(
        {"time_s": np.r_[t, t[:4]], "ego": ["a"] * 14, "target": ["b"] * 10 + ["c"] * 4,
         "relation": ["leader"] * 10 + ["adjacent"] * 4, "method": ["hybrid"] * 14,
         "cm_level": np.r_[cm, np.zeros(4, bool)], "reason": np.r_[reason, [Reason.OUT_OF_FOV] * 4]}
    )  # fmt: skip
    for col in ("ego", "target", "relation", "method"):
        rows[col] = rows[col].astype("category")
    out = av.outages(rows, 0.1).sort_values(["target", "begin_s"]).reset_index(drop=True)
    assert out["target"].tolist() == ["b", "b", "c"]
    np.testing.assert_allclose(out["begin_s"], [0.3, 0.6, 0.0])
    np.testing.assert_allclose(out["duration_s"], [0.2, 0.3, 0.4])
    assert out["reason"].tolist() == [Reason.OCCLUDED, Reason.OUT_OF_FOV, Reason.OUT_OF_FOV]
    assert out["censored"].tolist() == [False, False, True]
    # a relation that pauses (the target out of range in between) starts a new outage after it
    gap = rows[rows["target"] == "c"].assign(time_s=[0.0, 0.1, 0.5, 0.6])
    split = av.outages(gap, 0.1)
    np.testing.assert_allclose(sorted(split["begin_s"]), [0.0, 0.5])
    np.testing.assert_allclose(split["duration_s"], [0.2, 0.2])


def test_relations_classify_adjacent_and_oncoming():
    """Synthetic poses: ego 0 heading north in lane 0; 1 its leader; 2 beside it in lane 1;
    3 two lanes over; 4 coming the other way ahead on another edge; 5 the other way behind."""
    centre = np.array([[0, 0], [0, 20], [3.2, 5], [6.4, 0], [-4, 30], [-4, -20]], float)
    angle = np.radians([0, 0, 0, 0, 180, 180])
    edge = np.array([0, 0, 0, 0, 1, 1])
    lane = np.array([0, 0, 1, 2, 0, 0])
    leader = np.array([1, -1, -1, -1, -1, 4])
    e, g, rel = relations.relation_pairs(centre, angle, edge, lane, leader, 50.0)
    got = {(int(a), int(b)): RELATIONS[r] for a, b, r in zip(e, g, rel) if a == 0}
    assert got == {(0, 1): "leader", (0, 2): "adjacent", (0, 4): "oncoming"}
    xy = relations.relative_xy(centre, angle, np.array([0, 4]), np.array([2, 0]))
    np.testing.assert_allclose(
        xy, [[3.2, 5.0], [-4.0, 30.0]], atol=1e-12
    )  # seen from 4 (facing south): 0 is 30 m ahead, 4 m left


@pytest.fixture(scope="module")
def highway_by_fidelity(tmp_path_factory):
    """2 s of the shipped highway by day with all instant methods, analytic and bound."""
    out = {}
    for fidelity in ("analytic", "bound"):
        cfg = preset("physics").replace({"measure.fidelity": fidelity, "daylight.condition": "indirect_sun"})
        folder = tmp_path_factory.mktemp(fidelity) / "run"

        with SumoRun(
            resolve_scenario("highway"),
            cfg,
            get_methods("all"),
            duration_s=2.0,
            begin_s=60.0,
            out_dir=folder,
            availability=True,
        ) as run:
            run.run()
        out[fidelity] = folder
    return out


def test_bound_fidelity_has_the_same_links_in_view_as_analytic(highway_by_fidelity):
    rel = {f: read_table(d, "relations") for f, d in highway_by_fidelity.items()}
    assert len(rel["analytic"]) > 1000
    pd.testing.assert_frame_equal(rel["analytic"], rel["bound"])  # link reasons included
    led = rel["bound"][rel["bound"]["relation"].isin(["leader", "follower"])]
    assert len(led) > 100 and led["gap_m"].max() <= 50.0  # SUMO's leader within the receivers' range
    key = ["time_s", "ego", "target", "ego_face", "target_face"]
    est = {f: read_table(d, "estimates") for f, d in highway_by_fidelity.items()}
    sampled = set(np.round(rel["analytic"]["time_s"].unique(), 6))
    pairs = {
        f: set(map(tuple, e[np.isin(np.round(e["time_s"], 6), list(sampled))][key].astype(str).to_numpy()))
        for f, e in est.items()
    }
    assert pairs["analytic"] == pairs["bound"] and len(pairs["bound"]) > 1000
    b = est["bound"]
    assert b["x_est_m"].isna().all() and b["error_m"].isna().all()  # no estimator ran


def test_bound_fidelity_cm_level_availability_within_2_points_of_analytic(highway_by_fidelity):
    """The bound fidelity's cm-level shares against the analytic run's, where the analytic run
    has any (running and differential methods have none on this highway by day: 0 against 0
    says nothing, so they are left out and at least two methods must remain). Both decide with
    the same bound, so the bound itself is checked against what the analytic fixes did: the
    bound fidelity writes the analytic run's bound on the rows they share, and the efficient
    methods' fixes meet it (mean of (error / bound)^2 is 1 for an efficient unbiased estimator;
    measured 0.86-0.98 here, heavy tails and the window's motion included; a bound off by a
    factor sqrt(2) or more in std leaves [0.5, 2])."""
    shares, est = {}, {}
    for f, d in highway_by_fidelity.items():
        table, _ = av.run_availability(d)
        shares[f] = av.fleet_summary(table).set_index(["relation", "method"])
        est[f] = read_table(d, "estimates")
    informative = shares["analytic"]["cm_level"] > 0
    assert informative.groupby(level="method").any().sum() >= 2, shares["analytic"]["cm_level"]
    diff = (shares["bound"]["cm_level"] - shares["analytic"]["cm_level"]).abs()[informative]
    assert diff.max() <= 0.02, diff.sort_values().tail()
    keys = ["time_s", "ego", "target", "ego_face", "target_face", "method"]
    both = est["analytic"].merge(est["bound"], on=keys, suffixes=("", "_bound"))
    assert len(both) > 1000
    # the closed-form bounds depend on the geometry and the noise model only: equal on the rows
    # both have (the running methods' take the reported displacement, with odometry noise in
    # the analytic run and from the truth in the bound fidelity; the fused bound the links its
    # estimate used); a bound exists in one fidelity only where the analytic run lost a link's
    # measurement to its noise (below threshold, a bearing pushed outside the usable FoV)
    closed = both[both["method"].isin(["direct_bearing", "direct_range", "differential_bearing",
                                        "differential_range", "hybrid"])]  # fmt: skip
    mismatch = np.isfinite(closed["sqrt_crlb_m_bound"]) != np.isfinite(closed["sqrt_crlb_m"])
    assert mismatch.mean() < 0.02, mismatch.mean()  # measured 0.3 %
    same = closed[~mismatch]
    np.testing.assert_allclose(same["sqrt_crlb_m_bound"], same["sqrt_crlb_m"], rtol=1e-9, equal_nan=True)
    a = est["analytic"]
    ok = a[(a["reason"] == Reason.OK) & (a["mobility_error_m"] < 0.1 * a["sqrt_crlb_m"])]
    for method in ("direct_bearing", "direct_range", "fused"):
        rows = ok[ok["method"] == method]
        ratio = float(np.mean((rows["error_m"] / rows["sqrt_crlb_m"]) ** 2))
        assert len(rows) > 1000 and 0.5 <= ratio <= 2.0, (method, len(rows), ratio)


def test_a_study_runs_tables_counted_per_relation_instant_equal_the_whole_tables(highway_by_fidelity):
    """The study's run tables counted per relation-instant, each method's shares and outages
    on groups keyed once (no long table), are the tables of the whole availability table, row
    for row and in its order (2 s of the highway, eight methods)."""
    from vvlp_sumo.study.run_tables import count_run_tables, run_tables

    folder = highway_by_fidelity["analytic"]
    whole = run_tables(*av.run_availability(folder))
    counted = count_run_tables(*av.run_inputs(folder))
    assert set(whole) == set(counted) and len(whole["summary"]) > 6 and len(whole["outages"]) > 100
    for name, table in whole.items():
        pd.testing.assert_frame_equal(counted[name], table, obj=name)


def test_bound_fidelity_refuses_tracked_methods():
    from vvlp_sumo.errors import VvlpError
    from vvlp_sumo.pair_stage import PairStage

    with pytest.raises(VvlpError, match="bound fidelity has no tracked methods"):
        PairStage(preset("physics").replace({"measure.fidelity": "bound"}), get_methods("hybrid_tracked"))


def test_daylight_changing_over_simulated_time(tmp_path):
    """Night until 1.5 s, then indirect sun with nobody's lights on: the leaders' links (tail
    lights) go dark at 1.5 s, the followers' (front running lights) stay, with the day's
    background noise (a larger predicted std)."""
    over = {"daylight.schedule": "1.5:indirect_sun", "lights.day_on_share": 0.0}
    table, _, out = run_platoon(tmp_path, overrides=over)
    s = av.fleet_summary(table, conditions=True).query("method == 'hybrid'").set_index(["relation", "daylight"])
    assert s.loc[("leader", "night"), "in_view"] == 1.0 and s.loc[("leader", "indirect_sun"), "in_view"] == 0.0
    assert s.loc[("follower", "indirect_sun"), "in_view"] == 1.0
    night = table[table["daylight"] == "night"]["time_s"]
    assert night.max() < 1.5 <= table[table["daylight"] == "indirect_sun"]["time_s"].min()
    est = read_table(out, "estimates")
    fol = est[(est["method"] == "hybrid") & (est["ego_face"] == "rear")]
    early, late = fol[fol["time_s"] < 1.4]["sqrt_crlb_m"], fol[fol["time_s"] > 1.6]["sqrt_crlb_m"]
    assert late.min() > 3 * early.max()  # 750 uA of sun against 10 uA at night


@pytest.mark.parametrize(
    "value, message",
    [("5:noon", "expected TIME_S:NAME"), ("5:night, 2:indirect_sun", "times must increase"), ("x:night", "TIME_S")],
)
def test_bad_schedules_name_the_key(value, message):
    from vvlp_sumo.errors import ConfigError

    with pytest.raises(ConfigError, match=f"daylight.schedule.*{message}"):
        preset("physics").replace({"daylight.schedule": value})


def test_availability_table_joins_relations_and_estimates_by_hand():
    """Synthetic tables: relation a->b in view with two face pairs (one fixes, cm-level only with
    the mobility error left out), a->c not equipped, a->d in view but the method has no fix."""
    rel = pd.DataFrame(
        {"time_s": [0.1] * 3, "ego": ["a"] * 3, "target": ["b", "c", "d"],
         "relation": ["leader", "adjacent", "oncoming"],
         "gap_m": [8.0, np.nan, np.nan], "dx_m": [0.0, 3.5, -3.5], "dy_m": [13.0, 0.0, 30.0],
         "distance_m": [13.0, 3.5, 30.2], "ego_equipped": [True] * 3, "target_equipped": [True, False, True],
         "link_reason": [Reason.OK, Reason.NOT_EQUIPPED, Reason.OK], "weather": ["clear"] * 3,
         "daylight": ["night"] * 3, "road_class": ["primary"] * 3, "ego_x_m": [10.0] * 3, "ego_y_m": [-5.0] * 3}
    )  # fmt: skip
    est = pd.DataFrame(
        {"time_s": [0.1] * 3, "ego": ["a"] * 3, "target": ["b", "b", "d"], "method": ["hybrid"] * 3,
         "reason": [Reason.OK, Reason.OUT_OF_FOV, Reason.NO_SECOND_LINK],
         "sqrt_crlb_m": [0.05, np.nan, np.nan], "mobility_error_m": [0.06, 0.06, 0.2]}
    )  # fmt: skip
    t = av.availability_table(rel, est, ["hybrid"]).set_index("target")
    assert t.loc["b", "in_view"] and t.loc["b", "fix"] and not t.loc["b", "cm_level"]  # 0.05 + 0.06 >= 0.1
    assert t.loc["b", "reason"] == Reason.NOT_CM_LEVEL
    assert not t.loc["c", "in_view"] and t.loc["c", "reason"] == Reason.NOT_EQUIPPED
    assert t.loc["d", "in_view"] and not t.loc["d", "fix"] and t.loc["d", "reason"] == Reason.NO_SECOND_LINK
    est.loc[0, "mobility_error_m"] = 0.04  # now 0.09 < 0.1
    assert av.availability_table(rel, est, ["hybrid"]).set_index("target").loc["b", "cm_level"]


def test_shares_per_road_class_and_per_map_cell_by_hand():
    """Four relation-instants of one method: two on a tunnel edge at x = -0.5 and -99.9 m (one
    cell, [-100, 0)), one fixed; one in a roundabout at x = 0 (cell [0, 100)); one on a primary
    road at y = 250 (cell [200, 300))."""
    av_table = pd.DataFrame(
        {"relation": ["leader"] * 4, "method": ["hybrid"] * 4,
         "road_class": ["tunnel", "tunnel", "roundabout", "primary"],
         "ego_x_m": [-0.5, -99.9, 0.0, 50.0], "ego_y_m": [10.0, 99.0, 10.0, 250.0],
         "in_view": [True, True, False, True], "fix": [True, False, False, True],
         "cm_level": [True, False, False, False]}
    )  # fmt: skip
    road = av.per_road_class(av_table).set_index("road_class")
    assert road.loc["tunnel", "n"] == 2 and road.loc["tunnel", "fix"] == 0.5 and road.loc["tunnel", "cm_level"] == 0.5
    assert road.loc["roundabout", "in_view"] == 0.0 and road.loc["primary", "fix"] == 1.0
    cells = av.per_cell(av_table).set_index(["cell_x_m", "cell_y_m"])
    assert sorted(cells.index) == [(-100.0, 0.0), (0.0, 0.0), (0.0, 200.0)]
    assert cells.loc[(-100.0, 0.0), "n"] == 2 and cells.loc[(-100.0, 0.0), "fix"] == 0.5
    assert cells.loc[(0.0, 200.0), "fix"] == 1.0


def test_mobility_error_is_the_relative_speed_times_the_lag():
    """A held fix of the window's middle against the truth at the following period's end: under
    window_end T + T_w / 2 = 15 ms at 100 Hz; under survey2023 (1 ms window, truth at the
    interval's middle) 1.5 T - T_w / 2 = 14.5 ms."""
    from vvlp_sumo.pair_stage import mobility_error_m, mobility_lag_s

    assert mobility_lag_s(preset("physics")) == pytest.approx(0.015)
    assert mobility_lag_s(preset("survey2023")) == pytest.approx(0.0145)
    v = np.array([[3.0, 4.0], [0.0, 0.0]])  # 5 m/s, at rest
    np.testing.assert_allclose(mobility_error_m(preset("physics"), v), [0.075, 0.0])


def test_the_run_summary_reports_availability(tmp_path):
    from vvlp_sumo.report.run_report import write_report

    _, _, out = run_platoon(tmp_path, {"v2": {"vlp.lights": "off"}})
    text, paths = write_report(out)
    section = text[text.index("Availability (--availability") :]
    leader = next(line for line in section.splitlines() if line.strip().startswith("leader"))
    assert leader.split()[-3:] == ["0.667", "0.667", "0.667"]  # in view, fix, cm-level: 2 of 3
    # the straight road's one untyped edge: the same shares per road class; relations by share
    by_road = section[section.index("per road class") :]
    leader = next(line for line in by_road.splitlines() if line.strip().startswith("leader"))
    assert leader.split()[1] == "untyped" and leader.split()[-3:] == ["0.667", "0.667", "0.667"]
    assert (
        "crossing 0.0 %" in section and "outside the relative-position map (|dx|, |dy| up to 70 m): 0.00 %" in section
    )
    for name in ("availability_road.parquet", "availability_cells.parquet", "availability_cells.png"):
        assert out / name in paths and (out / name).is_file()


def _relations_of(poses, leader=None, edge=None, lane=None):
    """relation_pairs of vehicles given as (x, y, SUMO angle deg) centres; as {(ego, target): name}."""
    xy = np.array([p[:2] for p in poses], float)
    angle = np.radians([p[2] for p in poses])
    m = len(poses)
    e, g, rel = relations.relation_pairs(
        xy,
        angle,
        np.asarray(edge if edge is not None else np.arange(m)),  # each on its own road by default
        np.asarray(lane if lane is not None else np.zeros(m, int)),
        np.asarray(leader if leader is not None else np.full(m, -1)),
        50.0,
    )
    return {(int(a), int(b)): RELATIONS[r] for a, b, r in zip(e, g, rel)}


def test_crossing_traffic_at_a_junction_is_a_relation():
    """An ego heading north and a target 20 m ahead heading east (90 deg apart) cross; one 20 m
    behind the ego does not (behind); at 45 deg apart it is neither crossing nor oncoming."""
    rel = _relations_of([(0, 0, 0), (0, 20, 90), (0, -20, 90), (40, 30, 45)])
    assert rel[(0, 1)] == "crossing" and (0, 2) not in rel and (0, 3) not in rel
    assert (1, 0) not in rel  # seen from the east-bound car the ego is beside it, not ahead


@pytest.mark.parametrize("lateral_m,oncoming", [(3.5, True), (11.5, True), (20.0, False)])
def test_oncoming_is_on_the_same_road(lateral_m, oncoming):
    """A car 30 m ahead driving the other way 3.5 m (the next lane) or 11.5 m (across a wide
    road) to the side is oncoming; 20 m to the side it is on another road."""
    rel = _relations_of([(0, 0, 0), (lateral_m, 30, 180)])
    assert (rel.get((0, 1)) == "oncoming") is oncoming


def test_a_sumo_leader_behind_or_beside_the_ego_is_no_leader():
    """SUMO's leader along the lanes at a junction can be behind the ego or far to its side: no
    leader (and no follower) relation; one ahead is."""
    poses = [(0, 0, 0), (0, 15, 0), (0, -15, 0), (30, 10, 0)]
    rel = _relations_of(poses, leader=[1, -1, -1, -1], edge=[0, 0, 0, 0])
    assert rel[(0, 1)] == "leader" and rel[(1, 0)] == "follower"
    for sumo_leader in (2, 3):  # behind; 71 deg to the side
        rel = _relations_of(poses, leader=[sumo_leader, -1, -1, -1], edge=[0, 0, 0, 0])
        assert rel.get((0, sumo_leader)) != "leader" and rel.get((sumo_leader, 0)) != "follower"


def test_a_pairs_reason_is_the_smallest_of_its_face_pairs_without_a_fix():
    """The availability join on hand-made tables: a pair seen by two face pairs, neither with a
    fix (OCCLUDED and OUT_OF_FOV): OUT_OF_FOV, the smaller code; one with a fix above the cm
    criterion: NOT_CM_LEVEL; one within it: OK and cm-level; a pair not in view keeps its link
    reason whatever the estimates say."""
    from vvlp_sumo.study.availability import availability_table

    rel = pd.DataFrame(
        {
            "time_s": [0.1, 0.1, 0.1, 0.1],
            "ego": ["a", "a", "a", "b"],
            "target": ["b", "c", "d", "a"],
            "relation": ["leader", "adjacent", "oncoming", "follower"],
            "gap_m": [10.0, np.nan, np.nan, 10.0],
            "dx_m": 0.0,
            "dy_m": 10.0,
            "distance_m": 10.0,  # fmt: skip
            "link_reason": np.array([Reason.OK, Reason.OK, Reason.OK, Reason.OCCLUDED], np.int8),
            "weather": "clear",
            "daylight": "night",
            "road_class": "untyped",
            "ego_x_m": 0.0,
            "ego_y_m": 0.0,  # fmt: skip
        }
    )
    est = pd.DataFrame(
        {
            "time_s": 0.1,
            "ego": ["a", "a", "a", "a", "b"],
            "target": ["b", "b", "c", "d", "a"],
            "method": "hybrid",
            "reason": np.array([Reason.OCCLUDED, Reason.OUT_OF_FOV, Reason.OK, Reason.OK, Reason.OK], np.int8),
            "sqrt_crlb_m": [np.nan, np.nan, 0.5, 0.01, 0.01],
            "mobility_error_m": 0.0,
        }
    )
    av = availability_table(rel, est, ["hybrid"])
    assert av["reason"].tolist() == [Reason.OUT_OF_FOV, Reason.NOT_CM_LEVEL, Reason.OK, Reason.OCCLUDED]
    assert av["fix"].tolist() == [False, True, True, False] and av["cm_level"].tolist() == [False, False, True, False]


def test_a_coarser_bound_sample_gives_the_every_step_rows_at_its_instants(tmp_path):
    """``measure.bound_sample_interval_s = 0.5`` on the highway (0.1 s steps): relations and
    estimates only at the multiples of 0.5 s after the start, each row equal to the every-step
    run's at that instant; the run's sampling interval (the outages' unit) is 0.5 s; an
    interval that is not a multiple of the step is refused."""

    from vvlp_sumo.errors import VvlpError

    rel, est = {}, {}
    for every in (0.0, 0.5):
        cfg = preset("physics").replace({"measure.fidelity": "bound", "measure.bound_sample_interval_s": every})
        folder = tmp_path / f"every-{every}"
        with SumoRun(
            resolve_scenario("highway"), cfg, get_methods("all"), duration_s=3.0, begin_s=60.0, out_dir=folder,
            availability=True,
        ) as run:  # fmt: skip
            run.run()
        rel[every], est[every] = read_table(folder, "relations"), read_table(folder, "estimates")
    instants = np.round(rel[0.5]["time_s"].unique(), 6)
    np.testing.assert_allclose(instants, np.arange(60.5, 63.01, 0.5))
    assert av.run_inputs(folder)[3] == 0.5
    for every_step, sampled in ((rel[0.0], rel[0.5]), (est[0.0], est[0.5])):
        at = every_step[np.isin(np.round(every_step["time_s"], 6), instants)].reset_index(drop=True)
        assert len(sampled) > 500
        pd.testing.assert_frame_equal(at, sampled, check_categorical=False)
    cfg = preset("physics").replace({"measure.fidelity": "bound", "measure.bound_sample_interval_s": 0.15})
    with pytest.raises(VvlpError, match="bound_sample_interval_s = 0.15: expected a multiple of SUMO's step length"):
        with SumoRun(resolve_scenario("highway"), cfg, get_methods("hybrid"), duration_s=1.0, out_dir=tmp_path / "bad"):
            pass


def test_relations_of_a_crowd_follow_their_rules_in_ego_target_order():
    """300 random poses (headings on 45 deg multiples too: the class bounds), random lanes and
    SUMO leaders (some mutual): every relation, pair by pair, is the first rule of the module's
    list that holds, written out plainly here; rows ordered by ego then target."""
    rng = np.random.default_rng(7)
    m = 300
    centre = rng.uniform(0, 250, (m, 2))
    angle = np.where(rng.random(m) < 0.5, rng.uniform(0, 2 * np.pi, m), np.radians(45 * rng.integers(0, 8, m)))
    edge, lane = rng.integers(-1, 4, m), rng.integers(0, 3, m)
    leader = np.where(rng.random(m) < 0.5, rng.integers(0, m, m), -1)
    leader[leader == np.arange(m)] = -1
    leader[leader[:10]] = np.arange(10)  # some mutual leaders
    e, g, rel = relations.relation_pairs(centre, angle, edge, lane, leader, 50.0)
    assert (np.diff(e * m + g) >= 0).all()

    def frame(a, b):  # b's centre in a's frame: x right, y ahead
        dx, dy = centre[b] - centre[a]
        return dx * np.cos(angle[a]) - dy * np.sin(angle[a]), dx * np.sin(angle[a]) + dy * np.cos(angle[a])

    def faced(a):  # a's SUMO leader ahead within the field of view, else -1
        b = leader[a]
        if b < 0:
            return -1
        x, y = frame(a, b)
        return b if y > 0 and abs(x) <= y * np.tan(np.radians(relations.LEADER_MAX_BEARING_DEG)) else -1

    expected = []
    for a in range(m):
        for b in range(m):
            if a == b:
                continue
            names = [n for n, ok in (("leader", faced(a) == b), ("follower", faced(b) == a)) if ok]
            if not names and np.hypot(*(centre[b] - centre[a])) <= 50.0:
                x, y = frame(a, b)
                turn = abs((angle[b] - angle[a] + np.pi) % (2 * np.pi) - np.pi)
                if edge[a] == edge[b] >= 0 and abs(lane[a] - lane[b]) == 1:
                    names = ["adjacent"]
                elif y > 0 and turn > relations.ONCOMING_MIN_HEADING_RAD and abs(x) <= relations.ONCOMING_MAX_LATERAL_M:
                    names = ["oncoming"]
                elif y > 0 and np.radians(60) <= turn <= np.radians(120):
                    names = ["crossing"]
            expected += [(a, b, n) for n in names]
    got = [(int(a), int(b), RELATIONS[r]) for a, b, r in zip(e, g, rel)]
    assert got == expected and {n for *_, n in got} == set(RELATIONS)
