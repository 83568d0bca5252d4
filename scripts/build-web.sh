#!/usr/bin/env bash
# Builds the browser sandbox into web/dist: the engine as wasm (crates/softstep-wasm), bound by
# wasm-bindgen into web/src/wasm/pkg, then the TypeScript page with Vite.
# Installs what it needs when missing: the wasm32 target, wasm-bindgen-cli at the version the
# crate pins, and the page's npm packages (npm ci). Never uses Debian's binaryen (its wasm-opt
# corrupts wasm-bindgen output).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"

# The version pinned in crates/softstep-wasm/Cargo.toml (wasm-bindgen = "=X.Y.Z").
bindgen_version="$(sed -n 's/^wasm-bindgen = "=\([0-9.]*\)".*/\1/p' crates/softstep-wasm/Cargo.toml)"
[ -n "$bindgen_version" ] || { echo "build-web: cannot read the pinned wasm-bindgen version" >&2; exit 1; }

if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
  echo "build-web: installing the wasm32-unknown-unknown target"
  rustup target add wasm32-unknown-unknown
fi
export PATH="$HOME/.cargo/bin:$PATH"
if [ "$(wasm-bindgen --version 2>/dev/null || true)" != "wasm-bindgen $bindgen_version" ]; then
  echo "build-web: installing wasm-bindgen-cli $bindgen_version"
  # Only the wasm-bindgen command is used: without the default TLS feature (rustls and its
  # aws-lc C build, which only the test runner's downloads need), and built without LTO in
  # parallel codegen units, the install takes a fraction of the time on a fresh machine.
  CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 \
    cargo install wasm-bindgen-cli --version "$bindgen_version" --no-default-features
fi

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
if [ ! -d node_modules ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then
  echo "build-web: npm ci"
  npm ci --no-audit --no-fund
fi
echo "build-web: vite build"
npx --no-install tsc --noEmit
npx --no-install vite build --logLevel warn
echo "build-web: built $root/web/dist"
