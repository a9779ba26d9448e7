"""Actuation admission: which actuations the bridge forwards to the board. Pure (no rclpy,
no serial port): stamps and clocks come in as integer nanoseconds.

An actuation answers one measurement and carries its stamp (the contract:
``wbrd_interfaces/Actuation.header.stamp`` = the measurement's capture stamp). The bridge
forwards it only while that measurement still describes the robot:

* **stale** — older than ``max_actuation_age`` against the bridge's ROS clock: refused;
* **from the future** — newer than the clock by more than ``future_tolerance``: refused;
* **not advancing** — a stamp at or before the last admitted one: refused (a duplicate, a
  replay, a second publisher interleaving, or a backlog delivered out of order);
* **never a backlog** — after a *gap* (no admitted actuation for ``stream_gap`` s on the
  bridge's steady clock) or a *refusal run* (``refusal_run`` refusals in a row) the stream
  *restarts*: the first fresh actuation is admitted whatever the last stamp was (a restarted
  controller, a twin reset to t = 0), and it is the new baseline, so anything queued behind
  it that is older is refused as not advancing. The stale part of a backlog is refused by
  age; the bridge node also drains its subscription queue so that only the newest queued
  actuation is judged at all (``superseded`` = the older ones, never driven).

**Ordering by stamp, no sequence field.** The controller publishes exactly one actuation
per measurement stamped with it, so the stamp is already a strictly increasing key of the
stream: a repeated stamp is the controller's answer to a measurement repeated by the twin
(same content; the board already has it if the first one reached it) or a replay. Refusing
it drops nothing new, and the Actuation interface (its type hash, recorded bags, Foxglove's
schemas) stays as it is.

**Clock.** "now" is the bridge node's ROS clock, the time base of the stamps: in ``hw`` the
camera stamps its frames with the system clock, which is the bridge's ROS time; in ``hil``
the twin stamps its frames with sim time t_k and publishes ``/clock``, so the hil graph runs
the bridge with ``use_sim_time`` (the controller needs no clock of its own there: its time
base is the measurement stamp). Sim time is what the age means in hil: how far the plant has
moved since the measurement; the twin waits (lock-step) for the command, so an actuation is
stale there only when the twin gave up on it and went on. ``/clock`` comes at tick
granularity and may arrive after the actuation of its tick: ``future_tolerance`` covers
one control period and more. The controller's own service replies (stop, e-stop, reset)
stamped with its wall clock are "from the future" under sim time and refused, which sends
the safe frame: the same PWM 0 the reply asked for.

A refusal is answered with the safe frame by the node (PWM 0, pumps holding), as every
refused actuation is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

NS = 1_000_000_000


@dataclass(frozen=True)
class AdmissionConfig:
    max_age: float  # s, stamp older than the clock by more -> stale
    future_tolerance: float  # s, stamp newer than the clock by more -> from the future
    stream_gap: float  # s (steady clock) without an admitted actuation -> the stream restarts
    refusal_run: int  # refusals in a row -> the stream restarts


@dataclass(frozen=True)
class Verdict:
    admit: bool
    reason: str = ""  # why refused ("" when admitted)
    kind: str = ""  # "stale" | "future" | "not_advancing" ("" when admitted)
    restart: bool = False  # admitted as the first of a restarted stream
    age: float = 0.0  # s, clock - stamp


class Admission:
    """The admission state of one actuation stream (one bridge)."""

    def __init__(self, cfg: AdmissionConfig):
        self.cfg = cfg
        self.last_stamp: Optional[int] = None  # ns, the last admitted stamp (the baseline)
        self.last_admit: Optional[float] = None  # s, steady clock of the last admission
        self.run = 0  # refusals in a row
        self.restarts = 0
        self.refused = {"stale": 0, "future": 0, "not_advancing": 0}

    def restarting(self, steady: float) -> bool:
        """The next fresh actuation restarts the stream (a gap, a refusal run, or the first)."""
        return (
            self.last_stamp is None
            or self.last_admit is None
            or steady - self.last_admit > self.cfg.stream_gap
            or self.run >= self.cfg.refusal_run
        )

    def _refuse(self, kind: str, reason: str, age: float) -> Verdict:
        self.run += 1
        self.refused[kind] += 1
        return Verdict(False, reason, kind, age=age)

    def judge(self, stamp_ns: int, now_ns: int, steady: float) -> Verdict:
        """Admit or refuse the actuation stamped ``stamp_ns`` arriving when the bridge's ROS
        clock reads ``now_ns`` and its steady clock ``steady`` (s)."""
        age = (now_ns - stamp_ns) / NS
        if age > self.cfg.max_age:
            return self._refuse("stale", f"{age:.3f} s old (max_actuation_age {self.cfg.max_age} s)", age)
        if -age > self.cfg.future_tolerance:
            return self._refuse(
                "future",
                f"stamped {-age:.3f} s ahead of the bridge's clock "
                f"(future_tolerance {self.cfg.future_tolerance} s)",
                age,
            )
        restart = self.restarting(steady)
        if not restart and self.last_stamp is not None and stamp_ns <= self.last_stamp:
            return self._refuse(
                "not_advancing",
                f"stamp {stamp_ns / NS:.6f} s <= the last admitted {self.last_stamp / NS:.6f} s",
                age,
            )
        self.last_stamp, self.last_admit, self.run = stamp_ns, steady, 0
        if restart:
            self.restarts += 1
        return Verdict(True, restart=restart, age=age)
