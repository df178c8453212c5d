"""Shared helpers of the avsim tests."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import avsim

REPO = Path(__file__).resolve().parents[3]


def sim_binary() -> Path | None:
    """The `sim` command of this checkout: `$AVSIM_SIM_BIN`, else a built `target/*/sim`."""
    env = os.environ.get("AVSIM_SIM_BIN")
    if env:
        path = Path(env)
        if not path.is_absolute():
            path = REPO / path
        if not path.exists():
            pytest.fail(f"AVSIM_SIM_BIN={env} does not exist")
        return path
    for profile in ("release", "debug"):
        path = REPO / "target" / profile / "sim"
        if path.exists():
            return path
    return None


@pytest.fixture(params=avsim.tasks())
def task(request: pytest.FixtureRequest) -> str:
    return request.param
