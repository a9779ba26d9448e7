"""Hybrid supervisor of the gait (paper sections 3-4, eq. 1, Algorithm 2 line 3).

States (:class:`~wbrd_control.modes.SupervisorState`, published on ``mode`` by value):
``idle`` -> ``a`` | ``b`` -> ``switching`` -> ``b`` | ``a`` ... -> ``idle``, and
``safe_stop`` from anywhere. Pumps ([rear, front], 1 = holding): idle, switching and
safe_stop hold both; a holds the rear, b the front.

* Guard (eq. 1): ||Delta|| <= SW*, evaluated only once the phase reference has reached its
  final pose (at the phase start it is trivially true), and, where ``contact`` reports the
  free end, only with the free end on the floor.
* Switch with overlap: both pumps hold for ``overlap`` s while the controller holds the final
  pose, then the old anchor is released (the controller applies the reset map then).
* Vacuum-sealed touch-down (the cup's physics is the contact sensor): once the phase
  reference is final the free cup's pump goes on too (``pumps`` = both) and the guard waits
  for that cup to report *sealed* (``free_end_on_floor`` is the free cup's sealed flag from
  ``board/state``); the touch-down search lowers the free end meanwhile.
* Anchor loss (:meth:`check_anchor`): a held cup that stops reporting sealed during a phase
  or a switch -> safe_stop (PWM 0, both pumps on) at that measurement, i.e. within two
  control periods of the seal loss (one for the report to arrive, one to answer).
* Ts: a phase that has not met its guard ``ts`` s after its start -> safe_stop.
* Near barrier: a measured angle within ``barrier_stop`` of a Table 1 limit -> safe_stop.
* Stale: no valid measurement for ``stale_limit`` s on the STEADY clock -> safe_stop (a dead
  twin freezes sim time, so the reference clock cannot be used for this).
* E-stop: safe_stop, latched until ``reset``; ``reset`` also leaves any other safe_stop.
* Arm (``require_arm``, the hw and hil graphs): a start is refused until :meth:`arm` (its
  preconditions are ``wbrd_control.arming``'s); any safe stop, a stop and the end of a gait
  disarm, so every start needs its own arm.
* Every transition is recorded with its reason (and handed to a log callback).

Times ``t`` are on the reference clock (measurement stamps, sim time under use_sim_time);
``steady`` is a monotonic clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, List, Optional

from .modes import ACTIVE, PHASES, Anchor, SupervisorState
from .params import ControllerParams

S = SupervisorState
_SWITCHING = S.SWITCHING
_HELD = {S.PHASE_A: (True, False), S.PHASE_B: (False, True), S.SWITCHING: (True, True)}
# pumps [rear, front], 1 = holding
PUMPS = {S.IDLE: (1, 1), S.PHASE_A: (1, 0), S.PHASE_B: (0, 1), S.SWITCHING: (1, 1), S.SAFE_STOP: (1, 1)}


@dataclass
class Transition:
    t: float
    old: SupervisorState
    new: SupervisorState
    reason: str


@dataclass
class SupervisorConfig:
    """The supervisor's settings in SI units (rad, s); ranges are checked by ControllerParams."""

    sw_star: float
    ts: float
    overlap: float
    barrier_stop: float  # rad
    stale_limit: float
    contact_required: bool
    max_invalid_frames: int
    require_arm: bool = False

    @classmethod
    def from_params(cls, p: ControllerParams) -> SupervisorConfig:
        s = p.supervisor
        return cls(
            sw_star=s.sw_star,
            ts=s.ts,
            overlap=s.overlap,
            barrier_stop=math.radians(s.barrier_stop_deg),
            stale_limit=p.stale_limit,
            contact_required=s.contact_required,
            max_invalid_frames=p.max_invalid_frames,
            require_arm=p.require_arm,
        )


