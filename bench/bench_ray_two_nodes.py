"""A study on a Ray cluster of two nodes on this machine (a head and a second raylet, each
started with ``ray start``, 1 CPU each) against the local executor: the same aggregated tables,
and how the runs spread over the nodes.

    python bench/bench_ray_two_nodes.py [--study studies/example.toml] [--port 6390] [--out /tmp/ray2]

Stops every Ray runtime of this machine at its end (``ray stop``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]


def _ray(*args: str) -> None:
    subprocess.run([str(Path(sys.executable).with_name("ray")), *args], check=True, capture_output=True)


def _study(study: Path, out: Path, *extra: str) -> float:
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "vvlp_sumo", "study", "run", str(study), "--out", str(out), "--quiet", *extra]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=ROOT / "studies" / "example.toml")
    ap.add_argument("--port", type=int, default=6390)
    ap.add_argument("--out", type=Path, default=Path("/tmp/ray2"))
    a = ap.parse_args()
    address = f"127.0.0.1:{a.port}"
    ray_out, local_out = a.out / "ray", a.out / "local"
    shutil.rmtree(a.out, ignore_errors=True)  # (a study folder reuses its finished runs)
    _ray("stop")
    try:
        _ray("start", "--head", "--port", str(a.port), "--num-cpus", "1", "--include-dashboard", "false",
             "--disable-usage-stats")  # fmt: skip
        _ray("start", "--address", address, "--num-cpus", "1", "--disable-usage-stats")
        ray_s = _study(a.study, ray_out, "--executor", "ray", "--address", address)
    finally:
        _ray("stop")
    local_s = _study(a.study, local_out, "--processes", "2")
    nodes = Counter(json.loads(p.read_text()).get("node") for p in sorted((ray_out / "runs").glob("*/meta.json")))
    print(f"runs per Ray node: {dict((str(k)[:8], v) for k, v in nodes.items())}")
    print(f"study wall time: Ray, 2 nodes x 1 CPU {ray_s:.1f} s; local, 2 processes {local_s:.1f} s")
    same = True
    for path in sorted(local_out.glob("*.parquet")):
        mine, theirs = pd.read_parquet(ray_out / path.name), pd.read_parquet(path)
        try:
            pd.testing.assert_frame_equal(mine, theirs, check_exact=True)
            print(f"{path.name}: equal ({len(theirs)} rows)")
        except AssertionError as exc:
            same = False
            print(f"{path.name}: DIFFERS {str(exc).splitlines()[0]}")
    return 0 if same and len(nodes) == 2 else 1


if __name__ == "__main__":
    sys.exit(main())
