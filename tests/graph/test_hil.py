"""End to end: hardware-in-the-loop with the twin as the plant (graph mode hil). The hw
graph — camera node, controller, bridge on a serial port, recorder — walks the twin, which
stands behind a pty as the robot and its board; only serial bytes cross to the plant."""

from collections import Counter

import pytest
from hil_bag import ns as _ns
from hil_bag import seal_loss_walk
from hil_bag import topics as _topics
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from graph_util import json_report, run_walk
from wbrd_interfaces.msg import Actuation, BoardState

pytestmark = pytest.mark.graph


# Tracking error of the 3-cycle HIL walk, measured 22 Dec 2026 with
#   ROS_DOMAIN_ID=182 WBRD_BAGS=DIR bash scripts/walk_twin.sh hil --cycles 3   (its JSON report)
# 0.01961 rad (the sim graph's 1-cycle walk: 0.01429, tests/graph/test_walk_graph.py); bound 1.5x.
MEASURED_RMS = 0.01961


@pytest.fixture(scope="module")
def hil_walk(tmp_path_factory):
    out = tmp_path_factory.mktemp("hil")
    r = run_walk(
        "scripts/walk_twin.sh", "hil", "--cycles", "3", out=out, extra_env={"WBRD_BAGS": str(out / "bags")}
    )
    bags = sorted((out / "bags").iterdir()) if (out / "bags").exists() else []
    return r, bags, out


def test_walk_twin_hil_walks_three_cycles_through_the_serial_link(hil_walk):
    r, bags, out = hil_walk
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    report = json_report(r.stdout)
    assert report["advance_m"] >= 3 * 0.09, report  # >= 9 cm per cycle
    # tracking error through the serial link (wbrd_report's RMS ||x - x*||, twin ground truth)
    print(f"hil walk: rms {report['rms_error_rad']:.5f} rad (measured {MEASURED_RMS}, bound x1.5)")
    assert report["measured_from"] == "sim/joint_states"
    assert 0.5 * MEASURED_RMS <= report["rms_error_rad"] <= 1.5 * MEASURED_RMS
    assert report["modes"].count("a") == 3 and report["modes"].count("b") == 3
    assert report["modes"][-1] == "idle"
    assert (bags[0] / "run.png").is_file()
    sim_log = (out / "logs" / "wbrd_sim.log").read_text()
    assert "actuation from serial frames (HIL)" in sim_log
    assert "link fault" not in (out / "logs" / "wbrd_bridge.log").read_text()


def test_hil_bag_holds_one_actuation_and_one_applied_frame_per_measurement(hil_walk):
    r, bags, _ = hil_walk
    assert bags, r.stderr[-3000:]
    topics = _topics(bags[0])
    meas = [_ns(deserialize_message(m.data, JointState).header.stamp) for m in topics["/wbrd/joint_states"]]
    acts = Counter(
        _ns(deserialize_message(m.data, Actuation).header.stamp) for m in topics["/wbrd/actuation"]
    )
    states = [deserialize_message(m.data, BoardState) for m in topics["/wbrd/board/state"]]
    applied = {_ns(s.applied_stamp) for s in states}
    # from the first recorded answer (under load the recorder can match the controller's
    # writer seconds late: a recording gap, not a missing answer) to the last (after it the
    # controller has exited: the twin times out and re-sends)
    inner = sorted(t for t in set(meas) if min(acts) <= t <= max(acts))
    sent = Counter(meas)  # a measurement whose answer was late is re-sent (same stamp)
    # re-sent: a few (a loaded machine answers some ticks later than resend_after)
    assert len(inner) > 500 and sum(sent.values()) - len(sent) <= 0.05 * len(sent)
    # one actuation per measurement the controller received (a re-sent one was lost once) ...
    assert [t for t in inner if not 1 <= acts[t] <= sent[t]] == []
    assert [t for t in inner if t not in applied] == []  # ... and the board applied its frame
    # board/state comes from the bridge only (wall-clock stamps; the twin's would be sim time)
    assert min(_ns(s.header.stamp) for s in states) > 1e18
    assert not any(s.watchdog or s.fault or s.estop for s in states[len(states) // 10 :])


def test_hil_seal_loss_ends_in_a_safe_stop(tmp_path):
    """Weak cups (config/scenarios/seal_loss.yaml): the held cup peels; the board's vacuum
    sensing reports it; the controller stops within two control periods, pumps holding."""
    seal_loss_walk(tmp_path)
