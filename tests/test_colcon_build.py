"""`colcon build` of ros2_ws yields install/<pkg>/lib/<pkg>/<exe> for every executable,
where `ros2 run` looks, and an installed executable runs from the sourced install."""
import re
import subprocess

import pytest

from graph_util import ROOT, VENV, ros_env


def _console_scripts():
    out = {}
    for setup in sorted((ROOT / "src").glob("wbrd_*/setup.py")):
        text = setup.read_text()
        out[setup.parent.name] = re.findall(r"['\"]\s*([A-Za-z0-9_]+)\s*=\s*[\w.]+:\w+\s*['\"]", text)
    return out


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    base = tmp_path_factory.mktemp("colcon")
    r = subprocess.run([str(VENV / "bin" / "colcon"), "--log-base", str(base / "log"), "build",
                        "--base-paths", str(ROOT / "ros2_ws" / "src"),
                        "--build-base", str(base / "build"), "--install-base", str(base / "install")],
                       cwd=base, capture_output=True, text=True, timeout=600, env=ros_env(0))
    assert r.returncode == 0, r.stdout + r.stderr
    return base / "install"


def test_every_executable_lands_where_ros2_run_looks(install):
    scripts = _console_scripts()
    assert set(scripts) >= {"wbrd_common", "wbrd_control", "wbrd_sim", "wbrd_vision", "wbrd_bridge", "wbrd_bag"}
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
    assert (install / "wbrd_common" / "share" / "wbrd_common" / "config" / "robot.yaml").is_file()


def test_installed_executable_runs_from_the_install(install, tmp_path):
    """Sourced install, outside the source tree: the player starts, reads its parameters
    from the installed config and refuses a missing bag with a clear error (exit 2)."""
    env = ros_env(0)
    env.pop("WBRD_CONFIG_DIR")
    cmd = (f"source {VENV}/bin/activate && source {install}/setup.bash && "
           f"{install}/wbrd_bag/lib/wbrd_bag/wbrd_player --ros-args -p bag:={tmp_path}/nothing")
    r = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "must name a recorded bag" in r.stdout + r.stderr
