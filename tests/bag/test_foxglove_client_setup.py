"""The Node.js gate (scripts/setup_node.sh, called by scripts/test.sh), tested like the firmware
toolchain's (tests/common/test_ci_rules.py): without node and npm, and with no apt-get to
install them, CI fails naming what is missing; outside CI it is a named skip; with them, the
client's packages are installed from the committed lock file."""

import os
import shutil
import subprocess
from pathlib import Path

from graph_util import ROOT

GATE = ROOT / "scripts" / "setup_node.sh"
TOOLS = ("bash", "dirname", "id", "cmp", "cp")  # what the gate calls, but neither node, npm nor apt-get


def _gate(tmp_path: Path, **env: str) -> subprocess.CompletedProcess:
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for t in TOOLS:
        found = shutil.which(t)
        if found:
            (bin_dir / t).symlink_to(found)
    e = {k: v for k, v in os.environ.items() if k not in ("CI", "WBRD_NO_SKIPS")}
    e.update(PATH=str(bin_dir), **env)
    return subprocess.run(
        [shutil.which("bash") or "/bin/bash", str(GATE)], capture_output=True, text=True, env=e, timeout=60
    )


def test_ci_without_node_fails_naming_it(tmp_path):
    r = _gate(tmp_path, CI="true")
    assert r.returncode == 3, r.stderr
    assert "FAIL: CI requires Node.js and Foxglove's client; missing: node npm." in r.stderr
    assert "bash scripts/setup_node.sh" in r.stderr


def test_outside_ci_missing_node_is_a_named_skip(tmp_path):
    r = _gate(tmp_path)
    assert r.returncode == 1, r.stderr
    assert "Foxglove client tests are skipped" in r.stderr and "node npm" in r.stderr


def test_test_sh_runs_the_gate_and_stops_on_its_failure():
    text = (ROOT / "scripts" / "test.sh").read_text()
    assert 'bash scripts/setup_node.sh || { rc=$?; [[ $rc -eq 1 ]] || exit "$rc"; }' in text
    assert text.index("setup_node.sh") < text.index("-m pytest")


def test_the_client_is_pinned_and_its_modules_stay_out_of_git():
    pkg = (ROOT / "foxglove" / "client" / "package.json").read_text()
    assert '"@foxglove/ws-protocol": "0.8.0"' in pkg
    lock = (ROOT / "foxglove" / "client" / "package-lock.json").read_text()
    assert '"node_modules/@foxglove/ws-protocol": {\n      "version": "0.8.0"' in lock
    assert "foxglove/client/node_modules/" in (ROOT / ".gitignore").read_text().splitlines()
