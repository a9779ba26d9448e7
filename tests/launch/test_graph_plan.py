"""The launch rules in Python (wbrd_launch.graph_plan, launcher option parsing, the one
scenario lookup): pure, no processes."""

import shlex
from pathlib import Path

import pytest
from wbrd_launch.graph_plan import GraphOptions

from graph_util import CONFIG, ROOT, VENV
from wbrd_common import contract, scenarios
from wbrd_common.config import ConfigError
from wbrd_launch import graph_plan, launcher


def _names(mode, **opts):
    return [n.name for n in graph_plan.plan(mode, GraphOptions(**opts), config=CONFIG, use_ros2=False)]


def test_node_table_per_graph_mode_in_start_order():
    assert _names("sim") == ["wbrd_recorder", "wbrd_controller", "wbrd_camera", "wbrd_sim"]
    assert _names("sim", measurement="joint_states", record=False) == ["wbrd_controller", "wbrd_sim"]
    assert _names("hw", port="/dev/null") == [
        "wbrd_recorder",
        "wbrd_controller",
        "wbrd_camera",
        "wbrd_bridge",
    ]
    assert _names("replay", bag="b", record=False) == ["wbrd_player"]
    # hil = the hw graph + the twin behind the serial link (started before the bridge)
    assert _names("hil", port="/tmp/x") == [
        "wbrd_recorder",
        "wbrd_controller",
        "wbrd_camera",
        "wbrd_sim",
        "wbrd_bridge",
    ]
    # hw without a camera node: another process publishes joint_states (the board emulator)
    assert _names("hw", port="/dev/null", measurement="joint_states") == [
        "wbrd_recorder",
        "wbrd_controller",
        "wbrd_bridge",
    ]
    nodes = graph_plan.plan("hw", GraphOptions(port="/dev/null"), config=CONFIG)
    assert [n.name for n in graph_plan.stop_order(nodes)][0] == "wbrd_bridge"
    assert [n.name for n in graph_plan.stop_order(nodes)][-1] == "wbrd_recorder"
    for mode in graph_plan.GRAPH_MODES.values():
        for rule in mode.nodes:  # every node of the table is an executable of the contract
            assert rule.executable in contract.NODE_CONFIG
            assert rule.executable in contract.EXECUTABLES[graph_plan.package_of(rule.executable)]


def test_argv_order_namespace_and_prefix(tmp_path):
    extra = tmp_path / "extra.yaml"
    extra.write_text("{}\n")
    (ctrl,) = [
        n
        for n in graph_plan.plan(
            "sim",
            GraphOptions(controller="pd", cycles=2, params_files=(str(extra),)),
            config=CONFIG,
            use_ros2=False,
        )
        if n.name == "wbrd_controller"
    ]
    assert list(ctrl.argv) == [
        str(VENV / "lib" / "wbrd_control" / "wbrd_controller"),
        "--ros-args",
        "-r",
        "__ns:=/wbrd",
        "--params-file",
        str(CONFIG / "control.yaml"),
        "--params-file",
        str(CONFIG / "robot.yaml"),
        "--params-file",
        str(extra),
        "-p",
        "use_sim_time:=true",
        "-p",
        "controller:=pd",
        "-p",
        "cycles:=2",
        "-p",
        "auto_start:=true",
        "-p",
        "exit_when_done:=true",
    ]
    (ros2,) = [
        n
        for n in graph_plan.plan("sim", GraphOptions(), config=CONFIG, use_ros2=True)
        if n.name == "wbrd_sim"
    ]
    assert list(ros2.argv[:4]) == ["ros2", "run", "wbrd_sim", "wbrd_sim"]
    assert list(ros2.argv[4:]) == graph_plan.ros_args("wbrd_sim", ["measurement:=image"], config=CONFIG)


def test_hil_plan_links_the_twin_and_the_bridge_through_one_port():
    nodes = {
        n.name: list(n.argv)
        for n in graph_plan.plan(
            "hil",
            GraphOptions(port="/tmp/wbrd_x.tiva", start=True, scenario="/s.yaml"),
            config=CONFIG,
            use_ros2=False,
        )
    }
    assert "hil.link:=/tmp/wbrd_x.tiva" in nodes["wbrd_sim"] and "measurement:=image" in nodes["wbrd_sim"]
    assert "scenario:=/s.yaml" in nodes["wbrd_sim"]
    assert "port:=/tmp/wbrd_x.tiva" in nodes["wbrd_bridge"] and "open_timeout:=60.0" in nodes["wbrd_bridge"]
    assert "source:=topic" in nodes["wbrd_camera"]
    assert (
        "auto_start:=true" in nodes["wbrd_controller"] and "exit_when_done:=true" in nodes["wbrd_controller"]
    )
    # as in hw, but the bridge: it judges actuation ages on the twin's sim time (the stamps' base)
    assert [n for n, argv in nodes.items() if any("use_sim_time" in a for a in argv)] == ["wbrd_bridge"]
    s = launcher.parse_args(["hil"], environ={})
    assert s.options.port and s.options.port.endswith(".tiva")  # a fresh /tmp path when none is given
    hw = {n.name for n in graph_plan.plan("hw", GraphOptions(port="/dev/null"), config=CONFIG)}
    assert set(nodes) - hw == {"wbrd_sim"}


