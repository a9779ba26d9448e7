"""The operator's operations as Foxglove WebSocket services (what ``wbrd_foxglove`` advertises
with the ``services`` capability), so the layout's Call Service panels can e-stop, reset, arm,
start and stop the graph. Pure: no ROS here; ``run(operation)`` is the one runner of the
operations (``wbrd_common.ros_operator.OperatorCalls.run``), given by the node.

One service per operation of ``wbrd_common.operator.OPERATIONS``, named
``<namespace>/operator/<operation>`` (e.g. ``/wbrd/operator/estop``): an operation is several
ROS service calls in order (e-stop: the bridge's, then the controller's), not one ROS service,
so it gets a name of its own beside the nodes' services.

Encoding: ``json`` (the server's only supported encoding), request and response described by
JSON Schemas (``jsonschema``). Foxglove's Call Service panel sends its request editor's text
(``{}`` here) as the request when the server's encodings include json (it picks the first of
json / ros1 / cdr the server lists, and json needs no message definition to write), and
shows the response as JSON; ``@foxglove/ws-protocol``'s client sends and reads the same
bytes. A ``ros2msg``/``cdr`` std_srvs/srv/Trigger schema (what ros-foxglove-bridge
advertises for ROS services) would need a CDR writer in every client and could not carry the
per-call lines. The response keeps Trigger's two fields (``success``, ``message``: every
call's line, ``Outcome.text()``) and adds ``calls``, one object per call made or skipped.

A request that is not a JSON object fails the call (the client gets a Service Call Failure
with the reason); its fields are ignored (the operations take no arguments).
"""

from __future__ import annotations

import json
import threading
from typing import Any, Callable, Dict, Iterable, List

OPERATOR_SCHEMA_NAME = "wbrd/Operation"
REQUEST_SCHEMA: Dict[str, Any] = {
    "title": "wbrd operator request (no fields)",
    "type": "object",
    "properties": {},
}
RESPONSE_SCHEMA: Dict[str, Any] = {
    "title": "wbrd operator response",
    "type": "object",
    "properties": {
        "success": {
            "type": "boolean",
            "description": "every call answered ok (or its node is not in this graph)",
        },
        "message": {
            "type": "string",
            "description": "one line per call: '<op>: <service> <outcome>: <reply>'",
        },
        "calls": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "service": {"type": "string"},
                    "outcome": {"type": "string", "description": "ok | refused | timeout | skipped"},
                    "message": {"type": "string"},
                },
            },
        },
    },
}


def service_name(namespace: str, operation: str) -> str:
    """The Foxglove service name of ``operation`` ("/wbrd", "estop" -> "/wbrd/operator/estop")."""
    return f"{namespace.rstrip('/')}/operator/{operation}"


def parse_request(payload: bytes) -> None:
    """Accept an empty payload or a JSON object (its fields ignored); anything else raises."""
    text = bytes(payload).decode("utf-8", errors="replace").strip()
    if not text:
        return
    try:
        req = json.loads(text)
    except ValueError as exc:
        raise ValueError(f"request is not JSON ({exc}); send {{}}") from None
    if not isinstance(req, dict):
        raise ValueError(f"request must be a JSON object, got {type(req).__name__}; send {{}}")


def response_payload(outcome) -> bytes:
    """The JSON response for an ``ros_operator.Outcome``."""
    return json.dumps(
        {
            "success": bool(outcome.ok),
            "message": outcome.text(),
            "calls": [
                {"service": c.service, "outcome": c.outcome, "message": c.message} for c in outcome.calls
            ],
        }
    ).encode()


class OperatorServices:
    """The handlers: each parses the request, runs its operation through ``run`` and answers.

    The SDK calls handlers on its own threads, one per call, so two panels pressed together run
    at once; the operations are serialized by a lock (an e-stop pressed during a reset runs
    after it, in full, so the last thing done is the e-stop, never an interleaving that leaves
    one latch set and the other cleared)."""

    def __init__(self, run: Callable[[str], Any], namespace: str, operations: Iterable[str]):
        self._run = run
        self.namespace = namespace
        self.operations = list(operations)
        self._lock = threading.Lock()

    def handle(self, operation: str, payload: bytes) -> bytes:
        parse_request(payload)
        with self._lock:
            outcome = self._run(operation)
        return response_payload(outcome)

    def services(self) -> List[Any]:
        """The ``foxglove.Service`` list for ``start_server(services=...)``."""
        from foxglove import MessageSchema, Schema, Service, ServiceSchema

        def schema(name: str, body: Dict[str, Any]) -> MessageSchema:
            return MessageSchema(
                encoding="json",
                schema=Schema(name=name, encoding="jsonschema", data=json.dumps(body).encode()),
            )

        svc_schema = ServiceSchema(
            name=OPERATOR_SCHEMA_NAME,
            request=schema(f"{OPERATOR_SCHEMA_NAME}_Request", REQUEST_SCHEMA),
            response=schema(f"{OPERATOR_SCHEMA_NAME}_Response", RESPONSE_SCHEMA),
        )
        return [
            Service(service_name(self.namespace, op), schema=svc_schema, handler=self.handler(op))
            for op in self.operations
        ]

    def handler(self, operation: str) -> Callable[[Any], bytes]:
        """The SDK's handler for ``operation`` (``ServiceRequest`` -> response bytes)."""

        def handle(request: Any) -> bytes:
            return self.handle(operation, request.payload)

        return handle
