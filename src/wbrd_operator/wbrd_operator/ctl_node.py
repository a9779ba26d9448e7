"""wbrd_ctl: the operator console of a running WBRD graph (no ``ros2`` CLI needed).

    wbrd_ctl [--domain ID] [--namespace NS] [--timeout S] [--json] COMMAND

Commands:
  status            the graph's nodes, the supervisor's mode (and whether it is armed), link
                    health (the bridge's diagnostics), the board's state, where an e-stop is
                    latched, the cups' vacuum; exit 0 when a graph answered
  watch             the same as one line, refreshed every --period s until Ctrl-C (--count N: N lines)
  arm               check the arm preconditions and arm (refused with every failed one named)
  start             start the gait (refused until armed where the graph requires an arm: hw, hil)
  stop              a running gait ends in the supervisor's safe stop (duty 0, both pumps holding)
  estop             latch the e-stop: the bridge first (the board applies duty 0), then the controller
  reset             clear the e-stop: the bridge (refused while the board's input is pressed), then the controller
  params [NODE...]  the running nodes' key parameters (--all: every parameter)

The graph is found by its ROS domain and namespace, which the launcher prints at start
(``graph mode=hw ROS_DOMAIN_ID=0 namespace=/wbrd ...``): ``--domain`` (default
``$ROS_DOMAIN_ID``, else 0, the hw graph's) and ``--namespace`` (default /wbrd). The DDS
settings the launcher gives its nodes (localhost discovery, UDP, config/fastdds.xml) are the
defaults here too; the environment wins. Exit codes: 0 done, 1 refused / failed / no graph,
2 usage. An operation is the calls of ``wbrd_common.operator.OPERATIONS``, made by
``wbrd_common.ros_operator`` (the Foxglove bridge makes the same ones).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Dict, List, Optional

from wbrd_common import contract
from wbrd_common.operator import OPERATIONS

from . import status as st


def reset_text(cause: int) -> str:
    """The board's reset-cause bits in words (``wbrd_bridge.protocol.RESET_NAMES``)."""
    from wbrd_bridge.protocol import RESET_NAMES

    return ", ".join(name for bit, name in RESET_NAMES.items() if cause & bit)


EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
COMMANDS = ("status", "watch", *OPERATIONS, "params")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="wbrd_ctl",
        description="the operator console of a running WBRD graph",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__[__doc__.index("Commands:") :] if __doc__ else None,
    )
    p.add_argument("command", choices=COMMANDS, metavar="COMMAND", help=" | ".join(COMMANDS))
    p.add_argument("nodes", nargs="*", help="params: the nodes to read (default: every one up)")
    p.add_argument("--domain", type=int, default=None, help="ROS_DOMAIN_ID (default $ROS_DOMAIN_ID, else 0)")
    p.add_argument(
        "--namespace", default=contract.NAMESPACE, help=f"graph namespace (default {contract.NAMESPACE})"
    )
    p.add_argument(
        "--timeout", type=float, default=1.5, help="s to find the graph / per service call (default 1.5)"
    )
    p.add_argument(
        "--wait",
        type=float,
        default=0.0,
        help="s to wait for a graph that is still starting (default 0: only --timeout)",
    )
    p.add_argument("--period", type=float, default=0.5, help="watch: s between lines (default 0.5)")
    p.add_argument("--count", type=int, default=0, help="watch: stop after N lines (default: until Ctrl-C)")
    p.add_argument("--all", action="store_true", help="params: every parameter, not only the key ones")
    p.add_argument("--json", action="store_true", help="the result as one JSON object (last line)")
    return p


def _dds_env(domain: int) -> None:
    """The launcher's DDS settings as defaults (the caller's environment wins)."""
    from wbrd_launch.launcher import dds_defaults

    from wbrd_common.config import config_dir

    for key, value in dds_defaults(config_dir()).items():
        os.environ.setdefault(key, value)
    os.environ["ROS_DOMAIN_ID"] = str(domain)


