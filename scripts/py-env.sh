#!/usr/bin/env bash
# Makes the virtual environment target/py-venv (PY_VENV) when missing and installs maturin and
# the Python tests' requirements from PyPI into it (again whenever python/requirements-test.txt
# changes). Called by scripts/build-python.sh.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
venv="${PY_VENV:-$root/target/py-venv}"
python="${PYTHON:-python3}"
if [ ! -x "$venv/bin/python" ]; then
  echo "py-env: making $venv" >&2
  "$python" -m venv "$venv"
fi
# Installed again whenever the requirements file changes (a stamp of its hash), so an existing
# venv gets a newly added test requirement instead of skipping its test.
stamp="$venv/.requirements-test.sha256"
want="$(sha256sum python/requirements-test.txt | cut -d' ' -f1)"
if ! "$venv/bin/python" -c "import maturin" 2>/dev/null || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "py-env: installing maturin and the test requirements from PyPI" >&2
  "$venv/bin/pip" install -q --disable-pip-version-check -r python/requirements-test.txt >&2
  echo "$want" > "$stamp"
fi
