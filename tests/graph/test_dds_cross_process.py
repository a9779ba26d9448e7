"""A message crosses DDS between two packages' nodes, each its own process, with no test
node in between: wbrd_player (wbrd_bag) replays recorded actuations (duties + pumps) into
wbrd_bridge (wbrd_bridge), which drives the emulated TIVA board over a pty, one frame per
actuation. What the board applied is read from the emulator.

The replay runs on the bag's time, as a replay onto hardware must: the bridge refuses an
actuation older than ``max_actuation_age`` on its ROS clock, so the player publishes
``/clock`` from the bag (``clock``) and the bridge follows it (``use_sim_time``); each
actuation is stamped with its own log time, and a disabled lead-in 1 s before them lets the
bridge's clock run before the first one (the bridge's /clock subscription is best effort)."""

import pytest
from rclpy.serialization import serialize_message

from graph_util import NodeProcess, board_emulator, node_args, wait_for
from wbrd_bag.bag_writer import BagWriter, qos_yaml
from wbrd_common import ros as wros


@pytest.mark.graph
def test_player_to_bridge_to_board(domain, tmp_path):
    bag = BagWriter(tmp_path / "gait")
    bag.add_topic("/wbrd/actuation", "wbrd_interfaces/msg/Actuation", qos_yaml())
    t0 = 1_700_000_000_000_000_000
    duties = [[k, -k, 2 * k, -2 * k, 100] for k in range(1, 11)]
    lead_in = wros.actuation_msg(wros.sec_to_stamp(t0 * 1e-9), [0] * 5, (1, 1), enable=False)
    bag.write("/wbrd/actuation", serialize_message(lead_in), t0)
    for k, d in enumerate(duties):
        t = t0 + 1_000_000_000 + k * 50_000_000
        msg = wros.actuation_msg(wros.sec_to_stamp(t * 1e-9), d, (1, 0))
        bag.write("/wbrd/actuation", serialize_message(msg), t)
    bag.close()

    emu, link, applied = board_emulator(tmp_path)
    bridge = NodeProcess(
        "wbrd_bridge",
        "wbrd_bridge",
        node_args(
            "wbrd_bridge", "-p", f"port:={link}", "-p", "command_timeout:=5.0", "-p", "use_sim_time:=true"
        ),
        domain,
        tmp_path,
    )
    player = NodeProcess(
        "wbrd_bag",
        "wbrd_player",
        node_args(
            "wbrd_player",
            "-p",
            f"bag:={tmp_path / 'gait'}",
            "-p",
            "wait_for:=node:wbrd_bridge,topic:/clock",
            "-p",
            "clock:=true",
            "-p",
            "wait_timeout:=30.0",
        ),
        domain,
        tmp_path,
    )
    try:
        wait_for(lambda: player.proc.poll() is not None, 60, what="the replay to finish\n" + player.log())
        assert player.proc.returncode == 0, player.log()
        wait_for(
            lambda: sum(1 for a in applied if a.get("duty") in duties) == len(duties),
            10,
            what=f"the board to apply every replayed command: {applied}",
        )
    finally:
        bridge.stop()
        emu.terminate()
        emu.wait(10)
    got = [a["duty"] for a in applied if a.get("duty") in duties]
    assert got == duties  # all of them, in order
    assert all(a["pumps"] == [1, 0] for a in applied if a.get("duty") in duties)
