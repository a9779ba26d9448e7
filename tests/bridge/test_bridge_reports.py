"""The bridge's /diagnostics from the outside, against the Python board core on a real pty
(``PtyBoard`` in this process, so the test can put any bytes on the board's side of the link):

* malformed telemetry — an unknown frame type, a telemetry frame of the wrong length, a
  command frame echoed by the board, a CRC error — is counted by kind in /diagnostics' values
  and reported WARN while any is within ``report_window``, ERROR above
  ``malformed_error_rate``, OK again once the window has passed; the link is not faulted by it;
* the message says what happens now: with the board gone (its pty closed) it says "cannot
  open PORT: ...: retrying in N s", not the stale "serial read failed"; with a new board on
  the same path it recovers to OK by itself.

Windows shortened for the test (``report_window`` 2 s, ``malformed_error_rate`` 2/s: ERROR
above 4 frames in 2 s); the bounds are the status function's own (tests/bridge/test_bridge_status.py).
"""

import time
from pathlib import Path

import pytest

from graph_util import NodeProcess, node_args, wait_for
from wbrd_bridge.board import Board, board_params
from wbrd_bridge.protocol import Telemetry, encode_command, encode_telemetry, make_frame
from wbrd_bridge.pty_board import PtyBoard
from wbrd_common import ros as wros

pytestmark = pytest.mark.graph
OK, WARN, ERROR = 0, 1, 2
TELE = encode_telemetry(
    Telemetry(3, (0,) * 5, (1, 1), (50, 50), (True, True), False, False, False, False, 0, 0)
)
BAD = {
    "unknown_type": make_frame(bytes([0x99, 1, 2, 3])),
    "wrong_length": make_frame(TELE[2:-2] + b"\x00"),  # a telemetry frame one byte long
    "echoed_command": encode_command([0] * 5, (1, 1), 9, enable=False),
    "crc": TELE[:-1] + bytes([TELE[-1] ^ 0x01]),
}


class Diags:
    def __init__(self, ros):
        self.ros, self.all = ros, []
        wros.create_sub(ros.node, "/diagnostics", self._on)

    def _on(self, msg):
        for s in msg.status:
            if s.name.endswith("wbrd_bridge"):
                level = s.level[0] if isinstance(s.level, bytes) else s.level
                self.all.append((time.monotonic(), level, s.message, {kv.key: kv.value for kv in s.values}))

    def wait(self, pred, timeout, what):
        wait_for(
            lambda: self.all and pred(*self.all[-1][1:]), timeout, self.ros.spin, f"{what}: {self.all[-3:]}"
        )
        return self.all[-1]


def _board(link: Path) -> PtyBoard:
    return PtyBoard(Board(**board_params()), str(link)).start()


def _bridge(domain, tmp_path, link, *params):
    args = [f"port:={link}", "report_window:=2.0", "malformed_error_rate:=2.0", *params]
    return NodeProcess(
        "wbrd_bridge",
        "wbrd_bridge",
        node_args("wbrd_bridge", *[x for a in args for x in ("-p", a)]),
        domain,
        tmp_path,
    )


class Rig:
    """A board on ``tmp/tiva`` (replaceable: ``boards[-1]``), the bridge, its reports."""

    def __init__(self, ros, domain, tmp_path):
        self.link = tmp_path / "tiva"
        self.boards = [_board(self.link)]
        self.bridge = _bridge(domain, tmp_path, self.link)
        self.d = Diags(ros)


@pytest.fixture
def rig(ros, domain, tmp_path):
    r = Rig(ros, domain, tmp_path)
    try:
        r.d.wait(lambda lv, msg, v: lv == OK and msg == "forwarding actuations", 30, "the bridge up, OK")
        yield r
    finally:
        rc = r.bridge.stop()
        for b in r.boards:
            b.close()
    assert rc == 0, r.bridge.log()


