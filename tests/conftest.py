"""Shared test configuration: the hypothesis profiles and the test data folder."""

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

#: The maps the tests read, in the repository (sources and licences: data/SOURCES.md).
DATA_DIR = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The test data folder (always present: it is part of the repository)."""
    return DATA_DIR


def pytest_sessionfinish(session, exitstatus):
    """Under ``PMCDT_NO_SKIPS=1`` (``make test``, hence CI) a skipped test fails the run:
    a fresh clone must run the whole suite."""
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    skipped = reporter.stats.get("skipped", []) if reporter else []
    if skipped and os.environ.get("PMCDT_NO_SKIPS") == "1" and session.exitstatus == 0:
        reporter.write_line(f"{len(skipped)} tests skipped with PMCDT_NO_SKIPS=1:"
                            f" {skipped[0].nodeid}: {skipped[0].longrepr[-1]}", red=True)
        session.exitstatus = 1
