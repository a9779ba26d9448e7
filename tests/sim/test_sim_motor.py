"""DC motor + gearbox model (pure): stall torque, back-EMF, current limit, dead-zone,
friction, backlash, and agreement with the controller's duty mapping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbrd_common.config import load_robot
from wbrd_sim.motor import MotorBank, MotorErrors


@pytest.fixture(scope="module")
def motor():
    return load_robot().motor


ELECTRIC = MotorErrors(coulomb_model="constraint")  # Coulomb friction left to pybullet


def test_stall_torque_and_no_load_speed(motor):
    b = MotorBank(motor, ELECTRIC)
    v = b.voltage([255, -255, 0, 127.5, 255])
    assert v[0] == pytest.approx(motor.supply_voltage) and v[1] == pytest.approx(-motor.supply_voltage)
    tau = b.torque(v, [0.0] * 5, 1e-3)
    assert tau[0] == pytest.approx(motor.stall_torque)  # current-limited
    assert tau[1] == pytest.approx(-motor.stall_torque)
    assert tau[2] == 0.0
    w0 = motor.supply_voltage / (motor.back_emf_constant * motor.gear_ratio)
    tau = b.torque(v, [w0] * 5, 1e-3)
    assert tau[0] == pytest.approx(-motor.viscous_friction * w0)  # back-EMF cancels V
    # generator braking: driven backwards at full voltage, the current limit holds
    tau = b.torque(v, [-w0] * 5, 1e-3)
    assert tau[0] == pytest.approx(motor.stall_torque + motor.viscous_friction * w0)


def test_duty_mapping_inverts_the_model(motor):
    """duty = 255/V (R tau/(eta N kt) + ke N omega) gives tau back (below the current limit)."""
    b = MotorBank(motor, ELECTRIC)
    rng = np.random.default_rng(0)
    for _ in range(50):
        tau = rng.uniform(-1.5, 1.5, 5)
        w = rng.uniform(-1.0, 1.0, 5)
        duty = b.duty_for_torque(tau, w)
        out = np.array(b.torque(b.voltage(duty), w, 1e-3)) + motor.viscous_friction * w
        np.testing.assert_allclose(out, tau, atol=1e-9)


def test_bad_duty_is_zero_and_saturates(motor):
    b = MotorBank(motor)
    v = b.voltage([float("nan"), float("inf"), 1000, -1000, 10])
    assert v[0] == 0.0 and v[1] == 0.0
    assert v[2] == pytest.approx(motor.supply_voltage) and v[3] == pytest.approx(-motor.supply_voltage)


def test_dead_zone(motor):
    b = MotorBank(motor, MotorErrors(dead_zone=12))
    v = b.voltage([11.9, -11.9, 12.0, -30, 0])
    assert v[:2] == [0.0, 0.0] and v[2] > 0 and v[3] < 0


def test_friction_scale(motor):
    b2 = MotorBank(motor, MotorErrors(friction_scale=2.0))
    assert b2.coulomb == pytest.approx(2 * motor.coulomb_friction)
    assert b2.viscous == pytest.approx(2 * motor.viscous_friction)
    t1 = MotorBank(motor).torque([0] * 5, [1.0] * 5, 1e-3)[0]
    t2 = b2.torque([0] * 5, [1.0] * 5, 1e-3)[0]
    assert t2 - t1 == pytest.approx(-motor.viscous_friction - motor.coulomb_friction, rel=1e-3)
    e = MotorBank(motor, ELECTRIC).torque([0] * 5, [1.0] * 5, 1e-3)[0]
    assert t1 == pytest.approx(e - motor.coulomb_friction, rel=1e-3)  # smooth Coulomb term
    with pytest.raises(ValueError):
        MotorBank(motor, MotorErrors(coulomb_model="magic"))


def test_backlash_reversal_costs_the_gap(motor):
    """After a torque reversal no torque is transmitted until the motor crossed the gap."""
    beta = math.radians(2.0)
    b = MotorBank(motor, MotorErrors(backlash=beta))
    dt = 1e-3
    v_pos = b.voltage([100] * 5)
    assert b.torque(v_pos, [0.0] * 5, dt)[0] > 0  # engaged on the + side
    v_neg = b.voltage([-100] * 5)
    n = 0
    while b.torque(v_neg, [0.0] * 5, dt)[0] >= 0.0:
        n += 1
        assert n < 1000
    w_free = abs(v_neg[0]) / (motor.back_emf_constant * motor.gear_ratio)
    assert n * dt == pytest.approx(beta / w_free, abs=2 * dt)  # time to cross the gap
    assert b.engaged[0] == -1


def test_bank_is_the_common_motor_model_plus_friction(motor):
    """One motor model: without dead zone / backlash the bank's torque is
    ``wbrd_common.motor.DcMotor`` (the controller's duty map inverts the same one) minus the
    friction, and its duty_for_torque is DcMotor's inverse, clipped."""
    from wbrd_common.motor import DcMotor

    dc = DcMotor.from_params(motor)
    b = MotorBank(motor)
    rng = np.random.default_rng(3)
    for _ in range(20):
        duty = rng.uniform(-400, 400, 5)
        w = rng.uniform(-3, 3, 5)
        tau = np.array(b.torque(b.voltage(duty), w, 1e-3))
        fric = -motor.viscous_friction * w - motor.coulomb_friction * np.tanh(w / 0.02)
        np.testing.assert_allclose(tau, dc.torque_from_duty(duty, w) + fric, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.current, dc.current(dc.voltage(duty), w), rtol=0, atol=1e-12)
        t_req = rng.uniform(-2, 2, 5)
        np.testing.assert_array_equal(b.duty_for_torque(t_req, w), dc.saturate(dc.duty_for_torque(t_req, w)))


def test_hand_computed_torques_from_robot_yaml(motor):
    """Independent anchor: numbers worked out by hand from config/robot.yaml's motor (12 V at
    duty 255, R 2 ohm, kt = ke 0.010, N 250, eta 0.70, 3 A limit, viscous 0.02 N m s/rad):
    - stall at full duty: 12 V / 2 ohm = 6 A, limited to 3 A: 0.010 * 3 * 250 * 0.70 = 5.25 N m
    - duty 51 = 2.4 V at stall: 1.2 A -> 0.010 * 1.2 * 250 * 0.70 = 2.1 N m
    - full duty at 2 rad/s: back-EMF 0.010 * 250 * 2 = 5 V, (12 - 5) / 2 = 3.5 A -> 3 A:
      5.25 - 0.02 * 2 = 5.21 N m
    - duty 200 at 2 rad/s: 200/255 * 12 = 9.4118 V, (9.4118 - 5) / 2 = 2.2059 A:
      0.010 * 2.2059 * 250 * 0.70 - 0.04 = 3.8203 N m
    - duty -200 at stall: -9.41 V, -4.7 A -> -3 A: -5.25 N m"""
    assert (motor.supply_voltage, motor.resistance, motor.gear_ratio) == (12.0, 2.0, 250.0)
    b = MotorBank(motor, ELECTRIC)
    tau = b.torque(b.voltage([255, 51, 255, 200, -200]), [0.0, 0.0, 2.0, 2.0, 0.0], 1e-3)
    np.testing.assert_allclose(tau, [5.25, 2.1, 5.21, 3.8203, -5.25], atol=1e-4)
