"""Benchmark: pair-estimates per CPU-second for every positioning method (10 000 pairs).

Measurements come from the analytic fidelity (static parallel targets spread over the ES4 grid
with previous measurements for the running fixes). Baseline, measured in the same run: the
analytic measurement stage itself for the same pairs (4 links each); ratios say how much each
estimator costs relative to it.

    python bench/bench_positioning.py [--pairs 10000]
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import cpu_seconds

from vvlp_sumo.config import preset
from vvlp_sumo.positioning import METHODS, PairMeasurements
from vvlp_sumo.relative import static_pair_measurements


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=10_000)
    n = ap.parse_args().pairs
    rng = np.random.default_rng(0)
    tx1 = np.column_stack([rng.uniform(-2.2, 3.8, n), rng.uniform(3.0, 15.0, n), np.zeros(n)])
    tx = np.stack([tx1, tx1 + [1.5, 0.0, 0.0]], axis=1)
    cfg = preset("physics").replace({"daylight.condition": "indirect_sun"})
    measure = lambda: static_pair_measurements(tx, np.zeros(n), 1.6, cfg, 1, seed=1)
    base = cpu_seconds(measure, 3)
    m = measure()
    prev = static_pair_measurements(tx - [0.04, 0.0, 0.0], np.zeros(n), 1.6, cfg, 1, seed=2)
    pm = PairMeasurements(
        m.bearing_rad,
        m.bearing_std_rad,
        m.range_m,
        m.range_std_m,
        m.rx_separation_m,
        prev.bearing_rad,
        prev.range_m,
        np.full(n, 0.04),
        np.zeros(n),
    )
    print(f"baseline: analytic measurements of {n} pairs (4 links each): {n / base:.4g} pairs/CPU-s")
    print(f"{'method':22s} {'pair-estimates/CPU-s':>21s} {'x measurement baseline':>23s}")
    for name, est in METHODS.items():
        cost = cpu_seconds(lambda: est.estimate(pm))
        print(f"{name:22s} {n / cost:21.4g} {cost / base:23.3g}")
    total = cpu_seconds(lambda: [est.estimate(pm) for est in METHODS.values()], 3)
    print(f"{'all eight':22s} {n / total:21.4g} {total / base:23.3g}")


if __name__ == "__main__":
    main()
