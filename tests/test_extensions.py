"""A positioning method from a package of one's own, found through its entry point
(``vvlp_sumo.methods``) by ``run``, a study and ``resume``, without editing vvlp-sumo.

The package is a real distribution on the subprocesses' ``PYTHONPATH``: a module and a
``.dist-info`` folder with its ``entry_points.txt``, as ``pip install`` would leave them
(importlib.metadata finds distributions on sys.path)."""

import json
import os
import signal
import subprocess
import sys

import pandas as pd
import pytest
from cli_helpers import cli, one_line_error, spawn, wait_for_parts

from vvlp_sumo.recorder import read_table

#: the method: the survey's hybrid under another name (so its rows can be checked against the
#: hybrid's of the same run, noise and all)
MODULE = """
from vvlp_sumo.positioning.classical_direct import Hybrid


class MyHybrid(Hybrid):
    name = "my_hybrid"
    reference = "a package of one's own (test)"
"""


@pytest.fixture(scope="module")
def plugin_env(tmp_path_factory):
    site = tmp_path_factory.mktemp("site")
    (site / "my_vlp_method.py").write_text(MODULE)
    info = site / "my_vlp_method-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-vlp-method\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[vvlp_sumo.methods]\nmy_hybrid = my_vlp_method:MyHybrid\n")
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}


def _same_as_hybrid(est: pd.DataFrame) -> None:
    keys = ["time_s", "ego", "target", "ego_face", "target_face"]
    mine = est[est.method.astype(str) == "my_hybrid"].drop(columns="method").sort_values(keys).reset_index(drop=True)
    ref = est[est.method.astype(str) == "hybrid"].drop(columns="method").sort_values(keys).reset_index(drop=True)
    assert len(mine) > 0
    pd.testing.assert_frame_equal(mine, ref)


def test_an_installed_method_runs_and_resumes(plugin_env, tmp_path):
    """run --methods names it; a run interrupted by SIGTERM resumes with it (its manifest names
    it, resume finds it again); without the package it is a one-line error naming the known ones."""
    args = ["run", "platoon", "--duration", "3", "--methods", "hybrid,my_hybrid", "--chunk-rows", "40", "--quiet"]
    out = tmp_path / "run"
    proc = spawn(*args, "--out", str(out), env=plugin_env, stderr=subprocess.PIPE, text=True)
    wait_for_parts(out, 3, poll_s=0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    r = cli("resume", str(out), "--quiet", env=plugin_env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "manifest.json").read_text())["methods"] == ["hybrid", "my_hybrid"]
    _same_as_hybrid(read_table(out, "estimates"))
    one_line_error(cli(*args, "--out", str(tmp_path / "none")), "unknown method(s) my_hybrid")


def test_an_installed_method_runs_in_a_study(plugin_env, tmp_path):
    study = tmp_path / "s.toml"
    study.write_text('[study]\nscenario = "platoon"\nduration_s = 1.0\nmethods = "hybrid,my_hybrid"\n')
    out = tmp_path / "study"
    r = cli("study", "run", str(study), "--out", str(out), "--processes", "1", "--quiet", env=plugin_env)
    assert r.returncode == 0, r.stderr
    summary = pd.read_parquet(out / "availability.parquet")
    rows = {m: g.drop(columns="method").reset_index(drop=True) for m, g in summary.groupby("method", observed=True)}
    pd.testing.assert_frame_equal(rows["my_hybrid"], rows["hybrid"])


def test_all_means_the_built_in_methods(plugin_env):
    code = "from vvlp_sumo.positioning import get_methods; print(','.join(m.name for m in get_methods('all')))"
    r = subprocess.run([sys.executable, "-c", code], env=plugin_env, capture_output=True, text=True)
    assert r.returncode == 0 and "my_hybrid" not in r.stdout and "fused" in r.stdout, r.stderr
