"""Bad input and unwritable places, as a user meets them on the command line: each is a one-line
error (exit 2, no traceback) or an honest result; and a recording that starts late replays over
its recorded span with the importer's suggested command as it is printed."""

import csv
import os
import subprocess
from pathlib import Path

import pytest
from cli_helpers import cli, one_line_error

from vvlp_sumo.recorder import read_table

ROOT = Path(__file__).resolve().parents[1]
SYNTHETIC = ROOT / "tests" / "data" / "interaction" / "synthetic" / "vehicle_tracks_000.csv"
DEVKIT_MAP = ROOT / "tests" / "data" / "interaction" / "devkit" / "TestScenarioForScripts.osm"


@pytest.fixture
def read_only(tmp_path):
    """A folder nobody may write into: a read-only tmpfs for root (chmod does not stop root),
    a folder without write permission otherwise."""
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() == 0:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(ro)], capture_output=True)
        if r.returncode != 0:
            pytest.skip(f"root without permission to mount a read-only tmpfs: {r.stderr.decode().strip()}")
        yield ro
        subprocess.run(["umount", str(ro)], check=True)
    else:
        ro.chmod(0o555)
        yield ro
        ro.chmod(0o755)


def shifted_recording(tmp_path: Path, frames: int) -> Path:
    """The synthetic recording with every frame ``frames`` later (timestamp_ms = 100 frame_id)."""
    rows = list(csv.reader(SYNTHETIC.open()))
    fi, ti = rows[0].index("frame_id"), rows[0].index("timestamp_ms")
    out = tmp_path / "vehicle_tracks_late.csv"
    with out.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(rows[0])
        for r in rows[1:]:
            r[fi], r[ti] = str(int(r[fi]) + frames), str(int(r[ti]) + 100 * frames)
            w.writerow(r)
    return out


@pytest.mark.parametrize(
    "args",
    [
        ["run", "platoon", "--duration", "1", "--quiet", "--out", "{ro}/run"],
        ["import-interaction", str(SYNTHETIC), "--out", "{ro}/imp"],
        ["paper", "es1", "--iterations", "2", "--quiet", "--out", "{ro}/es1"],
        ["study", "run", "{study}", "--quiet", "--out", "{ro}/study"],
        ["channel", "--tx", "1,8", "--csv", "{ro}/lb.csv"],
    ],
    ids=["run", "import-interaction", "paper", "study", "channel"],
)
def test_an_unwritable_output_folder_is_a_one_line_error(tmp_path, read_only, args):
    study = tmp_path / "s.toml"
    study.write_text('[study]\nscenario = "platoon"\nduration_s = 1.0\nmethods = "hybrid"\n')
    r = cli(*(a.format(ro=read_only, study=study) for a in args), cwd=tmp_path)
    one_line_error(r, str(read_only))


def test_reports_of_unwritable_or_empty_folders(tmp_path, read_only):
    one_line_error(cli("report", str(read_only)), "not a vvlp-sumo run folder")
    one_line_error(cli("study", "report", str(read_only)), "not a study folder")


def test_trajectory_files_that_are_not_npz(tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    one_line_error(cli("paper", "es6", "--trajectory", str(empty), "--out", str(tmp_path / "o")), "empty file")
    r = cli("paper", "es6", "--trajectory", str(SYNTHETIC), "--out", str(tmp_path / "o"))
    one_line_error(r, "not an .npz archive")
    assert "pickle" not in r.stderr


def test_study_file_errors_name_the_file_once_and_the_config_key(tmp_path):
    bad_share = tmp_path / "share.toml"
    bad_share.write_text('[study]\nscenario = "platoon"\npenetration = 1.5\n')
    r = cli("study", "run", str(bad_share), "--out", str(tmp_path / "o"))
    one_line_error(r, "penetration = 1.5: expected a share in [0, 1]")
    assert r.stderr.count("share.toml") == 1, r.stderr
    bad_key = tmp_path / "key.toml"
    bad_key.write_text('[study]\nscenario = "platoon"\n[config]\nqrx.bogus = 1\n')
    r = cli("study", "run", str(bad_key), "--out", str(tmp_path / "o"))
    one_line_error(r, "key.toml: unknown key 'qrx.bogus'")
    assert "command line" not in r.stderr


def test_absurd_coordinates_and_a_map_elsewhere(tmp_path):
    rows = SYNTHETIC.read_text().splitlines()
    header, first = rows[0].split(","), rows[1].split(",")
    first[header.index("x")] = "1e302"
    absurd = tmp_path / "absurd.csv"
    absurd.write_text("\n".join([rows[0], ",".join(first), *rows[2:]]) + "\n")
    one_line_error(cli("import-interaction", str(absurd), "--out", str(tmp_path / "a")), "column x: '1e302' m")
    # the devkit map lies at x 1..101 m, the synthetic tracks at x ~1000 m
    r = cli("import-interaction", str(SYNTHETIC), "--map", str(DEVKIT_MAP), "--out", str(tmp_path / "m"))
    one_line_error(r, "no vehicle sample lies within")


def test_a_recording_that_starts_late_replays_over_its_recorded_span(tmp_path):
    """A recording whose first sample is at 42.2 s: the importer's printed command, run as it is
    printed (from the folder the import ran in), evaluates the recorded span and says so."""
    late = shifted_recording(tmp_path, 422 - 100)  # the synthetic file starts at frame 100
    r = cli("import-interaction", str(late), "--out", "imp", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "t = 42.2 .. " in r.stdout, r.stdout
    command = next(ln for ln in r.stdout.splitlines() if "run it:" in ln).split("run it:")[1].split()
    assert command[:2] == ["vvlp-sumo", "run"] and command[-2:] == ["--out", "RUN"]
    run = cli(*command[1:], "--quiet", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    est = read_table(tmp_path / "RUN", "estimates")
    assert len(est) > 0 and est["time_s"].min() >= 42.2 - 1e-9
    last = float(r.stdout.split("t = 42.2 .. ")[1].split()[0])
    assert est["time_s"].max() == pytest.approx(last, abs=0.1 + 1e-9)
    assert "(the recording's span)" in (tmp_path / "RUN" / "summary.md").read_text()


def test_tracks_partly_off_the_map_are_a_warning_with_their_share(tmp_path):
    devkit = DEVKIT_MAP.with_name("vehicle_tracks_000.csv")
    rows = list(csv.reader(devkit.open()))
    h = rows[0]
    first_track = rows[1][h.index("track_id")]
    for r in rows[1:]:
        if r[h.index("track_id")] == first_track:
            r[h.index("x")] = f"{float(r[h.index('x')]) + 1000.0:.3f}"  # one track 1 km east of the map
    moved = tmp_path / "vehicle_tracks_moved.csv"
    with moved.open("w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    share = 100 * sum(r[h.index("track_id")] == first_track for r in rows[1:]) / (len(rows) - 1)
    r = cli("import-interaction", str(moved), "--map", str(DEVKIT_MAP), "--out", str(tmp_path / "m"))
    assert r.returncode == 0, r.stderr
    warning = [ln for ln in r.stderr.splitlines() if "lie more than" in ln]
    assert len(warning) == 1 and f"{share:.1f} % of the vehicle samples" in warning[0], r.stderr
    clean = cli("import-interaction", str(devkit), "--map", str(DEVKIT_MAP), "--out", str(tmp_path / "c"))
    assert clean.returncode == 0 and "lie more than" not in clean.stderr, clean.stderr
