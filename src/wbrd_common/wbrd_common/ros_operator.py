"""Running the operator's operations (``wbrd_common.operator.OPERATIONS``) on a live graph:
the one implementation the console (``wbrd_ctl``) and the Foxglove bridge (``wbrd_foxglove``)
both call, so "e-stop" is the same calls in the same order from either.

Each call of an operation is a std_srvs/Trigger request to ``<namespace>/<node>/<service>``.
First every call's service is waited for at once (up to the timeout: DDS discovers a graph's
processes one by one, and a console started a moment ago may not have seen them all); a
call whose service did not appear and whose node is not in the graph either is *skipped*
(the sim graph has no bridge), never one whose node is there. A call refused (``success``
false), or whose service or answer did not come within the timeout, *fails* the operation
and the calls after it are not made (an e-stop the bridge did not take must not look done);
an operation none of whose services or nodes is found fails with "no graph". (A wbrd_ctl
``reset`` once skipped the controller's call because the console's node list did not show the
controller yet: the e-stop stayed latched in the controller while the console said done.) ``wait`` decides how a call's future is
awaited: by spinning ``node`` here (the console, which owns its node) or by an event while
another thread spins it (:func:`wait_threaded`, the Foxglove bridge's service handlers run
on the SDK's threads).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Set, Tuple

import rclpy
from std_srvs.srv import Trigger

from . import contract
from .operator import OPERATIONS, service_name

Wait = Callable[[object, float], bool]  # (future, timeout s) -> done


@dataclass(frozen=True)
class CallResult:
    service: str
    outcome: str  # ok | refused | timeout | skipped
    message: str

    @property
    def ok(self) -> bool:
        return self.outcome in ("ok", "skipped")


@dataclass
class Outcome:
    operation: str
    calls: List[CallResult] = field(default_factory=list)
    error: str = ""  # set when the operation could not run at all (no graph, unknown name)

    @property
    def ok(self) -> bool:
        return not self.error and all(c.ok for c in self.calls)

    def text(self) -> str:
        """One line per call, e.g. ``estop: /wbrd/wbrd_bridge/estop ok: e-stop latched``."""
        if self.error:
            return f"{self.operation}: {self.error}"
        return "\n".join(f"{self.operation}: {c.service} {c.outcome}: {c.message}" for c in self.calls)


def nodes_up(node, namespace: str = contract.NAMESPACE) -> Set[str]:
    """Names of the nodes the graph shows in ``namespace`` (as this node's DDS sees it now)."""
    ns = "/" + namespace.strip("/")
    return {name for name, n_ns in node.get_node_names_and_namespaces() if n_ns.rstrip("/") == ns.rstrip("/")}


def wait_spinning(node) -> Wait:
    """Await a future by spinning ``node`` here (a caller that owns its node)."""

    def wait(future, timeout: float) -> bool:
        rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
        return future.done()

    return wait


def wait_threaded(future, timeout: float) -> bool:
    """Await a future that another thread's executor completes."""
    done = threading.Event()
    future.add_done_callback(lambda _f: done.set())
    return done.wait(timeout) or future.done()


class OperatorCalls:
    """The operations on one node's graph view; clients are made once per service."""

    def __init__(self, node, namespace: str = contract.NAMESPACE, wait: Optional[Wait] = None):
        self.node = node
        self.namespace = namespace
        self.wait = wait or wait_spinning(node)
        self._clients: Dict[str, object] = {}

    def client(self, name: str):
        if name not in self._clients:
            self._clients[name] = self.node.create_client(Trigger, name)
        return self._clients[name]

    def run(self, operation: str, timeout: float = 1.0, up: Optional[Set[str]] = None) -> Outcome:
        """Make ``operation``'s calls in order (module docstring); ``timeout`` s per call,
        service discovery included. ``up``: the nodes in the graph (default: asked now)."""
        out = Outcome(operation)
        calls: Tuple[Tuple[str, str], ...] = OPERATIONS.get(operation, ())
        if not calls:
            out.error = f"unknown operation (one of {', '.join(OPERATIONS)})"
            return out
        names = [service_name(self.namespace, call) for call in calls]
        ready = self._wait_services(names, timeout)
        up = set(up or ()) | nodes_up(self.node, self.namespace)
        if not any(ready.values()) and not any(n in up for n, _ in calls):
            out.error = (
                f"no graph: none of {', '.join(sorted({n for n, _ in calls}))} is running in {self.namespace}"
            )
            return out
        for call, name in zip(calls, names):
            if not ready[name]:
                if call[0] in up:
                    result = CallResult(
                        name, "timeout", f"{call[0]} is up but {name} did not appear within {timeout:g} s"
                    )
                else:
                    result = CallResult(name, "skipped", f"{call[0]} is not part of this graph")
            else:
                result = self._call(name, timeout)
            out.calls.append(result)
            if not result.ok:
                break
        return out

    def _wait_services(self, names, timeout: float) -> Dict[str, bool]:
        """Every service of ``names`` available? Waited for together, at most ``timeout`` s."""
        clients = {n: self.client(n) for n in names}
        end = time.monotonic() + timeout
        ready = {n: c.service_is_ready() for n, c in clients.items()}
        while not all(ready.values()) and time.monotonic() < end:
            time.sleep(0.01)  # discovery runs in the DDS threads; nothing to spin here
            ready = {n: ok or clients[n].service_is_ready() for n, ok in ready.items()}
        return ready

    def _call(self, name: str, timeout: float) -> CallResult:
        future = self.client(name).call_async(Trigger.Request())
        if not self.wait(future, timeout) or future.result() is None:
            return CallResult(name, "timeout", f"no answer within {timeout:g} s")
        res = future.result()
        return CallResult(name, "ok" if res.success else "refused", res.message)
