import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from graph_util import RosHarness, next_domain  # noqa: E402


@pytest.fixture
def domain():
    return next_domain()


@pytest.fixture
def ros(domain):
    h = RosHarness(domain)
    yield h
    h.close()
