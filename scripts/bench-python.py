"""The Python package's performance figures (make bench-python), each measured here:

1. 10,000 runs of box-good for 1 s (euler at 0.01 s; the grid: 10,000 spring dampings) through
   `softstep sweep` (the CLI) and through `softstep.sweep` on local threads: the ratio of their
   wall times (the issue asks for Python within 1.2x of the CLI);
2. the same sweep on a Dask LocalCluster of 1 and of 2 single-threaded worker processes: the
   speed-up (asks >= 1.7x).

Each figure is the best of --repeat runs (default 3): the machine is shared, and the best run
is the one least disturbed. Prints one JSON object.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import softstep

ROOT = Path(__file__).resolve().parents[1]


def spec(n):
    return {
        "format": "softstep-sweep/1",
        "scenes": ["box-good"],
        "integrators": ["euler"],
        "steps": [0.01],
        "duration": 1.0,
        "overrides": {"springs.damping": {"linspace": [0.05, 0.15, n]}},
    }


def best(repeat, f):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--cli", default=os.environ.get("SOFTSTEP_CLI", str(ROOT / "target/release/softstep")))
    args = ap.parse_args()
    s = spec(args.cells)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "spec.json"
        path.write_text(json.dumps(s))
        out = Path(tmp) / "out.csv"
        cli = best(args.repeat, lambda: subprocess.run(
            [args.cli, "sweep", str(path), "--threads", str(args.threads), "--out", str(out)],
            check=True, capture_output=True))
        py = best(args.repeat, lambda: softstep.sweep(path, workers=args.threads, out=Path(tmp) / "py.csv"))
    result = {"cells": args.cells, "threads": args.threads, "cli_seconds": cli, "python_seconds": py,
              "python_over_cli": py / cli}
    from dask.distributed import Client, LocalCluster

    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as c:
            with Client(c) as client:
                softstep.sweep(spec(100), client=client)  # warm the workers (import, first parse)
                result[f"dask_{workers}_seconds"] = best(args.repeat, lambda: softstep.sweep(s, client=client))
    result["dask_speedup"] = result["dask_1_seconds"] / result["dask_2_seconds"]
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    sys.exit(main())
