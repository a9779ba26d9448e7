"""wbrd_foxglove: the live Foxglove view of the graph (started by the graph script's
``--foxglove``). Serves every topic (contract topics from the start, others once they
appear; ``topics`` regex to narrow) over the Foxglove WebSocket protocol on
``ws://<host>:<port>`` (config/recorder.yaml ``wbrd_foxglove``: 127.0.0.1:8765, localhost
only), with the foxglove-sdk server. Messages go out as they arrive, still CDR-serialized,
with their ``ros2msg`` schemas (the same ones the bags carry), so the repository's layout
``foxglove/wbrd_layout.json`` shows the live graph as it shows a bag.

It also lets the operator act (capabilities ``services`` and ``parameters``):

* one service per operator operation, ``/wbrd/operator/<arm|start|stop|estop|reset>``
  (:mod:`.foxglove_services`: json, the encoding Foxglove's Call Service panel sends), run by
  ``wbrd_common.ros_operator.OperatorCalls``, the same runner as the console's. The SDK
  calls a service handler on a thread of its own (not the thread rclpy's executor spins
  this node on); the handler sends the ROS requests from there and waits on each reply with
  ``ros_operator.wait_threaded`` (an event the executor's thread sets when the reply
  arrives). That is safe with rclpy: ``Client.call_async`` takes the client's lock, the
  executor completes the future, and every Trigger client is made here at start-up, on the
  executor's thread, so none is created while the executor builds its wait set.
* the running nodes' parameters, read-only (:mod:`.foxglove_params`): each get reads them
  live from every node in the namespace through its ``~/list_parameters`` and
  ``~/get_parameters`` services (``param_timeout`` per node) -- the values in force, after
  every params file and ``-p``, which no log line gives as reliably; a set is refused with a
  Warning status.
"""

from __future__ import annotations

import threading
from typing import Any, Dict, List, Tuple

from rcl_interfaces.srv import GetParameters, ListParameters
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python

from wbrd_common import contract
from wbrd_common import ros as wros
from wbrd_common import ros_operator as ops
from wbrd_common.config import ConfigError
from wbrd_common.operator import OPERATIONS, service_name

from .foxglove_params import ReadOnlyParameters, param_name
from .foxglove_services import OperatorServices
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
        from foxglove.websocket import Capability

        from foxglove import StatusLevel

        self.params = p
        self.namespace = contract.NAMESPACE
        self.calls = ops.OperatorCalls(self, self.namespace, wait=ops.wait_threaded)
        for op_calls in OPERATIONS.values():  # every Trigger client now, on the executor's thread
            for call in op_calls:
                self.calls.client(service_name(self.namespace, call))
        self.operator = OperatorServices(
            lambda op: self.calls.run(op, timeout=p.call_timeout), self.namespace, OPERATIONS
        )
        self._param_clients: Dict[str, Tuple[Any, Any]] = {}
        self._param_lock = threading.Lock()
        self.parameters = ReadOnlyParameters(
            self.read_parameters,
            lambda msg, warn: self.server.publish_status(
                msg, StatusLevel.Warning if warn else StatusLevel.Info, "wbrd_foxglove.parameters"
            ),
        )
        try:
            self.server = foxglove.start_server(
                name="wbrd",
                host=p.host,
                port=p.port,
                capabilities=[Capability.Services, Capability.Parameters],
                supported_encodings=["json"],
                services=self.operator.services(),
                server_listener=self.parameters,
            )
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
        self.get_logger().info(
            f"Foxglove WebSocket on ws://{p.host}:{self.server.port}; operator services "
            f"{', '.join(s.name for s in self.operator.services())}; parameters read-only"
        )

    def _param_clients_of(self, node: str) -> Tuple[Any, Any]:
        with self._param_lock:
            if node not in self._param_clients:
                base = f"{self.namespace.rstrip('/')}/{node}"
                self._param_clients[node] = (
                    self.create_client(ListParameters, f"{base}/list_parameters"),
                    self.create_client(GetParameters, f"{base}/get_parameters"),
                )
            return self._param_clients[node]

    def _ask(self, client, request) -> Any:
        """One request, answered within ``param_timeout`` (called on an SDK thread)."""
        t = self.params.param_timeout
        if not client.wait_for_service(timeout_sec=t):
            return None
        future = client.call_async(request)
        return future.result() if ops.wait_threaded(future, t) else None

    def read_parameters(self) -> Tuple[Dict[str, Any], List[str]]:
        """Every parameter of every other node in the namespace, ``{name: value}``, and the
        nodes that did not answer in time."""
        values: Dict[str, Any] = {}
        silent: List[str] = []
        for node in sorted(ops.nodes_up(self, self.namespace) - {self.get_name()}):
            list_cli, get_cli = self._param_clients_of(node)
            listed = self._ask(list_cli, ListParameters.Request())
            names = list(listed.result.names) if listed is not None else []
            got = self._ask(get_cli, GetParameters.Request(names=names)) if names else None
            if got is None or len(got.values) != len(names):
                silent.append(node)
                continue
            for name, value in zip(names, got.values):
                values[param_name(self.namespace, node, name)] = parameter_value_to_python(value)
        return values, silent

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
