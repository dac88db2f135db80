"""Fleet studies: study files, content-derived run ids, the local and Ray executors
on the shipped example study, restart after a kill, and a failing run among good ones."""

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

import pandas as pd
import pytest
from cli_helpers import cli, one_line_error
from sumo_cases import teleport_scenario

from vvlp_sumo.study import driver
from vvlp_sumo.study.spec import load_study

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "studies" / "example.toml"


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


SMALL = """
[study]
scenario = "platoon"
duration_s = 2.0
methods = "hybrid"
[grid]
daylight = ["night", "indirect_sun", "direct_sun"]
"""


def test_grid_and_random_axes_expand_into_runs(tmp_path):
    study = load_study(
        write(
            tmp_path,
            """
[study]
scenario = "platoon"
[grid]
penetration = [0.5, 1.0]
[random]
samples = 3
seed = 4
day_on_share = { uniform = [0.0, 1.0] }
weather = { choice = ["rain", "fog"] }
""",
        )
    )
    assert len(study.runs) == 6  # each random sample with every grid point
    shares = sorted({r.overrides["lights.day_on_share"] for r in study.runs})
    assert len(shares) == 3 and all(0.0 <= s <= 1.0 for s in shares)
    assert {r.config().weather.condition for r in study.runs} <= {"rain", "fog"}
    assert len({r.run_id for r in study.runs}) == 6


def test_run_ids_follow_the_content_not_the_spelling(tmp_path):
    a = load_study(write(tmp_path, "[study]\nscenario='platoon'\n[grid]\ndaylight=['night']\nseed=[1]\n", "a.toml"))
    # the same content: axis order swapped, the daylight given as a config key, a default spelled out
    b = load_study(
        write(
            tmp_path,
            "[study]\nscenario='platoon'\nbegin_s=0.0\n[config]\ndaylight.condition='night'\n[grid]\nseed=[1]\n",
            "b.toml",
        )  # fmt: skip
    )
    c = load_study(write(tmp_path, "[study]\nscenario='platoon'\n[grid]\ndaylight=['night']\nseed=[2]\n", "c.toml"))
    assert a.runs[0].run_id == b.runs[0].run_id
    assert a.runs[0].run_id != c.runs[0].run_id
    # the scenario files' bytes, not their place: a copy is the same run, an edited copy another
    shipped = Path(a.runs[0].scenario)
    for name, text in (("same", shipped.read_text()), ("edited", shipped.read_text() + "<!-- edited -->\n")):
        for folder in ("routes", "networks"):
            (tmp_path / name / folder).mkdir(parents=True)
            for f in (shipped.parents[1] / folder).glob(shipped.stem + "*"):
                (tmp_path / name / folder / f.name).write_bytes(f.read_bytes())
        (tmp_path / name / "routes" / shipped.name).write_text(text)
    ids = {}
    for name in ("same", "edited"):
        path = tmp_path / name / "routes" / shipped.name
        study = write(tmp_path, f"[study]\nscenario='{path}'\n[grid]\ndaylight=['night']\nseed=[1]\n", f"{name}.toml")
        ids[name] = load_study(study).runs[0].run_id
    assert ids["same"] == a.runs[0].run_id
    assert ids["edited"] != a.runs[0].run_id


#: One scenario's inputs spelt three ways: with SUMO's sections; as SUMO also reads it (option
#: synonyms, no sections, the ``v`` attribute); and in a file SUMO rejects (an unknown option):
#: then the ``<input>`` sections as written
SCENARIO_CONFIGS = {
    "sections": '<configuration><input><net-file value="net.net.xml"/><route-files value="a.rou.xml,b.rou.xml"/>'
    '<additional-files value="poly.add.xml"/><load-state value="warm.state.xml"/></input></configuration>',
    "synonyms": '<configuration><n v="net.net.xml"/><routes value="a.rou.xml,b.rou.xml"/><a value="poly.add.xml"/>'
    '<load-state v="warm.state.xml"/></configuration>',
    "rejected": '<configuration><input><net-file value="net.net.xml"/><route-files value="a.rou.xml,b.rou.xml"/>'
    '<additional-files value="poly.add.xml"/><load-state value="warm.state.xml"/></input>'
    '<processing><no-such-option value="1"/></processing></configuration>',
}


