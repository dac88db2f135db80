"""Watching a run in sumo-gui (real sumo-gui on a virtual display, Xvfb): markers drawn with the
vehicles of their own instant (checked on the GUI's own screenshots), the legend, pacing options,
the same tables as without the GUI, and clear errors without a usable display."""

import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from cli_helpers import cli

from vvlp_sumo.recorder import read_table

XVFB = shutil.which("xvfb-run")
needs_xvfb = pytest.mark.skipif(XVFB is None, reason="no Xvfb (Debian package xvfb) to give sumo-gui a display")
#: a 24-bit screen: colours in screenshots are then exact enough to find vehicles and markers
SCREEN = ["xvfb-run", "-a", "-s", "-screen 0 1600x1200x24"]

SCRIPT = r"""
import json, sys
import numpy as np
from vvlp_sumo.config import preset
from vvlp_sumo.cosim.gui import GuiOptions, VIEW
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.cosim.scenarios import resolve_scenario
from vvlp_sumo.geometry import TX_ORDER, unit_xy
from vvlp_sumo.positioning import get_methods

out = sys.argv[1]
run = SumoRun(resolve_scenario("lane_change"), preset("physics"), get_methods("hybrid"), duration_s=6.0,
              gui=GuiOptions(speed=float("inf"), quit_at_end=True), sumo_args=("--window-size", "1200,900"))
run.start()
api = run.sumo
api.vehicle.setColor("ego", (255, 255, 0, 255))
api.vehicle.setColor("target", (0, 200, 0, 255))
shots = []
for k, t_shot in enumerate((2.0, 4.5)):
    while run.t_s < t_shot - 0.1 - 1e-9:
        run.step()
    api.gui.screenshot(VIEW, f"{out}/shot{k}.png")  # written when the next step ends: its frame
    run.step()
    (x0, y0), (x1, y1) = api.gui.getBoundary(VIEW)
    cur = run.plugin.current
    ps, fix = cur["pairs"], cur["fixes"]["hybrid"]
    i = int(np.flatnonzero((ps.ego == run.registry.index["ego"]) & (ps.ego_face == 0))[0])
    vg = run.history.vehicles_at(np.array([run.t_s]), np.array([ps.target[i]]))
    truth = unit_xy(vg, np.array([ps.target_face[i]]), np.array([TX_ORDER[0]]))[0]
    shots.append(dict(file=f"{out}/shot{k}.png", t=run.t_s, boundary=[x0, y0, x1, y1], truth=truth.tolist(),
                      heading=float(vg.angle_rad[0]), fix=[float(fix.x_m[i]), float(fix.y_m[i])]))
run.step()  # the second screenshot is written during this step's end
run.close()
print(json.dumps(shots))
"""


def _blob(img, rgb, tol=40):
    """(row, col) pixels of colour ``rgb`` (0-255) within ``tol`` per channel."""
    d = np.abs(img[..., :3].astype(int) - np.array(rgb)[None, None, :])
    return np.argwhere((d <= tol).all(-1))


def _to_world(px, boundary, shape):
    x0, y0, x1, y1 = boundary
    h, w = shape[:2]
    return np.column_stack([x0 + (px[:, 1] + 0.5) / w * (x1 - x0), y1 - (px[:, 0] + 0.5) / h * (y1 - y0)])


