"""What CI forbids, tested on the rules themselves: a run without the firmware toolchain fails
with a message naming what is missing (scripts/firmware_toolchain.sh, the gate of
scripts/test.sh), and under CI=true a skip of any kind is a failure (tests/no_skips.py)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from gate_util import run_gate

from graph_util import ROOT

GATE = ROOT / "scripts" / "firmware_toolchain.sh"
# what the gate and scripts/setup_firmware.sh call, but neither the ARM compiler nor apt-get
TOOLS = ("bash", "dirname", "dpkg-query", "grep", "id", "gcc", "make", "qemu-system-arm")


def _gate(tmp_path: Path, **env: str) -> subprocess.CompletedProcess:
    """The gate with arm-none-eabi-gcc hidden and no apt-get."""
    return run_gate(GATE, tmp_path, TOOLS, **env)


def test_ci_without_the_arm_toolchain_fails_with_a_clear_message(tmp_path):
    r = _gate(tmp_path, CI="true")
    assert r.returncode == 3, r.stderr
    assert "FAIL: CI requires the firmware toolchain" in r.stderr
    assert "arm-none-eabi-gcc" in r.stderr and "bash scripts/setup_firmware.sh" in r.stderr


def test_no_skips_locally_is_as_strict_as_ci(tmp_path):
    r = _gate(tmp_path, WBRD_NO_SKIPS="1")
    assert r.returncode == 3, r.stderr


def test_outside_ci_the_missing_toolchain_is_a_named_skip(tmp_path):
    r = _gate(tmp_path)
    assert r.returncode == 1, r.stderr
    assert "arm-none-eabi-gcc" in r.stderr and "firmware tests are skipped" in r.stderr


def test_test_sh_stops_on_the_gate_failure():
    """scripts/test.sh hands a gate failure (exit 3) on instead of running pytest."""
    text = (ROOT / "scripts" / "test.sh").read_text()
    assert "bash scripts/firmware_toolchain.sh || rc=$?" in text
    assert 'exit "$rc"' in text
    assert "export CI=true" in (ROOT / ".ci" / "run").read_text()


SKIPPING = '''
import pytest

mod = pytest.importorskip("no_such_module_wbrd")
'''
SKIPPING_TESTS = '''
import pytest

def test_skip_call():
    pytest.skip("no board")

@pytest.mark.skipif(True, reason="never here")
def test_skipif():
    pass

@pytest.mark.xfail(reason="known", strict=True)
def test_xfail():
    assert False

def test_pass():
    pass
'''


def _pytest(tmp_path: Path, name: str, text: str, **env: str) -> subprocess.CompletedProcess:
    """pytest with the no_skips plugin alone on one file; (exit code, last summary line)."""
    (tmp_path / name).write_text(text)
    e = {k: v for k, v in os.environ.items() if k not in ("CI", "WBRD_NO_SKIPS", "PYTEST_ADDOPTS")}
    e.update(PYTHONPATH=str(ROOT / "tests"), **env)
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no_skips", "-p", "no:cacheprovider", "-q", "-rA"]
        + ["-c", os.devnull, "--rootdir", str(tmp_path), str(tmp_path / name)],
        capture_output=True,
        text=True,
        env=e,
        cwd=tmp_path,
        timeout=120,
    )


def _tail(r: subprocess.CompletedProcess) -> str:
    return r.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize("env", [{"CI": "true"}, {"WBRD_NO_SKIPS": "1"}])
def test_under_ci_every_skip_fails(tmp_path, env):
    r = _pytest(tmp_path, "test_skips.py", SKIPPING_TESTS, **env)  # pytest.skip, skipif
    assert r.returncode == 1, r.stdout
    # skipif is decided at set-up: an error there; pytest.skip in the call: a failure
    assert _tail(r).startswith("1 failed, 1 passed, 1 xfailed, 1 error"), r.stdout
    assert r.stdout.count("skip forbidden") >= 2 and "no board" in r.stdout and "never here" in r.stdout
    m = _pytest(tmp_path, "test_mod_skip.py", SKIPPING, **env)  # importorskip at collection
    assert m.returncode == 2, m.stdout  # a collection error: the run stops
    assert "skip forbidden" in m.stdout and "no_such_module_wbrd" in m.stdout
    assert "skipped" not in _tail(r) + _tail(m)


def test_outside_ci_a_skip_is_a_skip(tmp_path):
    r = _pytest(tmp_path, "test_skips.py", SKIPPING_TESTS)
    assert r.returncode == 0, r.stdout
    assert _tail(r).startswith("1 passed, 2 skipped, 1 xfailed"), r.stdout
    m = _pytest(tmp_path, "test_mod_skip.py", SKIPPING)
    assert m.returncode == 5 and _tail(m).startswith("1 skipped"), m.stdout  # 5: no test ran


def test_the_allow_list_is_empty():
    """tests/README.md: nothing may skip under CI; an entry here needs its reason there."""
    from no_skips import SKIP_ALLOWED

    assert SKIP_ALLOWED == {}
