"""Following pairs with a collision threat: time-to-collision over the recorded samples.

At every frame both agents of an ordered pair (ego, target) are present, the target's box centre
is put into the ego's frame (x forward along the ego's heading, y to its left). The target
follows-ahead of the ego when

- it is ahead: x > 0, with headings within ``MAX_HEADING_DIFF_RAD`` (same direction of travel);
- it reaches into the ego's lane corridor: |y| < lane_width / 2 + target width / 2 (a corridor
  one lane wide centred on the ego).

Its time-to-collision is the bumper-to-bumper gap x - (L_ego + L_target) / 2 divided by the
closing speed (the ego's velocity minus the target's, along the ego's heading) where that is
positive, infinite otherwise. A pair is a collision threat if its minimum TTC is below the
threshold; the pairs file then lists every frame at which the pair is a following pair.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: same direction of travel: headings within 45 degrees (ours: halfway to a crossing at 90 deg)
MAX_HEADING_DIFF_RAD = np.pi / 4
#: default lane width [m] of the corridor (a common urban/highway lane width, 3.5 m)
LANE_WIDTH_M = 3.5


def following_ttc(table: pd.DataFrame, lane_width_m: float = LANE_WIDTH_M) -> pd.DataFrame:
    """Rows (timestamp_ms, ego, target, ttc_s) of every frame at which target follows-ahead of
    ego (see module), for agents with lights."""
    t = table[table["lights"]]
    cols = ["timestamp_ms", "agent", "x_m", "y_m", "psi_rad", "vx_m_s", "vy_m_s", "length_m", "width_m"]
    m = t[cols].merge(t[cols], on="timestamp_ms", suffixes=("_e", "_t"))
    m = m[m["agent_e"] != m["agent_t"]]
    c, s = np.cos(m["psi_rad_e"].to_numpy()), np.sin(m["psi_rad_e"].to_numpy())
    dx, dy = (m["x_m_t"] - m["x_m_e"]).to_numpy(), (m["y_m_t"] - m["y_m_e"]).to_numpy()
    lon, lat = c * dx + s * dy, -s * dx + c * dy
    d_psi = np.abs(np.angle(np.exp(1j * (m["psi_rad_t"] - m["psi_rad_e"]).to_numpy())))
    ahead = (lon > 0) & (d_psi < MAX_HEADING_DIFF_RAD) & (np.abs(lat) < 0.5 * lane_width_m + 0.5 * m["width_m_t"])
    gap = lon - 0.5 * (m["length_m_e"] + m["length_m_t"]).to_numpy()
    closing = c * (m["vx_m_s_e"] - m["vx_m_s_t"]).to_numpy() + s * (m["vy_m_s_e"] - m["vy_m_s_t"]).to_numpy()
    with np.errstate(divide="ignore", invalid="ignore"):
        ttc = np.where(closing > 0, np.maximum(gap, 0.0) / closing, np.inf)
    out = pd.DataFrame({"timestamp_ms": m["timestamp_ms"], "ego": m["agent_e"], "target": m["agent_t"], "ttc_s": ttc})
    return out[ahead].sort_values(["timestamp_ms", "ego", "target"]).reset_index(drop=True)


def threat_pairs(table: pd.DataFrame, max_ttc_s: float, lane_width_m: float = LANE_WIDTH_M) -> pd.DataFrame:
    """The following rows (timestamp_ms, ego, target) of pairs whose minimum TTC < ``max_ttc_s``."""
    rows = following_ttc(table, lane_width_m)
    worst = rows.groupby(["ego", "target"])["ttc_s"].transform("min")
    return rows.loc[worst < max_ttc_s, ["timestamp_ms", "ego", "target"]].reset_index(drop=True)
