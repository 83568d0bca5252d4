"""Shared fixtures: the CLI binary the comparisons run (``SOFTSTEP_CLI``, else target/ci/softstep)."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """Runs ``softstep ARGS…`` and returns its stdout (the binary ``make test`` built)."""
    binary = os.environ.get("SOFTSTEP_CLI") or str(ROOT / "target" / "ci" / "softstep")
    if not Path(binary).exists():
        pytest.skip(f"no softstep binary at {binary} (set SOFTSTEP_CLI)")

    def run(*args: str) -> str:
        return subprocess.run([binary, *args], check=False, capture_output=True, text=True).stdout

    return run
