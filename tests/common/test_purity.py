"""Pure cores, thin nodes: outside the node files (``*_node.py``) and the rclpy helpers
(``wbrd_common/ros.py``, ``ros_params.py``), no module imports rclpy or a ROS message package, and pybullet is
imported only by the twin (``wbrd_sim``): the controller, the vision pipeline, the frame codec,
the board core, the bag tools and the config code run without ROS and without the simulator.
Checked on the source (every import statement, also inside functions)."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
ROS = {
    "rclpy",
    "sensor_msgs",
    "std_msgs",
    "std_srvs",
    "diagnostic_msgs",
    "rosgraph_msgs",
    "builtin_interfaces",
    "rcl_interfaces",
    "lifecycle_msgs",
    "wbrd_interfaces",
}
MODULES = sorted(SRC.glob("wbrd_*/wbrd_*/*.py"))


def _imports(path: Path):
    out = set()
    for n in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(n, ast.Import):
            out |= {a.name.split(".")[0] for a in n.names}
        elif isinstance(n, ast.ImportFrom) and n.module and n.level == 0:
            out.add(n.module.split(".")[0])
    return out


def _is_node_side(path: Path) -> bool:
    return path.name.endswith("_node.py") or (
        path.parent.name in ("wbrd_common",) and path.name in ("ros.py", "ros_params.py", "ros_operator.py")
    )


def test_the_scan_sees_the_packages():
    pkgs = {p.parent.name for p in MODULES}
    assert {
        "wbrd_common",
        "wbrd_control",
        "wbrd_sim",
        "wbrd_vision",
        "wbrd_bridge",
        "wbrd_bag",
        "wbrd_launch",
    } <= pkgs
    assert len(MODULES) > 40


@pytest.mark.parametrize("path", MODULES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_module_is_pure(path):
    imports = _imports(path)
    if not _is_node_side(path):
        assert not imports & ROS, f"{path.name} imports {sorted(imports & ROS)}: move it to a node file"
    if path.parent.name != "wbrd_sim":
        assert "pybullet" not in imports, f"{path.name} imports pybullet: only the twin may"