def test_defaults_come_from_config(monkeypatch):
    monkeypatch.delenv("WBRD_PREFIX", raising=False)
    assert graph_plan.prefix() == VENV
    assert graph_plan.default_bag_dir(CONFIG) == ROOT / "bags" / "runs"  # config/recorder.yaml
    o = graph_plan.with_defaults(GraphOptions(), CONFIG)
    assert o.measurement == "image" and o.bag_dir == str(ROOT / "bags" / "runs")
    monkeypatch.setenv("WBRD_PREFIX", "/opt/x")
    assert graph_plan.node_command("wbrd_sim", "wbrd_sim", use_ros2=False) == ["/opt/x/lib/wbrd_sim/wbrd_sim"]


def test_an_extra_params_file_sets_the_measurement_for_the_whole_graph(tmp_path):
    extra = tmp_path / "extra.yaml"
    extra.write_text("/**/wbrd_sim:\n  ros__parameters:\n    measurement: joint_states\n")
    assert _names("sim", params_files=(str(extra),), record=False) == ["wbrd_controller", "wbrd_sim"]


def test_params_file_is_the_same_option_as_params(tmp_path):
    """``--params-file`` (the ros2 run spelling) and ``--params`` both add an extra file, in
    command-line order; in every node's command line they are its last params files."""
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    for f in (a, b):
        f.write_text("/**/wbrd_controller:\n  ros__parameters:\n    cycles: 2\n")
    s = launcher.parse_args(["sim", "--params-file", str(a), "--params", str(b)])
    assert s.options.params_files == (str(a), str(b))
    for n in graph_plan.plan("sim", s.options, config=CONFIG, use_ros2=False):
        files = [n.argv[i + 1] for i, x in enumerate(n.argv) if x == "--params-file"]
        assert files[-2:] == [str(a), str(b)], n.argv
    with pytest.raises(launcher.UsageError, match="does not exist"):
        launcher.parse_args(["sim", "--params-file", str(tmp_path / "missing.yaml")])


def test_parse_args_maps_options(tmp_path):
    s = launcher.parse_args(
        [
            "sim",
            "--controller",
            "pid",
            "--cycles",
            "1",
            "--scenario",
            "gearbox.yaml",
            "--measurement",
            "joint_states",
            "--realtime",
            "--no-record",
            "--no-exit-when-done",
            "--domain",
            "7",
            "--duration",
            "2.5",
        ],
        environ={},
    )
    assert s.mode == "sim" and s.domain == 7 and s.duration == 2.5
    assert s.options == GraphOptions(
        controller="pid",
        cycles=1,
        measurement="joint_states",
        scenario=str(CONFIG / "scenarios" / "gearbox.yaml"),
        realtime=True,
        record=False,
        exit_when_done=False,
    )
    assert launcher.parse_args([], environ={"ROS_DOMAIN_ID": "12"}).domain == 12
    assert launcher.parse_args([], environ={}).domain is None
    with pytest.raises(launcher.UsageError, match="--domain must be 0..232"):
        launcher.parse_args(["--domain", "300"], environ={})
    with pytest.raises(launcher.UsageError, match="--rate must be"):
        launcher.parse_args(["replay", "--bag", str(tmp_path), "--rate", "fast"], environ={})
    with pytest.raises(launcher.UsageError, match="--cycles needs a value"):
        launcher.parse_args(["--cycles"], environ={})


@pytest.mark.parametrize("name", ["gearbox", "gearbox.yaml", str(CONFIG / "scenarios" / "gearbox.yaml")])
def test_one_scenario_lookup_in_launcher_and_twin(name):
    from wbrd_sim import params

    assert params.resolve_scenario is scenarios.resolve_scenario
    want = scenarios.resolve_scenario(name).resolve()
    assert want == CONFIG / "scenarios" / "gearbox.yaml"
    assert launcher.parse_args(["--scenario", name], environ={}).options.scenario == str(want)


