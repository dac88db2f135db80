"""Every bad start, empty run and killed run ends cleanly (CLI subprocesses, real SUMO): a one-line
error with exit code 2, or a normal exit whose summary says why there is nothing; manifests say
what happened; nothing written is lost."""

import json
import signal
import subprocess
import time

import pandas as pd
import pytest
from cli_helpers import cli, one_line_error, spawn, wait_for_parts

from vvlp_sumo.recorder import read_run, read_table


def manifest(folder):
    return json.loads((folder / "manifest.json").read_text())


@pytest.mark.parametrize(
    "args,why",
    [
        (["highway", "--begin", "250", "--penetration", "0", "--duration", "0.5"], "no equipped vehicle"),
        (["lane_change", "--begin", "100", "--duration", "1"], "no vehicle was on the road"),
    ],
)
def test_an_empty_run_ends_normally_and_says_why(tmp_path, args, why):
    out = tmp_path / "empty"
    r = cli("run", *args, "--out", str(out), "--quiet")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert why in r.stdout and "nan" not in r.stdout.split("wall time")[1].split("\n")[0]
    assert manifest(out)["status"] == "complete"
    assert not list(out.glob("*.png"))  # no figures of nothing
    r = cli("report", str(out))
    assert r.returncode == 0 and why in r.stdout


def write_broken_scenarios(tmp):
    (tmp / "broken.sumocfg").write_text("<configuration><input><net-file value='x.net.xml'/></input")
    (tmp / "nonet.sumocfg").write_text(
        "<configuration><input><net-file value='missing.net.xml'/></input></configuration>"
    )


