"""Shared fixtures: where the real recordings live, and small generated datasets."""

from __future__ import annotations

from pathlib import Path

import pytest

import ctxnet.jobs  # noqa: F401  (registers the structured configs the groups build on)
from ctxnet.conf import CONF_DIR

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"
CONF = CONF_DIR


def shared_path(*parts: str) -> Path:
    """Path under ``../shared/data``, or skip the test with the reason."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"real recordings not available: {path} is absent (CI has ../shared/data)")
    return path


@pytest.fixture(scope="session")
def contraction_root() -> Path:
    return shared_path("contraction_intensity")


@pytest.fixture(scope="session")
def authors_root() -> Path:
    return shared_path("authors_csv_sample")
