"""Gait on the twin with the test-only PD + gravity feed-forward (tests/sim/sim_gait_pd.py)
and the default poses (config/control.yaml gait.arch_deg): 3 cycles, each >= 9 cm toward
+x; no joint faster than 20 rad/s at any physics step; the peak torque of every joint
>= 20 % below its motor's stall torque (the motor sizing holds)."""

from __future__ import annotations

import numpy as np
import pytest

from sim_gait_pd import GaitPD
from wbrd_common.config import load_node_params
from wbrd_sim.params import load_sim_params
from wbrd_sim.plant import Plant


def default_arch():
    arch = load_node_params("wbrd_controller")["gait"]["arch_deg"]  # the controller's own arch
    return np.deg2rad(np.asarray(arch, float))


@pytest.mark.parametrize("scenario", [None, "model_errors", "gearbox", "disturbances"])
def test_three_cycles_advance_and_motor_sizing(scenario):
    p = Plant.from_params(load_sim_params(scenario))
    try:
        g = GaitPD(p, default_arch())
        per_cycle = []
        for _ in range(3):
            a0 = p.advance()
            assert g.cycle(), "a free end did not seal at touch-down"
            per_cycle.append(p.advance() - a0)
        print(
            f"advance per cycle {np.round(per_cycle, 4)} m; max |qdot| {np.round(g.max_speed, 2)}"
            f" rad/s; peak |tau| {np.round(g.max_torque, 2)} N m (stall {p.robot.motor.stall_torque:.2f})"
        )
        assert min(per_cycle) >= 0.09
        assert np.max(g.max_speed) < 20.0
        assert np.all(g.max_torque <= 0.8 * p.robot.motor.stall_torque)
        assert p.holding() == (True, True)
        # back to flat at the end
        assert np.max(np.abs(p.joint_state()[0])) < np.deg2rad(3.0)
    finally:
        p.close()
