"""wbrd_recorder: records every topic of the graph to a rosbag2-compatible MCAP bag.

Subscribes (serialized, no deserialisation cost) to every contract topic from the start,
and to any other topic that appears on the graph (like ``ros2 bag record -a``), filtered by
``topics`` / ``exclude`` (regex). Every ``flush_period`` s (a steady-clock timer) the MCAP
chunk in progress is closed, compressed and written, and ``metadata.yaml`` is rewritten, so a
killed recorder loses at most that period and its folder always says what it holds
(``wbrd_bag recover DIR`` then completes the MCAP files). Splits by ``max_bag_duration`` /
``max_bag_size_mb``. On SIGINT/SIGTERM it writes the summary, the ``rosbag2`` metadata record
and metadata.yaml.

The parameters of the nodes in ``parameters_of`` (fetched from their parameter services
when they appear) go into the bag as MCAP metadata records ``wbrd_params/<node>`` (a
``ros__parameters`` YAML: re-drive reads it) and label the bag (``custom_data``: controller,
scenario, measurement).

A write failure (disk full, no permission, a folder that cannot be made) is ONE line on
stderr naming the cause and the bag; then ``on_failure`` decides: ``stop`` = exit 5 (the graph
script stops the walk), ``continue`` = recording stops, what was written is kept (closed if
possible), /diagnostics reports ERROR and the walk goes on.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Dict, Optional

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from wbrd_common import config as cfg
from wbrd_common import ros as wros
from wbrd_common.config import ConfigError
from wbrd_common.contract import QoSSpec

from .bag_writer import BagWriter, qos_yaml
from .params import RecorderParams
from .playback import compile_regex
from .raw_topics import IGNORED, RawTopics, import_type  # noqa: F401 (re-exported)

EXIT_RECORD_FAILED = 5
LABELS = {"wbrd_controller": ("controller", "cycles"), "wbrd_sim": ("scenario", "measurement")}


def record_qos(spec):
    """The recorder's subscription QoS: as offered, but KEEP_ALL history, so a recorder that
    falls behind slows a reliable publisher down (DDS flow control) instead of losing samples."""
    from rclpy.qos import HistoryPolicy

    q = wros.qos_profile(QoSSpec(spec.reliability, spec.durability, max(spec.depth, 1000)))
    q.history = HistoryPolicy.KEEP_ALL
    return q


def params_yaml(node: str, values: Dict[str, object]) -> str:
    """A node's flat parameters as a params file body ``/**/<node>: ros__parameters: {...}``."""
    return yaml.safe_dump({f"/**/{node}": {"ros__parameters": cfg.unflatten(values)}}, sort_keys=True)


