"""The WBRD node graph as a ROS 2 launch file, for full ROS 2 Jazzy installs (the `launch`
packages are not on PyPI, so pip-only machines use ros2_ws/wbrd_graph.sh):

    ros2 launch ros2_ws/launch/wbrd.launch.py graph_mode:=sim controller:=pd cycles:=1

The nodes, their packages and their --ros-args come from wbrd_launch.graph_plan, the same
plan the launcher runs and `wbrd_graph.sh --dry-run` prints. The run ends when the
controller (sim, hw) or the player (replay) exits. `ros2 launch` does its own process
work; the launcher's extras (ordered stop, lifelines) are wbrd_graph.sh's.
"""

from wbrd_launch.graph_plan import GraphOptions

from wbrd_launch import graph_plan

ARGUMENTS = {  # launch argument -> (GraphOptions field, conversion); "" = config/ decides
    "controller": ("controller", str),
    "cycles": ("cycles", int),
    "scenario": ("scenario", str),
    "measurement": ("measurement", str),
    "port": ("port", str),
    "bag": ("bag", str),
    "rate": ("rate", float),
    "bag_dir": ("bag_dir", str),
    "record": ("record", lambda v: v.lower() == "true"),
}


def options(values):
    """GraphOptions from launch argument values (strings; empty = not given)."""
    return GraphOptions(
        **{field: conv(values[arg]) for arg, (field, conv) in ARGUMENTS.items() if values.get(arg)}
    )


def nodes(mode, opts):
    """(package, executable, ros_arguments) of every node of ``mode``, in start order."""
    out = []
    for n in graph_plan.plan(mode, opts, use_ros2=True):
        argv = list(n.argv)
        out.append((n.package, n.name, argv[argv.index("--ros-args") + 1 :]))
    return out


def _actions(context):
    import os

    from launch.actions import EmitEvent, RegisterEventHandler, SetEnvironmentVariable
    from launch.event_handlers import OnProcessExit
    from launch.events import Shutdown
    from launch_ros.actions import Node

    values = {k: context.launch_configurations.get(k, "") for k in ("graph_mode", *ARGUMENTS)}
    mode = values["graph_mode"] or "sim"
    if values.get("scenario"):
        from wbrd_common.scenarios import resolve_scenario

        values["scenario"] = str(resolve_scenario(values["scenario"]).resolve())
    from wbrd_launch.launcher import dds_defaults

    from wbrd_common.config import config_dir

    # the launcher's DDS defaults (the caller's environment wins), config/fastdds.xml included
    actions = [
        SetEnvironmentVariable(k, v) for k, v in dds_defaults(config_dir()).items() if k not in os.environ
    ]
    for pkg, exe, ros_arguments in nodes(mode, options(values)):
        node = Node(package=pkg, executable=exe, ros_arguments=ros_arguments, output="screen")
        actions.append(node)
        if exe in graph_plan.graph_mode(mode).ends_run:
            actions.append(
                RegisterEventHandler(
                    OnProcessExit(
                        target_action=node, on_exit=[EmitEvent(event=Shutdown(reason=f"{exe} exited"))]
                    )
                )
            )
    return actions


def generate_launch_description():
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction

    args = [
        DeclareLaunchArgument(
            "graph_mode", default_value="sim", description=" | ".join(graph_plan.GRAPH_MODES)
        )
    ]
    args += [DeclareLaunchArgument(a, default_value="") for a in ARGUMENTS]
    return LaunchDescription(args + [OpaqueFunction(function=_actions)])
