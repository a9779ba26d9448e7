"""The arm step (our addition for the real robot; the paper starts its gait by hand): before a
gait may start where ``require_arm`` is set (the hw and hil graphs), ``~/arm`` checks that
the robot is in a state a gait can start from, and names every precondition that fails.
Pure (no rclpy): the controller node gathers :class:`ArmInputs`, this decides.

Preconditions (thresholds: config/control.yaml ``arming``):

* the supervisor idle, its e-stop not latched (a safe stop must be reset first);
* the link healthy: a ``board/state`` report at most ``max_board_state_age`` old, with no
  watchdog, e-stop or fault flag (on the robot: the bridge's telemetry; the bridge sets
  ``fault`` while its link is faulted);
* the e-stop released at the board (its input or latch: the ``estop`` flag);
* both cups sealed (the board's vacuum sensing with hysteresis): a gait starts with one end
  released, so the other must hold;
* a valid measurement (every joint finite) at most ``max_measurement_age`` old;
* every measured angle at least ``joint_margin_deg`` inside its Table 1 limit.

An armed supervisor is disarmed by any safe stop, a stop, and the end of the gait: every start
needs its own arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from wbrd_common import contract

from .params import ArmingParams


@dataclass(frozen=True)
class ArmInputs:
    """What the controller knows when ``arm`` is asked (ages on the steady clock, s; None: never)."""

    state: str  # supervisor state (contract.SUPERVISOR_STATES)
    estop_latched: bool  # the supervisor's latch
    measurement: Optional[Sequence[float]]  # last measurement, body numbering, rad
    measurement_age: Optional[float]  # since the last VALID measurement
    board_state_age: Optional[float]
    board_alarm: str = ""  # the board's watchdog / e-stop / fault flags, "" when none
    board_estop: bool = False
    sealed: Optional[Tuple[bool, bool]] = None  # (rear, front)


def failed(inp: ArmInputs, cfg: ArmingParams, lower, upper) -> List[str]:
    """Every precondition that fails, one line each (empty: the robot may be armed).
    ``lower`` / ``upper``: the Table 1 limits, rad, body numbering."""
    out: List[str] = []
    if inp.estop_latched:
        out.append("e-stop latched in the controller: reset first")
    elif inp.state != "idle":
        out.append(
            f"supervisor in {inp.state}: " + ("reset first" if inp.state == "safe_stop" else "stop first")
        )
    if inp.board_state_age is None:
        out.append("link: no board/state report yet (is the bridge up, the board connected?)")
    elif inp.board_state_age > cfg.max_board_state_age:
        out.append(
            f"link: last board/state report {inp.board_state_age:.2f} s old > {cfg.max_board_state_age:g} s"
        )
    if inp.board_estop:
        out.append("e-stop: the board reports its e-stop (release the button, then reset)")
    others = [a for a in inp.board_alarm.split(", ") if a and a != "e-stop"]
    if others:
        out.append(f"link: the board reports {', '.join(others)}")
    if inp.sealed is None:
        out.append("cups: no vacuum report yet")
    else:
        loose = [name for name, ok in zip(("rear", "front"), inp.sealed) if not ok]
        if loose:
            out.append(f"cups: {' and '.join(loose)} not sealed (both must hold before a start)")
    if inp.measurement is None or inp.measurement_age is None:
        out.append("measurement: no valid measurement yet")
    elif inp.measurement_age > cfg.max_measurement_age:
        out.append(
            f"measurement: last valid one {inp.measurement_age:.2f} s old > {cfg.max_measurement_age:g} s"
        )
    else:
        out += _limits(np.asarray(inp.measurement, float), cfg, lower, upper)
    return out


def _limits(y: np.ndarray, cfg: ArmingParams, lower, upper) -> List[str]:
    margin = math.radians(cfg.joint_margin_deg)
    out = []
    for name, v, lo, hi in zip(contract.JOINT_NAMES, y, lower, upper):
        if not math.isfinite(v):
            out.append(f"{name}: no valid angle")
        elif v < lo + margin or v > hi - margin:
            near = lo if v - lo < hi - v else hi
            out.append(
                f"{name}: {math.degrees(v):.1f} deg is within {cfg.joint_margin_deg:g} deg of its "
                f"Table 1 limit {math.degrees(near):.1f} deg"
            )
    return out
