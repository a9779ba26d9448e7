"""The in-process runner (wbrd_lab.inprocess) against the node graph (the reference). Both
drive the same controller loop (``wbrd_control.loop.ControllerLoop``: the controller node
and the runner call it, neither copies it), so the one thing to check is that they FEED it
the same inputs: the same scenario and seed through ros2_ws/wbrd_graph.sh (twin, camera node,
controller, recorder: four processes over DDS) and in one process give, at every stamp of
the gait, the same measurement and the same board report (sealed flags of the previous tick,
no alarm) — and then the same commands.

Tolerance stated: joint measurements within 1e-9 rad where both are valid (and NaN at the
same joints), sealed flags equal, duties within 1 count (rounding of a value at .5 is the
only expected difference), the same number of ticks up to the end of the gait. Measured:
identical (0 rad, 0 counts) on the disturbances scenario (latency, image noise, torque
pulses)."""

import numpy as np
import pytest
from mcap_ros2.reader import read_ros2_messages
from wbrd_lab.inprocess import run

from graph_util import run_walk
from wbrd_bag.bag_reader import mcap_files
from wbrd_bag.report import load_run

SCENARIO = "disturbances"  # latency 10 ms, image noise, random + scheduled torque pulses


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    out = tmp_path_factory.mktemp("agree")
    r = run_walk(
        "ros2_ws/wbrd_graph.sh",
        "sim",
        "--controller",
        "hadrc",
        "--cycles",
        "1",
        "--scenario",
        SCENARIO,
        "--measurement",
        "image",
        "--bag-dir",
        str(out / "bags"),
        out=out,
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    (bag,) = sorted((out / "bags").iterdir())
    board = {}  # stamp -> (rear_sealed, front_sealed, any alarm) as the twin's board reported
    for path in mcap_files(bag):
        for m in read_ros2_messages(str(path), topics=["/wbrd/board/state"]):
            b = m.ros_msg
            t = round(b.header.stamp.sec + b.header.stamp.nanosec * 1e-9, 6)
            board[t] = (float(b.rear_sealed), float(b.front_sealed), bool(b.watchdog or b.estop or b.fault))
    return load_run(bag)["series"], board, run("hadrc", 1, scenario=SCENARIO, measurement="image")


def test_the_loop_gets_the_same_board_report_at_every_stamp(both):
    """The sealed flags the runner feeds at tick k are the twin's board/state of tick k-1 (the
    controller node's last report before measurement k), and the board raises no alarm."""
    _, board, ip = both
    assert board and not any(alarm for _, _, alarm in board.values())
    assert np.all(np.isnan(ip.sealed[0]))  # no report before the first measurement
    fed = [
        (k, board[round(float(ip.t[k - 1]), 6)])
        for k in range(1, len(ip.t))
        if round(float(ip.t[k - 1]), 6) in board
    ]
    assert len(fed) >= 0.5 * len(ip.t), (len(fed), len(ip.t))
    for k, (rear, front, _) in fed:
        assert tuple(ip.sealed[k]) == (rear, front), f"sealed flags differ at t = {ip.t[k]:.3f}"
    assert len({tuple(ip.sealed[k]) for k, _ in fed}) >= 2  # the flags change during the gait


def test_same_measurements_and_commands_at_every_stamp(both):
    series, _, ip = both
    assert ip.outcome == "done"
    meas = {round(t, 6): q for t, q in series["joint_states"]}
    act = {round(t, 6): u for t, u in series["actuation"]}
    dy, du, common = [], [], []
    for k, t in enumerate(ip.t):
        key = round(float(t), 6)
        if key not in meas or key not in act:
            continue  # not in the bag (a recorder that matched late loses the first samples)
        g, y = meas[key], ip.y[k]
        assert np.array_equal(np.isfinite(g), np.isfinite(y)), f"validity differs at t = {t:.3f}"
        ok = np.isfinite(g)
        dy.append(float(np.max(np.abs(g[ok] - y[ok]))) if ok.any() else 0.0)
        du.append(float(np.max(np.abs(act[key] - ip.duty[k]))))
        common.append(k)
    # the comparison covers most of the gait, and always its end (the graph lock-steps every tick)
    assert len(common) >= 0.5 * len(ip.t) and common[-1] == len(ip.t) - 1, (len(common), len(ip.t))
    assert max(dy) <= 1e-9, max(dy)
    assert max(du) <= 1.0, max(du)
    # the graph's energy over the common ticks equals the runner's
    e_graph = sum(float(np.sum(act[round(float(ip.t[k]), 6)] ** 2)) for k in common)
    assert e_graph == pytest.approx(float(np.sum(ip.duty[common] ** 2)), rel=1e-3)


def test_in_process_run_is_deterministic_for_a_seed():
    a = run("pd", 1, measurement="joint_states", seed=3, sim_overrides={"noise_std_deg": 0.5}, max_ticks=60)
    b = run("pd", 1, measurement="joint_states", seed=3, sim_overrides={"noise_std_deg": 0.5}, max_ticks=60)
    c = run("pd", 1, measurement="joint_states", seed=4, sim_overrides={"noise_std_deg": 0.5}, max_ticks=60)
    assert np.array_equal(a.y, b.y) and np.array_equal(a.duty, b.duty)
    assert not np.array_equal(a.y, c.y)