@pytest.mark.parametrize("spelling", SCENARIO_CONFIGS)
def test_changing_any_input_file_behind_the_scenario_changes_the_run_id(tmp_path, spelling):
    """A .sumocfg naming a network, two route files (one including a third from a subfolder,
    ``<include href>``, which SUMO reads in its place), an additional file and a state to load,
    with a replay's recording beside it: editing any one of them (or the configuration) gives
    another run id; the untouched scenario keeps its id; a file it names that is missing counts
    too."""
    from vvlp_sumo.cosim.scenarios import scenario_input_files, sumo_options

    net = Path(__file__).parent / "data" / "straight" / "straight.net.xml"
    files = {
        "net.net.xml": net.read_text(),
        "a.rou.xml": '<routes><include href="inc/c.rou.xml"/></routes>',
        "inc/c.rou.xml": "<routes/>",
        "b.rou.xml": "<routes/>",
        "poly.add.xml": "<additional/>",
        "warm.state.xml": "<snapshot/>",
        "s.replay.parquet": "recorded",
    }
    (tmp_path / "inc").mkdir()
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "s.sumocfg").write_text(SCENARIO_CONFIGS[spelling])
    # (SUMO's own reading where it accepts the file)
    assert sumo_options(tmp_path / "s.sumocfg").normalised == (spelling != "rejected")
    named = {p.relative_to(tmp_path).as_posix() for p in scenario_input_files(tmp_path / "s.sumocfg")}
    assert named == {"s.sumocfg", *files}
    study = write(tmp_path, "[study]\nscenario='s.sumocfg'\n", "study.toml")

    def run_id():
        from vvlp_sumo.cosim import scenarios

        scenarios._DIGESTS.clear()  # (the cache keys on size and mtime: an edit within a tick keeps both)
        return load_study(study).runs[0].run_id

    base = run_id()
    assert run_id() == base
    for name in ["s.sumocfg", *files]:
        path = tmp_path / name
        original = path.read_bytes()
        path.write_bytes(original + b"<!-- edited -->")
        assert run_id() != base, name
        path.write_bytes(original)
        assert run_id() == base, name
    (tmp_path / "b.rou.xml").unlink()
    assert run_id() != base


def test_an_include_is_found_across_the_blocks_a_file_is_read_in(tmp_path):
    """Whether an input file includes another is read a block at a time: ``<include`` is found
    wherever it starts, also split over two blocks, in plain and gzipped files; absent, not."""
    import gzip

    from vvlp_sumo.cosim.scenarios import _holds

    needle = b"<include"
    for start in range(0, 2 * 16):
        data = b"x" * start + needle + b"y" * 5
        (tmp_path / "a.xml").write_bytes(data)
        (tmp_path / "a.xml.gz").write_bytes(gzip.compress(data))
        assert _holds(tmp_path / "a.xml", needle, block=16), start
        assert _holds(tmp_path / "a.xml.gz", needle, block=16), start
        assert not _holds(tmp_path / "a.xml", b"<includ_", block=16), start


@pytest.mark.parametrize(
    "text, end_s",
    [
        ('<configuration><time><end value="42"/></time></configuration>', 42.0),
        ('<configuration><end v="42"/></configuration>', 42.0),  # (SUMO's reading: no section, v)
        ('<configuration><time><end value="42"/></time><no-such-option value="1"/></configuration>', 42.0),
        ('<configuration><time><begin value="5"/></time></configuration>', None),
        ("<configuration>", None),  # (not XML)
    ],
)
def test_a_configurations_end_time_as_sumo_reads_it(tmp_path, text, end_s):
    """A controlled run's default span ends at the configuration's end time: read as SUMO reads
    it, also from a file SUMO rejects (the run then says why); none where it has none or is
    not XML."""
    from vvlp_sumo.cosim.scenarios import config_end_s

    (tmp_path / "s.sumocfg").write_text(text)
    assert config_end_s(tmp_path / "s.sumocfg") == end_s


