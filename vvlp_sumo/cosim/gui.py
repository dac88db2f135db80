"""Watching VLP in sumo-gui: launch, pacing, a view that follows an ego, markers, a legend.

sumo-gui runs as its own process driven through TraCI (in-process libsumo GUI hung on close,
docs/cosim.md). What a user sees, per SUMO step:

- the view centred on the watched ego (``--gui-ego``; default the vehicle named ``ego``, else
  the first equipped vehicle with a target in view), zoomed so that it and its targets in view
  fill the view (at least +-15 m);
- for every pair of the watched ego and every method of the run, a filled disc at the estimate
  of the target's TX 1 in the method's colour (the figures' colours), and a line from it to the
  true light where the error exceeds 10 cm (the survey's cm-level criterion);
- the ego's usable field of view (bearing FoV, ``qrx.usable_fov_deg``, out to
  ``qrx.max_range_m``) of each face with a target in view, as an outline;
- a legend in the view's top-left corner: one coloured dot per method with its name and the
  ego's current error to its nearest target, updated every step.

Markers on the right step: TraCI acts at the start of a SUMO step, the GUI draws its end (SUMO's
simulation loop; SUMO issue 15752), so markers set after ``simulationStep`` would be drawn with
the next step's vehicles (25 m/s x 0.1 s = 2.5 m behind). With the GUI the runner therefore
moves the vehicles with ``simulation.executeMove()``, reads their poses, runs VLP and draws, and
only then finishes the step with ``simulationStep()``: the frame shows markers and vehicles of the
same instant (verified on screenshots, tests/test_gui.py), and the tables equal those of a run
without the GUI. A replay's vehicles (``moveToXY``) get their exact pose only at the step's end,
so mid-step their poses are taken from what the replay commanded (equal to SUMO's to ~1e-13 m);
their lane and leader columns, read mid-step, show a lane change one step late.
"""

from __future__ import annotations

import contextlib
import math
import os
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import VvlpError
from ..metrics import CM_LEVEL_M

VIEW = "View #0"
#: radius of an estimate's disc [m]: visible at the follow zoom (+-15 m on ~1000 px: 3 cm per
#: pixel, so ~16 px across), small against the 1.5 m light separation
MARKER_RADIUS_M = 0.25
#: smallest half-size of the view [m] (a 5 m car and a 10 m gap fill it), and the margin
#: around the ego and its targets' lights [m]
MIN_VIEW_HALF_M = 8.0
VIEW_MARGIN_M = 4.0
#: how long sumo-gui may take to accept the TraCI connection [s]
CONNECT_TIMEOUT_S = 30.0
#: TraCI layer above vehicles and roads for our shapes
LAYER = 100
TEXT_PARAM = "vvlp.text"
#: legend text size (sumo-gui's text size unit at non-constant size: a character is ~0.06 x size
#: m wide, measured on screenshots) and the legend's row pitch [m]
TEXT_SIZE = 6.0
CHAR_W_M = 0.06 * TEXT_SIZE
ROW_M = 0.9

#: sumo-gui settings: POIs show the text of their ``vvlp.text`` parameter (the legend)
SETTINGS_XML = f"""<viewsettings>
    <scheme name="vvlp-sumo">
        <vehicles vehicleQuality="2"
                  vehicleName_color="0,0,0"/>
        <pois poiTextParam="{TEXT_PARAM}" poiText_show="1" poiText_size="{TEXT_SIZE}" poiText_constantSize="0"
              poiText_color="0,0,0" poiText_bgColor="0,0,0,0" poi_exaggeration="1"/>
    </scheme>
    <delay value="0"/>
</viewsettings>
"""


@dataclass(frozen=True)
class GuiOptions:
    """How a ``--gui`` run is shown (see module)."""

    speed: float = 1.0  # x real time; math.inf: as fast as possible
    quit_at_end: bool = False  # close sumo-gui at the end (default: it stays open)
    ego: str | None = None  # the vehicle the view follows (None: see module)

    def __post_init__(self):
        if not self.speed > 0:
            raise VvlpError(f"--gui-speed {self.speed:g}: expected a positive factor of real time, or max")


def parse_speed(text: str) -> float:
    if text == "max":
        return math.inf
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not value > 0:
        raise VvlpError(f"--gui-speed {text}: expected a positive factor of real time (1 = real time) or max")
    return value


def rgba(colour) -> tuple[int, int, int, int]:
    return tuple(int(round(255 * c)) for c in colour[:3]) + (255,)


