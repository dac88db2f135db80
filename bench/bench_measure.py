"""Benchmark: link measurements per CPU-second at both fidelities (batch of 10 000 links).

Baseline, measured in the same run: the channel stage alone (link budget at the window's two
ends) for the same batch. Ratios say how many times the baseline's cost each fidelity adds.

    python bench/bench_measure.py [--links 10000]
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import cpu_seconds

from vvlp_sumo.channel import ChannelModel, LinkGeometry
from vvlp_sumo.config import preset
from vvlp_sumo.measure import link_signals, measure_links


def random_links(n: int, rng: np.random.Generator) -> tuple[LinkGeometry, LinkGeometry]:
    """TXs 2-20 m ahead within +-40 deg, facing back, moving 0.1 m over the window."""
    d = rng.uniform(2, 20, n)
    b = np.radians(rng.uniform(-40, 40, n))
    tx = np.column_stack([d * np.sin(b), d * np.cos(b), rng.uniform(0, 0.6, n)])
    bore = np.tile([0.0, -1.0], (n, 1))
    return LinkGeometry(tx, bore), LinkGeometry(tx + [0.0, 0.1, 0.0], bore)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, default=10_000)
    args = ap.parse_args()
    n = args.links
    rng = np.random.default_rng(0)
    g0, g1 = random_links(n, rng)
    rows = []
    for label, cfg, fidelity, n_links in (
        ("analytic, 10 ms window (physics)", preset("physics"), "analytic", n),
        (
            "waveform, 1 ms window (survey2023 timing)",
            preset("physics").replace({"timing.window_mode": "fixed", "timing.window_s": 1e-3}),
            "waveform",
            n,
        ),
        ("waveform, 10 ms window (physics)", preset("physics"), "waveform", max(1, n // 10)),
    ):
        model = ChannelModel.from_config(cfg)
        s0, s1 = (
            LinkGeometry(g0.tx_xyz_m[:n_links], g0.tx_boresight[:n_links]),
            LinkGeometry(g1.tx_xyz_m[:n_links], g1.tx_boresight[:n_links]),
        )
        base = cpu_seconds(lambda: link_signals(s0, s1, model))
        sig = link_signals(s0, s1, model)
        cost = cpu_seconds(
            lambda: measure_links(sig, model, np.random.default_rng(1), fidelity),
            repeat=3 if fidelity == "analytic" else 1,
        )
        rows.append((label, n_links, n_links / cost, cost / base))
    print(f"{'fidelity':45s} {'links':>7s} {'meas/CPU-s':>12s} {'x channel baseline':>19s}")
    for label, n_links, rate, ratio in rows:
        print(f"{label:45s} {n_links:7d} {rate:12.4g} {ratio:19.3g}")
    print(f"waveform(1 ms) / analytic cost per link: {rows[0][2] / rows[1][2]:.3g}")


if __name__ == "__main__":
    main()
