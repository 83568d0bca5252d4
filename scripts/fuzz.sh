#!/usr/bin/env bash
# make fuzz: runs each cargo-fuzz target (fuzz/fuzz_targets: scene_json, obj_import, url_params,
# cli_numbers) for FUZZ_SECONDS (default 60) one after another, each corpus seeded from scenes/
# (fuzz/seeds.py). FUZZ_TARGETS picks some; FUZZ_JOBS runs that many in parallel; FUZZ_TIMEOUT
# (default 10 s) is how long one input may run before it counts as a hang.
#
# cargo-fuzz wants a nightly compiler for its -Z flags; here the stable toolchain is told to
# accept them (RUSTC_BOOTSTRAP=1), so no nightly is needed. libFuzzer's coverage comes from
# -Cpasses=sancov-module; no sanitizer (`--sanitizer none`): the code under test is safe Rust
# but for the AVX spring kernel, whose lanes the kernel tests check against the scalar loop, and
# ASan would halve the executions. A crash or hang leaves its input in fuzz/artifacts/TARGET/;
# each one found is kept as a regression test in the normal suite (*/tests/fuzz_found.rs).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
seconds="${FUZZ_SECONDS:-60}"
targets="${FUZZ_TARGETS:-scene_json obj_import url_params cli_numbers}"
jobs="${FUZZ_JOBS:-1}"
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
export RUSTC_BOOTSTRAP=1
corpus="target/fuzz-corpus"
python3 fuzz/seeds.py scenes "$corpus"
cargo fuzz build --fuzz-dir fuzz --sanitizer none
run() {
  local t="$1" rc=0
  mkdir -p "target/fuzz-logs"
  cargo fuzz run --fuzz-dir fuzz --sanitizer none "$t" "$corpus/$t" -- \
    -max_total_time="$seconds" -max_len=8192 -timeout="${FUZZ_TIMEOUT:-10}" -rss_limit_mb=4096 -print_final_stats=1 \
    >"target/fuzz-logs/$t.log" 2>&1 || rc=$?
  echo "fuzz $t: $(grep -E '^stat::number_of_executed_units' "target/fuzz-logs/$t.log" | awk '{print $2}') executions (run for at most ${seconds} s), exit $rc (log: target/fuzz-logs/$t.log)"
  return $rc
}
status=0
if [ "$jobs" -gt 1 ]; then
  pids=()
  for t in $targets; do
    run "$t" & pids+=($!)
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do sleep 1; done
  done
  for p in "${pids[@]}"; do wait "$p" || status=1; done
else
  for t in $targets; do run "$t" || status=1; done
fi
exit $status
