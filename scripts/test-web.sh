#!/usr/bin/env bash
# The sandbox's browser tests (web/tests/sandbox.test.mjs, node's test runner): headless Debian
# Chromium driven by playwright-core against web/dist served on 127.0.0.1. Builds the page first
# (scripts/build-web.sh) and the native side of the determinism test. Installs Debian's chromium
# when it is missing. Screenshots go to target/web-tests/.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"

if [ ! -x /usr/bin/chromium ]; then
  echo "test-web: installing Debian's chromium"
  if [ "$(id -u)" != 0 ]; then SUDO=sudo; else SUDO=; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq chromium >/dev/null
fi

if [ "${SKIP_WEB_BUILD:-0}" != 1 ]; then
  # The tests check bits and behaviour, not speed: the quick-to-build ci profile serves them.
  WASM_PROFILE="${WASM_PROFILE:-ci}" scripts/build-web.sh
fi
echo "test-web: building the native side of the determinism test"
# The native side builds with the `ci` profile `make test` already built (optimised, no LTO): the
# determinism test compares bits, which do not depend on the optimisation settings. Built for the
# whole workspace with an example (so with the dev-dependencies' features), the engine has the
# features `cargo test --workspace` gave it and its compiled crates are reused (`-p` alone
# compiles it again: 3 minutes on 2 cores).
profile="${NATIVE_PROFILE:-ci}"
bins=(--example native_hash)
if [ -f crates/softstep-cli/Cargo.toml ] && [ -z "${SOFTSTEP_CLI:-}" ]; then
  echo "test-web: and the CLI, for the determinism test against \`softstep run --json\`"
  bins+=(--bin softstep)
  export SOFTSTEP_CLI="$root/target/$profile/softstep"
fi
cargo build --profile "$profile" --workspace "${bins[@]}"
export NATIVE_HASH="$root/target/$profile/examples/native_hash"

mkdir -p target/web-tests
cd web
node --test --test-concurrency=1 --test-reporter=spec tests/
