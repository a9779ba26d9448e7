"""What the operator console shows, from what it heard on the graph. Pure (no rclpy): the
console (``ctl_node``) fills a :class:`Snapshot` from the ``mode``, ``board/state`` and
``/diagnostics`` topics and the graph's node list; this module turns it into the status
report, the one-line ``watch`` status, a verdict, and the parameter listing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}

# The parameters ``wbrd_ctl params`` reads from each running node (``--all``: every one).
KEY_PARAMS: Dict[str, Tuple[str, ...]] = {
    "wbrd_controller": (
        "controller",
        "cycles",
        "duty_cap",
        "require_arm",
        "auto_start",
        "gait.phase_duration",
        "supervisor.ts",
        "stall.enabled",
        "stall.time",
        "stale_limit",
    ),
    "wbrd_bridge": ("port", "baud", "duty_cap", "command_timeout", "direction_flip"),
    "wbrd_sim": ("scenario", "measurement", "hil.link", "real_time_factor"),
    "wbrd_camera": ("source", "device", "calibration_file"),
    "wbrd_recorder": ("output_dir",),
    "wbrd_foxglove": ("host", "port"),
    "wbrd_player": ("bag", "rate"),
}


@dataclass(frozen=True)
class Diagnostic:
    level: int
    message: str
    values: Mapping[str, str] = field(default_factory=dict)

    @property
    def level_name(self) -> str:
        return LEVELS.get(self.level, str(self.level))


@dataclass
class Board:
    """A ``board/state`` report, as plain values."""

    duty: Tuple[int, ...]
    pumps: Tuple[bool, bool]
    vacuum_kpa: Tuple[float, float]
    sealed: Tuple[bool, bool]
    watchdog: bool
    estop: bool
    fault: bool
    frame_errors: int
    rejected: int
    duty_cap: int = 255
    vacuum_saturated: bool = False
    reset_cause: str = ""  # the board's last reset, in words ("" = none reported)
    age: Optional[float] = None  # s since it was received


@dataclass
class Snapshot:
    namespace: str
    domain: int
    nodes: List[str] = field(default_factory=list)
    mode: Optional[str] = None
    board: Optional[Board] = None
    diagnostics: Dict[str, Diagnostic] = field(default_factory=dict)  # node name -> its last status

    def diag(self, node: str) -> Optional[Diagnostic]:
        return self.diagnostics.get(node)

    @property
    def running(self) -> bool:
        return bool(self.nodes)


def no_graph(domain: int, namespace: str) -> str:
    return (
        f"no WBRD graph is running in namespace {namespace} on ROS_DOMAIN_ID={domain} "
        "(the launcher prints the domain it runs on: pass it with --domain, or export ROS_DOMAIN_ID)"
    )


def _cups(b: Board) -> str:
    parts = []
    for name, kpa, sealed, pump in zip(("rear", "front"), b.vacuum_kpa, b.sealed, b.pumps):
        v = "n/a" if kpa is None or not math.isfinite(kpa) else f"{kpa:.0f} kPa"
        parts.append(f"{name} {v} {'sealed' if sealed else 'NOT sealed'} (pump {'on' if pump else 'off'})")
    return ", ".join(parts)


def estop_text(s: Snapshot) -> str:
    """Where an e-stop is latched (board, bridge, controller), or "released"."""
    where = []
    if s.board is not None and s.board.estop:
        where.append("board")
    for node in ("wbrd_bridge", "wbrd_controller"):
        d = s.diag(node)
        key = "estop" if node == "wbrd_bridge" else "estop_latched"
        if d is not None and d.values.get(key) == "True":
            where.append(node.replace("wbrd_", ""))
    return "LATCHED at " + ", ".join(where) if where else "released"


def link_text(s: Snapshot) -> str:
    d = s.diag("wbrd_bridge")
    if "wbrd_bridge" not in s.nodes:
        return "no bridge in this graph (the twin is the board)" if "wbrd_sim" in s.nodes else "no bridge"
    if d is None:
        return "bridge up, no diagnostics heard yet"
    return f"{d.level_name}: {d.message}"


def mode_text(s: Snapshot) -> str:
    if "wbrd_controller" not in s.nodes:
        return "no controller"
    d = s.diag("wbrd_controller")
    armed = d is not None and d.values.get("armed") == "True"
    text = s.mode or "unknown"
    if text == "idle":
        text += " (armed)" if armed else " (not armed)"
    if d is not None and d.values.get("last_transition"):
        text += f"; last: {d.values['last_transition']}"
    return text


def board_text(s: Snapshot) -> str:
    b = s.board
    if b is None:
        return "no board/state report"
    flags = [n for n, v in (("watchdog", b.watchdog), ("fault", b.fault)) if v] or ["ok"]
    age = "" if b.age is None else f", {b.age:.2f} s ago"
    return (
        f"duty {list(b.duty)}, {'/'.join(flags)}, frame errors {b.frame_errors}, rejected {b.rejected}{age}"
    )


def report(s: Snapshot) -> str:
    """The ``status`` report: one line per item."""
    if not s.running:
        return no_graph(s.domain, s.namespace)
    lines = [
        f"graph      ROS_DOMAIN_ID={s.domain} namespace={s.namespace}: {', '.join(sorted(s.nodes))}",
        f"mode       {mode_text(s)}",
        f"link       {link_text(s)}",
        f"board      {board_text(s)}",
        f"e-stop     {estop_text(s)}",
        f"cups       {_cups(s.board) if s.board is not None else 'no vacuum report'}",
    ]
    for node in sorted(s.diagnostics):
        d = s.diagnostics[node]
        lines.append(f"diag       {node}: {d.level_name}: {d.message}")
    return "\n".join(lines)


def one_line(s: Snapshot) -> str:
    """The ``watch`` line."""
    if not s.running:
        return "no graph"
    b = s.board
    cups = "cups n/a"
    if b is not None:
        cups = "cups " + "/".join(
            f"{'-' if not math.isfinite(k) else f'{k:.0f}'}{'S' if ok else '!'}"
            for k, ok in zip(b.vacuum_kpa, b.sealed)
        )
    link = s.diag("wbrd_bridge")
    return (
        f"mode {s.mode or '?'} | e-stop {'LATCHED' if 'LATCHED' in estop_text(s) else 'off'} | "
        f"link {link.level_name if link else '-'} | {cups} | duty {list(b.duty) if b else '-'} | "
        f"nodes {len(s.nodes)}"
    )


def as_dict(s: Snapshot) -> Dict[str, Any]:
    """The status as one JSON-able object (``--json``)."""
    b = s.board
    return {
        "running": s.running,
        "domain": s.domain,
        "namespace": s.namespace,
        "nodes": sorted(s.nodes),
        "mode": s.mode,
        "armed": (s.diag("wbrd_controller") or Diagnostic(0, "")).values.get("armed") == "True",
        "estop": estop_text(s),
        "link": link_text(s),
        "board": None
        if b is None
        else {
            "duty": list(b.duty),
            "pumps": list(b.pumps),
            "vacuum_kpa": [None if not math.isfinite(v) else v for v in b.vacuum_kpa],
            "sealed": list(b.sealed),
            "watchdog": b.watchdog,
            "estop": b.estop,
            "fault": b.fault,
            "frame_errors": b.frame_errors,
            "rejected": b.rejected,
            "duty_cap": b.duty_cap,
            "vacuum_saturated": b.vacuum_saturated,
            "reset_cause": b.reset_cause,
        },
        "diagnostics": {n: {"level": d.level_name, "message": d.message} for n, d in s.diagnostics.items()},
    }


def params_text(values: Mapping[str, Mapping[str, Any]], missing: Sequence[str] = ()) -> str:
    """``params``: ``node: key = value`` lines, nodes sorted."""
    lines = []
    for node in sorted(values):
        for key, value in values[node].items():
            lines.append(f"{node}: {key} = {value}")
    for node in missing:
        lines.append(f"{node}: parameters not answered")
    return "\n".join(lines)