@dataclass
class Supervisor:
    cfg: SupervisorConfig
    log_cb: Optional[Callable[[Transition], None]] = None
    state: SupervisorState = S.IDLE
    estop_latched: bool = False
    phases_left: int = 0
    next_anchor: Anchor = Anchor.FRONT
    phase_t0: float = 0.0
    switch_t0: float = 0.0
    last_valid_steady: Optional[float] = None
    invalid_frames: int = 0
    completed: bool = False  # the last start_gait finished all its phases
    free_pump_on: bool = False  # the phase's reference is final: the free cup's pump is on
    armed: bool = False  # require_arm: arm() passed since the last stop / safe stop / gait end
    transitions: List[Transition] = field(default_factory=list)

    # ------------------------------------------------------------------ helpers
    def _go(self, t: float, new: SupervisorState, reason: str) -> Transition:
        tr = Transition(float(t), self.state, new, reason)
        if new is not self.state and new in (S.IDLE, S.SAFE_STOP):
            self.armed = False
        self.state = new
        self.transitions.append(tr)
        if self.log_cb:
            self.log_cb(tr)
        return tr

    def note(self, t: float, reason: str) -> Transition:
        """Log an event that keeps the state (e.g. the touch-down search)."""
        return self._go(t, self.state, reason)

    @property
    def pumps(self):
        """(rear, front), 1 = holding; in a phase whose reference is final, both (the free
        cup's pump is on for the vacuum-sealed touch-down)."""
        if self.free_pump_on and self.state in PHASES:
            return (1, 1)
        return PUMPS[self.state]

    def held_cups(self):
        """(rear, front): which cups must hold now (a: rear, b: front, switching: both)."""
        return _HELD.get(self.state, (False, False))

    def check_anchor(self, t: float, sealed) -> Optional[Transition]:
        """``sealed`` (rear, front) from the board's vacuum sensing (None: unknown): a held
        cup not sealed is an anchor loss -> safe_stop."""
        if sealed is None:
            return None
        lost = [
            name for name, held, ok in zip(("rear", "front"), self.held_cups(), sealed) if held and not ok
        ]
        if lost:
            return self._go(
                t,
                S.SAFE_STOP,
                f"anchor lost: the held {' and '.join(lost)} cup's vacuum "
                f"dropped below the seal threshold in {self.state}",
            )
        return None

    @property
    def active(self) -> bool:
        return self.state in ACTIVE

    # ------------------------------------------------------------------ commands
    def not_armed(self) -> Optional[str]:
        """The refusal of a start that needs an arm first, else None."""
        if self.cfg.require_arm and not self.armed:
            return "not armed: arm first (wbrd_ctl arm, or the controller's ~/arm service)"
        return None

    def arm(self, t: float) -> Optional[str]:
        """Arm (the caller has checked the preconditions); refused outside idle."""
        if self.state is not S.IDLE or self.estop_latched:
            return f"cannot arm in state {self.state}" + (" (e-stop latched)" if self.estop_latched else "")
        self.armed = True
        self.note(t, "armed: preconditions hold; start_gait may start a gait")
        return None

    def start(self, t: float, first: Anchor, phases: int) -> Optional[str]:
        """Start a gait of ``phases`` phases; returns an error string if refused."""
        if self.estop_latched:
            return "e-stop latched: reset first"
        if self.state is not S.IDLE:
            return f"cannot start in state {self.state}"
        refusal = self.not_armed()
        if refusal:
            return refusal
        if phases < 1:
            return "cycles must be >= 1"
        if first not in (Anchor.REAR, Anchor.FRONT):
            return f"bad first phase {first!r}"
        first = Anchor(first)
        self.phases_left = phases
        self.completed = False
        self.phase_t0 = t
        self.free_pump_on = False
        self._go(t, first.state, f"start gait: {phases} phases, first {first}")
        return None

    def stop(self, t: float, reason: str = "stop requested") -> Optional[str]:
        if self.state is S.SAFE_STOP:
            return "in safe_stop: use reset"
        if self.state is not S.IDLE:
            self._go(t, S.IDLE, reason)
        return None

    def estop(self, t: float) -> None:
        self.estop_latched = True
        if self.state is not S.SAFE_STOP:
            self._go(t, S.SAFE_STOP, "e-stop (latched until reset)")

    def reset(self, t: float) -> Optional[str]:
        if self.state not in (S.SAFE_STOP, S.IDLE):
            return f"reset only from safe_stop or idle (state {self.state}); stop first"
        self.estop_latched = False
        self.invalid_frames = 0
        if self.state is S.SAFE_STOP:
            self._go(t, S.IDLE, "reset")
        return None

    def fault(self, t: float, reason: str) -> None:
        if self.state is not S.SAFE_STOP:
            self._go(t, S.SAFE_STOP, reason)

    # ------------------------------------------------------------------ watchdogs
    def measurement(self, steady: float, valid: bool, t: float) -> None:
        """Record a measurement on the steady clock (valid = every joint finite)."""
        if valid:
            self.last_valid_steady = steady
            self.invalid_frames = 0
        else:
            self.invalid_frames += 1
            if self.active and self.invalid_frames > self.cfg.max_invalid_frames:
                self.fault(t, f"{self.invalid_frames} consecutive invalid measurements")

    def check_stale(self, steady: float, t: float) -> bool:
        """Steady-clock watchdog; True if it tripped."""
        if not self.active:
            return False
        if self.last_valid_steady is None:
            self.last_valid_steady = steady
            return False
        age = steady - self.last_valid_steady
        if age > self.cfg.stale_limit:
            self.fault(t, f"stale measurement: {age:.3f} s > {self.cfg.stale_limit:.3f} s (steady clock)")
            return True
        return False

    # ------------------------------------------------------------------ per measurement
    def update(
        self,
        t: float,
        delta_norm: float,
        ref_done: bool,
        free_end_on_floor: Optional[bool],
        barrier_distance: float,
    ) -> Optional[Transition]:
        """Evaluate guards after the observer; returns the transition taken, if any.

        barrier_distance: smallest distance (rad) of a measured angle to a Table 1 limit.
        free_end_on_floor: None where contact is unknown.
        """
        if self.state in PHASES:
            return self._update_phase(t, delta_norm, ref_done, free_end_on_floor, barrier_distance)
        if self.state is _SWITCHING:
            return self._update_switching(t, barrier_distance)
        return None

    def _update_phase(self, t, delta_norm, ref_done, free_end_on_floor, barrier_distance):
        cfg = self.cfg
        if barrier_distance < cfg.barrier_stop:
            return self._go(
                t,
                S.SAFE_STOP,
                f"near barrier: {math.degrees(barrier_distance):.2f} deg "
                f"< {math.degrees(cfg.barrier_stop):.2f} deg from a joint limit",
            )
        if t - self.phase_t0 > cfg.ts:
            return self._go(
                t,
                S.SAFE_STOP,
                f"time-out: phase {self.state} not settled within "
                f"Ts = {cfg.ts:.2f} s (||Delta|| = {delta_norm:.4f})",
            )
        if ref_done:
            self.free_pump_on = True  # vacuum-sealed touch-down: the free cup's pump goes on
        if not (ref_done and delta_norm <= cfg.sw_star):
            return None
        if not (free_end_on_floor is None or not cfg.contact_required or free_end_on_floor):
            return None
        self.switch_t0 = t
        self.next_anchor = self.state.anchor.other
        self.phases_left -= 1
        return self._go(
            t,
            S.SWITCHING,
            f"guard: ||Delta|| = {delta_norm:.4f} <= SW* = "
            f"{cfg.sw_star:.4f}, reference final"
            + ("" if free_end_on_floor is None else ", free cup sealed")
            + "; both pumps hold",
        )

    def _update_switching(self, t, barrier_distance):
        if barrier_distance < self.cfg.barrier_stop:
            return self._go(
                t, S.SAFE_STOP, f"near barrier while switching: {math.degrees(barrier_distance):.2f} deg"
            )
        if t - self.switch_t0 < self.cfg.overlap:
            return None
        if self.phases_left <= 0:
            self.completed = True
            return self._go(t, S.IDLE, "gait done: all phases completed")
        nxt = self.next_anchor
        self.phase_t0 = t
        self.free_pump_on = False
        return self._go(
            t, nxt.state, f"overlap {self.cfg.overlap:.2f} s over: release {nxt.other.end} pump, mode {nxt}"
        )
