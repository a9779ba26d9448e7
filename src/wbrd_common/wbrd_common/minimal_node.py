"""A minimal but real node for a package whose full node is not written yet.

It declares its parameters from ``config/``, creates the contract's publishers and
subscriptions for its node name, publishes ``/diagnostics`` once a second and exits
cleanly on SIGINT/SIGTERM. Each node issue replaces it with the real node.
"""
from __future__ import annotations

from typing import Any, Dict

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node

from . import contract
from . import ros as wros


class MinimalNode(Node):
    def __init__(self, name: str):
        super().__init__(name)
        self.params: Dict[str, Any] = wros.declare_params(self)
        io = contract.NODE_IO[name]
        self.pubs = {t: wros.create_pub(self, t) for t in io["pub"] if t != "/diagnostics"}
        self.subs = {t: wros.create_sub(self, t, self._on_msg) for t in io["sub"]}
        self.received = 0
        self._diag = wros.create_pub(self, "/diagnostics")
        self.create_timer(1.0, self._publish_diagnostics)
        wros.warn_unknown_overrides(self)
        self.get_logger().info(f"{name}: minimal node up ({len(self.params)} parameter groups)")

    def _on_msg(self, _msg) -> None:
        self.received += 1

    def _publish_diagnostics(self) -> None:
        self._diag.publish(wros.diagnostic_array(
            self, DiagnosticStatus.OK, "minimal node", {"received": self.received}))


def main_for(name: str, args=None) -> int:
    return wros.spin_node(lambda: MinimalNode(name), args=args)
