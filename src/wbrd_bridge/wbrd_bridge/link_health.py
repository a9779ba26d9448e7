"""Board-side evidence -> link faults, and the reconnect back-off: the bridge's judgement
of the serial link, as a pure core (no rclpy, no serial port).

The board's telemetry (``protocol.Telemetry``) tells the bridge what the board did with
its frames. :class:`LinkHealth` turns it into a fault reason (None = healthy):

* **watchdog tripped while commanding**: once the board has acknowledged the bridge's
  re-arm (a report with the watchdog clear), every report with the watchdog set is a fault
  — the bridge sends a frame at least every ``keepalive_period`` (< the board's watchdog),
  so the board only trips when frames stop reaching it;
* **frame errors rising**: ``frame_error_limit`` or more corrupt frames counted by the
  board within ``error_window`` s (the counter is mod 256: increments are taken mod 256);
* **sequence not advancing**: ``seq_stuck_frames`` frames sent after the last one the board
  reports having accepted (its telemetry seq), i.e. the board accepts none of them.

Telemetry silence is the bridge's own timer (``telemetry_timeout``).
:meth:`LinkHealth.healthy` says when a faulted link may be used again: ``healthy_reports``
reports in a row with the watchdog clear, no new frame errors, and the seq of a frame sent
since the fault.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Deque, Optional, Tuple

from .protocol import Telemetry


@dataclass(frozen=True)
class HealthConfig:
    seq_stuck_frames: int
    frame_error_limit: int
    error_window: float
    healthy_reports: int


class LinkHealth:
    def __init__(self, cfg: HealthConfig):
        self.cfg = cfg
        self.reset()

    def reset(self) -> None:
        """Forget the board (a new port, a fault): wait for its acknowledgement again."""
        self.armed = False  # the board acknowledged our re-arm
        self.unacked: Deque[int] = deque()  # seqs sent, not yet reported accepted
        self._errors: Optional[int] = None
        self._error_times: Deque[Tuple[float, int]] = deque()
        self._good = 0

    def sent(self, seq: int) -> None:
        self.unacked.append(seq & 0xFF)
        while len(self.unacked) > 256:
            self.unacked.popleft()

    def _new_errors(self, t: Telemetry, now: float) -> int:
        n = 0 if self._errors is None else (t.errors - self._errors) % 256
        self._errors = t.errors
        if n:
            self._error_times.append((now, n))
        while self._error_times and now - self._error_times[0][0] > self.cfg.error_window:
            self._error_times.popleft()
        return n

    def report(self, t: Telemetry, now: float) -> Optional[str]:
        """One telemetry frame at ``now`` -> a fault reason, or None."""
        new_errors = self._new_errors(t, now)
        if t.seq in self.unacked:  # drop every seq up to the one reported
            while self.unacked and self.unacked.popleft() != t.seq:
                pass
        good = not t.watchdog and new_errors == 0
        self._good = self._good + 1 if good else 0
        if self.armed and t.watchdog:
            return "board watchdog tripped while commanding (frames are not reaching the board)"
        if not t.watchdog:
            self.armed = True
        recent = sum(n for _, n in self._error_times)
        if recent >= self.cfg.frame_error_limit:
            return (
                f"board counts {recent} corrupt frames within {self.cfg.error_window:.1f} s "
                f"(limit {self.cfg.frame_error_limit})"
            )
        if len(self.unacked) >= self.cfg.seq_stuck_frames:
            return f"board sequence stuck at {t.seq}: {len(self.unacked)} frames sent since, none accepted"
        return None

    @property
    def good(self) -> int:
        """Good reports in a row so far (what ``healthy`` counts towards ``healthy_reports``)."""
        return self._good

    def healthy(self) -> bool:
        """Enough good reports in a row (watchdog clear, no new errors, seq advancing)."""
        return self._good >= self.cfg.healthy_reports and len(self.unacked) < self.cfg.seq_stuck_frames


class Backoff:
    """Reconnect delays: ``start``, doubling up to ``cap``; ``reset()`` after a success."""

    def __init__(self, start: float, cap: float):
        if not 0 < start <= cap:
            raise ValueError("need 0 < start <= cap")
        self.start, self.cap = start, cap
        self.delay = start

    def next(self) -> float:
        d = self.delay
        self.delay = min(self.delay * 2.0, self.cap)
        return d

    def reset(self) -> None:
        self.delay = self.start
