"""What the hil graph tests (tests/graph/test_hil*.py) read from a walk's bag, and the
seal-loss walk they share (the twin's board or the firmware's)."""

import re
from pathlib import Path

from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from graph_util import run_walk
from wbrd_bag.bag_reader import read_messages
from wbrd_interfaces.msg import Actuation, BoardState


def ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def topics(bag: Path) -> dict:
    """Topic -> its messages (raw), in bag order."""
    out: dict = {}
    for m in read_messages(bag):
        out.setdefault(m.topic, []).append(m)
    return out


def seal_loss_walk(tmp_path: Path, *board_args: str) -> tuple:
    """Weak cups (config/scenarios/seal_loss.yaml) in the hil graph (``board_args``: e.g.
    ``--board qemu --firmware ELF``): the held cup peels; the board's vacuum sensing reports
    it; the controller stops within two control periods, pumps holding. (t the board first
    reported the held cup unsealed, t of the safe stop), sim time."""
    r = run_walk(
        "ros2_ws/wbrd_graph.sh",
        "hil",
        "--start",
        "--scenario",
        "seal_loss",
        *board_args,
        "--bag-dir",
        str(tmp_path / "bags"),
        out=tmp_path,
        timeout=600,
    )
    log = (tmp_path / "logs" / "wbrd_controller.log").read_text()
    assert r.returncode != 0 and "exiting with code 3" in log, r.stderr[-3000:]
    m = re.search(r"-> safe_stop at t=([0-9.]+): anchor lost", log)
    assert m, log[-3000:]
    t_stop = float(m.group(1))
    (bag,) = sorted((tmp_path / "bags").iterdir())
    by_topic = topics(bag)
    states = [deserialize_message(x.data, BoardState) for x in by_topic["/wbrd/board/state"]]
    # the first frame the board reports with the one held cup unsealed (a report before any
    # frame it can name has applied stamp 0)
    lost = [
        s
        for s in states
        if s.front_pump != s.rear_pump
        and not (s.front_sealed if s.front_pump else s.rear_sealed)
        and ns(s.applied_stamp) > 0
    ]
    assert lost, "the board never reported the held cup unsealed"
    t_lost = ns(lost[0].applied_stamp) / 1e9
    assert t_stop - t_lost <= 2 * 0.05 + 1e-6, (t_lost, t_stop)
    last = deserialize_message(by_topic["/wbrd/actuation"][-1].data, Actuation)
    assert list(last.duty) == [0] * 5 and last.rear_pump and last.front_pump
    assert deserialize_message(by_topic["/wbrd/mode"][-1].data, String).data == "safe_stop"
    return t_lost, t_stop
