"""A hostile publisher on ``actuation`` (issue 23) end to end: real DDS between processes,
the bridge process, the board emulator on a real pty. The board's own log of applied frames
is the evidence, not the bridge's word.

**The stale-backlog attack**, the issue's recipe: one empty raw message on ``actuation``
stalls Fast DDS delivery of that topic (measured: 10.9 s, with an independent raw
subscriber too; the issue saw 10.2 s) while the publisher goes on at 20 Hz; then the whole
backlog arrives at once. Before admission the bridge forwarded 42-49 of those actuations, up
to 10 s old, and the board applied them. Now:

* the board applies **0** actuations older than ``max_actuation_age`` (0.2 s,
  config/bridge.yaml) + 50 ms (one control period: the bridge -> board leg and the clock
  mapping below), counted from the board's applied frames;
* the stalled stream's actuations are refused (``refused_stale`` / ``refused_superseded`` in
  /diagnostics) and the first fresh one after the stall drives again. (The empty payload
  itself never reaches a subscriber: it only stalls the stream.)

Each actuation k carries its own tag in its duties (duty[0] = 1 + k % 200, duty[1] = 1 + k //
200), so an applied frame names its actuation; the board's clock (its log's ``t``, the
emulator's monotonic time) is mapped onto the publisher's by the smallest offset seen before
the stall, which under-states every age by at most the fastest bridge -> board latency (a few
ms).

**Wrong-length raw messages** (a duty array of 4 or 6, a truncated payload, extra fields),
each built from a good payload carrying a tag of its own: none is driven (no tag of theirs in
the board's log); all but the duty array of 4 are counted ``refused_malformed_payload``; that
one arrives padded to the 32 bytes of a good payload and reads as a disabled actuation (its
enable byte lands on the padding: see wbrd_bridge/actuation_cdr.py), PWM off; the good
stream goes on.

**One at a time** (nothing to drain): actuations stamped 1 s old, 1 s ahead, or with the
last good one's stamp are refused as ``stale`` / ``future`` / ``not_advancing``, none driven.

Measured (``WBRD_TEST_DOMAIN_BASE=120 .venv/bin/python -m pytest -q -s
tests/graph/test_bridge_hostile.py``, the 2-core box shared with other runs): the stall
10.6 s (twice), 200 actuations published into it, all 200 refused (superseded: the bridge
drains its queue and judges only the newest, which was fresh), the board applied 0 stale
ones, the oldest it applied after the release 0.003-0.007 s old; 12 wrong-length payloads:
9 refused, the 3 int16[4] read disabled, 0 driven, the good stream among them 24 of 24
applied.
"""

import struct
import time

import pytest

from graph_util import NodeProcess, board_emulator, node_args, wait_for
from wbrd_common import ros as wros

pytestmark = [pytest.mark.graph, pytest.mark.slow]
PERIOD = 0.05
MAX_AGE = 0.2  # config/bridge.yaml max_actuation_age
MARGIN = 0.05  # one control period: the bridge -> board leg and the clock mapping
MIN_STALL = 100  # actuations published into the stall (~200 measured at 20 Hz); fewer: no attack
BAD_TAGS = 30_000  # tags of the wrong-length payloads start here (duty[1] >= 151)


