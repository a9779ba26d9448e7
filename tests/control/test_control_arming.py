"""The arm step (wbrd_control.arming, ControllerLoop.arm), the operator's stop and the stall
guard (wbrd_control.stall), pure: each precondition refused by name, a start refused until
armed where require_arm is set, every start needs its own arm, a stop ends a gait in
safe_stop, and the guard trips on a joint held at the cap that does not move (and not on one
that moves, or on one below the threshold)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbrd_common import contract
from wbrd_control import arming
from wbrd_control.controller import WbrdController
from wbrd_control.loop import ControllerLoop
from wbrd_control.modes import SupervisorState
from wbrd_control.params import load, override
from wbrd_control.stall import StallGuard

PERIOD = 0.05
Y0 = np.zeros(contract.N_JOINTS)
SEALED = (True, True)


def make(**changes) -> ControllerLoop:
    p, robot = load()
    return ControllerLoop(WbrdController(p if not changes else override(p, changes), robot))


def fresh(loop: ControllerLoop, n: int = 2, y=Y0) -> float:
    """Answer n measurements; the steady time of the last."""
    for k in range(n):
        loop.tick(k * PERIOD, y, sealed=SEALED, steady=k * PERIOD)
    return (n - 1) * PERIOD


def test_every_precondition_is_named_when_it_fails():
    p, robot = load()
    ok = arming.ArmInputs("idle", False, Y0, 0.01, 0.01, "", False, SEALED)
    assert arming.failed(ok, p.arming, robot.lower, robot.upper) == []
    near = Y0.copy()
    near[2] = robot.upper[2] - math.radians(p.arming.joint_margin_deg) / 2
    cases = {
        "e-stop latched in the controller": dict(estop_latched=True),
        "supervisor in safe_stop: reset first": dict(state="safe_stop"),
        "link: no board/state report yet": dict(board_state_age=None),
        "link: last board/state report 2.00 s old": dict(board_state_age=2.0),
        "e-stop: the board reports its e-stop": dict(board_estop=True, board_alarm="e-stop"),
        "link: the board reports watchdog": dict(board_alarm="watchdog"),
        "cups: front not sealed": dict(sealed=(True, False)),
        "measurement: no valid measurement yet": dict(measurement=None),
        "measurement: last valid one 1.00 s old": dict(measurement_age=1.0),
        "joint_3: ": dict(measurement=near),
    }
    for want, change in cases.items():
        got = arming.failed(arming.ArmInputs(**{**ok.__dict__, **change}), p.arming, robot.lower, robot.upper)
        assert len(got) == 1 and got[0].startswith(want), (want, got)


def test_start_is_refused_until_armed_and_each_start_needs_its_own_arm():
    loop = make(require_arm=True, cycles=1)
    core = loop.core
    t = fresh(loop)
    assert core.start_gait().startswith("not armed")
    # no board report yet: refused with the reason
    assert "no board/state report" in loop.arm(steady=t, board_state_steady=None, sealed=SEALED)
    assert not core.sup.armed
    assert loop.arm(steady=t, board_state_steady=t, sealed=SEALED) is None and core.sup.armed
    assert core.start_gait() is None
    tick = loop.tick(2 * PERIOD, Y0, sealed=SEALED, steady=2 * PERIOD)
    assert tick.mode.is_phase
    assert core.stop() is None  # the operator's stop: safe stop, disarmed
    assert core.sup.state is SupervisorState.SAFE_STOP and not core.sup.armed
    assert "stop requested" in core.sup.transitions[-1].reason
    assert core.reset() is None and core.start_gait().startswith("not armed")


def test_without_require_arm_start_needs_no_arm():
    loop = make(require_arm=False)
    fresh(loop)
    assert loop.core.start_gait() is None


def guard(**kw) -> StallGuard:
    p, _ = load()
    return StallGuard(override(p, {f"stall.{k}": v for k, v in kw.items()}).stall, 100)


@pytest.mark.parametrize(
    "moved_deg,duty,trips", [(0.0, 95, True), (0.5, -100, True), (1.5, 100, False), (0.0, 80, False)]
)
def test_stall_guard_trips_on_a_joint_at_the_cap_that_does_not_move(moved_deg, duty, trips):
    """duty_fraction 0.9 of a cap of 100: 90 counts; time 1.0 s; min motion 1 deg. A joint
    moving 1.5 deg per second keeps re-opening its window; 80 counts is below the threshold."""
    g = guard(duty_fraction=0.9, time=1.0, min_motion_deg=1.0)
    d = np.zeros(5)
    d[3] = duty
    reason = None
    for k in range(41):  # 2 s at 20 Hz
        t = k * PERIOD
        y = np.zeros(5)
        y[3] = math.radians(moved_deg) * t
        reason = reason or g.update(t, d, y)
    assert (reason is not None) == trips, reason
    if trips:
        assert reason.startswith("stall: joint_4 at duty") and "for 1.00 s" in reason


def test_stall_guard_restarts_on_reversal_and_ignores_nan():
    g = guard(duty_fraction=0.9, time=1.0, min_motion_deg=1.0)
    d = np.full(5, 0.0)
    for k in range(15):  # 0.7 s pushing +, then reversed: the window starts again
        d[0] = 100 if k < 8 else -100
        y = np.full(5, np.nan if k == 3 else 0.0)
        assert g.update(k * PERIOD, d, y) is None
    assert g.t0[0] == pytest.approx(8 * PERIOD)


def test_a_stall_in_the_loop_is_a_safe_stop_with_duty_zero():
    """The loop's answer at the trip is duty 0 with both pumps holding: the jammed joint is
    commanded at its cap (a huge reference error) and never moves; the others follow their
    reference exactly."""
    loop = make(require_arm=False, duty_cap=100, **{"stall.time": 0.5})
    loop.tick(0.0, Y0, sealed=SEALED, steady=0.0)
    loop.core.start_gait()
    y = Y0.copy()
    got = None
    for k in range(1, 200):
        tick = loop.tick(k * PERIOD, y, sealed=SEALED, steady=k * PERIOD)
        if tick.step is not None:
            y = np.array(tick.step.reference[0], float)
            y[2] = 0.0  # joint_3 stays at 0 whatever it is told
        assert np.all(np.abs(tick.duty) <= 100)  # the controller's duty cap
        if tick.mode is SupervisorState.SAFE_STOP:
            got = tick
            break
    assert got is not None and got.events[-1].reason.startswith("stall: joint_3")
    assert np.all(got.duty == 0) and got.pumps == (1, 1)
