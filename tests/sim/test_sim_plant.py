"""The twin's plant (no ROS): pumps, force sensing, sign convention, scenarios, seeds,
latency, seal loss."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from sim_gait_pd import GaitPD, lift_vector
from wbrd_common import contract
from wbrd_common.config import load_robot
from wbrd_common.urdf import make_urdf
from wbrd_sim.params import load_sim_params
from wbrd_sim.plant import Plant


@pytest.fixture(scope="module")
def params():
    return load_sim_params()


@pytest.fixture
def plant(params):
    p = Plant.from_params(params)
    yield p
    p.close()


def cup_point(p, k):
    """World position of the bottom centre of cup k."""
    pos, orn = p._link_com_pose(p.end_links[k])
    return np.array(pb.multiplyTransforms(pos, orn, [0, 0, p._cup_offset], [0, 0, 0, 1])[0])


def hold(p, q_ref, ticks, anchor="rear", ff=1.0):
    g = GaitPD(p, np.zeros(5))
    g.anchor = anchor
    for _ in range(ticks):
        g._tick(q_ref, np.zeros(5), ff=ff)
    return g


def test_initial_state_flat_both_pumps_holding(plant):
    assert plant.holding() == (True, True)
    q, qd, _ = plant.joint_state()
    assert np.max(np.abs(q)) < np.deg2rad(0.1)
    m = plant.marker_points()
    assert m[0, 0] == pytest.approx(0.0, abs=1e-4)
    assert m[-1, 0] == pytest.approx(plant.robot.total_length, abs=1e-4)
    assert plant.advance() == pytest.approx(0.0, abs=1e-9)
    assert plant.t == 0.0


def test_contact_forces_sum_to_weight_at_rest(plant):
    # both pumps holding (force through the constraint), duty 0, 1 s
    plant.step(1000)
    c = plant.contact()
    assert c[:2] == [1.0, 1.0]
    assert sum(c[2:]) == pytest.approx(plant.weight, rel=0.02)
    # pumps released: the cups stand on the floor (contact normal forces); PD keeps it flat
    plant.set_pumps([0, 0])
    hold(plant, np.zeros(5), 20)
    c = plant.contact()
    assert plant.holding() == (False, False)
    assert c[:2] == [1.0, 1.0]
    assert sum(c[2:]) == pytest.approx(plant.weight, rel=0.02)
    assert min(c[2:]) > 0.3 * plant.weight


def test_pump_engage_moves_end_less_than_1mm(plant):
    plant.set_pumps([0, 1])  # release the rear cup, let it rest on the floor
    hold(plant, np.zeros(5), 10, anchor="front", ff=0.5)
    assert plant.holding() == (False, True) and plant.contact()[2] > 0.3
    before = cup_point(plant, 0)
    plant.set_pumps([1, 1])  # seals once its vacuum builds (0.11 s): constraint at that pose
    assert plant.holding() == (False, True)
    for _ in range(4):  # 0.2 s
        hold(plant, np.zeros(5), 1, anchor="front", ff=0.5)
    assert plant.holding() == (True, True)
    hold(plant, np.zeros(5), 6, anchor="front")
    assert np.linalg.norm(cup_point(plant, 0) - before) < 1e-3


def test_held_end_drift_under_cantilever_load(plant):
    """Rear cup holds the whole chain lifted (front end 3 cm up) for 10 s."""
    plant.set_pumps([1, 0])
    L = lift_vector(plant.lengths, np.zeros(5), "rear", 0.03)
    hold(plant, L, 20)
    assert plant.contact()[1] == 0.0  # the front end is in the air
    start = cup_point(plant, 0)
    drift = 0.0
    for _ in range(20):  # 20 x 0.5 s = 10 s
        hold(plant, L, 10)
        drift = max(drift, np.linalg.norm(cup_point(plant, 0) - start))
    assert drift < 1e-4
    # the rear cup carries the whole weight
    assert plant.contact()[2] == pytest.approx(plant.weight, rel=0.02)


def test_sign_convention_positive_duty_raises_angle(params):
    p = Plant.from_params(params)
    try:
        for k in range(5):
            for s in (1.0, -1.0):
                p.reset()
                p.set_pumps([0, 0])
                duty = np.zeros(5)
                duty[k] = 150.0 * s
                p.command(duty)
                p.step(150)
                q = p.joint_state()[0]
                assert s * q[k] > np.deg2rad(1.0), (k, s, q)
    finally:
        p.close()


def test_ground_truth_and_urdf_agree_with_contract(plant):
    r = plant.robot
    names = [pb.getJointInfo(plant.body, j, physicsClientId=plant.cid)[1].decode() for j in range(5)]
    assert tuple(names) == contract.JOINT_NAMES
    for j in range(5):
        info = pb.getJointInfo(plant.body, j, physicsClientId=plant.cid)
        assert info[2] == pb.JOINT_REVOLUTE
        np.testing.assert_allclose(info[13], [0, 1, 0])  # axis +y
        assert info[8] == pytest.approx(r.lower[j]) and info[9] == pytest.approx(r.upper[j])
    # positive angle k: the next link pitches down (its far marker below the joint marker)
    for k in range(5):
        q = np.zeros(5)
        q[k] = 0.3
        plant.set_pose(q)
        m = plant.marker_points()
        assert m[k + 2, 2] < m[k + 1, 2] - 0.02
        np.testing.assert_allclose(plant.joint_state()[0], q, atol=1e-12)
    # lengths and height of the description
    assert r.total_length == pytest.approx(0.716)
    assert r.cup_height + r.link_height == pytest.approx(0.072)
    # rotor inertia option: iyy of the end link grows by half of J N^2 (and ixx too)
    robot = load_robot()
    assert make_urdf(robot) == make_urdf(robot, rotor_inertia=[0.0] * 5)  # default unchanged
    with pytest.raises(ValueError):
        make_urdf(robot, rotor_inertia=[1.0, 2.0])
    dyn = pb.getDynamicsInfo(plant.body, -1, physicsClientId=plant.cid)
    m0, L, h = r.link_masses[0], r.link_lengths[0], r.link_height
    iyy = m0 * (L * L + h * h) / 12 + r.motor.reflected_inertia / 2
    assert dyn[2][1] == pytest.approx(iyy, rel=1e-6)  # not zeroed by pybullet


def _joint_speed(params, duty_k, steps=300):
    p = Plant.from_params(params)
    try:
        p.set_pumps([0, 0])
        duty = np.zeros(5)
        duty[2] = duty_k
        p.command(duty)
        p.step(steps)
        return p.joint_state()[0][2]
    finally:
        p.close()


@pytest.mark.parametrize("coulomb", ["smooth", "constraint"])
def test_scenario_double_friction_slows_joint(coulomb):
    no_g = {"plant": {"gravity": 0.0, "coulomb_model": coulomb}}
    nominal = load_sim_params(overrides=no_g)
    doubled = load_sim_params("double_friction", overrides=no_g)
    assert doubled["errors"]["friction_scale"] == 2.0
    q_nom = _joint_speed(nominal, 8.0)
    q_dbl = _joint_speed(doubled, 8.0)
    assert q_nom > np.deg2rad(1.0)
    assert q_dbl < 0.9 * q_nom


def test_scenario_model_errors_change_masses_and_lengths():
    p = Plant.from_params(load_sim_params("model_errors"))
    try:
        r = p.robot
        assert p.weight == pytest.approx(9.81 * float(np.sum(r.link_masses * p.mass_scale)))
        assert p.weight > 9.81 * r.total_mass * 1.05
        assert p.marker_points()[-1, 0] == pytest.approx(float(np.sum(p.lengths)), abs=1e-3)
        # joint 1 sits 2 % further from the rear tip than in the nominal model
        assert p.marker_points()[1, 0] - p.marker_points()[0, 0] == pytest.approx(
            1.02 * r.link_lengths[0], abs=1e-4
        )
        p.step(500)
        assert sum(p.contact()[2:]) == pytest.approx(p.weight, rel=0.02)
    finally:
        p.close()


def _run_disturbed(seed, ticks=60):
    p = Plant.from_params(load_sim_params("disturbances"), seed=seed)
    try:
        p.set_pumps([1, 0])
        out = []
        for k in range(ticks):
            p.advance_tick(duty=[30 * np.sin(0.2 * k), 0, 20, 0, -20], latency=0.01)
            out.append(np.concatenate(p.joint_state()[:2]))
        return np.array(out), len(p.pulses)
    finally:
        p.close()


def test_same_seed_same_run_other_seed_differs():
    a, _ = _run_disturbed(11)
    b, _ = _run_disturbed(11)
    c, _ = _run_disturbed(12)
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - c)) > 1e-4


def test_torque_pulse_moves_joint():
    over = {
        "plant": {"gravity": 0.0},
        "errors": {"pulse_time": 0.1, "pulse_joint": 2, "pulse_value": 1.0, "pulse_duration": 0.2},
    }
    p = Plant.from_params(load_sim_params(overrides=over))
    q_nopulse = Plant.from_params(load_sim_params(overrides={"plant": {"gravity": 0.0}}))
    try:
        for pl in (p, q_nopulse):
            pl.set_pumps([0, 0])
            pl.step(400)
        assert p.joint_state()[0][1] - q_nopulse.joint_state()[0][1] > np.deg2rad(1.0)
    finally:
        p.close()
        q_nopulse.close()


def test_latency_delays_the_command(plant):
    plant.command([100, 0, 0, 0, 0], at=plant.t + 0.02)
    plant.step(19)
    assert plant.duty[0] == 0.0
    plant.step(2)
    assert plant.duty[0] == 100.0
    with pytest.raises(ValueError):
        plant.command([np.nan, 0, 0, 0, 0])
    with pytest.raises(ValueError):
        plant.command([1, 2, 3])
    assert plant.duty[0] == 100.0  # bad input leaves the duty in force unchanged


def test_seal_loss_scenario_releases_cantilevered_cup():
    p = Plant.from_params(load_sim_params("seal_loss"))
    try:
        p.set_pumps([1, 0])
        L = lift_vector(p.lengths, np.zeros(5), "rear", 0.03)
        hold(p, L, 20)
        assert p.seal_losses >= 1  # (test_sim_vacuum: it does not re-seal under the load)
    finally:
        p.close()


def test_pump_does_not_seal_in_the_air(plant):
    plant.set_pumps([1, 0])
    L = lift_vector(plant.lengths, np.zeros(5), "rear", 0.03)
    hold(plant, L, 20)
    plant.set_pumps([1, 1])  # front cup 3 cm above the floor
    plant.step(100)
    assert plant.holding() == (True, False)
    assert plant.contact()[1] == 0.0
