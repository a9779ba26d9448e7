"""The WBRD graph launcher (behind ``ros2_ws/wbrd_graph.sh`` and ``ros2 launch``), pure: no
rclpy, no node imports it.

* ``graph_plan``: the node table per graph mode and every node's exact command line;
* ``launcher``: the options, ``--dry-run``, ``--list-scenarios``, the run's domain and DDS
  environment (``python -m wbrd_launch.launcher``);
* ``process_supervisor``: start, watch and stop the nodes' processes in order;
* ``lifeline``: the launcher's side of the nodes' lifeline (its pid and start time in their
  environment);
* ``scenario_list``: the scenario listing.

What nodes import stays in ``wbrd_common``, which nodes depend on: the node side of the
lifeline (``wbrd_common.lifeline``, run by ``wbrd_common.ros.spin_node``) and the one scenario
lookup (``wbrd_common.scenarios.resolve_scenario``, shared with the twin, so both accept and
refuse the same names). This package depends on ``wbrd_common`` and starts the node packages
as processes; it never imports them.
"""
