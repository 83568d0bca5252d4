#!/usr/bin/env bash
# Installs what building and testing softstep needs beyond Rust itself, each only when missing:
# Debian packages (fontconfig headers and a font for the figures' PNG text, chromium for the
# browser tests), python3-venv when Python cannot make a virtual environment, and the Rust
# components (rustfmt, clippy). The wasm target, wasm-bindgen-cli and the npm packages are
# installed by scripts/web-tools.sh, the Python venv's packages by scripts/py-env.sh.
set -euo pipefail

need=()
for pkg in pkg-config libfontconfig1-dev fonts-dejavu-core chromium; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "setup: installing ${need[*]}"
  if [ "$(id -u)" != 0 ]; then SUDO=sudo; else SUDO=; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
# The Python package's tests make a virtual environment (scripts/build-python.sh).
if ! python3 -c "import venv, ensurepip" >/dev/null 2>&1; then
  echo "setup: installing python3-venv"
  if [ "$(id -u)" != 0 ]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get install -y -qq python3-venv >/dev/null
fi
for component in rustfmt clippy; do
  rustup component list --installed 2>/dev/null | grep -q "^$component" || rustup component add "$component"
done
