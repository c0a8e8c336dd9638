"""Shared fixtures: the repository's folders and its `dronecoil` command line."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The `dronecoil` binary: `$DRONECOIL_BIN`, else the repository's release build (the
    README's test command builds it before pytest runs)."""
    path = pathlib.Path(os.environ.get("DRONECOIL_BIN", ROOT / "target" / "release" / "dronecoil"))
    if not path.exists():
        pytest.fail(f"{path}: no dronecoil binary (run `cargo build --release` first)")
    return path


def run_cli(cli: pathlib.Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(cli), *args], cwd=ROOT, capture_output=True, text=True, check=False)