class Recorder(Node):
    def __init__(self):
        super().__init__("wbrd_recorder")
        p, _ = wros.declare_typed(self, RecorderParams)
        self.cfg: RecorderParams = p
        try:
            self._include = compile_regex("topics", p.topics)
            self._exclude = compile_regex("exclude", p.exclude)
        except ValueError as exc:
            raise ConfigError(f"wbrd_recorder: {exc}") from None
        name = p.bag_name or time.strftime(f"wbrd_%Y%m%d_%H%M%S_d{os.environ.get('ROS_DOMAIN_ID', '0')}")
        self.folder = Path(p.output_dir) / name
        self.exit_code: Optional[int] = None
        self.failure: Optional[str] = None
        self.bag: Optional[BagWriter] = None
        self.topics = RawTopics(self, self._wanted, self._on_topic, qos=record_qos)
        self._params_done: Dict[str, bool] = {}
        self._param_clients: Dict[str, object] = {}
        self._diag = wros.create_pub(self, "/diagnostics")
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        try:
            self.bag = BagWriter(
                self.folder,
                flush_period=p.flush_period,
                compression=p.compression,
                max_duration=p.max_bag_duration,
                max_size=int(p.max_bag_size_mb * 1e6),
                custom_data={"recorded_by": "wbrd_recorder", "namespace": self.get_namespace()},
            )
        except (OSError, FileExistsError) as exc:
            self._fail(exc)
            return
        self.topics.contract_topics()
        self.create_timer(p.discovery_period, self._discover, clock=steady)
        self.create_timer(p.flush_period, self._flush, clock=steady)
        for n in (s.strip() for s in p.parameters_of.split(",")):
            if n:
                self._params_done[n] = False
        if self._params_done:
            self.create_timer(0.5, self._fetch_parameters, clock=steady)
        self.get_logger().info(
            f"recording to {self.folder} (compression {p.compression}, flush every {p.flush_period:g} s)"
        )

    # ------------------------------------------------------------------ failures
    def _fail(self, exc: BaseException) -> None:
        """One clear line, then the safe state the ``on_failure`` option asks for."""
        if self.failure is not None:
            return
        what = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        where = getattr(exc, "filename", None) or self.folder
        self.failure = f"{what}: {where}"
        action = (
            "stopping the graph (on_failure=stop)"
            if self.cfg.on_failure == "stop"
            else "recording stopped, the walk goes on (on_failure=continue)"
        )
        print(
            f"[wbrd_recorder] recording failed: {self.failure}; messages written so far are kept in "
            f"{self.folder}; {action}",
            file=sys.stderr,
            flush=True,
        )
        self.topics.drop_all()
        if self.bag is not None:
            try:
                self.bag.close()
            except Exception:  # the disk is still full: the flushed chunks remain (recoverable)
                pass
        if self.cfg.on_failure == "stop":
            self.exit_code = EXIT_RECORD_FAILED

    def _guard(self, fn, *args) -> None:
        if self.failure is not None:
            return
        try:
            fn(*args)
        except OSError as exc:
            self._fail(exc)

    # ------------------------------------------------------------------ topics
    def _wanted(self, topic: str) -> bool:
        if topic in IGNORED:
            return False
        if self._include is not None and not self._include.search(topic):
            return False
        return not (self._exclude is not None and self._exclude.search(topic))

    def _on_topic(self, topic, type_name, spec):
        if self.failure is not None:
            return None
        try:
            self.bag.add_topic(topic, type_name, qos_yaml(spec.reliability, spec.durability, spec.depth))
        except OSError as exc:
            self._fail(exc)
            return None
        return lambda data, recv, sent, topic=topic: self._guard(self.bag.write, topic, data, recv, sent)

    def _discover(self):
        if self.failure is None:
            self.topics.discover()

    def _flush(self):
        if self.bag is not None:
            self._guard(self.bag.flush)

    # ------------------------------------------------------------------ parameters of other nodes
    def _fetch_parameters(self):
        from rclpy.parameter_client import AsyncParameterClient

        for node, done in self._params_done.items():
            if done or self.failure is not None:
                continue
            client = self._param_clients.get(node)
            if client is None:
                client = self._param_clients[node] = AsyncParameterClient(
                    self, f"{self.get_namespace().rstrip('/')}/{node}"
                )
            if getattr(client, "_wbrd_pending", False) or not client.services_are_ready():
                continue
            client._wbrd_pending = True
            client.list_parameters([], 0, callback=lambda f, n=node, c=client: self._on_list(n, c, f))

    def _on_list(self, node, client, future):
        try:
            names = list(future.result().result.names)
        except Exception:
            client._wbrd_pending = False
            return
        client.get_parameters(names, callback=lambda f, n=node, ns=names: self._on_values(n, ns, f))

    def _on_values(self, node, names, future):
        from rclpy.parameter import parameter_value_to_python

        try:
            values = {k: parameter_value_to_python(v) for k, v in zip(names, future.result().values)}
        except Exception:
            self._param_clients[node]._wbrd_pending = False
            return
        values = {
            k: (list(v) if isinstance(v, (list, tuple)) or hasattr(v, "tolist") else v)
            for k, v in values.items()
            if k not in ("use_sim_time", "start_type_description_service")
        }
        self._params_done[node] = True
        for key in LABELS.get(node, ()):
            if key in values:
                self.bag.custom_data[key] = str(values[key])
        self._guard(self.bag.add_metadata, f"wbrd_params/{node}", {"yaml": params_yaml(node, values)})
        self.get_logger().info(f"stored the {len(values)} parameters of {node} in the bag")

    # ------------------------------------------------------------------ status
    def _publish_diagnostics(self):
        if self.failure is not None:
            self._diag.publish(
                wros.diagnostic_array(
                    self,
                    DiagnosticStatus.ERROR,
                    "recording failed",
                    {"bag": str(self.folder), "error": self.failure},
                )
            )
            return
        self._diag.publish(
            wros.diagnostic_array(
                self,
                DiagnosticStatus.OK,
                "recording",
                {"bag": str(self.folder), "messages": self.bag.message_count, "topics": self.topics.active},
            )
        )

    def close(self):
        if self.bag is None or self.failure is not None:
            return
        try:
            self.bag.close()
        except OSError as exc:
            print(
                f"[wbrd_recorder] closing the bag failed: {exc.strerror or exc}: {self.folder} "
                "(`wbrd_bag recover` completes it)",
                file=sys.stderr,
                flush=True,
            )
            return
        self.get_logger().info(f"closed {self.folder} ({self.bag.message_count} messages)")


# within the SIGINT step of the graph script's stop (5 s before it escalates to SIGTERM): a
# publisher outside the graph that goes on (the board emulator's joint model) ends the drain
# at DRAIN_MAX, and the launcher does not report a recorder that "ignored SIGINT"
DRAIN_QUIET, DRAIN_MAX = 0.3, 4.0


def _run(node: Recorder, executor) -> int:
    """Spin until SIGINT/SIGTERM (or a failure with on_failure=stop), then DRAIN: keep taking
    what the subscriptions already hold until nothing came for 0.3 s (at most 4 s), so the
    messages queued when the stop signal arrived are in the bag, not lost with the process."""
    import signal

    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(1))
    while rclpy.ok() and node.exit_code is None and not stop:
        executor.spin_once(timeout_sec=0.1)
    if node.exit_code is not None or not rclpy.ok():
        return node.exit_code or 0
    end = time.monotonic() + DRAIN_MAX
    quiet_since = time.monotonic()
    while time.monotonic() < end and time.monotonic() - quiet_since < DRAIN_QUIET and node.exit_code is None:
        before = node.bag.message_count if node.bag is not None else 0
        executor.spin_once(timeout_sec=0.05)
        if node.bag is not None and node.bag.message_count != before:
            quiet_since = time.monotonic()
    return node.exit_code or 0


def main(args=None):
    raise SystemExit(
        wros.spin_node(
            Recorder, args=args, run=_run, node_help=wros.NodeHelp("wbrd_recorder", __doc__, RecorderParams)
        )
    )


if __name__ == "__main__":
    main()