@needs_xvfb
def test_screenshots_markers_on_the_drawn_vehicles(tmp_path):
    import matplotlib.image as mpimg

    from vvlp_sumo.style import method_colours

    script = tmp_path / "shots.py"
    script.write_text(SCRIPT)
    cmd = [*SCREEN, sys.executable, str(script), str(tmp_path)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr[-3000:]
    shots = json.loads(r.stdout.strip().splitlines()[-1])
    hybrid = [round(255 * c) for c in method_colours(["hybrid"])["hybrid"][:3]]
    for shot in shots:
        img = (mpimg.imread(shot["file"]) * 255).round().astype(np.uint8)
        ego, target = _blob(img, (255, 255, 0), 60), _blob(img, (0, 200, 0), 60)
        # both vehicles in view, each a car-sized blob (~5 m x 1.8 m at ~25 px per m: thousands of px)
        assert len(ego) > 1000 and len(target) > 1000, (shot["t"], len(ego), len(target))
        # the target's left tail light as drawn: its body's rear edge along its heading, 0.15 m
        # in from its left side (the lights' inset, docs/cosim.md)
        body = _to_world(target, shot["boundary"], img.shape)
        a = shot["heading"]  # SUMO angle [rad], clockwise from north
        fwd, left = np.array([np.sin(a), np.cos(a)]), np.array([-np.cos(a), np.sin(a)])
        rear, side = (body @ fwd).min(), (body @ left).max()
        drawn_light = rear * fwd + (side - 0.15) * left
        # the simulation's own light agrees with the drawing (the view shows this instant's vehicles)
        assert np.hypot(*(drawn_light - shot["truth"])) < 0.3, (shot["t"], drawn_light, shot["truth"])
        # the hybrid marker: a disc in the method's colour, its centre within 0.3 m of the drawn
        # light (a step behind would be 25 m/s x 0.1 s = 2.5 m off)
        px = _blob(img, hybrid, 12)
        # the legend's swatch of the hybrid in the view's top-left corner
        assert ((px[:, 0] < img.shape[0] / 3) & (px[:, 1] < img.shape[1] / 4)).sum() > 50
        disc = _to_world(px, shot["boundary"], img.shape)
        near = disc[np.hypot(*(disc - drawn_light).T) < 2.0]
        assert len(near) > 50, (shot["t"], len(disc))
        assert np.hypot(*(near.mean(0) - drawn_light)) < 0.3, (shot["t"], near.mean(0), drawn_light)


@needs_xvfb
def test_gui_run_gives_the_same_tables(tmp_path):
    """A --gui run (paced as fast as possible, closed at the end) writes the tables a run without
    the GUI writes: the GUI only changes when the markers are drawn, not what is computed."""
    args = ["run", "lane_change", "--duration", "2", "--methods", "hybrid,fused", "--quiet"]
    r = subprocess.run(
        [
            *SCREEN,
            sys.executable,
            "-m",
            "vvlp_sumo",
            *args,
            "--gui",
            "--gui-speed",
            "max",
            "--gui-quit",
            "--out",
            str(tmp_path / "gui"),
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert cli(*args, "--out", str(tmp_path / "plain")).returncode == 0
    assert json.loads((tmp_path / "gui" / "manifest.json").read_text())["status"] == "complete"
    key = ["time_s", "ego", "target", "ego_face", "target_face", "method"]
    a, b = (read_table(tmp_path / d, "estimates").sort_values(key).reset_index(drop=True) for d in ("gui", "plain"))
    pd.testing.assert_frame_equal(a, b)


def test_unreachable_display_is_a_quick_one_line_error(tmp_path):
    out = tmp_path / "g"
    t0 = time.monotonic()
    r = cli("run", "lane_change", "--gui", "--out", str(out), env=dict(os.environ, DISPLAY=":4321"))
    took = time.monotonic() - t0
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "':4321'" in lines[0] and "display" in lines[0], r.stderr
    assert took < 20  # (TraCI's own retries took 63 s)
    assert json.loads((out / "manifest.json").read_text())["status"] == "failed"


def test_gui_without_display_and_gui_options_without_gui(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    r = cli("run", "lane_change", "--gui", "--out", str(tmp_path / "g"), env=env)
    assert r.returncode == 2 and "display" in r.stderr and "Traceback" not in r.stderr
    r = cli("run", "lane_change", "--gui-speed", "2", "--out", str(tmp_path / "h"))
    assert r.returncode == 2 and "need --gui" in r.stderr
    bad_speed = ["--gui", "--gui-speed", "0", "--out", str(tmp_path / "i")]
    r = cli("run", "lane_change", *bad_speed, env={**env, "DISPLAY": ":9"})
    assert r.returncode == 2 and "--gui-speed 0: expected a positive factor" in r.stderr
