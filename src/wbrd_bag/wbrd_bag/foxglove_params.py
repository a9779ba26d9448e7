"""The graph's parameters over the Foxglove WebSocket protocol (the ``parameters`` capability of
``wbrd_foxglove``), read-only. Pure: no ROS here; ``read()`` (the node's) returns the running
nodes' parameters.

Names follow ros-foxglove-bridge: ``<node's full name>.<parameter>``, e.g.
``/wbrd/wbrd_controller.gait.phase_duration``. Every get (Foxglove's app asks for all of
them on connect and every 15 s) reads the nodes afresh, so a value shown is the one in force.

A set is refused: the gains, the gait timing, the duty cap and the port are read once when a
node starts, and changing them mid-walk is unsafe anyway (the supervisor's Ts, the certificate
of the gains). The refusal is a status message (Warning) naming the parameters, and the
answer to the set carries their unchanged values, so the app's optimistic edit snaps back.
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Iterable, List, Optional, Tuple

READ_ONLY = (
    "wbrd_foxglove: parameters are read-only here (changing them mid-walk is unsafe; set them in "
    "config/*.yaml or with --params FILE and restart the graph)"
)

Read = Callable[[], Tuple[Dict[str, Any], List[str]]]  # -> (name -> value, nodes that did not answer)


def param_name(namespace: str, node: str, name: str) -> str:
    """``("/wbrd", "wbrd_controller", "supervisor.ts")`` -> ``/wbrd/wbrd_controller.supervisor.ts``."""
    return f"{namespace.rstrip('/')}/{node}.{name}"


def to_foxglove(name: str, value: Any):
    """A ``foxglove.Parameter`` for a ROS parameter's Python value; floats carry the float64 hint
    (a whole 4.0 would otherwise reach the client as the integer 4)."""
    from foxglove import Parameter, ParameterType

    if hasattr(value, "tolist"):  # rclpy gives integer and double arrays as array.array
        value = value.tolist()
    if isinstance(value, float):
        return Parameter(name, value=value, type=ParameterType.Float64)
    if isinstance(value, (list, tuple)):
        items = list(value)
        if items and all(isinstance(v, float) for v in items):
            return Parameter(name, value=items, type=ParameterType.Float64Array)
        return Parameter(name, value=items)
    if isinstance(value, (bytes, bytearray)):
        return Parameter(name, value=bytes(value), type=ParameterType.ByteArray)
    return Parameter(name, value=value)


def select(values: Dict[str, Any], names: Iterable[str]) -> Dict[str, Any]:
    """``values`` narrowed to ``names`` (none named: all), in name order."""
    wanted = set(names)
    return {k: values[k] for k in sorted(values) if not wanted or k in wanted}


def refusal(names: Iterable[str]) -> str:
    return f"{READ_ONLY}: refused setting {', '.join(sorted(names)) or 'nothing'}"


class ReadOnlyParameters:
    """The server listener's parameter callbacks (``foxglove.websocket.ServerListener``).
    ``status(message, warning)`` publishes a status message to the clients."""

    def __init__(self, read: Read, status: Callable[[str, bool], None]):
        self._read = read
        self._status = status
        self.refused = 0

    def _values(self, names: Iterable[str]) -> List[Any]:
        values, silent = self._read()
        if silent:
            self._status(
                f"wbrd_foxglove: no parameters from {', '.join(sorted(silent))} (no answer in time)", True
            )
        return [to_foxglove(k, v) for k, v in select(values, names).items()]

    def on_get_parameters(self, client, param_names: List[str], request_id: Optional[str] = None):
        return self._values(param_names)

    def on_set_parameters(self, client, parameters, request_id: Optional[str] = None):
        names = [p.name for p in parameters]
        self.refused += 1
        self._status(refusal(names), True)
        return self._values(names) if names else []
