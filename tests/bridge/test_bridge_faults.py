"""The bridge and the board under faults, tried as a hostile user would, over a real pty:
each fault ends in the documented safe state within the documented time, and the link
recovers by itself (no node restarted). The times measured are printed (pytest -s).

Every test runs against both boards (tests/firmware/boards.py): ``python``, the Python
board core in ``wbrd_board_emulator``, and ``qemu``, the C firmware in QEMU behind a pty
relay that injects the same faults (skipped when QEMU or the image is missing, failed
instead under WBRD_REQUIRE_FIRMWARE=1, as ``make -C firmware qemu-test`` sets).

Documented bounds (config/bridge.yaml, board watchdog 0.25 s, telemetry 10 Hz, 20 Hz
actuations): one-way fault -> link fault within 0.5 s (the board's error count or its
watchdog in the next telemetry); stalled board -> within 0.5 s (telemetry silent 0.3 s,
or 5 frames not acknowledged); board restart -> actuations reach the new board within 3 s.
"""

import sys
import time
from pathlib import Path

import pytest
import serial

from graph_util import NodeProcess, node_args, wait_for
from wbrd_bridge.protocol import FrameDecoder, Telemetry, encode_command, make_frame, stop_frame
from wbrd_common import ros as wros

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "firmware"))
from boards import KINDS, FaultBoard, fault_board  # noqa: E402

pytestmark = pytest.mark.graph
PERIOD = 0.05
# config/bridge.yaml: telemetry_timeout 0.3 s without telemetry -> link fault, i.e. 6 periods
# of the 20 Hz stream; the bound: 10 actuations sent after the fault began (was "< 0.5 s")
FAULT_WITHIN_ACTUATIONS = 10


