"""`colcon build` of ros2_ws (the ament_python packages and the wbrd_interfaces rosidl
package) yields install/<pkg>/lib/<pkg>/<exe> for every executable, where `ros2 run` looks,
the message types and config/ (scenarios included) once; installed executables run from the
sourced install."""

import re
import subprocess

import pytest

from graph_util import NO_DDS, ROOT, VENV, ros_env


def _console_scripts():
    out = {}
    for setup in sorted((ROOT / "src").glob("wbrd_*/setup.py")):
        text = setup.read_text()
        out[setup.parent.name] = re.findall(r"['\"]\s*([A-Za-z0-9_]+)\s*=\s*[\w.]+:\w+\s*['\"]", text)
    return out


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    """``cd ros2_ws && ../.venv/bin/colcon build`` as the README shows it, in a checkout-like
    folder (ros2_ws/src -> src, .venv -> the venv) and a new user's environment: nothing
    exported (no AMENT_PREFIX_PATH, no CMAKE_PREFIX_PATH; wbrd_interfaces finds the
    checkout's .venv itself)."""
    base = tmp_path_factory.mktemp("colcon")
    (base / "ros2_ws").mkdir()
    (base / "ros2_ws" / "src").symlink_to(ROOT / "src")
    (base / ".venv").symlink_to(VENV)
    env = ros_env(NO_DDS)
    for key in ("AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH", "PYTHONPATH"):
        env.pop(key, None)
    r = subprocess.run(
        "cd ros2_ws && ../.venv/bin/colcon build",
        shell=True,
        cwd=base,
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    return base / "ros2_ws" / "install"


def test_every_executable_lands_where_ros2_run_looks(install):
    scripts = _console_scripts()
    assert set(scripts) >= {
        "wbrd_common",
        "wbrd_control",
        "wbrd_sim",
        "wbrd_vision",
        "wbrd_bridge",
        "wbrd_bag",
        "wbrd_launch",
        "wbrd_lab",
    }
    n = 0
    for pkg, exes in scripts.items():
        for exe in exes:
            path = install / pkg / "lib" / pkg / exe
            assert path.is_file(), f"missing {path}"
            assert path.read_text().startswith("#!"), path
            n += 1
        assert (install / pkg / "share" / pkg / "package.xml").is_file()
        assert (install / pkg / "share" / "ament_index" / "resource_index" / "packages" / pkg).is_file()
    assert n >= 6
    config = install / "wbrd_common" / "share" / "wbrd_common" / "config"
    assert (config / "robot.yaml").is_file() and (config / "scenarios" / "seal_loss.yaml").is_file()
    assert sorted(p.name for p in (config / "scenarios").iterdir()) == sorted(
        p.name for p in (ROOT / "config" / "scenarios").glob("*.yaml")
    )
    # config is installed once (by wbrd_common), not per package
    assert not [p for p in install.glob("*/share/*/config") if p != config]
    msgs = install / "wbrd_interfaces" / "share" / "wbrd_interfaces" / "msg"
    assert {p.name for p in msgs.glob("*.msg")} == {"Actuation.msg", "BoardState.msg", "Contact.msg"}


def test_installed_executable_runs_from_the_install(install, tmp_path):
    """Sourced install, outside the source tree: the player starts, reads its parameters
    from the installed config and refuses a missing bag with a clear error (exit 2)."""
    env = ros_env(NO_DDS)
    env.pop("WBRD_CONFIG_DIR")
    cmd = (
        f"source {VENV}/bin/activate && source {install}/setup.bash && "
        f"{install}/wbrd_bag/lib/wbrd_bag/wbrd_player --ros-args -p bag:={tmp_path}/nothing"
    )
    r = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "must name a recorded bag" in r.stdout + r.stderr


def test_installed_twin_finds_a_scenario_by_name(install, tmp_path):
    """The scenario lookup works on a colcon install (config/scenarios is installed), and the
    messages come from the sourced install."""
    env = ros_env(NO_DDS)
    env.pop("WBRD_CONFIG_DIR")
    cmd = (
        f"source {VENV}/bin/activate && source {install}/setup.bash && "
        f"python -c 'import wbrd_interfaces; print(wbrd_interfaces.__file__)' && "
        f"{install}/wbrd_sim/lib/wbrd_sim/wbrd_sim --ros-args -p scenario:=seal_loss "
        f"-p measurement:=joint_states -p wait_for_controller:=false -p max_ticks:=2 "
        f"-p command_timeout:=0.05"
    )
    r = subprocess.run(
        ["bash", "-c", cmd], cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env
    )
    out = r.stdout + r.stderr
    assert r.returncode == 0, out[-3000:]
    assert str(install / "wbrd_interfaces") in out
    assert "scenario=seal_loss" in out
