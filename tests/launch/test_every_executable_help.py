"""Every installed executable answers --help and exits 0 without starting anything: a node
that started would spin (or record, or open a port) and never exit by itself, so each run
must end within the time-out, with a usage text; node executables also list the params
files they read and every parameter of their schema with its description."""

from __future__ import annotations

import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from graph_util import CONFIG, ROOT, VENV, next_domain, ros_env
from wbrd_common import contract


def _installed():
    exes = sorted(p for p in VENV.glob("lib/wbrd_*/*") if p.is_file() and p.stat().st_mode & 0o111)
    exes += sorted(p for p in VENV.glob("bin/wbrd_*") if p.is_file())
    return exes


def _console_scripts():
    import re

    names = []
    for setup in sorted((ROOT / "src").glob("wbrd_*/setup.py")):
        names += re.findall(r"['\"]\s*([A-Za-z0-9_]+)\s*=\s*[\w.]+:\w+\s*['\"]", setup.read_text())
    return sorted(names)


def _bag_runs():
    runs = ROOT / "bags" / "runs"
    return sorted(p.name for p in runs.iterdir()) if runs.is_dir() else []


@pytest.fixture(scope="module")
def helps(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("help")
    env = ros_env(next_domain())
    before = _bag_runs()

    def run(exe: Path):
        r = subprocess.run([str(exe), "--help"], cwd=cwd, capture_output=True, text=True, timeout=90, env=env)
        return exe.name, r

    with ThreadPoolExecutor(max_workers=3) as pool:
        out = dict(pool.map(run, _installed()))
    assert _bag_runs() == before, "a --help run recorded a bag"
    assert list(cwd.iterdir()) == [], f"a --help run wrote files: {list(cwd.iterdir())}"
    return out


def test_every_console_script_is_installed(helps):
    assert sorted(helps) == _console_scripts()
    assert len(helps) >= 17


def test_every_executable_answers_help_and_exits_0(helps):
    bad = {name: (r.returncode, (r.stdout + r.stderr)[-400:]) for name, r in helps.items() if r.returncode}
    assert not bad
    for name, r in helps.items():
        assert "usage:" in r.stdout.lower(), (name, r.stdout[:400])


@pytest.mark.parametrize("node", sorted(contract.NODE_CONFIG))
def test_node_help_lists_its_files_and_parameters(helps, node):
    """The node's --help names the params files it reads and every parameter it declares
    (robot and its own section), each with a description and its default; the graph's
    nodes take them as ROS parameters (--params-file, -p)."""
    text = helps[node].stdout
    assert str(CONFIG / "robot.yaml") in text, text[:600]
    assert str(CONFIG / contract.NODE_CONFIG[node]) in text, text[:600]
    if node not in {exe for exes in contract.EXECUTABLES.values() for exe in exes}:
        return  # wbrd_bringup: a command with options (argparse) that reads those files
    assert "--params-file" in text and "-p NAME:=VALUE" in text
    assert "robot parameters:" in text and f"{node} parameters:" in text
    params = [ln for ln in text.splitlines() if ln.startswith("  ") and "(" in ln and ", default " in ln]
    assert len(params) >= 5, text
    assert "robot.link_lengths" in text  # a robot.yaml parameter, with its description below
    lines = text.splitlines()
    for i, ln in enumerate(lines):
        if ln in params:
            assert lines[i + 1].startswith("      ") and "allowed:" in lines[i + 1], (ln, lines[i + 1])
