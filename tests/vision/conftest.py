import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def cfg():
    from wbrd_vision.params import load_vision_config

    return load_vision_config()