def _tag(k: int):
    return [1 + k % 200, 1 + k // 200, 0, 0, 0]


def _k(duty) -> int:
    return (duty[0] - 1) + 200 * (duty[1] - 1)


def _driven(applied):
    """The board's applied frames that drive a tag (the safe frame and keep-alives do not)."""
    return [a for a in list(applied) if a.get("enable") and "duty" in a and a["duty"][1] > 0]


class Stream:
    """20 Hz actuations stamped now (ROS time = the system clock), each tagged with its k."""

    def __init__(self, ros):
        self.ros, self.k, self.pub_t, self.next_t = ros, 0, {}, 0.0
        self.pub = wros.create_pub(ros.node, "actuation")
        self.diag = {}
        wros.create_sub(ros.node, "/diagnostics", self._on_diag)

    def _on_diag(self, msg):
        for s in msg.status:
            if s.name.endswith("wbrd_bridge"):
                self.diag = {kv.key: kv.value for kv in s.values}

    def count(self, key: str) -> int:
        return int(self.diag.get(key, 0))

    def stamp(self):
        return self.ros.node.get_clock().now().to_msg()

    def spin(self, dt=0.005):
        now = time.monotonic()
        if now >= self.next_t:
            self.next_t = now + PERIOD
            self.pub_t[self.k] = time.monotonic()
            self.last_stamp = self.stamp()
            self.pub.publish(wros.actuation_msg(self.last_stamp, _tag(self.k), (1, 0)))
            self.k += 1
        self.ros.spin(dt)

    def ticks(self, n: int) -> None:
        k_end = self.k + n
        wait_for(lambda: self.k >= k_end, 10 + 2 * n * PERIOD, self.spin, f"{n} actuations sent")


@pytest.fixture
def rig(ros, domain, tmp_path):
    emu, link, applied = board_emulator(tmp_path)
    bridge = NodeProcess(
        "wbrd_bridge", "wbrd_bridge", node_args("wbrd_bridge", "-p", f"port:={link}"), domain, tmp_path
    )
    s = Stream(ros)
    try:
        wait_for(lambda: len(_driven(applied)) >= 40, 60, s.spin, "40 actuations applied\n" + bridge.log())
        yield s, bridge, applied
    finally:
        rc = bridge.stop()
        emu.terminate()
        emu.wait(10)
    assert rc == 0, bridge.log()


def test_a_stalled_then_released_backlog_is_never_applied(rig):
    s, bridge, applied = rig
    offset = min(a["t"] - s.pub_t[_k(a["duty"])] for a in _driven(applied))  # board clock -> ours
    k_empty = s.k
    s.pub.publish(b"")  # the hostile publisher's empty raw message
    t_empty = time.monotonic()
    # the stall and its release: the board applies an actuation published after the empty one
    wait_for(
        lambda: any(_k(a["duty"]) > k_empty for a in _driven(applied)),
        60,
        s.spin,
        "an actuation after the empty message applied\n" + bridge.log()[-3000:],
    )
    t_release, k_release = time.monotonic(), s.k
    s.ticks(20)  # 1 s more of the stream
    wait_for(lambda: s.count("stream_restarts") >= 2, 5, s.spin, f"the bridge's report {s.diag}")
    stall = t_release - t_empty
    after = [a for a in _driven(applied) if _k(a["duty"]) >= k_empty]
    ages = [(a["t"] - offset) - s.pub_t[_k(a["duty"])] for a in after]
    stale = [age for age in ages if age > MAX_AGE + MARGIN]
    into_stall = k_release - k_empty  # counted in the stream's own ticks
    refused = s.count("refused_stale") + s.count("refused_superseded")
    print(
        f"\n[hostile] stall {stall:.1f} s, {into_stall} actuations published into it; the board applied "
        f"{len(after)} after the empty message, {len(stale)} stale, the oldest {max(ages):.3f} s old; "
        f"bridge: refused stale {s.count('refused_stale')}, superseded {s.count('refused_superseded')}, "
        f"stream restarts {s.count('stream_restarts')}"
    )
    assert into_stall >= MIN_STALL, "the empty message did not stall delivery: the attack did not happen"
    assert stale == [], f"the board applied {len(stale)} stale actuations (ages {stale[:10]})"
    assert len(after) >= 10, "the stream did not drive again after the stall"
    # the backlog reached the bridge and was refused there (all but the fresh tail of it)
    assert refused >= into_stall - int(MAX_AGE / PERIOD) - 2


def _duty_offset(data: bytes) -> int:
    """Byte offset of ``duty`` in a little-endian Actuation payload (after the frame_id)."""
    (n,) = struct.unpack_from("<I", data, 12)
    return 16 + n + (12 + n) % 2


AMBIGUOUS = "short duty (int16[4])"  # refused or read disabled: never driven
SHAPES = {
    AMBIGUOUS: lambda g, d: g[: d + 8] + g[d + 10 :],
    "long duty (int16[6])": lambda g, d: g[: d + 10] + b"\x07\x00" + g[d + 10 :],
    "truncated": lambda g, d: g[: d + 4],
    "extra fields": lambda g, d: g + bytes(5),
}


def test_wrong_length_raw_messages_are_refused_and_never_driven(rig):
    from rclpy.serialization import serialize_message

    s, bridge, applied = rig
    bad_tags, n_refusable, k_first = set(), 0, s.k
    for rep in range(3):
        for i, make in enumerate(SHAPES.values()):
            k = BAD_TAGS + 10 * rep + i
            g = serialize_message(wros.actuation_msg(s.stamp(), _tag(k), (1, 0)))
            s.pub.publish(make(g, _duty_offset(g)))
            bad_tags.add(k)
            n_refusable += list(SHAPES)[i] != AMBIGUOUS
            s.ticks(2)
    k_end = s.k
    wait_for(
        lambda: (
            s.count("refused_malformed_payload") >= n_refusable
            and any(_k(a["duty"]) >= k_end - 1 for a in _driven(applied))
        ),
        10,
        s.spin,
        f"{n_refusable} refusals and the stream applied\n{s.diag}",
    )
    driven = {_k(a["duty"]) for a in _driven(applied)}
    good = [k for k in range(k_first, k_end) if k in driven]
    print(
        f"\n[hostile] {len(bad_tags)} wrong-length payloads ({', '.join(SHAPES)}): refused "
        f"{s.count('refused_malformed_payload')}, driven {len(driven & bad_tags)}; the good stream "
        f"among them: {len(good)} of {k_end - k_first} applied"
    )
    assert driven & bad_tags == set()
    assert s.count("refused_malformed_payload") == n_refusable
    assert all(k < s.k for k in driven)  # nothing driven but a good actuation's tag
    assert len(good) >= k_end - k_first - 2  # the good stream goes on (a loaded box may lose one)


def test_stale_future_and_repeated_stamps_are_refused_by_the_node(rig):
    """The admission path through the node, one actuation at a time (no backlog to drain):
    stamped 1 s old, 1 s ahead, and with the stamp of the last good one; each tagged, none
    driven, each counted by its kind; the good stream goes on."""
    from builtin_interfaces.msg import Time

    s, bridge, applied = rig

    def shifted(dt: float):
        t = s.ros.node.get_clock().now().nanoseconds + int(dt * 1e9)
        return Time(sec=t // 10**9, nanosec=t % 10**9)

    cases = {
        "stale": lambda: shifted(-1.0),
        "future": lambda: shifted(1.0),
        "not_advancing": lambda: s.last_stamp,
    }
    tags = {}
    for rep in range(2):
        for i, (kind, stamp) in enumerate(cases.items()):
            k = BAD_TAGS + 100 + 10 * rep + i
            s.pub.publish(wros.actuation_msg(stamp(), _tag(k), (1, 0)))
            tags[k] = kind
            s.ticks(2)
    k_end = s.k
    wait_for(
        lambda: (
            all(s.count(f"refused_{kind}") >= 2 for kind in cases)
            and any(_k(a["duty"]) >= k_end - 1 for a in _driven(applied))
        ),
        10,
        s.spin,
        f"the refusals by kind\n{s.diag}",
    )
    driven = {_k(a["duty"]) for a in _driven(applied)}
    print(
        f"\n[hostile] refused by kind: { {kind: s.count(f'refused_{kind}') for kind in cases} }, driven 0 of them"
    )
    assert not driven & set(tags)
    assert {kind: s.count(f"refused_{kind}") for kind in cases} == {kind: 2 for kind in cases}
