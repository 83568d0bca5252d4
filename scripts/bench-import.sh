#!/usr/bin/env bash
# `softstep import --connect k-nearest=12` on a point cloud of N vertices (default 10^6, points
# scattered uniformly in a 100 m cube from a fixed seed), timed end to end with the release
# build: reading the OBJ, the spatial index, validating, writing the scene JSON.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
n="${N:-1000000}"
k="${K:-12}"
out="target/bench-import"
mkdir -p "$out"
cargo build -q --release -p softstep-cli
python3 - "$n" "$out/cloud.obj" <<'PY'
import random, sys
n, path = int(sys.argv[1]), sys.argv[2]
rng = random.Random(1)
with open(path, "w") as f:
    f.write(f"# {n} scattered points\n")
    for _ in range(n):
        f.write(f"v {rng.uniform(-50, 50)!r} {rng.uniform(-50, 50)!r} {rng.uniform(-50, 50)!r}\n")
PY
start=$(date +%s.%N)
target/release/softstep import "$out/cloud.obj" --connect "k-nearest=$k" --out "$out/cloud.json"
end=$(date +%s.%N)
seconds=$(python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$start" "$end")
springs=$(python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print(len(s['particles']), 'particles,', len(s['springs']), 'springs')" "$out/cloud.json")
echo "bench-import: $n vertices, k-nearest=$k: $seconds s ($springs)"
