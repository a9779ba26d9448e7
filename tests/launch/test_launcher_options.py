"""Launcher options added with the wbrd_launch package: the hw dry run needs no hardware,
the scenario listing names every scenario --scenario takes."""

import subprocess

import pytest

from graph_util import CONFIG, ROOT, ros_env
from wbrd_common.scenarios import resolve_scenario
from wbrd_launch import launcher, scenario_list

SCRIPT = ROOT / "ros2_ws" / "wbrd_graph.sh"


def _script(*args):
    return subprocess.run(
        ["bash", str(SCRIPT), *args], capture_output=True, text=True, timeout=60, env=ros_env(0)
    )


@pytest.mark.parametrize("port", [[], ["--port", "/dev/ttyUSB-nothing-here"]])
def test_hw_dry_run_needs_no_hardware(port):
    r = _script("hw", *port, "--dry-run")
    assert r.returncode == 0, r.stderr
    bridge = [ln for ln in r.stdout.splitlines() if "/wbrd_bridge --ros-args" in ln or " wbrd_bridge " in ln]
    assert len(bridge) == 1, r.stdout
    if port:
        assert f"port:={port[1]}" in bridge[0]
    else:  # config/bridge.yaml's port applies
        assert "port:=" not in bridge[0] and str(CONFIG / "bridge.yaml") in bridge[0]


def test_hw_without_dry_run_still_checks_the_port():
    with pytest.raises(launcher.UsageError, match="does not exist"):
        launcher.parse_args(["hw", "--port", "/dev/ttyUSB-nothing-here"], environ={})
    with pytest.raises(launcher.UsageError, match="needs --port"):
        launcher.parse_args(["hw"], environ={})


def test_list_scenarios_names_every_scenario_the_option_takes():
    r = _script("--list-scenarios")
    assert r.returncode == 0, r.stderr
    rows = [ln.split()[0] for ln in r.stdout.splitlines() if not ln.startswith("#")]
    names = sorted(p.stem for p in (CONFIG / "scenarios").glob("*.yaml"))
    assert rows == names and len(names) >= 5
    for name in rows:
        assert resolve_scenario(name) == CONFIG / "scenarios" / f"{name}.yaml"
    assert dict(scenario_list.scenarios())["seal_loss"] == "weak suction cups"
