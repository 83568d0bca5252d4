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
  cargo build -q --profile "$profile" -p softstep-cli
  export SOFTSTEP_CLI="$root/target/$profile/softstep"
fi
"$python" -m pytest -q python/tests "$@"
