"""The Node.js gate (scripts/setup_node.sh, called by scripts/test.sh), tested like the firmware
toolchain's (tests/common/test_ci_rules.py): without node and npm, and with no apt-get to
install them, CI fails naming what is missing; outside CI it is a named skip; the client's
packages are pinned by the committed lock file and their folder is not in git."""

import pytest
from gate_util import run_gate

from graph_util import ROOT

GATE = ROOT / "scripts" / "setup_node.sh"
TOOLS = ("bash", "dirname", "id", "cmp", "cp")  # what the gate calls, but neither node, npm nor apt-get


FAILS = ("FAIL: CI requires Node.js and Foxglove's client; missing: node npm.", "bash scripts/setup_node.sh")
SKIPS = ("Foxglove client tests are skipped", "(node npm)")


@pytest.mark.parametrize(
    "env, code, says",
    [({"CI": "true"}, 3, FAILS), ({"WBRD_NO_SKIPS": "1"}, 3, FAILS), ({}, 1, SKIPS)],
    ids=["ci", "no-skips", "local"],
)
def test_without_node_the_gate_fails_in_ci_and_names_the_skip_elsewhere(tmp_path, env, code, says):
    r = run_gate(GATE, tmp_path, TOOLS, **env)
    assert r.returncode == code, r.stderr
    assert all(s in r.stderr for s in says), r.stderr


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
