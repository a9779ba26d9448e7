"""A seized gearbox on the twin (config/scenarios/jammed_joint.yaml: joint_3 held where it is
from sim time 2.0 s) ends the walk in the controller's stall guard, naming the joint, long
before the phase time-out Ts.

Measured (wbrd_inprocess --scenario jammed_joint --cycles 1, image and joint_states): the
commanded duty of joint_3 reaches the 0.9 x 255 threshold 0.55-0.6 s after the jam and the
guard trips stall.time = 1.0 s later: safe stop at t = 3.55-3.6 s, 1.55-1.6 s after the jam
(Ts = 9 s). Bound: trip within jam + stall.time + 1.0 s (the saturation delay, measured 0.6 s,
with 0.4 s margin), and not before jam + stall.time."""

import pytest
from wbrd_lab.inprocess import run

from wbrd_control.params import load
from wbrd_sim.params import load_sim_params

JAM = 2.0


@pytest.mark.parametrize("measurement", ["joint_states", "image"])
def test_a_jammed_joint_ends_in_the_stall_guard_naming_it(measurement):
    sim = load_sim_params("jammed_joint")
    assert sim["errors"]["jam_joint"] == 3 and sim["errors"]["jam_time"] == JAM
    stall = load()[0].stall
    r = run("hadrc", cycles=1, scenario="jammed_joint", measurement=measurement)
    assert r.outcome == "safe_stop" and r.reason.startswith("stall: joint_3 at duty"), r.reason
    t_stop = float(r.t[-1])
    assert JAM + stall.time <= t_stop <= JAM + stall.time + 1.0, t_stop
    assert abs(r.duty[-1]).max() == 0  # the answer at the trip: duty 0
    # the jammed joint's true angle did not move after the jam (the twin holds it)
    k = int(JAM / 0.05) + 1
    assert abs(r.q[k:, 2] - r.q[k, 2]).max() < 1e-3


def test_the_nominal_twin_never_trips_the_stall_guard():
    """The same walk without the jam completes (the guard's thresholds do not fire on a
    healthy robot; every scenario of config/scenarios/ and both baselines were checked the
    same way: 21 runs of 3 cycles, none tripped)."""
    r = run("hadrc", cycles=1)
    assert r.outcome == "done", r.reason
