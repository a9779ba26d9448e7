"""The Foxglove bridge's operator services and read-only parameters, without ROS: the service
table follows wbrd_common.operator.OPERATIONS, a request is {} (or empty), the response carries
Trigger's success/message and every call, operations run one at a time, and a set of
parameters is refused with a status while the values stay. Plus the real SDK server with these
services, seen by a plain WebSocket client (the advertisement Foxglove's Call Service panel
reads: json encoding, JSON Schemas)."""

import json
import threading

import pytest
from websockets.sync.client import connect
from ws_util import free_port

from wbrd_bag.foxglove_params import READ_ONLY, ReadOnlyParameters, param_name, select, to_foxglove
from wbrd_bag.foxglove_services import OperatorServices, parse_request, response_payload, service_name
from wbrd_common.operator import OPERATIONS
from wbrd_common.ros_operator import CallResult, Outcome


def _outcome(op: str, *calls: CallResult, error: str = "") -> Outcome:
    return Outcome(op, list(calls), error)


def test_service_names_follow_the_operations_table():
    svc = OperatorServices(lambda op: _outcome(op), "/wbrd", OPERATIONS)
    names = [s.name for s in svc.services()]
    assert names == [f"/wbrd/operator/{op}" for op in OPERATIONS]
    assert names[3] == service_name("/wbrd/", "estop") == "/wbrd/operator/estop"
    assert {s.schema.name for s in svc.services()} == {"wbrd/Operation"}


@pytest.mark.parametrize("payload", [b"", b"{}", b'  {"ignored": 1} ', b"\n"])
def test_a_request_is_empty_or_a_json_object(payload):
    parse_request(payload)


@pytest.mark.parametrize(
    "payload, why", [(b"[]", "JSON object"), (b"estop", "not JSON"), (b"1", "JSON object")]
)
def test_other_requests_fail_with_the_reason(payload, why):
    with pytest.raises(ValueError, match=why):
        parse_request(payload)


def test_the_response_says_ok_and_every_call():
    out = _outcome(
        "estop",
        CallResult("/wbrd/wbrd_bridge/estop", "ok", "latched"),
        CallResult("/wbrd/wbrd_controller/estop", "timeout", "no answer within 1 s"),
    )
    r = json.loads(response_payload(out))
    assert r["success"] is False
    assert r["message"] == (
        "estop: /wbrd/wbrd_bridge/estop ok: latched\nestop: /wbrd/wbrd_controller/estop timeout: no answer within 1 s"
    )
    assert [c["outcome"] for c in r["calls"]] == ["ok", "timeout"]
    r = json.loads(response_payload(_outcome("reset", error="no graph: none of x is running in /wbrd")))
    assert r == {"success": False, "message": "reset: no graph: none of x is running in /wbrd", "calls": []}


def test_operations_run_one_at_a_time():
    """Two calls from two SDK threads: the second operation starts after the first ended."""
    inside = threading.Event()
    release = threading.Event()
    log = []

    def run(op):
        log.append(f"begin {op}")
        if op == "reset":
            inside.set()
            release.wait(10)
        log.append(f"end {op}")
        return _outcome(op, CallResult("s", "ok", ""))

    svc = OperatorServices(run, "/wbrd", OPERATIONS)
    first = threading.Thread(target=svc.handle, args=("reset", b"{}"))
    first.start()
    assert inside.wait(10)
    second = threading.Thread(target=svc.handle, args=("estop", b"{}"))
    second.start()
    second.join(0.2)  # the e-stop waits on the lock while the reset runs
    assert log == ["begin reset"]
    release.set()
    first.join(10)
    second.join(10)
    assert log == ["begin reset", "end reset", "begin estop", "end estop"]


def _params(values, silent=()):
    statuses = []
    ro = ReadOnlyParameters(lambda: (dict(values), list(silent)), lambda m, w: statuses.append((m, w)))
    return ro, statuses


