"""One SUMO process for a run: libsumo in this process, or sumo-gui as its own process through
TraCI; started with one-line errors, stepped (the replay's vehicles moved first), closed.

libsumo holds global state: one simulation per process (never two at once, never in threads).
"""

from __future__ import annotations

import contextlib
import sys
import tempfile
from pathlib import Path

from ..errors import VvlpError
from .gui import GuiOptions, close_gui, launch
from .replay import Replay
from .sumo_output import redirected
from .sumo_programs import sumo_binary


class _Captured:
    text = ""


@contextlib.contextmanager
def _captured_stderr():
    """Capture what SUMO's C++ core writes to file descriptor 2 (it bypasses sys.stderr), so its
    messages can become part of our one-line error."""
    result = _Captured()
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        try:
            with redirected((2,), tmp):
                yield result
        finally:
            tmp.seek(0)
            result.text = tmp.read().decode(errors="replace")


class SumoSession:
    """SUMO on ``sumocfg`` with ``seed`` and extra ``sumo_args``; a ``replay``'s recorded vehicles
    come from its routes and move to their recorded poses before each step; ``gui``: sumo-gui
    shown so (None: no GUI). :attr:`api` is the SUMO API (``libsumo``, or ``traci``)."""

    def __init__(
        self,
        sumocfg: Path,
        seed: int,
        sumo_args: tuple[str, ...] = (),
        replay: Replay | None = None,
        gui: GuiOptions | None = None,
    ):
        self.sumocfg, self.seed, self.sumo_args = Path(sumocfg), seed, tuple(sumo_args)
        self.replay, self.gui = replay, gui
        self.api = None
        self._gui_proc = None
        #: SUMO's time [s] after the latest (possibly unfinished) step
        self.t_s = 0.0
        #: whether SUMO began from a saved state (``load-state``, from the .sumocfg or an argument)
        self.loaded_state = False

    def _arguments(self) -> list[str]:
        args = [
            sumo_binary("sumo-gui") if self.gui else "sumo",
            "-c",
            str(self.sumocfg),
            "--seed",
            str(self.seed),
            "--no-step-log",
            "true",
            "--duration-log.disable",
            "true",
            *self.sumo_args,
        ]
        if self.replay is not None:  # the recorded vehicles come from the replay, not as routes
            args += ["--route-files", self.replay.route_files]
        return args

    def open(self):
        """Start SUMO; returns its API. SUMO's loading warnings are passed on to stderr."""
        if not self.sumocfg.is_file():
            raise VvlpError(f"{self.sumocfg}: no such SUMO configuration file")
        args = self._arguments()
        if self.gui:
            # sumo-gui inside the process through libsumo is "highly experimental" (SUMO's Libsumo
            # page) and closing it hung here; TraCI runs sumo-gui as its own process instead
            api, self._gui_proc = launch(args, self.gui)
        else:
            import libsumo as api

            with _captured_stderr() as captured:
                try:
                    api.start(args)
                    failure = None
                except Exception as exc:  # libsumo raises its own exception types with SUMO's message
                    failure = str(exc).strip() or type(exc).__name__
            sumo_errors = [ln.strip() for ln in captured.text.splitlines() if ln.strip()]
            if failure is not None:
                details = " ".join(ln for ln in sumo_errors if ln.startswith("Error")) or failure
                raise VvlpError(f"{self.sumocfg}: SUMO failed to start: {details} ({failure})")
            if sumo_errors:  # warnings while loading: pass them on
                print("\n".join(sumo_errors), file=sys.stderr)
        self.api = api
        self.t_s = api.simulation.getTime()
        self.loaded_state = api.simulation.getOption("load-state") != ""
        return api

    def step(self, finish: bool = True) -> float:
        """One SUMO step (the replay's vehicles moved to their poses at its end first); returns
        SUMO's time after it. With the GUI and ``finish=False`` only up to the vehicles' move
        (``simulation.executeMove``), so that markers drawn now show with these poses (gui.py);
        :meth:`finish_step` ends it."""
        api = self.api
        try:
            if self.replay is not None:
                self.replay.before_step(api, api.simulation.getTime() + api.simulation.getDeltaT())
            if self.gui and not finish:
                # SUMO counts time in ms: the step's end time exactly as getTime() will return it
                end_ms = round(1000 * (api.simulation.getTime() + api.simulation.getDeltaT()))
                api.simulation.executeMove()
                self.t_s = end_ms / 1000.0
                return self.t_s
            api.simulationStep()
        except Exception as exc:
            raise VvlpError(f"SUMO: {str(exc).strip()}") from None
        self.t_s = api.simulation.getTime()
        return self.t_s

    def finish_step(self) -> None:
        """End a step begun with ``step(finish=False)``."""
        try:
            self.api.simulationStep()
        except Exception as exc:
            raise VvlpError(f"SUMO: {str(exc).strip()}") from None

    def traffic_left(self) -> bool:
        """Vehicles running or still to come (SUMO's own, and recorded ones of a replay)."""
        pending = self.replay is not None and self.replay.pending(self.t_s)
        return pending or self.api.simulation.getMinExpectedNumber() > 0

    def close(self, complete: bool = True) -> None:
        """Close SUMO (sumo-gui stays open after a ``complete`` run unless told to quit)."""
        if self.api is None:
            return
        if not self.gui:
            self.api.close()
        else:
            keep = complete and not self.gui.quit_at_end
            close_gui(self.api, self._gui_proc, keep_open=keep, quits=self.gui.quit_at_end)
        self.api = None
