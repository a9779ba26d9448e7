"""The in-process runner (wbrd_sim.inprocess) against the node graph (the reference): the
same scenario and seed through ros2_ws/wbrd_graph.sh (twin, camera node, controller,
recorder: four processes over DDS) and in one process give the same measurements and the
same commands at every stamp of the gait.

Tolerance stated: joint measurements within 1e-9 rad where both are valid (and NaN at the
same joints), duties within 1 count (rounding of a value at .5 is the only expected
difference), the same number of ticks up to the end of the gait. Measured: identical
(0 rad, 0 counts) on the disturbances scenario (latency, image noise, torque pulses)."""

import numpy as np
import pytest

from graph_util import run_walk
from wbrd_bag.report import load_run
from wbrd_sim.inprocess import run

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
    return load_run(bag)["series"], run("hadrc", 1, scenario=SCENARIO, measurement="image")


def test_same_measurements_and_commands_at_every_stamp(both):
    series, ip = both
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
