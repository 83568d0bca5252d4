#!/usr/bin/env bash
# Installs what building the browser sandbox needs, each only when missing: the wasm32 target,
# wasm-bindgen-cli at the version the crate pins, and the page's npm packages (npm ci). Called
# by scripts/build-web.sh.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"

# The version pinned in crates/softstep-wasm/Cargo.toml (wasm-bindgen = "=X.Y.Z").
bindgen_version="$(sed -n 's/^wasm-bindgen = "=\([0-9.]*\)".*/\1/p' crates/softstep-wasm/Cargo.toml)"
[ -n "$bindgen_version" ] || { echo "web-tools: cannot read the pinned wasm-bindgen version" >&2; exit 1; }

if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
  echo "web-tools: installing the wasm32-unknown-unknown target"
  rustup target add wasm32-unknown-unknown
fi
export PATH="$HOME/.cargo/bin:$PATH"
if [ "$(wasm-bindgen --version 2>/dev/null || true)" != "wasm-bindgen $bindgen_version" ]; then
  echo "web-tools: installing wasm-bindgen-cli $bindgen_version"
  # Only the wasm-bindgen command is used, without the default TLS feature (rustls and its
  # aws-lc C build serve only the test runner's downloads), and unoptimised (--debug): it
  # installs in 1m20 instead of 2m26 on 2 cores, binds the page's wasm in 1.1 s instead of
  # 0.2 s, and writes the same pkg byte for byte.
  cargo install wasm-bindgen-cli --version "$bindgen_version" --no-default-features --debug
fi

cd web
if [ ! -d node_modules ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then
  echo "web-tools: npm ci"
  npm ci --no-audit --no-fund
fi
