#!/usr/bin/env bash
# Builds the browser sandbox into web/dist: the engine as wasm (crates/softstep-wasm), bound by
# wasm-bindgen into web/src/wasm/pkg, then the TypeScript page with Vite.
# Installs what it needs when missing (scripts/web-tools.sh: the wasm32 target, wasm-bindgen-cli
# at the version the crate pins, the page's npm packages). Never uses Debian's binaryen (its wasm-opt
# corrupts wasm-bindgen output).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"

scripts/web-tools.sh
export PATH="$HOME/.cargo/bin:$PATH"

# WASM_PROFILE: release (the page as shipped: make demo, make bench-web) or ci (make test: the
# same bits, built in a fraction of the time, without LTO).
profile="${WASM_PROFILE:-release}"
echo "build-web: building the engine for wasm32 ($profile)"
cargo build --profile "$profile" -p softstep-wasm --target wasm32-unknown-unknown
pkg="web/src/wasm/pkg"
rm -rf "$pkg"
wasm-bindgen --target web --out-dir "$pkg" --out-name softstep \
  "target/wasm32-unknown-unknown/$profile/softstep_wasm.wasm"

cd web
echo "build-web: vite build"
npx --no-install tsc --noEmit
npx --no-install vite build --logLevel warn
echo "build-web: built $root/web/dist"