class Console:
    """One rclpy node that listens to the graph's state topics and calls its services."""

    def __init__(self, domain: int, namespace: str):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import String

        from wbrd_common import ros as wros

        self.rclpy = rclpy
        self.domain, self.namespace = domain, "/" + namespace.strip("/")
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(
            f"wbrd_ctl_{os.getpid()}", namespace=self.namespace, context=self.context
        )
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        # transient-local readers: the writers' last samples arrive at once (mode is latched;
        # board/state and /diagnostics writers keep theirs for late readers)
        latched = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=5,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self.mode: Optional[str] = None
        self.board: Optional[st.Board] = None
        self.board_at: Optional[float] = None
        self.diagnostics: Dict[str, st.Diagnostic] = {}
        n = self.node
        n.create_subscription(String, "mode", self._on_mode, latched)
        n.create_subscription(wros.msg_type("board/state"), "board/state", self._on_board, latched)
        n.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, latched)

    # ------------------------------------------------------------------ listening
    def _on_mode(self, msg) -> None:
        self.mode = msg.data

    def _on_board(self, m) -> None:
        self.board_at = time.monotonic()
        self.board = st.Board(
            duty=tuple(int(d) for d in m.duty),
            pumps=(bool(m.rear_pump), bool(m.front_pump)),
            vacuum_kpa=(float(m.rear_vacuum_kpa), float(m.front_vacuum_kpa)),
            sealed=(bool(m.rear_sealed), bool(m.front_sealed)),
            watchdog=bool(m.watchdog),
            estop=bool(m.estop),
            fault=bool(m.fault),
            frame_errors=int(m.frame_errors),
            rejected=int(m.rejected_frames),
            duty_cap=int(m.duty_cap),
            vacuum_saturated=bool(m.vacuum_saturated),
            reset_cause=reset_text(int(m.reset_cause)),
        )

    def _on_diag(self, msg) -> None:
        prefix = self.namespace.rstrip("/") + "/"
        for s in msg.status:
            if s.name.startswith(prefix):
                level = s.level[0] if isinstance(s.level, (bytes, bytearray)) else int(s.level)
                self.diagnostics[s.name[len(prefix) :]] = st.Diagnostic(
                    level, s.message, {kv.key: kv.value for kv in s.values}
                )

    def nodes(self) -> List[str]:
        from wbrd_common.ros_operator import nodes_up

        return sorted(n for n in nodes_up(self.node, self.namespace) if not n.startswith("wbrd_ctl_"))

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=max(0.0, min(0.02, end - time.monotonic())))

    def _complete(self, nodes: List[str]) -> bool:
        """Everything the graph should have told us has arrived: DDS discovers its processes
        one by one (some a second after the others), so what is seen must account for what
        must be there. Every graph but replay has a controller; a controller that requires an
        arm (its diagnostics say so) runs with a bridge (hw, hil); a bridge or a twin reports
        the board's state; the controller its mode."""
        if not nodes:
            return False
        if "wbrd_player" not in nodes and "wbrd_controller" not in nodes:
            return False
        if "wbrd_controller" in nodes:
            d = self.diagnostics.get("wbrd_controller")
            if self.mode is None or d is None:
                return False
            if d.values.get("require_arm") == "True" and "wbrd_bridge" not in nodes:
                return False
        if ("wbrd_bridge" in nodes or "wbrd_sim" in nodes) and self.board is None:
            return False
        return "wbrd_bridge" not in nodes or "wbrd_bridge" in self.diagnostics

    def find_graph(self, timeout: float, settle: float = 0.3) -> List[str]:
        """Spin until the graph's nodes and their state have been heard: at most ``timeout``
        s, and the node list unchanged for ``settle`` s (DDS discovers the graph's processes
        one by one)."""
        t0 = time.monotonic()
        changed = t0
        nodes: List[str] = []
        while time.monotonic() - t0 < timeout:
            self.spin(0.02)
            now_nodes = self.nodes()
            if now_nodes != nodes:
                nodes, changed = now_nodes, time.monotonic()
            if time.monotonic() - changed >= settle and self._complete(nodes):
                break
        return nodes

    def snapshot(self, nodes: List[str]) -> st.Snapshot:
        board = self.board
        if board is not None and self.board_at is not None:
            board.age = time.monotonic() - self.board_at
        return st.Snapshot(self.namespace, self.domain, nodes, self.mode, board, dict(self.diagnostics))

    # ------------------------------------------------------------------ acting
    def operation(self, name: str, timeout: float, nodes: List[str]):
        from wbrd_common.ros_operator import OperatorCalls

        def wait(future, t: float) -> bool:
            self.executor.spin_until_future_complete(future, timeout_sec=t)
            return future.done()

        return OperatorCalls(self.node, self.namespace, wait=wait).run(name, timeout, up=set(nodes))

    def parameters(self, nodes: List[str], every: bool, timeout: float):
        from rclpy.parameter import parameter_value_to_python
        from rclpy.parameter_client import AsyncParameterClient

        values: Dict[str, Dict[str, object]] = {}
        missing = []
        for node in nodes:
            client = AsyncParameterClient(self.node, f"{self.namespace}/{node}")
            if not client.wait_for_services(timeout_sec=timeout):
                missing.append(node)
                continue
            if every:
                f = client.list_parameters([], 0)
                self.executor.spin_until_future_complete(f, timeout_sec=timeout)
                names = sorted(f.result().result.names) if f.done() and f.result() else []
            else:
                names = list(st.KEY_PARAMS.get(node, ()))
            f = client.get_parameters(names)
            self.executor.spin_until_future_complete(f, timeout_sec=timeout)
            if not f.done() or f.result() is None:
                missing.append(node)
                continue
            got = {}
            for key, v in zip(names, f.result().values):
                value = parameter_value_to_python(v)
                if value is not None:
                    got[key] = list(value) if hasattr(value, "tolist") or isinstance(value, tuple) else value
            values[node] = got
        return values, missing

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