def launch(args: list[str], options: GuiOptions):
    """Start sumo-gui with ``args`` (binary first) and connect TraCI.
    A sumo-gui that exits before accepting the connection (no display, bad input) is a one-line
    error naming the display within ~a second. Returns (the traci module, the process)."""
    import sumolib
    import traci

    # one settings file for every run (same contents; sumo-gui reads it while loading, which may
    # be after TraCI connects, so it is not removed), replaced atomically
    settings = Path(tempfile.gettempdir()) / f"vvlp-sumo-gui-settings-{os.getuid()}.xml"
    tmp = settings.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(SETTINGS_XML)
    os.replace(tmp, settings)
    port = sumolib.miscutils.getFreeSocketPort()
    cmd = [*args, "--remote-port", str(port), "--gui-settings-file", str(settings), "--start", "true"]
    if options.quit_at_end:
        cmd += ["--quit-on-end", "true"]
    err = tempfile.TemporaryFile()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    while True:
        if proc.poll() is not None:
            err.seek(0)
            text = " ".join(ln.strip() for ln in err.read().decode(errors="replace").splitlines() if ln.strip())
            display = os.environ.get("DISPLAY", "")
            if "display" in text.lower():
                raise VvlpError(f"--gui: sumo-gui cannot open display {display!r} ({text}); run without --gui")
            raise VvlpError(f"--gui: sumo-gui exited (code {proc.returncode}) on display {display!r}: {text}")
        try:
            traci.init(port, numRetries=0, proc=proc)
            return traci, proc
        except Exception:  # not listening yet
            if time.monotonic() > deadline:
                proc.kill()
                raise VvlpError(
                    f"--gui: sumo-gui did not accept TraCI within {CONNECT_TIMEOUT_S:.0f} s "
                    f"(display {os.environ.get('DISPLAY', '')!r})"
                ) from None
            time.sleep(0.05)


def close_gui(api, proc: subprocess.Popen, keep_open: bool, quits: bool) -> None:
    """End TraCI. ``keep_open``: sumo-gui stays open until the user closes its window (this
    waits for that); else it is closed: it ``quits`` by itself (``--quit-on-end``, killed if
    not gone after 10 s) or is terminated."""
    import sys

    if keep_open:
        print("sumo-gui: the run has ended; close its window to finish (--gui-quit closes it)", file=sys.stderr)
        api.close()  # TraCI waits for the sumo-gui process
        return
    with contextlib.suppress(Exception):  # it may be gone already (the user closed it)
        api.close(wait=False)
    if not quits:
        proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()