class Rig:
    """A board + the bridge + a 20 Hz actuation stream (duty[0] = 1 + k % 200 names actuation k)."""

    def __init__(self, ros, domain, tmp_path, board: FaultBoard, *bridge_params):
        self.ros, self.tmp, self.board = ros, tmp_path, board
        self.bridge = NodeProcess(
            "wbrd_bridge",
            "wbrd_bridge",
            node_args("wbrd_bridge", "-p", f"port:={board.link}", *bridge_params),
            domain,
            tmp_path,
        )
        self.diags, self.states = [], []
        wros.create_sub(ros.node, "/diagnostics", self._on_diag)
        wros.create_sub(ros.node, "board/state", self.states.append)
        self.pub = wros.create_pub(ros.node, "actuation")
        self.estop_pub = wros.create_pub(ros.node, "estop")
        self.k, self.sent, self.streaming, self.next_t = 0, [], False, 0.0
        wait_for(
            lambda: self.pub.get_subscription_count() > 0 and self.enabled_seen() is not None,
            30,
            ros.spin,
            "bridge up\n" + self.bridge.log(),
        )

    @property
    def applied(self):
        """The board's log (a fresh one after a restart)."""
        return self.board.applied

    def _on_diag(self, msg):
        for s in msg.status:
            if s.name.endswith("wbrd_bridge"):
                self.diags.append(
                    (time.monotonic(), s.level[0] if isinstance(s.level, bytes) else s.level, s.message)
                )

    def enabled_seen(self):
        return [a for a in self.applied if "seq" in a]

    def spin(self, dt=0.005):
        now = time.monotonic()
        if self.streaming and now >= self.next_t:
            self.next_t = now + PERIOD
            self.publish([1 + self.k % 200, -20, 30, -40, 50], (1, 0))
        self.ros.spin(dt)

    def publish(self, duty, pumps):
        # stamped now: the bridge refuses actuations older than max_actuation_age
        self.pub.publish(wros.actuation_msg(self.ros.node.get_clock().now().to_msg(), duty, pumps))
        self.sent.append((self.k, time.monotonic()))
        self.k += 1

    def run(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.spin()

    def run_ticks(self, n):
        """Stream ``n`` more actuations (a window counted in the stream's own ticks: on a
        loaded box a wall-clock window sent fewer and proved less)."""
        k_end = self.k + n
        wait_for(lambda: self.k >= k_end, 30 + 2 * n * PERIOD, self.spin, f"{n} actuations sent")

    def wait(self, cond, timeout, what):
        wait_for(cond, timeout, self.spin, what + "\n" + self.bridge.log()[-3000:])
        return time.monotonic()

    def error_since(self, t0):
        return [d for d in self.diags if d[0] >= t0 and d[1] == 2]

    def ok_since(self, t0):
        return [d for d in self.diags if d[0] >= t0 and d[1] == 0]

    def moving_since(self, n):
        return [a for a in self.applied[n:] if a.get("enable") and a["duty"][0] != 0]

    def caught_up(self):
        """The board has applied the frame of the last actuation published (a slow board,
        e.g. QEMU on a loaded box, can lag a few frames behind the bridge)."""
        moving = self.moving_since(0)
        return bool(moving) and self.k > 0 and moving[-1]["duty"][0] == 1 + (self.k - 1) % 200

    def close(self):
        return self.bridge.stop()


@pytest.fixture(params=KINDS)
def board(request, tmp_path):
    b = fault_board(request.param, tmp_path)
    yield b
    log = list(b.applied)
    b.close()
    # the board's log is one JSON object per line (an e-stop toggle printed from inside a
    # signal handler once landed in the middle of a line and ended the log)
    assert not [a for a in log if a.get("event") == "unparsable"]


@pytest.fixture
def rig(ros, domain, tmp_path, board):
    r = Rig(ros, domain, tmp_path, board)
    yield r
    r.close()


def test_a_port_that_cannot_be_opened_exits_non_zero(domain, tmp_path):
    t0 = time.monotonic()
    b = NodeProcess(
        "wbrd_bridge",
        "wbrd_bridge",
        node_args("wbrd_bridge", "-p", f"port:={tmp_path / 'no_such_port'}", "-p", "open_timeout:=0.5"),
        domain,
        tmp_path,
    )
    rc = b.proc.wait(30)
    print(f"\n[faults] unopenable port: exit {rc} after {time.monotonic() - t0:.2f} s")
    assert rc == 1 and "cannot open" in b.log() and "exiting with code 1" in b.log()
    b.stop()


def test_one_way_corruption_is_a_fault_then_recovers(rig):
    # refused contract breaks first: both pumps off while driving -> the safe frame
    n = len(rig.applied)
    last = [0.0]

    def refused():
        # again every 0.1 s: the first one can reach the bridge stale (> max_actuation_age)
        # while the endpoints still match on a loaded box (QEMU: 0.35 s once), refused as that
        if "both pumps off while driving" in rig.bridge.log():
            return True
        if time.monotonic() - last[0] >= 0.1:
            last[0] = time.monotonic()
            rig.publish([0, 40, 0, 0, 0], (0, 0))
        return False

    rig.wait(refused, 10, "the refusal")
    rig.run(0.2)
    assert not rig.moving_since(n)
    assert [a for a in rig.applied[n:] if "seq" in a][-1]["pumps"] == [1, 1]  # the safe frame
    rig.streaming = True
    rig.wait(lambda: len(rig.moving_since(n)) >= 10, 10, "actuations applied")
    t0, k0 = time.monotonic(), rig.k
    rig.board.corrupt(True)  # every PC -> board frame now corrupt
    t_fault = rig.wait(lambda: rig.error_since(t0), 5, "a link fault")
    print(f"\n[faults] one-way corruption -> link fault in {t_fault - t0:.3f} s: {rig.error_since(t0)[0][2]}")
    # counted in the stream's own actuations, not wall time: the fault before the 11th
    # actuation sent into the corruption (telemetry_timeout 0.3 s = 6 periods, + margin)
    assert rig.k - k0 <= FAULT_WITHIN_ACTUATIONS
    rig.wait(lambda: any(a.get("event") == "watchdog" for a in rig.applied), 2, "the board's watchdog")
    wd = [a for a in rig.applied if a.get("event") == "watchdog"][-1]
    assert wd["duty"] == [0] * 5 and wd["pumps"] == [1, 1]
    rig.run_ticks(20)  # still corrupt: stays faulted
    assert not rig.ok_since(t_fault + 0.1)
    t1 = time.monotonic()
    n = len(rig.applied)
    rig.board.corrupt(False)  # the link heals
    t_ok = rig.wait(lambda: rig.ok_since(t1) and rig.moving_since(n), 5, "recovery")
    print(f"[faults] link healed -> actuations applied again after {t_ok - t1:.3f} s")
    assert rig.bridge.proc.poll() is None


def test_board_restart_recovers_without_restarting_a_node(rig):
    rig.streaming = True
    rig.wait(lambda: len(rig.moving_since(0)) >= 5, 10, "actuations applied")
    pid = rig.bridge.proc.pid
    t0 = time.monotonic()
    rig.board.restart()  # kill -9 and a fresh board on the same link
    t_new, k_new = time.monotonic(), rig.k
    rig.wait(lambda: rig.error_since(t0), 5, "a link fault when the board went away")
    t_ok = rig.wait(lambda: rig.moving_since(0), 10, "actuations on the restarted board")
    print(
        f"\n[faults] board restart: fault in {rig.error_since(t0)[0][0] - t0:.3f} s "
        f"({rig.error_since(t0)[0][2]}); new board drives again {t_ok - t_new:.3f} s after it came up"
    )
    assert rig.k - k_new <= 60  # driving again within 60 actuations (3 s at 20 Hz) of the new board
    first = [a for a in rig.applied if "seq" in a][0]
    assert first["enable"] is False  # the re-arm frame came first
    assert rig.bridge.proc.pid == pid and rig.bridge.proc.poll() is None


def test_a_stalled_board_applies_no_stale_frame(rig):
    rig.streaming = True
    rig.wait(lambda: len(rig.moving_since(0)) >= 5, 10, "actuations applied")
    # stall only once the board has consumed every frame sent so far: the frames it must not
    # apply are those sent during the stall, not ones still queued from before it (QEMU under
    # load once lagged 7 frames behind, and applied them after the resume, rightly)
    rig.wait(rig.caught_up, 10, "the board applying the last actuation")
    k_stop = rig.k
    t0 = time.monotonic()
    rig.board.stall()
    t_fault = rig.wait(lambda: rig.error_since(t0), 5, "a link fault for the stalled board")
    k_fault = rig.k
    rig.run(1.0 - (time.monotonic() - t0))
    k_cont = rig.k
    n = len(rig.applied)
    t1 = time.monotonic()
    rig.board.resume()
    t_ok = rig.wait(lambda: rig.ok_since(t1) and rig.moving_since(n), 10, "recovery after the stall")
    print(
        f"\n[faults] stall: fault in {t_fault - t0:.3f} s ({rig.error_since(t0)[0][2]}); "
        f"resumed -> driving fresh actuations after {t_ok - t1:.3f} s"
    )
    assert k_fault - k_stop <= FAULT_WITHIN_ACTUATIONS
    stale = {1 + k % 200 for k in range(k_stop, k_cont)}
    applied_after = [a for a in rig.applied[n:] if a.get("enable")]
    assert not [a for a in applied_after if a["duty"][0] in stale], (
        "a frame queued during the stall moved a motor"
    )
    rejected = sum(a["count"] for a in rig.applied[n:] if a.get("event") == "rejected")
    assert rejected >= 1  # the queued frames were refused as stale


def test_board_refuses_reserved_bits_and_old_sequence_numbers(board):
    port = serial.serial_for_url(str(board.link), 115200, timeout=0)
    try:
        dec = FrameDecoder()
        port.write(stop_frame(0) + encode_command([10, 0, 0, 0, 0], (1, 0), 1))
        good = make_frame(bytes([0x01, 2, 10, 0, 0, 0, 0, 0x01, 0x01, 0x01]))
        port.write(make_frame(bytes([0x01, 2, 10, 0, 0, 0, 0, 0x21, 0x01, 0x01])))  # direction bit 5
        port.write(make_frame(bytes([0x01, 2, 10, 0, 0, 0, 0, 0x01, 0x05, 0x01])))  # pump bit 2
        port.write(make_frame(bytes([0x01, 2, 10, 0, 0, 0, 0, 0x01, 0x01, 0x09])))  # flag bit 3
        port.write(encode_command([20, 0, 0, 0, 0], (1, 0), 1))  # duplicate seq
        port.write(encode_command([30, 0, 0, 0, 0], (1, 0), 200))  # 199 ahead = behind: replay
        port.write(good)
        tele = []
        wait_for(
            lambda: (
                tele.extend(f for f in dec.feed(port.read(4096)) if isinstance(f, Telemetry))
                or (tele and tele[-1].seq == 2)
            ),
            5,
            what="telemetry",
        )
        assert tele[-1].rejected == 5 and tele[-1].duty[0] == 10
        applied = [a for a in board.applied if "seq" in a]
        assert [a["seq"] for a in applied] == [0, 1, 2]
    finally:
        port.close()


def _call(ros, name):
    from std_srvs.srv import Trigger

    return ros.call_service(Trigger, f"/wbrd/wbrd_bridge/{name}", timeout=10)


def test_estop_is_latched_across_a_reconnect_and_reset_only_by_the_service(rig):
    from std_msgs.msg import Bool

    rig.streaming = True
    rig.wait(lambda: len(rig.moving_since(0)) >= 5, 10, "actuations applied")
    t0 = time.monotonic()
    rig.estop_pub.publish(Bool(data=True))
    rig.wait(lambda: any(s.estop for s in rig.states[-3:]), 5, "the board's e-stop latch")
    n = len(rig.applied)
    rig.run_ticks(10)
    assert not rig.moving_since(n)  # nothing but the safe frame
    assert all(a["pumps"] == [1, 1] and a["duty"] == [0] * 5 for a in rig.applied[n:] if "seq" in a)
    assert any("e-stop latched" in d[2] for d in rig.error_since(t0))
    rig.board.restart()  # reconnect: a fresh board, not latched
    rig.wait(lambda: [a for a in rig.applied if "seq" in a], 10, "the bridge on the new board")
    rig.run_ticks(20)
    assert not rig.moving_since(0)
    assert rig.states[-1].estop  # the bridge latched the new board too
    r = _call(rig.ros, "estop_reset")
    assert r.success
    t_reset = rig.wait(lambda: rig.moving_since(0), 5, "actuations after the reset")
    # the board's log can run ahead of board/state (QEMU's is read off the telemetry on its
    # way to the bridge): wait for the report of a driving frame
    rig.wait(lambda: rig.states[-1].duty[0] != 0, 5, "board/state driving")
    assert not rig.states[-1].estop
    # board-side e-stop (a button): latches the bridge; releasing the button does not reset it
    rig.board.estop_button(True)
    rig.wait(
        lambda: any("the board reports its e-stop" in d[2] for d in rig.error_since(t_reset)),
        5,
        "the bridge latching the board's e-stop",
    )
    rig.board.estop_button(False)
    rig.run_ticks(10)
    n = len(rig.applied)
    rig.run_ticks(10)
    assert not rig.moving_since(n)
    assert _call(rig.ros, "estop_reset").success
    rig.wait(lambda: rig.moving_since(n), 5, "actuations after the second reset")
