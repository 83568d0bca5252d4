#!/usr/bin/env bash
# The sandbox benchmark (not a timed test): jello-10 under RK4 at 10 steps per frame, measured in
# headless Chromium (ms of simulation per frame, frames per second with the software renderer)
# and natively on the same work; prints both and the wasm/native speed ratio; then cloth-32 drawn as
# its surface with the timeline recording (fps, ms a frame, the timeline's memory).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
if [ "${SKIP_WEB_BUILD:-0}" != 1 ]; then
  scripts/build-web.sh
fi
cargo build --release -p softstep-wasm --example native_bench
export NATIVE_BENCH="$root/target/release/examples/native_bench"
cd web
node tests/bench.mjs "$@"
