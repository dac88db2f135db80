"""Link-budget table for ``vvlp-sumo channel``: one row per TX position x weather x daylight."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..channel import ChannelModel, facing_geometry, link_budget
from ..config import Config
from ..reasons import Reason

#: Columns of the link-budget table and their units (docs/channel.md).
COLUMNS = {
    "weather": "",
    "daylight": "",
    "x_m": "m",
    "y_m": "m",
    "z_m": "m",
    "distance_m": "m",
    "bearing_deg": "deg",
    "power_uw": "uW (all quadrants, after weather)",
    "power_a_uw": "uW",
    "power_b_uw": "uW",
    "power_c_uw": "uW",
    "power_d_uw": "uW",
    "sigma_sample_na": "nA per ADC sample, quadrant A",
    "sigma_band_na": "nA in B_eff, quadrant A",
    "snr_db": "dB in B_eff, summed quadrants",
    "delay_ns": "ns one-way",
    "reason": "",
}


def link_budget_table(cfg: Config, tx_xyz_m: np.ndarray, weathers: list[str], daylights: list[str]) -> pd.DataFrame:
    """Link budget of TXs facing the receiver squarely at ``tx_xyz_m`` (n, 3)."""
    model = ChannelModel.from_config(cfg)
    geom = facing_geometry(tx_xyz_m)
    parts = []
    for weather in weathers:
        for daylight in daylights:
            lb = link_budget(geom, model, weather, daylight)
            ok = lb.reason == Reason.OK
            parts.append(
                pd.DataFrame(
                    {
                        "weather": weather,
                        "daylight": daylight,
                        "x_m": geom.tx_xyz_m[:, 0],
                        "y_m": geom.tx_xyz_m[:, 1],
                        "z_m": geom.tx_xyz_m[:, 2],
                        "distance_m": lb.distance_m,
                        "bearing_deg": np.degrees(lb.bearing_rad),
                        "power_uw": np.where(ok, lb.power_w * 1e6, np.nan),
                        **{
                            f"power_{q}_uw": np.where(ok, lb.quadrant_power_w[:, i] * 1e6, np.nan)
                            for i, q in enumerate("abcd")
                        },
                        "sigma_sample_na": lb.noise_sigma_per_sample_a[:, 0] * 1e9,
                        "sigma_band_na": lb.noise_sigma_band_a[:, 0] * 1e9,
                        "snr_db": lb.snr_band_db,
                        "delay_ns": lb.delay_s * 1e9,
                        "reason": [Reason(r).name for r in lb.reason],
                    }
                )
            )
    return pd.concat(parts, ignore_index=True)[list(COLUMNS)]