def test_malformed_telemetry_is_counted_by_kind_warn_then_error(rig):
    d, board = rig.d, rig.boards[-1]
    for frame in BAD.values():  # one of each kind: 4 frames in 2 s is the limit, a WARN
        board._write(frame)
    _, lv, msg, v = d.wait(
        lambda lv, msg, v: all(int(v.get(f"malformed_{k}", 0)) == 1 for k in BAD), 10, "one of each kind"
    )
    print(f"\n[reports] one of each: level {lv}, {msg!r}")
    assert lv == WARN and "malformed telemetry in the last 2 s" in msg
    assert all(f"{k} 1" in msg for k in BAD)
    for _ in range(6):  # a burst: 10 within the window > 2/s * 2 s
        board._write(BAD["unknown_type"])
    _, lv, msg, v = d.wait(lambda lv, msg, v: lv == ERROR, 10, "ERROR above the rate")
    print(f"[reports] burst: level {lv}, {msg!r}")
    assert "malformed telemetry: 10 frames in the last 2 s (limit 2/s)" in msg
    assert v["faults"] == "0"  # reported, not a link fault: the board still drives
    t0 = time.monotonic()
    _, lv, msg, v = d.wait(lambda lv, msg, v: lv == OK, 10, "OK once the window has passed")
    print(f"[reports] OK again after {time.monotonic() - t0:.1f} s: {msg!r}; counts {v}")
    assert int(v["malformed_unknown_type"]) == 7 and int(v["malformed_echoed_command"]) == 1


def test_diagnostics_say_what_happens_now_across_a_board_restart(rig):
    d, link = rig.d, rig.link
    rig.boards[-1].close()  # the board goes away: its pty closes, the link path is gone
    _, lv, msg, _ = d.wait(lambda lv, msg, v: "cannot open" in msg, 10, "the retrying report")
    print(f"\n[reports] board gone: {msg!r}")
    assert lv == ERROR and msg.startswith(f"cannot open {link}") and "retrying in" in msg
    assert "serial read failed" not in msg
    # while it retries, every report says so (the stale read error never comes back)
    d.wait(lambda lv, msg, v: sum("cannot open" in m for _, _, m, _ in d.all) >= 3, 10, "three reports")
    i = next(i for i, (_, _, m, _) in enumerate(d.all) if "cannot open" in m)
    assert all("cannot open" in m for _, _, m, _ in d.all[i:])
    rig.boards.append(_board(link))  # a new board on the same path
    _, lv, msg, v = d.wait(lambda lv, msg, v: lv == OK, 15, "OK on the new board")
    print(f"[reports] new board: {msg!r} (recoveries {v['recoveries']})")
    assert msg == "forwarding actuations" and v["recoveries"] == "1"


def test_the_bridge_clips_to_duty_cap(ros, domain, tmp_path):
    """``duty_cap`` 80: an actuation beyond it is clipped to it, sign kept (as the board clips
    to its own cap), counted ``clipped``; within it, unchanged. Read from the board's frames.
    The bridge also set the board's run-time cap to 80 (the duty-cap frame), which its
    telemetry reports before any enabled frame is sent."""
    link = tmp_path / "tiva"
    board = _board(link)
    bridge = _bridge(domain, tmp_path, link, "duty_cap:=80")
    d = Diags(ros)
    pub = wros.create_pub(ros.node, "actuation")
    sent = [[200, -255, 80, -81, 10], [10, 20, -30, 40, -50]]

    def got():
        return [list(f.duty) for f in board.applied if f.enable]

    def publish_until_applied():
        for duty in sent:
            pub.publish(wros.actuation_msg(ros.node.get_clock().now().to_msg(), duty, (1, 0)))
        return [80, -80, 80, -80, 10] in got() and sent[1] in got()

    try:
        wait_for(publish_until_applied, 30, lambda: ros.spin(0.05), f"the capped frames\n{bridge.log()}")
        d.wait(lambda lv, msg, v: int(v.get("clipped", 0)) >= 3, 5, "the clipped count")
        assert board.board.cap_in_force == 80  # the board enforces it too
        assert "the board reports duty cap 80 in force" in bridge.log(), bridge.log()
    finally:
        rc = bridge.stop()
        board.close()
    assert rc == 0, bridge.log()
    assert all(max(abs(x) for x in duty) <= 80 for duty in got())
    assert int(d.all[-1][3]["clipped"]) % 3 == 0  # three joints per capped actuation