def test_unknown_scenario_same_message_in_launcher_and_twin():
    from wbrd_sim import params

    with pytest.raises(ConfigError) as twin:
        params.load_sim_params("no_such_scenario")
    with pytest.raises(launcher.UsageError) as launch:
        launcher.parse_args(["--scenario", "no_such_scenario"], environ={})
    assert str(launch.value) == str(twin.value)
    assert "scenario file not found" in str(twin.value) and "gearbox" in str(twin.value)


def test_dry_run_text_is_a_script_of_the_plan():
    s = launcher.parse_args(["sim", "--cycles", "1"], environ={})
    lines = launcher.dry_run_text(s).splitlines()
    cmds = [line for line in lines if not line.startswith("#")]
    assert [shlex.split(c) for c in cmds] == [
        list(n.argv) for n in graph_plan.plan("sim", s.options, config=s.config)
    ]
    assert any("WBRD_CONFIG_DIR=" in line for line in lines if line.startswith("#"))


def test_every_node_gets_the_projects_fast_dds_profile():
    """config/fastdds.xml (writer heartbeat 0.1 s instead of Fast DDS's 3 s) reaches every
    node through FASTRTPS_DEFAULT_PROFILES_FILE unless the caller set one; --dry-run shows it."""
    import xml.etree.ElementTree as ET

    env = launcher.node_env(CONFIG, 42, environ={})
    profile = Path(env["FASTRTPS_DEFAULT_PROFILES_FILE"])
    assert profile == CONFIG / "fastdds.xml"
    ns = {"d": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    writer = ET.parse(profile).getroot().find("d:profiles/d:data_writer", ns)
    assert writer is not None and writer.get("is_default_profile") == "true"
    hb = writer.find("d:times/d:heartbeatPeriod", ns)
    assert hb is not None
    assert int(hb.find("d:sec", ns).text) + int(hb.find("d:nanosec", ns).text) * 1e-9 == 0.1
    mine = launcher.node_env(CONFIG, 42, environ={"FASTRTPS_DEFAULT_PROFILES_FILE": "/x.xml"})
    assert mine["FASTRTPS_DEFAULT_PROFILES_FILE"] == "/x.xml"  # the caller's environment wins
    s = launcher.parse_args(["sim"], environ={})
    assert f"FASTRTPS_DEFAULT_PROFILES_FILE={profile}" in launcher.dry_run_text(s).splitlines()[1]


def test_usage_lists_every_graph_mode():
    text = launcher.usage("wbrd_graph.sh")
    assert text.startswith("usage: wbrd_graph.sh [MODE]")
    for mode in graph_plan.GRAPH_MODES:
        assert f"\n  {mode} " in text
    assert Path(ROOT / "ros2_ws" / "wbrd_graph.sh").read_text().count("\n") < 25  # a thin wrapper


def test_launch_file_compiles_and_starts_the_plans_nodes():
    """ros2_ws/launch/wbrd.launch.py (full ROS installs; `launch` is not on PyPI, so only its
    pure part runs here): the same nodes and --ros-args as graph_plan."""
    import importlib.util

    path = ROOT / "ros2_ws" / "launch" / "wbrd.launch.py"
    compile(path.read_text(), str(path), "exec")
    spec = importlib.util.spec_from_file_location("wbrd_launch", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    opts = mod.options({"controller": "pd", "cycles": "1", "record": "false", "measurement": ""})
    assert opts == GraphOptions(controller="pd", cycles=1, record=False)
    for mode, o in (("sim", opts), ("hw", GraphOptions(port="/dev/null")), ("replay", GraphOptions(bag="b"))):
        plan = graph_plan.plan(mode, o, use_ros2=True)
        assert [(p, e, ["ros2", "run", p, e, "--ros-args", *a]) for p, e, a in mod.nodes(mode, o)] == [
            (n.package, n.name, list(n.argv)) for n in plan
        ]


def test_hw_keeps_its_camera_whatever_the_twins_measurement_setting(tmp_path):
    """config/sim.yaml's ``measurement`` is the twin's: on the robot only --measurement
    drops the camera node."""
    twin = tmp_path / "twin.yaml"
    twin.write_text("wbrd_sim:\n  ros__parameters:\n    measurement: joint_states\n")
    assert _names("sim", params_files=(str(twin),), record=False) == ["wbrd_controller", "wbrd_sim"]
    assert "wbrd_camera" in _names("hw", port="/dev/null", params_files=(str(twin),))
