"""End to end: hardware-in-the-loop on the firmware board (graph mode hil, ``--board``). The
hw graph — camera node, controller, bridge on a serial port, recorder — walks the twin; the
board is the C firmware (QEMU lm3s6965evb image, or the TM4C1294 image under wbrd_tiva_emu)
behind the twin's serial tap (wbrd_sim.board_tap); the plant applies what the BOARD reported
it applied (its telemetry), never what the PC sent."""

from collections import Counter

import pytest
from hil_bag import ns as _ns
from hil_bag import topics as _topics
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from graph_util import json_report, run_walk
from wbrd_interfaces.msg import Actuation, BoardState
from wbrd_sim.board_tap import default_image

pytestmark = pytest.mark.graph

IMAGES = {k: default_image(k) for k in ("qemu", "tm4c-emu")}  # make -C firmware qemu tm4c1294


@pytest.fixture(scope="module", params=["qemu", "tm4c-emu"])
def board_walk(request, tmp_path_factory):
    kind = request.param
    assert IMAGES[kind].exists(), f"{IMAGES[kind]} not built (make -C firmware qemu tm4c1294)"
    out = tmp_path_factory.mktemp(f"hil_{kind}")
    r = run_walk(
        "scripts/walk_twin.sh",
        "hil",
        "--board",
        kind,
        "--cycles",
        "3",
        out=out,
        extra_env={"WBRD_BAGS": str(out / "bags")},
    )
    bags = sorted((out / "bags").iterdir()) if (out / "bags").exists() else []
    return kind, r, bags, out


def test_walk_twin_hil_board_walks_three_cycles_through_the_firmware(board_walk):
    kind, r, bags, out = board_walk
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    report = json_report(r.stdout)
    print(f"hil --board {kind}: advance {report['advance_m']:.4f} m, rms {report['rms_error_rad']:.5f} rad")
    assert report["advance_m"] >= 3 * 0.09, report  # >= 9 cm per cycle
    assert report["modes"].count("a") == 3 and report["modes"].count("b") == 3
    sim_log = (out / "logs" / "wbrd_sim.log").read_text()
    assert "HIL: board " in sim_log and str(IMAGES[kind]) in sim_log
    assert "link fault" not in (out / "logs" / "wbrd_bridge.log").read_text()


def test_hil_board_applied_duties_are_the_commanded_ones(board_walk):
    """One actuation and one board-applied frame per measurement (board/state, from the
    board's telemetry), and the board's applied duties equal the commanded ones (the
    telemetry reports the 8-bit counts the firmware turned into PWM high times)."""
    kind, r, bags, _ = board_walk
    assert bags, r.stderr[-3000:]
    topics = _topics(bags[0])
    meas = [_ns(deserialize_message(m.data, JointState).header.stamp) for m in topics["/wbrd/joint_states"]]
    acts = [deserialize_message(m.data, Actuation) for m in topics["/wbrd/actuation"]]
    n_acts = Counter(_ns(a.header.stamp) for a in acts)
    commanded = {_ns(a.header.stamp): list(a.duty) for a in acts if a.enable}
    states = [deserialize_message(m.data, BoardState) for m in topics["/wbrd/board/state"]]
    applied = {}
    for s in states:
        applied.setdefault(_ns(s.applied_stamp), list(s.duty))  # the board's first report of it
    inner = sorted(t for t in set(meas) if min(n_acts) <= t <= max(n_acts))
    sent = Counter(meas)
    assert len(inner) > 500 and sum(sent.values()) - len(sent) <= 0.05 * len(sent)
    assert [t for t in inner if not 1 <= n_acts[t] <= sent[t]] == []
    missing = [t for t in inner if t not in applied]
    assert missing == [], f"{len(missing)} measurements without a board-applied frame"
    differ = [t for t in inner if t in commanded and applied[t] != commanded[t]]
    print(f"hil --board {kind}: {len(inner)} measurements, {len(commanded)} enabled, {len(differ)} differ")
    assert differ == []
    assert not any(s.watchdog or s.fault or s.estop for s in states[len(states) // 10 :])
