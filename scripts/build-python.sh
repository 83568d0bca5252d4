#!/usr/bin/env bash
# Builds the softstep wheel (python/, maturin + PyO3, one abi3 wheel for CPython >= 3.9) with the
# `ci` profile and installs it, with what the Python tests need from PyPI, into the virtual
# environment target/py-venv (made on first use). Prints the venv's python.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
venv="${PY_VENV:-$root/target/py-venv}"
profile="${PY_PROFILE:-ci}"
scripts/py-env.sh
rm -rf target/wheels
(cd python && "$venv/bin/maturin" build -q --profile "$profile" --out "$root/target/wheels") >&2
"$venv/bin/pip" install -q --disable-pip-version-check --force-reinstall --no-deps target/wheels/softstep-*.whl >&2
echo "$venv/bin/python"
