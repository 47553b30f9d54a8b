"""Shared fixtures. Figures are drawn with matplotlib's Agg canvas (no display needed)."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest

import nnftsmc


@pytest.fixture(scope="session")
def set_a() -> nnftsmc.QuadrotorParams:
    return nnftsmc.QuadrotorParams.preset("A")


@pytest.fixture(scope="session")
def controller_names() -> list:
    return nnftsmc.controllers()
