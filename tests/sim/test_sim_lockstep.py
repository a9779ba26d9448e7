"""Lock-step handshake of the wbrd_sim node (multi-process DDS).

* a controller stub that answers slowly on purpose makes the run take longer in wall time
  but gives exactly the same sim results as a fast one;
* a stub that never answers yields counted missed ticks (diagnostics) and the node keeps
  ticking and exits (max_ticks), it does not hang.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState

from graph_util import NodeProcess, RosHarness, next_domain, ros_env, wait_for
from wbrd_common import ros as wros

pytestmark = pytest.mark.graph

TICKS = 16


def _start_sim(domain, tmp_path, *params):
    args = ["--ros-args", "-r", "__ns:=/wbrd", "-p", "measurement:=joint_states", "-p", f"max_ticks:={TICKS}"]
    for p in params:
        args += ["-p", p]
    return NodeProcess("wbrd_sim", "wbrd_sim", args, domain, tmp_path, env=ros_env(domain))


def _stub_duty(k, q):
    """Deterministic answer from the tick index and the measurement."""
    base = np.array([120.0, -90.0, 150.0, -60.0, 100.0]) * np.cos(0.3 * k)
    return base - 300.0 * q


class Stub:
    def __init__(self, h: RosHarness, delay: float, silent: bool = False):
        self.h, self.delay, self.silent = h, delay, silent
        n = h.node
        self.cmd = wros.create_pub(n, "actuation")
        self.truth = {}
        self.diag = []
        self.answered = 0
        wros.create_sub(n, "joint_states", self._on_meas)
        wros.create_sub(n, "sim/joint_states", self._on_truth)
        n.create_subscription(DiagnosticArray, "/diagnostics", self.diag.append, 10)

    def _on_meas(self, msg: JointState):
        if self.silent:
            return
        q = wros.joint_arrays(msg)
        k = int(round(wros.stamp_to_sec(msg.header.stamp) / 0.05))
        if self.delay:
            time.sleep(self.delay)
        duty = np.clip(_stub_duty(k, q), -255, 255)  # the twin clips to the PWM range too
        self.cmd.publish(wros.actuation_msg(msg.header.stamp, duty, (1, 1)))
        self.answered += 1

    def _on_truth(self, msg: JointState):
        t = wros.stamp_to_sec(msg.header.stamp)
        self.truth[round(t, 3)] = np.array(msg.position + msg.velocity)

    def missed(self):
        vals = [dict((kv.key, kv.value) for kv in a.status[0].values) for a in self.diag if a.status]
        return max((int(v.get("missed_ticks", 0)) for v in vals), default=0)


def _run(domain, tmp_path, delay, silent=False, timeout="1.0"):
    h = RosHarness(domain, name="wbrd_stub")
    stub = Stub(h, delay, silent)
    sim = _start_sim(domain, tmp_path, f"command_timeout:={timeout}")
    try:
        # the sim exits by itself after max_ticks (and publishes its last tick first)
        wait_for(
            lambda: sim.proc.poll() is not None,
            90.0,
            spin=lambda: h.spin(0.02),
            what="sim to finish its ticks",
        )
        for _ in range(20):
            h.spin(0.02)
        code = sim.stop()
        assert code == 0, sim.log_path.read_text(errors="replace")[-3000:]
        return stub
    finally:
        sim.stop()
        h.close()


def test_slow_controller_same_results(tmp_path):
    fast = _run(next_domain(), tmp_path, 0.0)
    slow = _run(next_domain(), tmp_path, 0.15)
    assert fast.answered >= TICKS and slow.answered >= TICKS  # (+1: the final t_N measurement)
    assert fast.missed() == 0 and slow.missed() == 0
    assert sorted(fast.truth) == sorted(slow.truth)
    assert len(fast.truth) == TICKS + 1  # t_0 .. t_TICKS
    for t in fast.truth:
        np.testing.assert_allclose(slow.truth[t], fast.truth[t], rtol=0, atol=1e-12)
    # the plant really moved under the stub's duties
    last = max(fast.truth)
    assert np.max(np.abs(fast.truth[last][:5])) > np.deg2rad(1.0)
    # lock-step: a stub 3 ticks slow (0.15 s per answer) yields the same states as a fast one
    # and no missed tick: the twin waited for every answer (no wall-clock bound needed)


def test_silent_controller_counts_missed_ticks(tmp_path):
    stub = _run(next_domain(), tmp_path, 0.0, silent=True, timeout="0.2")
    assert stub.answered == 0
    assert stub.missed() == TICKS
    assert max(stub.truth) == pytest.approx(TICKS * 0.05)  # sim time still advanced
    # duty 0 on every missed tick: the chain stays (nearly) flat
    assert np.max(np.abs(stub.truth[max(stub.truth)][:5])) < np.deg2rad(2.0)
