"""Shared test configuration: the hypothesis profiles and the shared data folder."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# "ci" (the default): enough examples to hit the degenerate families hard while
# the whole suite stays within a couple of minutes on one core.  No deadline:
# the exact reference checker is slow by design and timing is not asserted.
# Derandomized: the gate runs the same examples every time, so a rare example
# found by chance cannot fail one run and not the next; new examples come from
# the "thorough" profile (HYPOTHESIS_PROFILE=thorough: random examples, ten times
# as many, see strategies.examples), run before a change lands.
settings.register_profile(
    "ci",
    max_examples=200,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile("thorough", parent=settings.get_profile("ci"), max_examples=2000,
                          derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

#: ../shared/data relative to the repository root (DESIGN.md, common layout).
DATA_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The shared data folder; skips the test cleanly only when it is truly absent."""
    if not DATA_DIR.is_dir():
        pytest.skip(f"shared data folder {DATA_DIR} is absent")
    return DATA_DIR
