"""BLF barrier term (eq. 29-30 spirit): with the supervisor's safe stop disabled and a torque
disturbance pushing joint 5 toward its upper limit (80 deg), the H-ADRC law without the
barrier term crosses the limit and the law with it stays inside (below limit - margin).

The ablation "disturbance estimate off" (and fixed gains) is used so the push is not simply
rejected by rhohat: with wc = 8 rad/s (pinned here, whatever config/control.yaml's tuned
bandwidth) the P term alone would settle at ~ 85 deg. The barrier gain is the configured one.
"""

import math

import numpy as np

from wbrd_control import params as params_mod
from wbrd_control.controller import WbrdController, renumber
from wbrd_control.law import barrier_term
from wbrd_control.planar_model import PlanarPlant

PARAMS, ROBOT = params_mod.load()


def _run(barrier: bool) -> float:
    p = params_mod.override(
        PARAMS,
        {
            "barrier": barrier,
            "disturbance_estimate": False,
            "adaptive": False,
            "hadrc.wc": [8.0] * 5,
            "gait.flat_deg": [0.0, 0.0, 0.0, 0.0, 60.0],
            "gait.lift_deg": 0.0,
            "gait.start_phase": "a",
            "gait.phase_duration": 2.0,
            "supervisor.ts": 100.0,
            "supervisor.sw_star": 1e-6,
        },
    )  # never switch, never time out
    ctrl = WbrdController(p, ROBOT)
    ctrl.sup.cfg.barrier_stop = -math.inf  # safe stop disabled
    push = np.array([0.0, 0.0, 0.0, 0.0, 3.2])  # N m on joint 5, toward +
    plant = PlanarPlant(ROBOT, mass_scale=1.0, disturbance=lambda t, mode: renumber(push, mode))
    ctrl.start_gait(1)
    T = ROBOT.control_period
    peak = -np.inf
    for k in range(160):
        res = ctrl.step(k * T, renumber(plant.q, plant.mode), None, steady=k * T)
        assert res.mode == "a"
        plant.step(renumber(res.duty, plant.mode), T)
        peak = max(peak, plant.q[4])
    return math.degrees(peak)


def test_barrier_keeps_joint_inside_limit():
    upper = math.degrees(ROBOT.upper[4])
    margin = math.degrees(ROBOT.margin)
    without = _run(barrier=False)
    with_barrier = _run(barrier=True)
    assert without > upper, f"without barrier peak {without:.1f} deg should cross {upper} deg"
    assert with_barrier < upper - margin, f"with barrier peak {with_barrier:.1f} deg"


def test_barrier_term_shape():
    ka = np.full(3, 64.0)
    k = np.full(3, 0.2)
    small = barrier_term(np.array([0.01, -0.01, 0.0]), ka, k, k, 2.0)
    near = barrier_term(np.array([0.19, -0.19, 0.0]), ka, k, k, 2.0)
    assert np.all(np.abs(small) < 0.01 * 64 * 0.01 * 2 + 1e-12)  # negligible near the reference
    assert near[0] < -100 and near[1] > 100 and near[2] == 0.0  # pushes back, toward the inside
    # asymmetric: the side the error points to sets the scale
    a = barrier_term(np.array([0.1]), ka[:1], np.array([0.5]), np.array([0.11]), 1.0)
    b = barrier_term(np.array([0.1]), ka[:1], np.array([0.11]), np.array([0.5]), 1.0)
    assert abs(a[0]) > 10 * abs(b[0])
