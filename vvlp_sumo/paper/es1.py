"""ES1: auto-digital versus DFT-based direct range on a 1-20 m straight test track.

Survey Section IV, ES1: static target on the receiver axis (bearing 0), conditions clear night
and heavy rain with direct sun, 100 iterations per point. True ranges are multiples of the
auto-digital whole-sample step c / (2 f_e r) (2.997 cm) so that the technique has no systematic
quantisation error (the survey's arrangement 1), and each point uses one gate of N XOR pulses
(arrangement 2).

Under ``survey2023`` the experiment also applies the survey's ES1 set-up (SURVEY_PRESET.md,
ES1 note and item 10): the DFT uses the whole 10.5 ms window on one front-end channel carrying
the whole link power, with the signal shot term scaled by 0.01. Under ``physics`` the configured
measurement (10 ms window, sum of the four quadrants, Eq. 5 noise) is used as it is.

The auto-digital technique is always simulated at the flip-flop level (``waveform``); the DFT at
the configured fidelity.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..channel import ChannelModel, facing_geometry
from ..config import Config
from ..measure import link_signals, measure_links
from ..measure.autodigital import AutoDigitalParams, autodigital_range
from ..metrics import IterationMoments
from . import Experiment, chunk_sizes, write_table_and_figure
from .published import ES1_CONDITIONS, ES1_STD_M

CONDITIONS = (("clear", "night"), ("rain", "direct_sun"))


def es1_config(cfg: Config) -> Config:
    """The configuration ES1 runs with (survey2023: plus the survey's ES1 set-up)."""
    if cfg.preset != "survey2023":
        return cfg
    return cfg.replace(
        {
            "noise.signal_shot_scale": 0.01,
            "measure.range_input": "single_channel",
            "timing.window_mode": "fixed",
            "timing.window_s": 10.5e-3,
        },
        origin="ES1 set-up",
    )


def es1_ranges_m(cfg: Config) -> np.ndarray:
    """Track points: multiples of c / (2 f_e r) near 1, 2, ..., 20 m plus the survey's four."""
    step = AutoDigitalParams.from_config(cfg).sample_lattice_m * cfg.measure.autodigital_n
    targets = np.union1d(np.arange(1.0, 20.5, 1.0), list(ES1_STD_M))
    return np.unique(np.round(targets / step)) * step


def run_es1(cfg: Config, iterations: int = 100, seed: int = 0, progress=None) -> pd.DataFrame:
    """One row per technique x condition x range with the sampled and predicted stds."""
    cfg = es1_config(cfg)
    ranges = es1_ranges_m(cfg)
    rows = []
    root = np.random.SeedSequence(seed)
    for (weather, daylight), cond_seq in zip(CONDITIONS, root.spawn(len(CONDITIONS))):
        c = cfg.replace({"weather.condition": weather, "daylight.condition": daylight})
        model = ChannelModel.from_config(c)
        for d, point_seq in zip(ranges, cond_seq.spawn(len(ranges))):
            moments = {tech: (IterationMoments(), IterationMoments()) for tech in ("autodigital", "dft")}
            for k, n in enumerate(chunk_sizes(iterations)):  # one chunk of draws at a time
                # chunk 0 draws as an unchunked run did; chunk k > 0 from its own child seed
                seq = (
                    point_seq
                    if k == 0
                    else np.random.SeedSequence(point_seq.entropy, spawn_key=(*point_seq.spawn_key, 10**6 + k))
                )
                # one TX (SURVEY_PRESET.md 10: the noise variance has the link's own power only)
                sig = link_signals(facing_geometry(np.tile([0.0, d, 0.0], (n, 1))), None, model)
                rng_ad, rng_dft = (np.random.default_rng(s) for s in seq.spawn(2))
                ad, ad_std, _ = autodigital_range(sig, c, rng_ad, "waveform")
                dft = measure_links(sig, model, rng_dft)
                for tech, est, pred in (("autodigital", ad, ad_std), ("dft", dft.range_m, dft.range_std_m)):
                    moments[tech][0].add(est - d)
                    moments[tech][1].add(pred)
            for tech, (err, pred) in moments.items():
                rows.append(
                    {
                        "preset": cfg.preset,
                        "technique": tech,
                        "weather": weather,
                        "daylight": daylight,
                        "range_m": d,
                        "iterations": iterations,
                        "valid": int(err.count),
                        "std_m": float(err.std()),
                        "mean_error_m": float(err.mean),
                        "predicted_std_m": float(pred.mean),
                    }
                )
            if progress:
                progress(1)
    return pd.DataFrame(rows)


def compare_with_published(table: pd.DataFrame) -> pd.DataFrame:
    """Published ES1 stds next to ours at the survey's four ranges."""
    rows = []
    for d_pub, values in ES1_STD_M.items():
        for (tech, weather, daylight), pub in zip(ES1_CONDITIONS, values):
            sel = table[(table.technique == tech) & (table.weather == weather) & (table.daylight == daylight)]
            ours = sel.iloc[int(np.argmin(np.abs(sel.range_m - d_pub)))]
            rows.append(
                {
                    "range_m": d_pub,
                    "technique": tech,
                    "condition": f"{weather}, {daylight}",
                    "published_std_m": pub,
                    "ours_std_m": ours.std_m,
                    "ratio": ours.std_m / pub,
                }
            )
    return pd.DataFrame(rows)


def write_es1(out_dir: str | Path, table: pd.DataFrame) -> list[Path]:
    """CSV table, PNG figure and (survey2023) the comparison with the published numbers."""
    from ..report.es1_plot import plot_es1

    compare = compare_with_published(table) if table.preset.iloc[0] == "survey2023" else None
    paths = write_table_and_figure(out_dir, "es1", table, lambda t, p: plot_es1(t, p, compare))
    if compare is not None:
        paths.append(paths[0].with_name("es1_vs_published.csv"))
        compare.to_csv(paths[-1], index=False)
    return paths


def summary_es1(table: pd.DataFrame, cfg: Config, iterations: int) -> str:
    piv = table.pivot_table(index="range_m", columns=["technique", "weather"], values="std_m")
    return f"ES1 ({cfg.preset} preset, {iterations} iterations): std of ranging error [m]\n" + piv.to_string(
        float_format="{:.3g}".format
    )


EXPERIMENT = Experiment(
    name="es1",
    default_iterations=100,
    run=run_es1,
    write=write_es1,
    summary=summary_es1,
    steps=lambda cfg: len(CONDITIONS) * len(es1_ranges_m(es1_config(cfg))),
    unit="pt",
)
