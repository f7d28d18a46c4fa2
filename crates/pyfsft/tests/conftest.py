"""Fixtures shared by the pyfsft tests."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
#: The command line the tests compare with: ``$AEUAV_CLI`` (``scripts/test-all`` sets it to the
#: binary it builds beside the wheel), else ``target/release/aeuav-cli``.
CLI = Path(os.environ.get("AEUAV_CLI") or ROOT / "target" / "release" / "aeuav-cli")


@pytest.fixture(scope="session")
def scene(tmp_path_factory):
    """A 1 s synthetic sky scene rendered by the CLI, with its truth and keyframes."""
    out = tmp_path_factory.mktemp("scene")
    raw = out / "scene.raw"
    subprocess.run(
        [str(CLI), "sim", "--light", "night-on", "--duration", "1", "--seed", "5", "-o", str(raw)],
        check=True,
        capture_output=True,
    )
    return raw
