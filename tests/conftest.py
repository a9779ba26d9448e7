"""Shared fixtures; puts tests/ on sys.path (the shared helpers: graph_util, no_skips, ...)
and loads the no-silent-skip rule (tests/no_skips.py)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from no_skips import pytest_make_collect_report, pytest_runtest_makereport  # noqa: E402,F401

from graph_util import RosHarness, next_domain  # noqa: E402


@pytest.fixture
def domain():
    return next_domain()


@pytest.fixture
def ros(domain):
    h = RosHarness(domain)
    yield h
    h.close()