@pytest.mark.parametrize(
    "text, message",
    [
        ("[study]\nscenario='platoon'\n[grid]\nspeed=[1]\n", "grid.speed: unknown axis"),
        ("[study]\nscenario='platoon'\n[grid]\npenetration=[1.5]\n", "penetration = 1.5: expected a share in [0, 1]"),
        ("[study]\nscenario='platoon'\n[grid]\n'qrx.max_rnage_m'=[1]\n", "unknown key 'qrx.max_rnage_m'"),
        ("[study]\nscenario='platoon'\n[config]\ntx.power_w=-1\n", "tx.power_w = -1.0 is out of range"),
        ("[study]\nscenario='nowhere'\n", "unknown scenario 'nowhere'"),
        ("[study]\nmethods='hybrid'\n", "study.scenario is missing"),
        ("[study]\nscenario='platoon'\nduraton_s=3\n", "study.duraton_s: unknown key"),
        ("[study]\nscenario='platoon'\n[random]\nsamples=2\nseed_x={uniform=[0,1]}\n", "random.seed_x: unknown axis"),
        ("[study]\nscenario='platoon'\n[random]\nsamples=2\nweather={normal=[0,1]}\n", "expected { uniform"),
        ("[study]\nscenario='platoon'\n[grid]\nseed=[1, 1]\n", "two runs with identical content"),
        ("[study\n", "not valid TOML"),
        ("[study]\nscenario='platoon'\nwarnings='foo<3'\n", "study.warnings = 'foo<3': unknown measure 'foo'"),
        ("[study]\nscenario='platoon'\nwarnings='ttc<-1'\n", "expected a positive threshold"),
        ("[study]\nscenario='platoon'\nwarnings=3\n", "study.warnings = 3: expected true or thresholds"),
        ("[study]\nscenario='platoon'\nwarnings=true\n[grid]\nfidelity=['bound']\n", "bound fidelity has no fixes"),
        ("[study]\nscenario='platoon'\nsource='radar'\n", "s.toml: source: needs control"),
        ("[study]\nscenario='platoon'\n[grid]\nsource_latency_s=[0.1]\n", "source_latency_s: needs control"),
        ("[study]\nscenario='platoon'\n[grid]\ncontrol=['acc:h=0']\n", "h must be positive"),
        ("[study]\nscenario='platoon'\ncontrol='acc'\n[grid]\nsource=['sonar']\n", "unknown source 'sonar'"),
        ("[study]\nscenario='platoon'\ncontrol='acc'\nmethods='hybrid'\nsource='vlp:fused'\n", "method of the run"),
        ("[study]\nscenario='platoon'\ncontrol='acc'\nsource_latency_s='1'\n", "expected a number"),
    ],
)
def test_bad_study_files_get_a_one_line_error(tmp_path, text, message):
    r = cli("study", "run", str(write(tmp_path, text)), "--out", str(tmp_path / "o"))
    one_line_error(r, message)
    assert "s.toml" in r.stderr


