#!/usr/bin/env bash
# The Python package's tests (python/tests, pytest): builds the wheel and installs it into
# target/py-venv (scripts/build-python.sh, which installs the test requirements from PyPI on
# first use), builds the CLI the comparisons run (`softstep run/diagnose/sweep` against the
# package), then runs pytest: scenes, worlds, the laboratory, sweeps (threads, processes, a
# 2-worker Dask LocalCluster) and the stability-map notebook.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
python="$(scripts/build-python.sh)"
profile="${NATIVE_PROFILE:-ci}"
if [ -z "${SOFTSTEP_CLI:-}" ]; then
  # test-web's build: for the whole workspace and with an example (so with the dev-dependencies'
  # features), the engine as `cargo test --workspace` compiled it. `-p softstep-cli` alone
  # compiles it again: a minute and a half on 2 cores.
  cargo build -q --profile "$profile" --workspace --example native_hash --bin softstep
  export SOFTSTEP_CLI="$root/target/$profile/softstep"
fi
"$python" -m pytest -q python/tests "$@"
