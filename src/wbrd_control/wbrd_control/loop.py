"""THE per-measurement controller loop, pure (no rclpy): one measurement in, one actuation out.

Frame-driven (paper Algorithm 2 returns to Algorithm 1): every measurement gets exactly one
answer. :meth:`ControllerLoop.tick` takes what the controller node receives — the joint
measurement and its stamp time, the cups' sealed flags (the board's vacuum sensing,
``board/state``; None until the first report), the board's alarms (watchdog, e-stop, fault) —
and does, in this order, everything the node's ``joint_states`` callback used to do:

1. a measurement with the stamp of the one just answered (a twin re-sending what it did not
   see answered) gets the same answer again, with no second step (the observer must not see
   dt = 0); a valid one still tells the stale-measurement watchdog the sensor is alive; a
   board alarm reported meanwhile is still a safe stop at once (a twin waiting for a board
   that reset re-sends its measurement: the alarm must not wait for a new one);
2. auto start (``auto_start``): the gait is requested on the first all-finite measurement;
3. the board's alarms while a gait runs are a safe stop at this measurement;
4. the anchor check (a held cup not sealed: safe stop, :meth:`Supervisor.check_anchor`);
5. the step (:meth:`WbrdController.step`) with the sealed flags as the free cup's contact
   (``floor``: a model's own ground truth instead, the planar simulation's);
6. an exception in the step (bad input, a model failure) is a safe stop: duty 0 on every
   joint, the supervisor's pumps (both holding), and the loop keeps running;
7. the duty rounded to counts (half to even, ``numpy.rint``) and clipped to the controller's
   ``duty_cap`` (at most ``contract.DUTY_MAX``): what the actuation carries;
8. the stall guard (``wbrd_control.stall``) on that duty and the measured angles while a gait
   runs: a trip is a safe stop at this measurement (duty 0, both pumps holding);
9. the exit decision (``exit_when_done``): gait done (idle after its phases) -> 0, safe
   stop -> 3.

Callers: ``controller_node`` (DDS), the in-process runner and re-drive (``wbrd_lab``) and the
planar simulation (``simulate.walk``). None of them repeats any of these parts.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Optional, Sequence, Tuple

import numpy as np

from wbrd_common import contract

from .arming import ArmInputs
from .controller import StepResult, WbrdController
from .modes import SupervisorState
from .stall import StallGuard
from .supervisor import Transition

EXIT_DONE, EXIT_SAFE_STOP = 0, 3  # process exit codes (a configuration error exits 2)


@dataclass(frozen=True)
class Exit:
    """The loop's exit decision: ``code`` (EXIT_DONE / EXIT_SAFE_STOP), ``outcome``
    ("done" / "safe_stop") and the reason (the last transition's)."""

    code: int
    outcome: str
    reason: str


@dataclass(frozen=True)
class Tick:
    """One answer. ``duty``: counts (rounded, clipped, body numbering) as the actuation
    carries them; ``step``: the controller's result (None when the step failed or the
    measurement was a repeat); ``events``: the supervisor transitions this measurement
    caused; ``error``: the step's exception text (a safe stop); ``repeated``: the answer of
    the previous measurement again."""

    t: float
    duty: np.ndarray
    pumps: Tuple[int, int]
    mode: SupervisorState
    step: Optional[StepResult]
    events: Tuple[Transition, ...]
    error: Optional[str] = None
    repeated: bool = False


def to_counts(duty, cap: float = contract.DUTY_MAX) -> np.ndarray:
    """Duty in counts as the actuation carries it: rounded half to even, within +-cap
    (at most DUTY_MAX)."""
    m = min(float(cap), contract.DUTY_MAX)
    return np.clip(np.rint(np.asarray(duty, float)), -m, m)


class ControllerLoop:
    """The loop around one :class:`WbrdController` (module docstring). ``auto_start`` /
    ``exit_when_done`` default to the controller's parameters; ``cycles`` is the auto-started
    gait's length (default: the parameters')."""

    def __init__(
        self,
        core: WbrdController,
        auto_start: Optional[bool] = None,
        exit_when_done: Optional[bool] = None,
        cycles: Optional[int] = None,
    ):
        self.core = core
        self.auto_start = bool(core.params.auto_start if auto_start is None else auto_start)
        self.exit_when_done = bool(core.params.exit_when_done if exit_when_done is None else exit_when_done)
        self.cycles = cycles
        self.started_once = False
        self.count = 0  # measurements answered by a step
        self.invalid = 0  # of which not every joint was finite
        self.repeated = 0  # measurements received again (same stamp)
        self.last: Optional[Tick] = None
        self._last_t: Optional[float] = None
        self.exit: Optional[Exit] = None
        self.stall = StallGuard(core.params.stall, core.map.duty_max)
        self.last_valid_y: Optional[np.ndarray] = None  # the last all-finite measurement (arm checks)

    def tick(
        self,
        t: float,
        y,
        sealed: Optional[Sequence[bool]] = None,
        alarm: str = "",
        steady: Optional[float] = None,
        floor: Optional[Sequence[float]] = None,
        clock: Optional[Callable[[], float]] = None,
    ) -> Tick:
        """Answer the measurement ``y`` (5 angles, body numbering, NaN = invalid) stamped ``t``.

        ``sealed``: (rear, front) from the board (None: no report yet); ``alarm``: the
        board's alarms, "" when none; ``steady``: the steady clock (stale-measurement
        watchdog; default the monotonic clock); ``floor``: [rear_on_floor, front_on_floor, ...]
        for the free cup's touch-down guard (default: the sealed flags); ``clock``: the
        caller's clock for an unstamped source (a stamp of 0 after the first measurement)."""
        core = self.core
        sup = core.sup
        y = np.asarray(y, float)
        finite = bool(np.all(np.isfinite(y)))
        if self.count > 0 and t == self._last_t and self.last is not None:
            self.repeated += 1
            if finite:
                sup.last_valid_steady = _steady(steady)  # the sensor is alive
            if sup.active and alarm:  # the board's alarm stops the gait even on a repeat
                ntr = len(sup.transitions)
                sup.fault(t, f"the board reports {alarm}")
                stop = Tick(
                    t,
                    np.zeros(contract.N_JOINTS),
                    tuple(int(v) for v in sup.pumps),
                    sup.state,
                    None,
                    tuple(sup.transitions[ntr:]),
                )
                self.last = stop
                self.decide_exit()
                return stop
            return Tick(t, self.last.duty, self.last.pumps, sup.state, None, (), repeated=True)
        self._last_t = t
        if finite:
            self.last_valid_y = y
        if t == 0.0 and self.count > 0 and clock is not None:
            t = clock()  # an unstamped source: the reference clock is the caller's
        ntr = len(sup.transitions)
        if self.auto_start and not self.started_once and finite:
            self.started_once = core.start_gait(self.cycles) is None
        if sup.active and alarm:
            sup.fault(t, f"the board reports {alarm}")
        sup.check_anchor(t, sealed)
        contact = floor if floor is not None else None if sealed is None else [float(s) for s in sealed]
        try:
            res: Optional[StepResult] = core.step(t, y, contact, steady=_steady(steady))
            error = None
        except Exception as exc:  # noqa: BLE001 - bad input or a model failure: safe stop, keep running
            sup.fault(t, f"controller step failed: {exc}")
            res, error = None, repr(exc)
        if res is not None:
            duty, pumps = to_counts(res.duty, core.map.duty_max), tuple(int(v) for v in res.pumps)
            self.count += 1
            self.invalid += not finite
            seen = np.asarray(res.estimate[0], float) if res.estimate is not None else y
            duty, pumps = self._stall_check(t, duty, pumps, seen)
        else:
            duty, pumps = np.zeros(contract.N_JOINTS), tuple(int(v) for v in sup.pumps)
        out = Tick(t, duty, pumps, sup.state, res, tuple(sup.transitions[ntr:]), error)
        self.last = out
        self.decide_exit()
        return out

    def _stall_check(self, t, duty, pumps, y):
        """The stall guard while a gait runs (a trip: safe stop, duty 0, the supervisor's pumps)."""
        sup = self.core.sup
        if not sup.active:
            self.stall.reset()
            return duty, pumps
        reason = self.stall.update(t, duty, y)
        if reason is None:
            return duty, pumps
        sup.fault(t, reason)
        self.stall.reset()
        return np.zeros(contract.N_JOINTS), tuple(int(v) for v in sup.pumps)

    def arm(
        self,
        steady: Optional[float] = None,
        board_state_steady: Optional[float] = None,
        sealed: Optional[Sequence[bool]] = None,
        alarm: str = "",
        board_estop: bool = False,
    ) -> Optional[str]:
        """The arm step (``wbrd_control.arming``) on what this loop has seen and what the
        caller knows of the board (``board_state_steady``: the steady time of its last report);
        None when armed, else every failed precondition."""
        sup = self.core.sup
        now = _steady(steady)
        age = (
            None
            if sup.last_valid_steady is None or self.last_valid_y is None
            else now - sup.last_valid_steady
        )
        inputs = ArmInputs(
            state=sup.state.value,
            estop_latched=sup.estop_latched,
            measurement=self.last_valid_y,
            measurement_age=age,
            board_state_age=None if board_state_steady is None else now - board_state_steady,
            board_alarm=alarm,
            board_estop=board_estop,
            sealed=None if sealed is None else (bool(sealed[0]), bool(sealed[1])),
        )
        return self.core.arm(inputs)

    def check_stale(self, steady: Optional[float] = None) -> bool:
        """The steady-clock watchdog between measurements (True: it tripped, a safe stop)."""
        tripped = self.core.check_stale(steady)
        if tripped:
            self.decide_exit()
        return tripped

    def decide_exit(self) -> Optional[Exit]:
        """The exit decision (once made it stays): None while the loop should go on."""
        if not self.exit_when_done or self.exit is not None:
            return self.exit
        sup = self.core.sup
        if sup.state is SupervisorState.SAFE_STOP:
            reason = sup.transitions[-1].reason if sup.transitions else "safe stop"
            self.exit = Exit(EXIT_SAFE_STOP, "safe_stop", reason)
        elif sup.state is SupervisorState.IDLE and sup.completed:
            self.exit = Exit(EXIT_DONE, "done", "gait completed")
        return self.exit

    def phases(self) -> int:
        """Phases entered so far (the exit message's count)."""
        return sum(1 for tr in self.core.sup.transitions if tr.new.is_phase and tr.new is not tr.old)


def _steady(steady: Optional[float]) -> float:
    return time.monotonic() if steady is None else steady
