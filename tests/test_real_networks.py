"""A real city: MoST (Monaco) built from its own OSM extract with SUMO's tools
(``vvlp-sumo build-most``), run from a saved state. Needs ``../shared/data/most`` (GPL-3.0 inputs,
never copied into the package): skipped with the reason when it is absent."""

import json
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import cli, one_line_error
from sumo_cases import teleport_scenario
from table_checks import check_run_folder

from vvlp_sumo.recorder import read_table

MOST = Path(__file__).resolve().parents[2] / "shared" / "data" / "most"
needs_most = pytest.mark.skipif(not (MOST / "network.osm").is_file(), reason=f"no MoST inputs at {MOST}")


@pytest.fixture(scope="module")
def most(tmp_path_factory):
    """MoST with a small demand (passenger cars, motorcycles and pedestrians departing over the
    first 150 s), its state saved at 120 s."""
    out = tmp_path_factory.mktemp("most")
    r = cli("build-most", str(MOST), "--out", str(out), "--end", "150", "--state-at", "120",
            "--classes", "passenger,motorcycle,pedestrian", "--quiet")  # fmt: skip
    assert r.returncode == 0, r.stderr
    return out


@needs_most
def test_most_builds_with_heights_and_a_warm_start(most):
    """The network's lanes carry heights (MoST's osm.elevation: Monaco's relief of tens of metres),
    and the warm-start configuration loads the saved state and begins at its time."""
    import re

    net = (most / "most.net.xml").read_text()
    heights = np.array([float(z) for z in re.findall(r"-?[\d.]+,-?[\d.]+,(-?[\d.]+)", net)])
    assert heights.size > 1000 and np.ptp(heights) > 20.0
    assert (most / "most.state.xml.gz").stat().st_size > 1000
    cfg = (most / "most_from_state.sumocfg").read_text()
    assert 'load-state value="most.state.xml.gz"' in cfg and '<begin value="120"/>' in cfg


@needs_most
def test_a_warm_started_city_run_holds_the_tables_invariants(most, tmp_path):
    """A bound run with relations from the saved state: VLP starts one SUMO step after the
    state's time (SUMO derives the restored poses again in that step) and lasts its duration,
    there are vehicles and links, every OK row has a finite truth and bound, and no relation
    pairs vehicles on different levels of the network."""
    out = tmp_path / "run"
    r = cli("run", str(most / "most_from_state.sumocfg"), "--duration", "1", "--fidelity", "bound",
            "--availability", "--out", str(out), "--quiet")  # fmt: skip
    assert r.returncode == 0, r.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    step_s = manifest["step_length_s"]
    assert manifest["vlp_begin_s"] == pytest.approx(120.0 + step_s, abs=1e-9)
    assert manifest["vlp_end_s"] == pytest.approx(121.0 + step_s, abs=1e-9)
    est = read_table(out, "estimates")
    assert est["time_s"].min() > 120.0 + step_s
    assert len(est) > 1000 and (est["reason"] == 0).sum() > 100
    assert check_run_folder(out) == {}


def test_build_most_needs_a_most_folder(tmp_path):
    one_line_error(cli("build-most", str(tmp_path), "--out", str(tmp_path / "o")), "not a MoST folder")
    if (MOST / "network.osm").is_file():
        r = cli("build-most", str(MOST), "--out", str(tmp_path / "o"), "--classes", "tram")
        one_line_error(r, "--classes tram")


def test_sumo_teleports_are_taken_from_sumos_own_lists(tmp_path):
    """A car stuck behind a stopped one is teleported by SUMO (waiting 3 s, at 9.7 s; beyond the
    end of its route, so it leaves): the run counts the teleport from SUMO's own lists, and its
    tables hold their invariants over it."""
    teleport_scenario(tmp_path)
    out = tmp_path / "run"
    r = cli("run", str(tmp_path / "t.sumocfg"), "--duration", "12", "--methods", "hybrid", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["teleports"] >= 1, manifest
    assert check_run_folder(out) == {}


def test_a_configuration_that_begins_late_counts_its_duration_from_there(tmp_path):
    """A .sumocfg beginning at 5 s (as one loading a saved state does), run without --begin:
    VLP starts at SUMO's first step and runs --duration from there."""
    net = Path(__file__).parent / "data" / "straight" / "straight.net.xml"
    (tmp_path / "l.rou.xml").write_text(
        '<routes><vType id="car" length="5" width="1.8" maxSpeed="10" sigma="0"/><route id="r" edges="road"/>'
        '<vehicle id="a" type="car" route="r" depart="5" departPos="40" departSpeed="10"/>'
        '<vehicle id="b" type="car" route="r" depart="5" departPos="20" departSpeed="10"/></routes>'
    )
    (tmp_path / "l.sumocfg").write_text(
        f'<configuration><input><net-file value="{net}"/><route-files value="l.rou.xml"/></input>'
        '<time><begin value="5"/><end value="60"/><step-length value="0.1"/></time></configuration>'
    )
    out = tmp_path / "run"
    r = cli("run", str(tmp_path / "l.sumocfg"), "--duration", "1", "--methods", "hybrid", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    assert "VLP from 5.0 s to 6.0 s" in r.stdout, r.stdout
    est = read_table(out, "estimates")
    assert est["time_s"].min() > 5.0 and est["time_s"].max() == pytest.approx(6.0, abs=1e-9)


@needs_most
def test_a_city_study_run_evaluating_its_relations_only_keeps_its_tables(most, tmp_path):
    """A study's bound run evaluates only the face pairs of each step's relations (junctions,
    oncoming and crossing traffic, motorcycles, pedestrians, heights): its tables equal, row
    for row, those of the same run evaluating every candidate pair, written to its folder and
    read back."""
    import pandas as pd

    from vvlp_sumo.study.execute import execute_run
    from vvlp_sumo.study.spec import RunSpec

    spec = RunSpec(scenario=str(most / "most_from_state.sumocfg"), begin_s=0.0, duration_s=3.0, seed=0,
                   penetration=1.0, demand=None, methods="all", preset="physics",
                   overrides={"measure.fidelity": "bound"})  # fmt: skip
    memory = execute_run(spec, str(tmp_path))
    folder = execute_run(spec, str(tmp_path), in_memory=False)
    assert memory["status"] == folder["status"] == "complete", (memory["error"], folder["error"])
    summary = memory["tables"]["summary"]
    assert summary["n"].sum() > 1000 and set(summary["relation"]) >= {"leader", "crossing", "oncoming"}
    for name, table in memory["tables"].items():
        pd.testing.assert_frame_equal(table, folder["tables"][name], obj=name)
