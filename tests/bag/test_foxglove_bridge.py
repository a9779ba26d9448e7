"""The live Foxglove bridge: a plain WebSocket client speaking the Foxglove WebSocket protocol
(subprotocol foxglove.sdk.v1, what this foxglove-sdk serves) connects, sees the graph's topics advertised with their ros2msg schemas, subscribes to
joint_states and receives a message it can decode; the repository's layout names our topics."""

import json
import struct
import time

import numpy as np
import pytest
from websockets.sync.client import connect
from ws_util import free_port, listening

from graph_util import ROOT, NodeProcess, node_args, wait_for
from wbrd_common import ros as wros


@pytest.mark.graph
def test_websocket_client_receives_joint_states(domain, ros, tmp_path):
    from mcap_ros2._dynamic import generate_dynamic

    port = free_port()
    node = NodeProcess(
        "wbrd_bag", "wbrd_foxglove", node_args("wbrd_foxglove", "-p", f"port:={port}"), domain, tmp_path
    )
    pub = wros.create_pub(ros.node, "joint_states")
    try:
        wait_for(lambda: pub.get_subscription_count() >= 1, 30, ros.spin, "bridge subscription")
        wait_for(lambda: listening(port), 20, what=f"the bridge listening on port {port}")
        ws = connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], open_timeout=5)
        with ws:
            channels = {}
            while "/wbrd/joint_states" not in channels:
                msg = json.loads(ws.recv(timeout=10))
                if msg.get("op") == "advertise":
                    channels.update({c["topic"]: c for c in msg["channels"]})
            ch = channels["/wbrd/joint_states"]
            assert ch["encoding"] == "cdr" and ch["schemaName"] == "sensor_msgs/msg/JointState"
            assert ch["schemaEncoding"] == "ros2msg" and "MSG: std_msgs/Header" in ch["schema"]
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": ch["id"]}]}))
            decode = generate_dynamic("sensor_msgs/msg/JointState", ch["schema"])[
                "sensor_msgs/msg/JointState"
            ]
            got = None
            end = time.monotonic() + 20
            while got is None and time.monotonic() < end:
                pub.publish(wros.joint_state(wros.sec_to_stamp(1.5), position=np.arange(5) * 0.1))
                ros.spin(0.05)
                try:
                    frame = ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
                if isinstance(frame, bytes) and frame[0] == 0x01:  # message data
                    sub_id, _log_time = struct.unpack_from("<IQ", frame, 1)
                    assert sub_id == 7
                    got = decode(frame[13:])
        assert got is not None, "no joint_states message over the WebSocket"
        assert list(got.name) == [f"joint_{i}" for i in range(1, 6)]
        assert np.allclose(got.position, np.arange(5) * 0.1) and got.header.stamp.sec == 1
    finally:
        assert node.stop() == 0, node.log()


def test_layout_shows_our_topics():
    layout = json.loads((ROOT / "foxglove" / "wbrd_layout.json").read_text())
    text = json.dumps(layout)
    for topic in (
        "/wbrd/joint_states",
        "/wbrd/reference",
        "/wbrd/actuation",
        "/wbrd/mode",
        "/wbrd/board/state",
        "/wbrd/sim/contact",
        "/wbrd/camera/image_raw",
        "/wbrd/camera/overlay",
    ):
        assert topic in text, topic
    kinds = {k.split("!")[0] for k in layout["configById"]}
    assert {"Plot", "Image", "StateTransitions", "RawMessages"} <= kinds


def _leaves(node):
    """The layout's panels, depth first (Foxglove draws a split's ``first`` left / on top)."""
    if isinstance(node, str):
        return [node]
    return _leaves(node["first"]) + _leaves(node["second"])


def test_layout_has_a_call_service_panel_per_operation_e_stop_first():
    """One Call Service panel per operator operation (wbrd_common.operator.OPERATIONS), sending
    ``{}`` to the service wbrd_foxglove advertises for it; the e-stop is the first panel drawn
    (top left) and red; the live plots stay."""
    from wbrd_bag.foxglove_services import service_name
    from wbrd_common.operator import OPERATIONS

    layout = json.loads((ROOT / "foxglove" / "wbrd_layout.json").read_text())
    panels = {k: v for k, v in layout["configById"].items() if k.startswith("CallService!")}
    assert sorted(p["serviceName"] for p in panels.values()) == sorted(
        service_name("/wbrd", op) for op in OPERATIONS
    )
    for p in panels.values():
        assert json.loads(p["requestPayload"]) == {} and p["buttonText"] and p["buttonTooltip"]
    order = _leaves(layout["layout"])
    assert set(order) == set(layout["configById"])  # every configured panel is placed, once
    assert len(order) == len(set(order))
    estop = layout["configById"][order[0]]
    assert estop["serviceName"] == "/wbrd/operator/estop" and estop["buttonText"] == "E-STOP"
    assert estop["buttonColor"] == "#d32f2f"
    assert [p for p in order if p.startswith("Plot!joint")] == [f"Plot!joint{i}" for i in range(1, 6)]
