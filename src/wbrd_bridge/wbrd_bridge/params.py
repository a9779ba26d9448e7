"""The bridge node's parameters (config/bridge.yaml, section ``wbrd_bridge``), typed. Pure."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

from wbrd_common.typed_config import param


@dataclass(frozen=True)
class BridgeParams:
    port: str = param("serial device or pyserial URL of the TIVA board")
    baud: int = param("serial baud rate", "baud", ge=1200, le=4_000_000)
    direction_flip: Tuple[bool, ...] = param(
        "per joint 1..5: the motor is wired reversed, so the bridge negates its duty in every frame "
        "and in board/state (wbrd_bringup measures and writes it)",
        length=5,
    )
    duty_cap: int = param(
        "the largest |duty| the bridge forwards, also sent to the board as its run-time cap "
        "(the first-walk profile lowers it; the board's build cap still applies)",
        "counts",
        ge=1,
        le=255,
    )
    autostart: bool = param("configure + activate at start (no lifecycle CLI on pip installs)")
    command_timeout: float = param("no command for this long -> safe frame", "s", gt=0.0, le=5.0)
    keepalive_period: float = param(
        "idle: the safe frame is repeated this often (below the board's watchdog)", "s", gt=0.0, le=1.0
    )
    telemetry_timeout: float = param(
        "no board telemetry for this long -> link fault (safe state)", "s", gt=0.0, le=10.0
    )
    open_timeout: float = param(
        "at start, keep trying to open the port this long, then exit 1 (0 = one try)", "s", ge=0.0, le=600.0
    )
    seq_stuck_frames: int = param(
        "this many frames sent with the board's sequence not advancing -> link fault", "frames", ge=2, le=255
    )
    frame_error_limit: int = param(
        "this many corrupt frames counted by the board within error_window -> link fault",
        "frames",
        ge=1,
        le=255,
    )
    error_window: float = param("window of frame_error_limit", "s", gt=0.0, le=60.0)
    healthy_reports: int = param(
        "after a fault: good board reports in a row before actuations are forwarded again",
        "reports",
        ge=1,
        le=100,
    )
    reconnect_min: float = param(
        "first delay before re-opening a failed port (doubles per try)", "s", gt=0.0, le=10.0
    )
    reconnect_max: float = param("longest delay between re-open tries", "s", gt=0.0, le=60.0)
    max_actuation_age: float = param(
        "an actuation whose stamp (its measurement's) is older than this on the bridge's ROS clock "
        "is refused: the safe frame instead",
        "s",
        gt=0.0,
        le=5.0,
    )
    future_tolerance: float = param(
        "an actuation stamped ahead of the bridge's ROS clock by more than this is refused "
        "(hil: /clock comes per tick, so at least one control period)",
        "s",
        ge=0.0,
        le=5.0,
    )
    stream_gap: float = param(
        "no admitted actuation for this long (steady clock) -> the stream restarts: the next fresh "
        "actuation is the new baseline whatever its stamp, older ones behind it are refused",
        "s",
        gt=0.0,
        le=60.0,
    )
    refusal_run: int = param("refusals in a row -> the stream restarts (as after stream_gap)", ge=1, le=1000)
    report_window: float = param(
        "/diagnostics: a refused actuation or a malformed telemetry frame within this long is "
        "reported (WARN)",
        "s",
        gt=0.0,
        le=600.0,
    )
    malformed_error_rate: float = param(
        "/diagnostics ERROR when malformed telemetry frames (CRC errors, unknown type, wrong length, "
        "an echoed command) come faster than this over report_window",
        "frames/s",
        gt=0.0,
        le=1000.0,
    )


@dataclass(frozen=True)
class BringupParams:
    """``wbrd_bringup``'s thresholds and step sizes (config/bridge.yaml, section
    ``wbrd_bringup``; the command's flags override some of them)."""

    jog_duty: int = param(
        "the polarity jog's duty (and the most the return drive uses)", "counts", ge=1, le=255
    )
    jog_frames: int = param("frames of the polarity jog", "frames", ge=1, le=100)
    move_deg: float = param("a jog that moves the angle this much counts as motion", "deg", gt=0.0, le=30.0)
    settle_frames: int = param("frames at duty 0 after a pump change", "frames", ge=0, le=100)
    max_excursion_deg: float = param(
        "a joint moving farther than this from its start angle stops the jog", "deg", gt=0.0, le=45.0
    )
    return_tol_deg: float = param(
        "the return drive stops this close to the start angle", "deg", gt=0.0, le=10.0
    )
    return_frames: int = param("longest return drive", "frames", ge=1, le=1000)
    return_gain: float = param(
        "duty of the return drive per degree off the start angle", "counts/deg", gt=0.0, le=50.0
    )
    ramp_step: int = param("dead-zone staircase: duty added per level", "counts", ge=1, le=50)
    ramp_hold: int = param("dead-zone staircase: frames per level", "frames", ge=1, le=100)
    ramp_move_deg: float = param(
        "dead-zone staircase: lift over one level that counts as motion", "deg", gt=0.0, le=10.0
    )
    ramp_max: int = param(
        "dead-zone staircase: no motion up to this duty is an error", "counts", ge=1, le=255
    )
    pump_off_frames: int = param(
        "pump test: frames with the pump off (the sealed flag must drop)", "frames", ge=1, le=1000
    )
    pump_on_frames: int = param(
        "pump test: longest wait for the seal with the pump on", "frames", ge=1, le=1000
    )
    measurement_timeout: float = param(
        "this long without a new joint_states measurement is an error", "s", gt=0.0, le=60.0
    )
    first_timeout: float = param(
        "wait for the first measurement (DDS discovery, camera start)", "s", gt=0.0, le=600.0
    )
    reply_timeout: float = param("wait for the board's telemetry reply to a frame", "s", gt=0.0, le=10.0)
