"""The bridge's ``/diagnostics`` status: level and message from the node's state, as one pure
function (no rclpy), so the message always says what is happening now.

:func:`bridge_status` takes a :class:`BridgeView` (a snapshot the node builds at each
publication) and returns (level, message), first match wins:

1. e-stop latched -> ERROR "e-stop latched: <why>";
2. not active after a failure (the port never opened) -> ERROR, the failure;
3. port closed, retrying -> ERROR "<latest error>: retrying in N s" (after a board restart:
   "cannot open PORT: ...: retrying in 0.5 s", not the stale "serial read failed");
4. link fault on an open port -> ERROR "link fault: <why>: safe state, waiting for the board
   (k/n healthy reports)";
5. malformed telemetry above ``malformed_error_rate`` over ``report_window`` -> ERROR;
6. any malformed telemetry within ``report_window`` -> WARN, counted by kind;
7. any refused actuation within ``report_window`` -> WARN, counted by kind, with the last reason;
8. otherwise OK: "forwarding actuations" (or "inactive").

:class:`RecentEvents` is the windowed count behind 5-7.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Deque, Dict, Mapping, Optional, Tuple

OK, WARN, ERROR = 0, 1, 2


class RecentEvents:
    """Events by kind within the last ``window`` s (times on one steady clock)."""

    def __init__(self, window: float):
        self.window = window
        self._events: Deque[Tuple[float, str, int]] = deque()
        self.last = ""  # the text of the last event added

    def add(self, now: float, kind: str, n: int = 1, text: str = "") -> None:
        if n > 0:
            self._events.append((now, kind, n))
            self.last = text or kind

    def counts(self, now: float) -> Dict[str, int]:
        while self._events and now - self._events[0][0] > self.window:
            self._events.popleft()
        out: Dict[str, int] = {}
        for _, kind, n in self._events:
            out[kind] = out.get(kind, 0) + n
        return out


@dataclass(frozen=True)
class BridgeView:
    port: str
    active: bool
    port_open: bool
    error: str = ""  # the latest error ("" none)
    fault: Optional[str] = None  # the link fault in force
    estop_reason: Optional[str] = None  # None: not latched
    retry_in: Optional[float] = None  # s to the next re-open try (port closed)
    good_reports: int = 0
    healthy_reports: int = 3
    malformed: Mapping[str, int] = field(default_factory=dict)  # kind -> count within the window
    refused: Mapping[str, int] = field(default_factory=dict)  # kind -> count within the window
    last_refusal: str = ""
    window: float = 5.0
    malformed_error_rate: float = 1.0


def _kinds(counts: Mapping[str, int]) -> str:
    return ", ".join(f"{k} {n}" for k, n in sorted(counts.items()) if n)


def bridge_status(v: BridgeView) -> Tuple[int, str]:
    """(level, message) for ``/diagnostics`` (levels as diagnostic_msgs: 0 OK, 1 WARN, 2 ERROR)."""
    if v.estop_reason is not None:
        return ERROR, f"e-stop latched: {v.estop_reason}"
    if not v.active:
        return (ERROR, v.error) if v.error else (OK, "inactive")
    if not v.port_open:
        why = v.error or v.fault or f"{v.port} closed"
        when = "now" if v.retry_in is None else f"in {max(v.retry_in, 0.0):.1f} s"
        return ERROR, f"{why}: retrying {when} (safe state)"
    if v.fault is not None:
        return ERROR, (
            f"link fault: {v.fault}: safe state, waiting for the board "
            f"({v.good_reports}/{v.healthy_reports} healthy reports)"
        )
    n_bad = sum(v.malformed.values())
    if n_bad > v.malformed_error_rate * v.window:
        return ERROR, (
            f"malformed telemetry: {n_bad} frames in the last {v.window:g} s "
            f"(limit {v.malformed_error_rate:g}/s): {_kinds(v.malformed)}"
        )
    if n_bad:
        return WARN, f"malformed telemetry in the last {v.window:g} s: {_kinds(v.malformed)}"
    if any(v.refused.values()):
        return WARN, (
            f"refused actuations in the last {v.window:g} s: {_kinds(v.refused)} (last: {v.last_refusal})"
        )
    return OK, "forwarding actuations"
