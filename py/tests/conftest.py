"""Shared fixtures: the CLI binary the Python results are compared with.

``EAPLAN_BIN`` names it (scripts/test-all.sh sets it); otherwise it is built with
``cargo build -p eaplan-cli`` in the workspace this package lives in.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def eaplan_bin() -> Path:
    env = os.environ.get("EAPLAN_BIN")
    if env:
        path = Path(env)
    else:
        subprocess.run(
            ["cargo", "build", "--quiet", "--locked", "-p", "eaplan-cli"], cwd=ROOT, check=True
        )
        target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
        path = target / "debug" / "eaplan"
    assert path.is_file(), f"eaplan binary not found at {path}"
    return path


class Cli:
    def __init__(self, path: Path) -> None:
        self.path = path

    def run(self, *args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(self.path), *args], capture_output=True, text=True, timeout=300, check=False
        )

    def json(self, *args: str) -> dict[str, Any]:
        p = self.run(*args, "--format", "json")
        assert p.returncode == 0, p.stderr
        doc: dict[str, Any] = json.loads(p.stdout)
        return doc

    def error(self, *args: str) -> str:
        """The one-line message of a failing command, without ``error: ``."""
        p = self.run(*args)
        assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
        assert p.stdout == ""
        line = p.stderr.strip()
        assert "\n" not in line and line.startswith("error: "), line
        return line.removeprefix("error: ")


@pytest.fixture(scope="session")
def cli(eaplan_bin: Path) -> Cli:
    return Cli(eaplan_bin)
