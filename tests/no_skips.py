"""The no-silent-skip rule, a pytest plugin (tests/conftest.py loads it; the test of the rule
loads it with ``-p no_skips``).

Under ``CI=true`` (as ``.ci/run`` sets) or ``WBRD_NO_SKIPS=1`` every skip — ``pytest.skip``,
``pytest.importorskip``, ``skipif``, at collection or in a test — is reported as a failure,
unless its test id is in ``SKIP_ALLOWED`` below with the reason it may skip (tests/README.md
states the rule). A skip is how a missing toolchain or a broken import turned a run green.
"""

import os
from typing import Dict

import pytest

# test id (or a prefix of it, e.g. a module path) -> why it may skip under CI. Empty: nothing may.
SKIP_ALLOWED: Dict[str, str] = {}


def skips_forbidden() -> bool:
    return os.environ.get("CI", "").lower() == "true" or os.environ.get("WBRD_NO_SKIPS") == "1"


def _allowed(nodeid: str) -> bool:
    return any(nodeid == k or nodeid.startswith(k + "::") for k in SKIP_ALLOWED)


def _forbid(report, nodeid: str) -> None:
    """Turn a skip report into a failure that says what was skipped and why."""
    if not report.skipped or getattr(report, "wasxfail", None) is not None:
        return
    if not skips_forbidden() or _allowed(nodeid):
        return
    lr = report.longrepr
    reason = lr[2] if isinstance(lr, tuple) and len(lr) == 3 else str(lr)
    report.outcome = "failed"
    report.longrepr = (
        f"skip forbidden (CI=true / WBRD_NO_SKIPS=1; allow-list: tests/no_skips.py SKIP_ALLOWED): "
        f"{nodeid}: {reason}"
    )


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    _forbid(outcome.get_result(), item.nodeid)


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    _forbid(outcome.get_result(), collector.nodeid)
