"""Shared fixtures: the repository root and the `tprf` command line the API is checked against.

The CLI is `$TPRF_CLI`, or `target/release/tprf` in the repository (`.ci/run` builds it). A
missing CLI fails the tests that need it: they compare numbers with it and must not pass
without it.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WORLDS = ROOT / "examples" / "worlds"


def cli_path() -> Path:
    p = Path(os.environ.get("TPRF_CLI", ROOT / "target" / "release" / "tprf"))
    if not p.is_file():
        pytest.fail(f"the tprf command line is not at {p}: run `cargo build --release --bin tprf` "
                    "or set TPRF_CLI", pytrace=False)
    return p


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI with the given arguments; returns its standard output (text)."""
    exe = cli_path()

    def run(*args: str, check: bool = True) -> subprocess.CompletedProcess:
        r = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True,
                           timeout=300)
        if check and r.returncode != 0:
            raise AssertionError(f"tprf {' '.join(map(str, args))} failed ({r.returncode}):\n"
                                 f"{r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """Runs the CLI and parses its JSON output."""

    def run(*args: str):
        return json.loads(cli(*args).stdout)

    return run