@pytest.fixture(scope="module")
def example_local(tmp_path_factory):
    out = tmp_path_factory.mktemp("example") / "local"
    r = cli("study", "run", str(EXAMPLE), "--out", str(out), "--processes", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    return out


def test_the_example_study_runs_end_to_end_locally(example_local):
    runs = pd.read_csv(example_local / "runs.csv")
    assert len(runs) == 6 and (runs["status"] == "complete").all()
    # each of the six runs on two workers had a process of its own (libsumo carries random-number
    # state over between the simulations of a process: docs/studies.md)
    metas = [driver.read_meta(example_local, run_id) for run_id in runs["run_id"]]
    assert [m["runs_before_in_process"] for m in metas] == [0] * 6
    # each run's record names its parameters (the spec's fields) once, its id beside them
    specs = {s.run_id: s for s in load_study(EXAMPLE).runs}
    assert [m["spec"] == json.loads(json.dumps(asdict(specs[m["run_id"]]), default=str)) for m in metas] == [True] * 6
    summary = pd.read_parquet(example_local / "availability.parquet")
    assert set(summary["relation"].astype(str)) >= {"leader", "follower", "adjacent"}
    # more equipped vehicles, more leaders in view (penetration^2 of the pairs)
    night = summary[(summary["daylight"] == "night") & (summary["relation"] == "leader")]
    by_p = night[night["method"] == "hybrid"].set_index("penetration")["in_view"]
    assert by_p[0.25] < by_p[0.5] < by_p[1.0]
    for name in ("summary.md", "availability_vs_penetration.png", "outage_cdf.png", "availability_map.png"):
        assert (example_local / name).is_file()
    assert (example_local / "availability_cells_highway.png").is_file()
    # the road classes (and the cells) partition each run's relation-instants
    keys = ["run_id", "relation", "method"]
    n = lambda t: t.astype({"relation": str, "method": str}).groupby(keys)["n"].sum()
    for name in ("road", "cells"):
        pd.testing.assert_series_equal(n(pd.read_parquet(example_local / driver.AGGREGATES[name])), n(summary))


def test_aggregated_outages_carry_their_runs_parameters_as_categories(example_local):
    """The aggregated outages (millions of spells on a city) hold each run's parameters as
    categories, not a value per row, and every run's own spells with its parameters."""
    tables = driver.aggregate(example_local, load_study(example_local / "study.toml"))
    outages = tables["outages"]
    assert isinstance(outages["run_id"].dtype, pd.CategoricalDtype)
    assert isinstance(outages["penetration"].dtype, pd.CategoricalDtype)
    runs = tables["runs"].set_index("run_id")
    for run_id, own in outages.groupby("run_id", observed=True):
        alone = pd.read_parquet(driver.run_dir(example_local, run_id) / "outages.parquet")
        assert len(own) == len(alone) > 0
        assert (own["penetration"].astype(float) == runs.loc[run_id, "penetration"]).all()
        pd.testing.assert_series_equal(own["duration_s"].reset_index(drop=True), alone["duration_s"], check_names=False)


def test_the_ray_executor_gives_identical_tables(example_local, tmp_path):
    out = tmp_path / "ray"
    r = cli("study", "run", str(EXAMPLE), "--out", str(out), "--executor", "ray", "--processes", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    for name in driver.AGGREGATES.values():
        assert (out / name).is_file() == (example_local / name).is_file()  # (warnings: a study with them)
        if (out / name).is_file():
            pd.testing.assert_frame_equal(pd.read_parquet(out / name), pd.read_parquet(example_local / name))
    assert (pd.read_csv(out / "runs.csv")["status"] == "complete").all()


def _study_cmd(study: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "vvlp_sumo", "study", "run", str(study), "--out", str(out), "--processes", "1"]


def _descendants(pid: int) -> set[int]:
    """Every living process below ``pid`` (from /proc: each process's parent id)."""
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    out, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - out
        out |= frontier
    return out


def _cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


#: a fast run and a slow one (the waveform fidelity: 2.3 s against the analytic run's 0.8 s
#: here), so that the study is killed between the two runs' ends (a study of three equal runs
#: at times finished all of them between two polls of its folder)
FAST_AND_SLOW = """
[study]
scenario = "platoon"
duration_s = 2.0
methods = "hybrid"
[grid]
fidelity = ["analytic", "waveform"]
"""


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to list the study's processes")
def test_a_killed_study_reruns_only_its_missing_runs(tmp_path):
    """SIGKILL on the study driver alone: its worker processes end with it (none left 10 s
    later); the half-done folder reports its finished run; a rerun runs only the missing one
    and its tables equal an uninterrupted study's."""
    study = write(tmp_path, FAST_AND_SLOW)
    out = tmp_path / "killed"
    cmd = _study_cmd(study, out)
    cmd[cmd.index("--processes") + 1] = "2"
    proc = subprocess.Popen(cmd + ["--quiet"], cwd=tmp_path, start_new_session=True, stderr=subprocess.DEVNULL)
    deadline = time.time() + 240
    while time.time() < deadline and len(list(out.glob("runs/*/meta.json"))) < 1:
        time.sleep(0.1)
    workers = _descendants(proc.pid)
    proc.send_signal(signal.SIGKILL)  # the driver only: a scheduler's kill, the OOM killer
    proc.wait()
    assert workers, "the study should have had worker processes"
    deadline = time.time() + 10
    while time.time() < deadline and any(_alive(p) for p in workers):
        time.sleep(0.2)
    left = [p for p in workers if _alive(p)]
    for p in left:  # (not to leave them to the rest of the suite)
        os.kill(p, signal.SIGKILL)
    assert not left, f"study processes still running 10 s after the driver was killed: {left}"
    finished = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("runs/*/meta.json")}
    assert len(finished) == 1, "the study should be killed part-way"
    report = cli("study", "report", str(out))
    assert report.returncode == 0, report.stderr
    assert "2 runs: 1 complete, 1 not finished" in report.stdout
    again = subprocess.run(_study_cmd(study, out), cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert "2 runs, 1 finished before, 1 to run" in again.stderr
    for run_id, mtime in finished.items():  # finished runs were not run again
        assert (out / "runs" / run_id / "meta.json").stat().st_mtime_ns == mtime
    fresh = tmp_path / "fresh"
    subprocess.run(_study_cmd(study, fresh) + ["--quiet"], cwd=tmp_path, check=True, timeout=300)
    for name in driver.AGGREGATES.values():
        assert (out / name).is_file() == (fresh / name).is_file()  # (warnings: a study with them)
        if (out / name).is_file():
            pd.testing.assert_frame_equal(pd.read_parquet(out / name), pd.read_parquet(fresh / name))


def test_a_failing_run_is_reported_and_the_others_complete(tmp_path):
    """One scenario SUMO rejects (a route over an edge the network lacks) beside a good one."""
    net = ROOT / "tests" / "data" / "straight" / "straight.net.xml"
    (tmp_path / "bad.rou.xml").write_text(
        '<routes><route id="r" edges="road nowhere"/><vehicle id="x" route="r" depart="0"/></routes>'
    )
    (tmp_path / "broken.sumocfg").write_text(
        f'<configuration><input><net-file value="{net}"/><route-files value="bad.rou.xml"/></input></configuration>'
    )
    study = write(
        tmp_path,
        '[study]\nduration_s = 2.0\nmethods = "hybrid"\n[grid]\nscenario = ["broken.sumocfg", "platoon"]\n',
    )
    out = tmp_path / "out"
    r = cli("study", "run", str(study), "--out", str(out), "--processes", "2", "--quiet")
    assert r.returncode == 1, r.stderr
    runs = pd.read_csv(out / "runs.csv").set_index("scenario")
    assert runs.loc["platoon", "status"] == "complete"
    assert runs.loc["broken", "status"] == "failed"
    assert "SUMO failed to start" in runs.loc["broken", "error"] and "nowhere" in runs.loc["broken", "error"]
    assert "failed: " in r.stdout and "nowhere" in r.stdout  # the report lists it with its error
    summary = pd.read_parquet(out / "availability.parquet")
    assert set(summary["scenario"]) == {"platoon"} and len(summary) > 0
    # a re-run retries the failed run only
    r = cli("study", "run", str(study), "--out", str(out), "--processes", "2")
    assert "2 runs, 1 finished before, 1 to run" in r.stderr


def test_the_report_keeps_every_varied_axis_apart(tmp_path):
    """A study over two VLP rates (a configuration axis) and two seeds: the report has one row
    per rate (the seeds pooled), not one row for both rates."""
    from vvlp_sumo.report.study_report import varied_axes

    study = write(
        tmp_path,
        '[study]\nscenario = "platoon"\nduration_s = 1.0\nmethods = "hybrid"\n'
        '[grid]\n"timing.vlp_rate_hz" = [50.0, 100.0]\nseed = [0, 1]\n',
    )
    out = tmp_path / "out"
    r = cli("study", "run", str(study), "--out", str(out), "--processes", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    summary = pd.read_parquet(out / "availability.parquet")
    assert varied_axes(summary) == ["axis.timing.vlp_rate_hz"]
    text = (out / "summary.md").read_text()
    table = text[text.index("```") : text.index("```", text.index("```") + 3)]
    leaders = [line.split() for line in table.splitlines() if line.strip().startswith("leader")]
    assert sorted(float(row[4]) for row in leaders) == [50.0, 100.0]


def test_sumos_own_output_goes_to_the_runs_log_not_the_terminal(tmp_path):
    """A scenario where SUMO warns (a stuck car teleported, as tests/test_real_networks.py's):
    the study's terminal shows none of SUMO's lines; the run's sumo.log has them."""
    teleport_scenario(tmp_path)
    study = write(tmp_path, '[study]\nscenario = "t.sumocfg"\nduration_s = 12.0\nmethods = "hybrid"\n')
    out = tmp_path / "out"
    r = cli("study", "run", str(study), "--out", str(out), "--processes", "1")
    assert r.returncode == 0, r.stderr
    assert "Teleporting" not in r.stdout + r.stderr and "Warning" not in r.stdout + r.stderr
    (log,) = (out / "runs").glob("*/sumo.log")
    assert "Teleporting vehicle 'stuck'" in log.read_text()


def test_runs_sharing_a_warm_up_run_it_once_and_equal_runs_warmed_separately(tmp_path):
    """Four runs of one scenario, seed and begin (a penetration axis): SUMO's warm-up runs once
    (one state, one run that made it), and every run's tables equal those of the same run warmed
    on its own (its own state saved and loaded)."""
    from vvlp_sumo.study.execute import execute_run

    study = write(
        tmp_path,
        '[study]\nscenario = "platoon"\nbegin_s = 5.0\nduration_s = 1.0\nmethods = "hybrid"\n'
        "[grid]\npenetration = [0.25, 0.5, 0.75, 1.0]\n",
    )
    out = tmp_path / "out"
    r = cli("study", "run", str(study), "--out", str(out), "--processes", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    assert len(list((out / "warm").glob("*.state.xml.gz"))) == 1
    metas = [driver.read_meta(out, s.run_id) for s in load_study(study).runs]
    assert sum(m["warmed"] for m in metas) == 1 and len({m["warm_state"] for m in metas}) == 1
    for spec in load_study(study).runs:
        alone = execute_run(spec, str(tmp_path))  # its own warm-up, in this process
        assert alone["status"] == "complete" and alone["warmed"]
        for name, table in alone["tables"].items():
            pd.testing.assert_frame_equal(pd.read_parquet(driver.run_dir(out, spec.run_id) / f"{name}.parquet"), table)


def test_warm_states_made_one_after_another_in_one_process_are_equal(tmp_path):
    """libsumo counts its route handler's random draws across the simulations of one process, and
    a state records that count (docs/studies.md): the same warm-up made three times in this
    process (after whatever it simulated before) saves the same state, all but its creation
    time, so a study worker's second run gets the traffic of its first."""
    import gzip

    from vvlp_sumo.cosim.warm_start import warm_state

    scenario = str(ROOT / "routes" / "highway.sumocfg")
    states = []
    for i in range(3):
        path, made = warm_state(scenario, 3, (), 60.0, tmp_path / f"w{i}")
        assert made
        text = gzip.open(path).read().decode()
        states.append([line for line in text.splitlines() if "generated on" not in line])
    assert 'routeHandler="' in "\n".join(states[0])
    assert states[1] == states[0] and states[2] == states[0]


@pytest.mark.parametrize("fidelity,sample_s", [("analytic", 0.0), ("bound", 0.0), ("bound", 0.5)])
def test_a_study_runs_tables_from_memory_equal_those_read_back_from_its_folder(tmp_path, fidelity, sample_s):
    """A study's run keeps its availability inputs in memory (the relations, the estimates at
    their instants) instead of writing parts and reading them back: its tables equal, row for
    row, those of the same run written to its folder and read back. 2 s
    of the highway: at the analytic fidelity ten VLP instants per SUMO step, one of them
    sampled; at the bound fidelity only the sampled one, also every 0.5 s (the outages in
    that unit)."""
    from vvlp_sumo.study.execute import execute_run

    study = write(
        tmp_path,
        '[study]\nscenario = "highway"\nbegin_s = 60.0\nduration_s = 2.0\nmethods = "all"\n'
        f'[config]\nmeasure.fidelity = "{fidelity}"\ndaylight.condition = "indirect_sun"\n'
        f"measure.bound_sample_interval_s = {sample_s}\n",
    )
    (spec,) = load_study(study).runs
    warm = tmp_path / "warm"
    warm.mkdir()
    memory = execute_run(spec, str(tmp_path), str(warm))
    folder = execute_run(spec, str(tmp_path), str(warm), in_memory=False)
    assert memory["status"] == folder["status"] == "complete", (memory["error"], folder["error"])
    assert set(folder["tables"]) == set(memory["tables"])
    assert memory["tables"]["summary"]["n"].sum() > 200
    outages = memory["tables"]["outages"]
    assert (outages["duration_s"] > (sample_s or 0.1) + 1e-9).any()  # (spells of several instants)
    for name, table in memory["tables"].items():
        pd.testing.assert_frame_equal(table, folder["tables"][name], obj=name)


def test_a_run_of_a_scenario_that_begins_later_counts_its_own_span(tmp_path):
    """A scenario whose .sumocfg begins at 30 s (as one that loads a saved state does), studied
    for 1 s from its start: the run's simulated span is 1 s (within a step), not the time since
    0."""
    from vvlp_sumo.study.execute import execute_run

    routes = ROOT / "routes"
    text = (routes / "highway.sumocfg").read_text().replace('<begin value="0"/>', '<begin value="30"/>')
    text = text.replace("../networks/", f"{ROOT}/networks/").replace('"highway.rou.xml"', f'"{routes}/highway.rou.xml"')
    (tmp_path / "late.sumocfg").write_text(text)
    study = write(tmp_path, '[study]\nscenario = "late.sumocfg"\nduration_s = 1.0\nmethods = "hybrid"\n')
    (spec,) = load_study(study).runs
    result = execute_run(spec, str(tmp_path))
    assert result["status"] == "complete", result["error"]
    assert result["vehicle_s"] > 0 and result["sim_s"] == pytest.approx(1.0, abs=0.1 + 1e-9)


def test_a_study_with_warnings_reports_them_per_condition(tmp_path):
    """study.warnings: each run's warnings table (one row per threshold and method), aggregated
    with the run's parameters into warnings.parquet and reported per varied axis; the thresholds
    are part of the run id."""
    text = (
        '[study]\nscenario = "merge_braking"\nduration_s = 13.0\nmethods = "hybrid,fused_tracked"\n'
        'warnings = "ttc<3.0"\n[grid]\ndaylight = ["night", "direct_sun"]\n'
    )
    study = write(tmp_path, text)
    plain = load_study(write(tmp_path, text.replace('warnings = "ttc<3.0"\n', ""), "plain.toml"))
    with_warnings = load_study(study)
    assert [r.run_id for r in plain.runs] != [r.run_id for r in with_warnings.runs]
    out = tmp_path / "out"
    r = cli("study", "run", str(study), "--out", str(out), "--quiet", timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    table = pd.read_parquet(out / "warnings.parquet")
    relations = sorted(set(table["relation"]))
    assert "leader" in relations and len(table) == 2 * 2 * len(relations)  # runs x methods x relations
    leaders = table[table["relation"] == "leader"]
    assert set(table["daylight"]) == {"night", "direct_sun"} and (leaders["true_episodes"] >= 1).all()
    assert (table["detected"] + table["missed"] == table["true_episodes"]).all()
    assert "Collision warnings per relation" in (out / "summary.md").read_text()


@pytest.mark.parametrize("path", sorted((ROOT / "studies").glob("*.toml")), ids=lambda p: p.name)
def test_every_shipped_study_file_is_valid(path):
    """Each study file in studies/ resolves every run (configuration, scenario, methods, control
    loop) before anything runs."""
    assert load_study(path).runs


TWO_SHORT_RUNS = """
[study]
scenario = "platoon"
duration_s = 2.0
methods = "hybrid"
[grid]
seed = [0, 1]
"""


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to list the study's processes")
def test_a_study_leaves_no_process_and_its_workers_cpu_is_its_own(tmp_path):
    """run_study in this process: once it returns no process of it is left (the forkserver its
    workers came from has ended), and the workers' CPU time counts as this process's children's
    (waited for through the server): at least what the runs counted as their own (``cpu_s``, in
    runs.csv), within the clocks' resolution of 0.01 s per run. No share of wall time is
    asserted: on a shared machine a run may get any share of a core."""
    import resource

    def children_cpu_s() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    before = children_cpu_s()
    _, results = driver.run_study(write(tmp_path, TWO_SHORT_RUNS), tmp_path / "out", processes=2, quiet=True)
    assert [r["status"] for r in results] == ["complete", "complete"]
    # (multiprocessing's resource tracker lives as long as this interpreter, whatever it ran)
    left = [p for p in _descendants(os.getpid()) if b"resource_tracker" not in _cmdline(p)]
    assert not left, "a process of the study outlived it"
    children = children_cpu_s() - before
    runs = pd.read_csv(tmp_path / "out" / "runs.csv")
    assert runs["cpu_s"].sum() == pytest.approx(sum(r["cpu_s"] for r in results))
    resolution_s = 0.01 * len(runs)
    # the runs' own CPU time is well above the resolution, so the comparison below can fail
    assert runs["cpu_s"].sum() > 2 * resolution_s
    assert runs["cpu_s"].sum() <= children + resolution_s
