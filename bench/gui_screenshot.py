"""The README's sumo-gui screenshot (docs/figures/gui_lane_change.png): lane_change with all
eight methods, the view following the ego, at t = 3.2 s.

    xvfb-run -a -s "-screen 0 1600x1200x24" python bench/gui_screenshot.py   (or on a desktop)
"""

from __future__ import annotations

import sys
from pathlib import Path

from vvlp_sumo.config import preset
from vvlp_sumo.cosim.gui import VIEW, GuiOptions
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.cosim.scenarios import resolve_scenario
from vvlp_sumo.positioning import get_methods

OUT = Path(__file__).resolve().parents[1] / "docs" / "figures" / "gui_lane_change.png"


def main(t_s: float = 3.2) -> int:
    run = SumoRun(
        resolve_scenario("lane_change"),
        preset("physics"),
        get_methods("all"),
        duration_s=t_s + 1.0,
        gui=GuiOptions(speed=float("inf"), quit_at_end=True),
        sumo_args=("--window-size", "1200,760"),
    )
    with run:
        while run.t_s < t_s - 0.1 - 1e-9:
            run.step()
        run.sumo.gui.screenshot(VIEW, str(OUT))  # written at the end of the next step
        run.step()
        run.step()
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
