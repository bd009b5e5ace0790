"""Shared fixtures of the gomdp Python tests."""

from __future__ import annotations

import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def gomdp_bin() -> pathlib.Path:
    """The gomdp command-line binary: $GOMDP_BIN, then the workspace's target folders, then PATH."""
    candidates = [os.environ.get("GOMDP_BIN")]
    candidates += [str(REPO / "target" / profile / "gomdp") for profile in ("release", "debug")]
    candidates.append(shutil.which("gomdp"))
    for candidate in candidates:
        if candidate and pathlib.Path(candidate).is_file():
            return pathlib.Path(candidate)
    pytest.skip("no gomdp binary: build it with `cargo build -p gomdp-cli` or set GOMDP_BIN")
