#!/usr/bin/env bash
# The Python package's tests (python/tests, pytest): builds the CLI the comparisons run
# (`softstep run/diagnose/sweep` against the package), builds the wheel and installs it into
# target/py-venv (scripts/build-python.sh, which installs the test requirements from PyPI on
# first use), then runs pytest: scenes, worlds, the laboratory, sweeps (threads, processes, a
# 2-worker Dask LocalCluster) and the stability-map notebook.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
profile="${NATIVE_PROFILE:-ci}"
engine_built=0
if [ -z "${SOFTSTEP_CLI:-}" ]; then
  # test-web's build: for the whole workspace and with an example (so with the dev-dependencies'
  # features), the engine as `cargo test --workspace` compiled it. `-p softstep-cli` alone
  # compiles it again: a minute and a half on 2 cores.
  cargo build -q --profile "$profile" --workspace --example native_hash --bin softstep
  export SOFTSTEP_CLI="$root/target/$profile/softstep"
  engine_built=1
fi
# The wheel's build (maturin builds crates/softstep-py alone) must find that engine compiled: it
# does while crates/softstep-py/Cargo.toml lists the workspace's features. A drift is named here
# instead of costing two minutes of every `make test` unseen.
stamp="$(mktemp)"
trap 'rm -f "$stamp"' EXIT
python="$(scripts/build-python.sh)"
if [ "$engine_built" = 1 ] && [ "${PY_PROFILE:-ci}" = "$profile" ] && [ -n "$(find "target/$profile/deps" -name 'libsoftstep-*.rlib' -newer "$stamp")" ]; then
  echo "test-python: the wheel's build compiled the engine again: crates/softstep-py/Cargo.toml no" >&2
  echo "  longer lists every feature the workspace turns on in a crate it shares with the engine." >&2
  echo "  Compare \`cargo +nightly build --workspace --profile ci --example native_hash --unit-graph -Z unstable-options\`" >&2
  echo "  with the same for \`--manifest-path crates/softstep-py/Cargo.toml --lib --features extension-module\`." >&2
  exit 1
fi
"$python" -m pytest -q python/tests "$@"