T0 = time.monotonic()  # module import: the console's own start (rclpy's import included)


def _emit(args, text: str, obj: dict) -> None:
    if args.json:
        print(json.dumps({**obj, "answered_in_s": round(time.monotonic() - T0, 3)}))
    else:
        print(text)


def run(args) -> int:
    domain = args.domain if args.domain is not None else int(os.environ.get("ROS_DOMAIN_ID") or 0)
    _dds_env(domain)
    con = Console(domain, args.namespace)
    try:
        nodes = con.find_graph(max(args.timeout, args.wait))
        if not nodes:
            msg = st.no_graph(domain, con.namespace)
            print(f"error: {msg}", file=sys.stderr)
            if args.json:
                print(json.dumps({"running": False, "error": msg}))
            return EXIT_FAILED
        if args.command == "status":
            snap = con.snapshot(nodes)
            _emit(args, st.report(snap), st.as_dict(snap))
            return EXIT_OK
        if args.command == "watch":
            return _watch(con, args)
        if args.command == "params":
            wanted = args.nodes or nodes
            values, missing = con.parameters([n for n in wanted if n in nodes], args.all, args.timeout)
            missing += [n for n in wanted if n not in nodes]
            _emit(args, st.params_text(values, missing), {"params": values, "missing": missing})
            return EXIT_OK if not missing else EXIT_FAILED
        out = con.operation(args.command, args.timeout, nodes)
        obj = {
            "operation": out.operation,
            "ok": out.ok,
            "error": out.error,
            "calls": [{"service": c.service, "outcome": c.outcome, "message": c.message} for c in out.calls],
        }
        _emit(args, out.text(), obj)
        return EXIT_OK if out.ok else EXIT_FAILED
    finally:
        con.close()


def _watch(con: Console, args) -> int:
    tty = sys.stdout.isatty() and not args.json
    n = 0
    try:
        while args.count <= 0 or n < args.count:
            snap = con.snapshot(con.nodes())
            if args.json:
                print(json.dumps(st.as_dict(snap)), flush=True)
            elif tty:
                print("\r\x1b[2K" + st.one_line(snap), end="", flush=True)
            else:
                print(st.one_line(snap), flush=True)
            n += 1
            con.spin(args.period)
    except KeyboardInterrupt:
        pass
    if tty:
        print()
    return EXIT_OK


def main(argv: Optional[List[str]] = None) -> int:
    args = parser().parse_args(argv)
    if args.nodes and args.command != "params":
        print(f"error: {args.command} takes no node names", file=sys.stderr)
        return EXIT_USAGE
    try:
        return run(args)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