class GuiView:
    """What a ``--gui`` run draws (see module); one per run."""

    def __init__(self, api, options: GuiOptions, method_names: list[str], cfg):
        from ..style import method_colours

        self.api, self.options = api, options
        self.colours = {m: rgba(c) for m, c in method_colours(method_names).items()}
        self.fov_rad = math.radians(cfg.qrx.usable_fov_deg)
        self.range_m = cfg.qrx.max_range_m
        self.ego: str | None = options.ego
        self._shapes: set[str] = set()
        self._half_m = MIN_VIEW_HALF_M
        self._wall0: float | None = None
        self._sim0 = 0.0
        self._methods = list(method_names)
        # the legend: a panel, per method a colour swatch and a text (placed at every step; the
        # text is centred on its POI, so it is centred in the panel's text column)
        for name in ["title", *method_names]:
            api.poi.add(f"legend:{name}", 0.0, 0.0, (0, 0, 0, 0), "vvlp.legend", LAYER + 2, width=0.01, height=0.01)
        self._legend_w_m = CHAR_W_M * (4 + max(len(self._text(m, 999.9)) for m in method_names))

    # ---------------------------------------------------------------- pacing
    def show(self, current: dict, history, t_s: float, finish_step) -> float:
        """Draw the latest instant's ``current`` pairs, pace to ``t_s``, then ``finish_step()``
        (SUMO's step ends after the markers are set: markers and vehicles of one instant);
        returns the wall seconds it took (drawing, pacing and the step's end: not VLP's time)."""
        t0 = time.perf_counter()
        self.draw(current, history, history.registry)
        self.pace(t_s)
        finish_step()
        return time.perf_counter() - t0

    def pace(self, t_s: float) -> None:
        """Sleep so that simulated time advances at ``speed`` x real time."""
        if math.isinf(self.options.speed):
            return
        now = time.perf_counter()
        if self._wall0 is None:
            self._wall0, self._sim0 = now, t_s
            return
        wait = self._wall0 + (t_s - self._sim0) / self.options.speed - now
        if wait > 0:
            time.sleep(wait)

    # ---------------------------------------------------------------- drawing
    def _poly(self, sid: str, shape: np.ndarray, colour, fill: bool, width: float = 0.05, layer: int = LAYER) -> None:
        pts = [(float(x), float(y)) for x, y in shape]
        if sid in self._shapes:
            self.api.polygon.setShape(sid, pts)
        else:
            self.api.polygon.add(sid, pts, colour, fill, "vvlp", layer, width)
        self._drawn.add(sid)

    def _pick_ego(self, current: dict, registry) -> int | None:
        if self.ego is None:
            if "ego" in registry.index:
                self.ego = "ego"
            elif current.get("fixes") and len(current["pairs"].ego):
                self.ego = registry.ids[int(current["pairs"].ego[0])]
            else:
                return None
            self.api.gui.trackVehicle(VIEW, "")  # our boundary, not SUMO's tracking
        return registry.index.get(self.ego)

    def draw(self, current: dict, history, registry) -> None:
        """One frame from the plugin's latest instant (``current``) and the pose history."""
        from ..geometry import TX_ORDER, face_normals, face_pitch_rad, face_to_world_xy, unit_xy

        api, self._drawn = self.api, set()
        ego = self._pick_ego(current, registry) if current else None
        t = current.get("time_s", math.nan)
        v = history.vehicles_at(np.array([t]), np.array([ego])) if ego is not None else None
        if v is not None and np.isfinite(v.x_m[0]):
            ps, fixes = current["pairs"], current.get("fixes", {})
            rows = np.flatnonzero(ps.ego == ego) if fixes else np.zeros(0, int)
            normals = face_normals(v)[0]  # (2 faces, 2)
            both = np.array([0, 1])
            faces = 0.5 * (unit_xy(v, both, both * 0) + unit_xy(v, both, both * 0 + 1))  # face centres
            ve = history.vehicles_at(np.full(rows.size, t), ps.ego[rows])
            vg = history.vehicles_at(np.full(rows.size, t), ps.target[rows])
            ef = ps.ego_face[rows]
            origin = unit_xy(ve, ef, np.zeros_like(ef))  # RX 1: the face frame's origin
            nrm = face_normals(ve)[np.arange(rows.size), ef]
            pitch = face_pitch_rad(ve)
            pitch = None if pitch is None else pitch[np.arange(rows.size), ef]
            truth = unit_xy(vg, ps.target_face[rows], np.full_like(ef, TX_ORDER[0]))  # TX 1, world
            self._follow(np.vstack([v.centre_xy(), faces, truth]))
            errors = {m: np.inf for m in self._methods}
            a = np.linspace(0, 2 * np.pi, 13)[:-1]
            circle = MARKER_RADIUS_M * np.column_stack([np.cos(a), np.sin(a)])
            for m, f in fixes.items():
                world = face_to_world_xy(np.column_stack([f.x_m[rows], f.y_m[rows]]), origin, nrm, pitch)
                for j, r in enumerate(rows):
                    p = world[j]
                    if not np.all(np.isfinite(p)):
                        continue
                    key = f"{m}:{registry.ids[ps.target[r]]}:{ps.ego_face[r]}{ps.target_face[r]}"
                    err = float(np.hypot(*(p - truth[j])))
                    errors[m] = min(errors[m], err)
                    self._poly(f"vlp:{key}", p + circle, self.colours[m], True)
                    if err > CM_LEVEL_M:
                        self._poly(f"vlp:{key}:line", np.array([p, truth[j]]), self.colours[m], False, 0.04)
            for f in sorted(set(ef.tolist())):
                base = math.atan2(normals[f][1], normals[f][0])
                ang = base + np.linspace(-self.fov_rad, self.fov_rad, 25)
                arc = faces[f] + self.range_m * np.column_stack([np.cos(ang), np.sin(ang)])
                self._poly(f"vlp:fov:{f}", np.vstack([faces[f], arc, faces[f]]), (255, 200, 0, 160), False, 0.08)
            self._legend(errors, t)
        for sid in self._shapes - self._drawn:
            api.polygon.remove(sid)
        self._shapes = self._drawn

    def _follow(self, points: np.ndarray) -> None:
        """Centre the view on ``points`` (the ego and its targets' lights) with a margin; its
        size grows at once and shrinks slowly (no jitter as targets come and go)."""
        lo, hi = points.min(0), points.max(0)
        centre, half = 0.5 * (lo + hi), max(MIN_VIEW_HALF_M, 0.5 * float(np.max(hi - lo)) + VIEW_MARGIN_M)
        self._half_m = half if half > self._half_m else max(half, self._half_m * 0.99)
        h = self._half_m
        self.api.gui.setBoundary(VIEW, centre[0] - h, centre[1] - h, centre[0] + h, centre[1] + h)

    @staticmethod
    def _text(method: str, error_m: float) -> str:
        return f"{method.replace('_', ' ')}: " + (f"{100 * error_m:.1f} cm" if np.isfinite(error_m) else "no fix")

    def _legend(self, errors: dict, t_s: float) -> None:
        """The panel in the view's top-left corner (the view as shown: its aspect ratio)."""
        api = self.api
        (left, _), (_, top) = api.gui.getBoundary(VIEW)
        swatch, width = ROW_M, self._legend_w_m
        x0, y0 = left + 0.5, top - 0.5
        n = len(self._methods) + 1
        x1, y1 = x0 + swatch + width, y0 - n * ROW_M - 0.3
        box = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        self._poly("legend:panel", box, (255, 255, 255, 230), True, 0.0, layer=LAYER + 1)
        centre_x = x0 + swatch + 0.5 * width
        rows = [("title", f"watching {self.ego}: t = {t_s:.2f} s")]
        rows += [(m, self._text(m, errors[m])) for m in self._methods]
        for i, (name, text) in enumerate(rows):
            y = y0 - (i + 1) * ROW_M
            api.poi.setPosition(f"legend:{name}", centre_x, y)
            api.poi.setParameter(f"legend:{name}", TEXT_PARAM, text)
            if name != "title":
                sq = np.array([[0.15, 0.1], [0.75, 0.1], [0.75, 0.7], [0.15, 0.7]]) * ROW_M
                self._poly(f"legend:{name}:swatch", sq + [x0, y], self.colours[name], True, 0.0, layer=LAYER + 2)