@pytest.mark.parametrize(
    "scenario,extra,needle",
    [
        ("{tmp}/broken.sumocfg", [], "SUMO failed to start"),
        ("{tmp}/nonet.sumocfg", [], "SUMO failed to start"),
        ("platoon", ["--demand-scale", "-1"], "SUMO failed to start"),
    ],
)
def test_a_failed_start_marks_the_run_failed_and_may_be_retried(tmp_path, scenario, extra, needle):
    write_broken_scenarios(tmp_path)
    out = tmp_path / "run"
    r = cli("run", scenario.format(tmp=tmp_path), *extra, "--out", str(out), "--duration", "1")
    one_line_error(r, needle)
    m = manifest(out)
    assert m["status"] == "failed" and needle in m["error"]
    r = cli("report", str(out))
    assert r.returncode == 0 and "the run failed" in r.stdout
    r = cli("run", "platoon", "--duration", "0.5", "--methods", "hybrid", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr  # the failed folder may be reused without --overwrite
    assert manifest(out)["status"] == "complete"


def test_out_must_be_a_new_or_empty_folder_or_a_run(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    one_line_error(cli("run", "platoon", "--out", str(afile)), "is a file")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    one_line_error(cli("run", "platoon", "--out", str(mine)), "not a vvlp-sumo run")
    assert (mine / "thesis.tex").read_text() == "precious" and not (mine / "manifest.json").exists()


@pytest.mark.parametrize(
    "args,needle",
    [
        (["run", "platoon", "--duration", "inf", "--out", "{tmp}/a"], "--duration inf"),
        (["run", "platoon", "--chunk-rows", "0", "--out", "{tmp}/b"], "--chunk-rows 0"),
        (["channel", "--csv", "/missing/dir/x.csv"], "--csv /missing/dir/x.csv"),
    ],
)
def test_impossible_options_are_one_line_errors(tmp_path, args, needle):
    one_line_error(cli(*[a.format(tmp=tmp_path) for a in args]), needle)


@pytest.mark.parametrize(
    "content,needle",
    [
        (b"\xff\xfe\x00 garbage", "unreadable manifest"),
        (b"{}", "schema_version"),
        (b"[1, 2, 3]", "expected a JSON object"),
    ],
)
@pytest.mark.parametrize("command", ["report", "resume"])
def test_report_and_resume_on_garbage_folders(tmp_path, content, needle, command):
    (tmp_path / "manifest.json").write_bytes(content)
    one_line_error(cli(command, str(tmp_path)), needle)


@pytest.mark.parametrize("command", ["report", "resume"])
def test_report_and_resume_on_a_corrupt_part(tmp_path, command):
    out = tmp_path / "run"
    assert cli("run", "platoon", "--duration", "1", "--methods", "hybrid", "--out", str(out), "--quiet").returncode == 0
    m = manifest(out)
    m["status"] = "interrupted"  # so that resume accepts it
    (out / "manifest.json").write_text(json.dumps(m))
    part = sorted((out / "estimates").glob("part-*.parquet"))[-1]
    part.write_bytes(b"PAR1 this is not parquet PAR1")
    one_line_error(cli(command, str(out)), part.name)


def test_sigterm_ends_a_run_like_ctrl_c_and_it_resumes(tmp_path):
    """SIGTERM mid-run: exit 130, the manifest says interrupted, the parts written are kept; the
    resumed run's tables equal, row for row, those of the same run done in one go."""
    # (30 s of 40-row parts: ~290 parts over ~2.4 s of the loop's wall time here, so that the
    # signal sent after the third lands mid-run also on a loaded machine; a 10 s run's ~0.8 s
    # loop let it land after the end, in the report, on a loaded CI machine)
    args = ["run", "platoon", "--duration", "30", "--methods", "hybrid,fused", "--chunk-rows", "40", "--quiet"]
    whole, out = tmp_path / "whole", tmp_path / "term"
    assert cli(*args, "--out", str(whole)).returncode == 0
    proc = spawn(*args, "--out", str(out), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_parts(out, 3, poll_s=0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err and "resume" in err, err
    m = manifest(out)
    assert m["status"] == "interrupted" and 0 < m["rows"]["estimates"] < manifest(whole)["rows"]["estimates"]
    r = cli("resume", str(out), "--quiet", timeout=300)
    assert r.returncode == 0 and manifest(out)["status"] == "complete", r.stderr
    keys = ["time_s", "ego", "target", "ego_face", "target_face", "method"]
    a, b = (read_table(d, "estimates").sort_values(keys).reset_index(drop=True) for d in (whole, out))
    pd.testing.assert_frame_equal(a, b)


def test_ctrl_c_during_the_warm_up_leaves_an_interrupted_run(tmp_path):
    out = tmp_path / "warm"
    proc = spawn(
        "run",
        "highway",
        "--begin",
        "3000",
        "--duration",
        "1",
        "--out",
        str(out),
        "--quiet",
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 60
    while time.time() < deadline and not (out / "manifest.json").exists():
        time.sleep(0.1)
    time.sleep(1.0)  # well inside the 3000 s warm-up
    proc.send_signal(signal.SIGINT)
    out_text, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err, err
    assert manifest(out)["status"] == "interrupted"
    assert "interrupted before any estimate" in out_text


def test_a_ctrl_c_that_a_library_re_raised_still_ends_the_run_as_interrupted(tmp_path, monkeypatch):
    """A SIGTERM that arrives while numba loads a compiled kernel comes out as a SystemError whose
    cause is the KeyboardInterrupt (seen once on a fresh clone): the run ends as interrupted, not
    failed."""
    from vvlp_sumo.config import preset
    from vvlp_sumo.cosim.plugin import VlpPlugin
    from vvlp_sumo.cosim.runner import SumoRun
    from vvlp_sumo.cosim.scenarios import resolve_scenario
    from vvlp_sumo.errors import interrupted
    from vvlp_sumo.positioning import get_methods

    def numba_like(*args, **kwargs):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as ctrl_c:
            raise SystemError("<function _numba_unpickle> returned a result with an exception set") from ctrl_c

    try:
        numba_like()
    except SystemError as exc:
        assert interrupted(exc) and not interrupted(SystemError("other"))
    monkeypatch.setattr(VlpPlugin, "estimate", numba_like)
    out = tmp_path / "run"
    run = SumoRun(resolve_scenario("platoon"), preset("physics"), get_methods("hybrid"), duration_s=1.0, out_dir=out)
    with pytest.raises(SystemError):
        with run:
            run.run()
    assert manifest(out)["status"] == "interrupted"


def test_runs_sharing_a_warm_cache_step_the_warm_up_once_and_equal_each_other(tmp_path):
    """run --warm-cache: the first run saves SUMO's state at --begin, the second loads it (and
    says so); both runs' estimates are equal row for row. Without --begin it is a one-line error."""
    cache = tmp_path / "warm"
    args = [
        "run",
        "platoon",
        "--begin",
        "5",
        "--duration",
        "1",
        "--methods",
        "hybrid",
        "--quiet",
        "--warm-cache",
        str(cache),
    ]
    first = cli(*args, "--out", str(tmp_path / "a"))
    second = cli(*args, "--out", str(tmp_path / "b"))
    assert first.returncode == 0 and "warm start: saved" in first.stderr, first.stderr
    assert second.returncode == 0 and "warm start: loaded" in second.stderr, second.stderr
    assert len(list(cache.glob("*.state.xml.gz"))) == 1
    a, b = (read_run(tmp_path / d).table("estimates") for d in ("a", "b"))
    assert len(a) > 0
    pd.testing.assert_frame_equal(a, b)
    # VLP begins after SUMO's first step from the loaded state (SUMO derives its poses again there)
    manifest = json.loads((tmp_path / "b" / "manifest.json").read_text())
    assert manifest["vlp_begin_s"] == pytest.approx(5.0 + manifest["step_length_s"], abs=1e-9)
    one_line_error(
        cli("run", "platoon", "--warm-cache", str(cache), "--out", str(tmp_path / "c")), "--warm-cache needs --begin"
    )
