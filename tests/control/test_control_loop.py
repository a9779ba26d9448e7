"""The one controller loop (wbrd_control.loop.ControllerLoop), pure: what every caller (the
controller node, the in-process runner, re-drive, the planar walk) gets from one call per
measurement. Each part of the policy asserted on numbers: auto start, the repeated stamp,
the board's alarms, the anchor check, the step's exception, the duty in counts, the exit
decision."""

from __future__ import annotations

import numpy as np

from wbrd_common import contract
from wbrd_control.controller import WbrdController
from wbrd_control.loop import EXIT_DONE, EXIT_SAFE_STOP, ControllerLoop, to_counts
from wbrd_control.modes import SupervisorState
from wbrd_control.params import load, override
from wbrd_control.simulate import walk

PERIOD = 0.05
Y0 = np.zeros(contract.N_JOINTS)


def make(**changes) -> ControllerLoop:
    p, robot = load()
    p = override(p, {"auto_start": True, "exit_when_done": True, **changes})
    return ControllerLoop(WbrdController(p, robot))


def test_auto_start_waits_for_the_first_all_finite_measurement():
    loop = make()
    nan = np.full(5, np.nan)
    nan[2] = 0.0
    first = loop.tick(0.0, nan, steady=0.0)
    assert first.mode is SupervisorState.IDLE and not loop.started_once
    second = loop.tick(PERIOD, Y0, steady=PERIOD)
    assert loop.started_once and second.mode.is_phase
    assert loop.count == 2 and loop.invalid == 1
    assert second.events and second.events[0].new.is_phase  # the start, this measurement's event


def test_a_repeated_stamp_gets_the_same_answer_without_a_second_step():
    loop = make()
    a = loop.tick(0.0, Y0, steady=0.0)
    b = loop.tick(PERIOD, Y0 + 0.01, steady=PERIOD)
    t_prev = loop.core.t_prev
    again = loop.tick(PERIOD, Y0 + 0.02, steady=2 * PERIOD)
    assert again.repeated and again.step is None and again.events == ()
    assert np.array_equal(again.duty, b.duty) and again.pumps == b.pumps
    assert loop.core.t_prev == t_prev and loop.count == 2 and loop.repeated == 1
    assert loop.core.sup.last_valid_steady == 2 * PERIOD  # the sensor is alive
    assert a.step is not None


def test_a_board_alarm_during_a_gait_is_a_safe_stop_with_exit_3():
    loop = make()
    loop.tick(0.0, Y0, sealed=(True, True), steady=0.0)
    t = loop.tick(PERIOD, Y0, sealed=(True, True), alarm="watchdog", steady=PERIOD)
    assert t.mode is SupervisorState.SAFE_STOP
    assert [e.reason for e in t.events] == ["the board reports watchdog"]
    assert loop.exit is not None and loop.exit.code == EXIT_SAFE_STOP == 3
    assert loop.exit.outcome == "safe_stop" and loop.exit.reason == "the board reports watchdog"
    assert t.pumps == (1, 1) and not np.any(t.duty)  # both holding, every PWM off


def test_an_alarm_while_idle_is_no_fault():
    loop = make(auto_start=False)
    t = loop.tick(0.0, Y0, alarm="fault", steady=0.0)
    assert t.mode is SupervisorState.IDLE and loop.exit is None


def test_the_held_cup_not_sealed_is_an_anchor_loss():
    loop = make()
    first = loop.tick(0.0, Y0, steady=0.0)  # the first phase starts: which cup holds
    held = loop.core.sup.held_cups()
    assert first.mode.is_phase and sum(held) == 1
    lost = tuple(not h for h in held)  # the held cup reports unsealed, the free one sealed
    t = loop.tick(PERIOD, Y0, sealed=lost, steady=PERIOD)
    assert t.mode is SupervisorState.SAFE_STOP and "anchor lost" in t.events[0].reason
    assert loop.exit is not None and loop.exit.code == 3


def test_an_exception_in_the_step_is_a_safe_stop_and_the_loop_keeps_answering():
    loop = make()
    loop.tick(0.0, Y0, steady=0.0)
    t = loop.tick(PERIOD, np.zeros(4), steady=PERIOD)  # 4 angles: the step raises
    assert t.step is None and t.error is not None and "5 angles" in t.error
    assert t.mode is SupervisorState.SAFE_STOP and t.pumps == (1, 1) and not np.any(t.duty)
    assert t.events[-1].reason.startswith("controller step failed")
    assert loop.count == 1  # answered, but not by a step
    later = loop.tick(2 * PERIOD, Y0, steady=2 * PERIOD)
    assert later.step is not None and later.mode is SupervisorState.SAFE_STOP


def test_duty_counts_round_half_to_even_and_clip_at_the_contract():
    c = to_counts([0.5, 1.5, -2.5, 300.0, -255.6])
    assert c.tolist() == [0.0, 2.0, -2.0, 255.0, -255.0]


def test_exit_when_done_off_never_decides():
    loop = make(exit_when_done=False)
    loop.tick(0.0, Y0, alarm="e-stop", steady=0.0)
    loop.tick(PERIOD, Y0, alarm="e-stop", steady=PERIOD)
    assert loop.core.sup.state is SupervisorState.SAFE_STOP and loop.exit is None


def test_a_whole_walk_ends_with_exit_0_and_the_duty_the_actuation_carries():
    p, robot = load()
    p = override(p, {"cycles": 1})
    core = WbrdController(p, robot)
    res = walk(p, robot, cycles=1, seed=0, controller=core, record_points=False)
    assert res["completed"] and not res["safe_stop"]
    loop = ControllerLoop(core, exit_when_done=True)
    assert loop.decide_exit() is not None and loop.exit.code == EXIT_DONE == 0
    assert loop.exit.outcome == "done"
    duty = np.array(res["log"].duty)
    assert np.all(np.abs(to_counts(duty) - duty) <= 0.5)


def test_the_stale_watchdog_between_measurements_decides_the_exit():
    loop = make()
    loop.tick(0.0, Y0, steady=0.0)
    limit = loop.core.sup.cfg.stale_limit
    assert not loop.check_stale(limit / 2) and loop.exit is None
    assert loop.check_stale(limit + 0.1)
    assert loop.exit is not None and loop.exit.code == 3 and "stale" in loop.exit.reason


def test_a_board_alarm_on_a_repeated_measurement_is_a_safe_stop_at_once():
    """A twin waiting for a board that reset re-sends its measurement (same stamp): the board's
    alarm reported meanwhile stops the gait on that repeat, duty 0 with both pumps holding,
    instead of the previous answer again."""
    loop = make()
    loop.tick(0.0, Y0, sealed=(True, True), steady=0.0)
    b = loop.tick(PERIOD, Y0, sealed=(True, True), steady=PERIOD)
    assert b.mode.is_phase
    again = loop.tick(PERIOD, Y0, sealed=(True, True), alarm="watchdog", steady=2 * PERIOD)
    assert again.mode is SupervisorState.SAFE_STOP and not again.repeated
    assert np.all(again.duty == 0) and again.pumps == (1, 1)
    assert [e.reason for e in again.events] == ["the board reports watchdog"]
    assert loop.exit is not None and loop.exit.code == EXIT_SAFE_STOP
