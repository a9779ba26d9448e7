"""wbrd_foxglove: the live Foxglove view of the graph (started by the graph script's
``--foxglove``). Serves every topic (contract topics from the start, others once they
appear; ``topics`` regex to narrow) over the Foxglove WebSocket protocol on
``ws://<host>:<port>`` (config/recorder.yaml ``wbrd_foxglove``: 127.0.0.1:8765, localhost
only), with the foxglove-sdk server. Messages go out as they arrive, still CDR-serialized,
with their ``ros2msg`` schemas (the same ones the bags carry), so the repository's layout
``foxglove/wbrd_layout.json`` shows the live graph as it shows a bag.
"""

from __future__ import annotations

from typing import Dict

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from wbrd_common import ros as wros
from wbrd_common.config import ConfigError

from .params import FoxgloveParams
from .playback import compile_regex
from .raw_topics import RawTopics
from .schema import message_definition


class FoxgloveBridge(Node):
    def __init__(self):
        super().__init__("wbrd_foxglove")
        import foxglove

        p, _ = wros.declare_typed(self, FoxgloveParams)
        try:
            self._include = compile_regex("topics", p.topics)
        except ValueError as exc:
            raise ConfigError(f"wbrd_foxglove: {exc}") from None
        try:
            self.server = foxglove.start_server(name="wbrd", host=p.host, port=p.port)
        except Exception as exc:  # port in use, bad address: one line, exit 2
            raise ConfigError(f"wbrd_foxglove: cannot serve on {p.host}:{p.port}: {exc}") from None
        self._foxglove = foxglove
        self.channels: Dict[str, object] = {}
        self.topics = RawTopics(
            self, lambda t: self._include is None or bool(self._include.search(t)), self._on_topic
        )
        self.topics.contract_topics()
        self.create_timer(
            p.discovery_period, self.topics.discover, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self.get_logger().info(f"Foxglove WebSocket on ws://{p.host}:{self.server.port}")

    def _on_topic(self, topic, type_name, spec):
        from foxglove import Channel, Schema

        try:
            schema = Schema(name=type_name, encoding="ros2msg", data=message_definition(type_name).encode())
        except FileNotFoundError:
            schema = None
        ch = Channel(topic, message_encoding="cdr", schema=schema)
        self.channels[topic] = ch
        return lambda data, recv, sent, ch=ch: ch.log(bytes(data), log_time=recv)

    def close(self) -> None:
        self.server.stop()


def main(args=None):
    raise SystemExit(
        wros.spin_node(
            FoxgloveBridge, args=args, node_help=wros.NodeHelp("wbrd_foxglove", __doc__, FoxgloveParams)
        )
    )


if __name__ == "__main__":
    main()