def test_parameters_are_read_and_typed():
    name = param_name("/wbrd", "wbrd_controller", "gait.phase_duration")
    assert name == "/wbrd/wbrd_controller.gait.phase_duration"
    ro, statuses = _params(
        {name: 4.0, "/wbrd/wbrd_bridge.port": "/dev/ttyACM0", "/wbrd/wbrd_controller.cycles": 1}
    )
    got = {p.name: p.get_value() for p in ro.on_get_parameters(None, [])}
    assert got == {name: 4.0, "/wbrd/wbrd_bridge.port": "/dev/ttyACM0", "/wbrd/wbrd_controller.cycles": 1}
    assert isinstance(got[name], float)  # a whole 4.0 stays a float (the Float64 hint)
    assert [p.name for p in ro.on_get_parameters(None, ["/wbrd/wbrd_bridge.port", "nope"])] == [
        "/wbrd/wbrd_bridge.port"
    ]
    assert statuses == []
    assert select({"b": 1, "a": 2}, []) == {"a": 2, "b": 1}
    assert to_foxglove("x", [1.0, 2.0]).get_value() == [1.0, 2.0]


def test_a_silent_node_is_named_in_a_status():
    ro, statuses = _params({"/wbrd/wbrd_sim.scenario": ""}, silent=["wbrd_camera"])
    assert [p.name for p in ro.on_get_parameters(None, [])] == ["/wbrd/wbrd_sim.scenario"]
    assert statuses == [("wbrd_foxglove: no parameters from wbrd_camera (no answer in time)", True)]


def test_a_set_is_refused_and_the_values_stay():
    from foxglove import Parameter

    ro, statuses = _params({"/wbrd/wbrd_controller.cycles": 3, "/wbrd/wbrd_bridge.duty_cap": 255})
    back = ro.on_set_parameters(None, [Parameter("/wbrd/wbrd_controller.cycles", value=5)])
    assert [(p.name, p.get_value()) for p in back] == [("/wbrd/wbrd_controller.cycles", 3)]
    assert ro.refused == 1
    ((msg, warning),) = statuses
    assert (
        warning and msg.startswith(READ_ONLY) and msg.endswith("refused setting /wbrd/wbrd_controller.cycles")
    )


def test_the_sdk_server_advertises_the_services_as_the_call_service_panel_reads_them():
    """The real foxglove-sdk server with these services and listener; a call of estop through
    the protocol (binary Service Call Request, op 2) reaches ``run`` and the JSON answer comes
    back (op 3); a bad request comes back as a Service Call Failure."""
    import struct

    from foxglove.websocket import Capability

    import foxglove

    ran = []
    svc = OperatorServices(
        lambda op: ran.append(op) or _outcome(op, CallResult("s", "ok", "done")), "/wbrd", OPERATIONS
    )
    ro, _ = _params({"/wbrd/wbrd_controller.cycles": 3})
    server = foxglove.start_server(
        name="wbrd",
        port=free_port(),
        capabilities=[Capability.Services, Capability.Parameters],
        supported_encodings=["json"],
        services=svc.services(),
        server_listener=ro,
    )
    try:
        with connect(f"ws://127.0.0.1:{server.port}", subprotocols=["foxglove.sdk.v1"], open_timeout=5) as ws:
            info, adv = None, None
            while adv is None:
                msg = json.loads(ws.recv(timeout=10))
                info = msg if msg["op"] == "serverInfo" else info
                adv = msg if msg["op"] == "advertiseServices" else None
            assert {"services", "parameters"} <= set(info["capabilities"]) and info["supportedEncodings"] == [
                "json"
            ]
            by_name = {s["name"]: s for s in adv["services"]}
            assert sorted(by_name) == sorted(f"/wbrd/operator/{op}" for op in OPERATIONS)
            estop = by_name["/wbrd/operator/estop"]
            assert (
                estop["request"]["encoding"] == "json" and estop["request"]["schemaEncoding"] == "jsonschema"
            )
            assert json.loads(estop["response"]["schema"])["properties"]["success"] == {
                "type": "boolean",
                "description": "every call answered ok (or its node is not in this graph)",
            }

            def call(call_id: int, payload: bytes) -> None:
                ws.send(struct.pack("<BIII", 2, estop["id"], call_id, 4) + b"json" + payload)

            call(7, b"{}")
            call(8, b"[1]")
            answers = {}
            while len(answers) < 2:
                frame = ws.recv(timeout=10)
                if isinstance(frame, bytes) and frame[0] == 3:
                    _sid, cid, n = struct.unpack_from("<III", frame, 1)
                    answers[cid] = json.loads(frame[13 + n :])
                elif isinstance(frame, str) and json.loads(frame)["op"] == "serviceCallFailure":
                    f = json.loads(frame)
                    answers[f["callId"]] = f
            assert answers[7]["success"] is True and answers[7]["message"] == "estop: s ok: done"
            assert "JSON object" in answers[8]["message"]
            assert ran == ["estop"]
    finally:
        server.stop()
