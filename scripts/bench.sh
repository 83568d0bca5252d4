#!/usr/bin/env bash
# `make bench`: softstep's force kernel against the plain serial C reference
# (../shared/bench/ref_rk4.c: its jello lattice, softstep's lattice-20, RK4 at 1 ms, ks 500, kd 0.5, drag 0.04), side by side in one
# run. Each program runs ROUNDS times, alternating, and the best of each is compared (the machine
# may be busy with other work: the best run is the least disturbed one).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
ROUNDS="${ROUNDS:-5}"
N="${N:-20}"
STEPS="${STEPS:-200}"
ref_src="${REF_RK4:-$root/../shared/bench/ref_rk4.c}"
[ -f "$ref_src" ] || { echo "bench: no C reference at $ref_src (set REF_RK4)" >&2; exit 2; }
mkdir -p target/bench
cc -O3 -march=native -o target/bench/ref_rk4 "$ref_src" -lm
cargo build --release -q -p softstep-cli
best_c=0; best_rs=0; line_c=""; line_rs=""
for _ in $(seq "$ROUNDS"); do
  out_c=$(target/bench/ref_rk4 "$N" "$STEPS")
  c=$(echo "$out_c" | awk '{for (i = 1; i < NF; i++) if ($i == "spring_evals_per_s") print $(i + 1)}')
  out_rs=$(target/release/softstep bench --scene "lattice-$N" --integrator rk4 --steps "$STEPS" --threads 1 --json)
  rs=$(echo "$out_rs" | python3 -c 'import json, sys; print(json.load(sys.stdin)["spring_evals_per_second"])')
  if python3 -c "import sys; sys.exit(0 if $c > $best_c else 1)"; then best_c=$c; line_c=$out_c; fi
  if python3 -c "import sys; sys.exit(0 if $rs > $best_rs else 1)"; then best_rs=$rs; line_rs=$out_rs; fi
done
echo "C reference : $line_c"
echo "softstep    : $(echo "$line_rs" | python3 -c "
import json, sys
b = json.load(sys.stdin)
print('particles %d springs %d steps %d seconds %.4f spring_evals_per_s %.3e checksum %.9f sumsq %.9f kernel %s'
      % (b['particles'], b['springs'], b['steps'], b['seconds'], b['spring_evals_per_second'], b['checksum'], b['sumsq'], b['kernel']))")"
python3 -c "print(f'ratio softstep / C = {$best_rs / $best_c:.3f}  (best of $ROUNDS each, lattice-$N, RK4, 1 thread)')"
