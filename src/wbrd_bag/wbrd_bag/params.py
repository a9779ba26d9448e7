"""The recorder's, the player's and the Foxglove bridge's parameters (config/recorder.yaml),
typed. Pure."""

from __future__ import annotations

from dataclasses import dataclass

from wbrd_common.typed_config import param


@dataclass(frozen=True)
class RecorderParams:
    """config/recorder.yaml ``/**/wbrd_recorder``."""

    output_dir: str = param("folder the bag folders are written into (relative: to the working directory)")
    bag_name: str = param("bag folder name; empty = wbrd_<date>_<time>_d<ROS_DOMAIN_ID>")
    flush_period: float = param(
        "period of closing the MCAP chunk and writing it (and metadata.yaml) out: "
        "a killed recorder loses at most this much",
        "s",
        gt=0.0,
        le=60.0,
    )
    discovery_period: float = param(
        "topics outside the contract are picked up this often", "s", gt=0.0, le=60.0
    )
    compression: str = param("MCAP chunk compression", choices=("zstd", "lz4", "none"))
    max_bag_duration: float = param(
        "split: start a new .mcap file after this much log time (0 = never)", "s", ge=0.0, le=86400.0
    )
    max_bag_size_mb: float = param(
        "split: start a new .mcap file once the current one reaches this size (0 = never)",
        "MB",
        ge=0.0,
        le=1.0e6,
    )
    topics: str = param("regular expression on the (absolute) topic names to record; empty = every topic")
    exclude: str = param("regular expression on the topic names NOT to record; empty = none")
    on_failure: str = param(
        "what a write failure (disk full, no permission) does: 'stop' = the recorder "
        "exits 5 and the graph stops (nothing unrecorded runs); 'continue' = the recorder "
        "stops recording, keeps what it wrote, reports ERROR on /diagnostics and the walk "
        "goes on",
        choices=("stop", "continue"),
    )
    parameters_of: str = param(
        "comma-separated nodes (of the namespace) whose parameters are stored in the "
        "bag (MCAP metadata 'wbrd_params/<node>'), for re-drive and report labels"
    )


@dataclass(frozen=True)
class PlayerParams:
    """config/recorder.yaml ``/**/wbrd_player``."""

    bag: str = param("the bag folder (or .mcap file) to play")
    rate: float = param("playback speed factor", "", gt=0.0, le=1000.0)
    loop: bool = param("start again at the end")
    start_offset: float = param("start this long after the bag's first message", "s", ge=0.0, le=1.0e6)
    duration: float = param("play only this much of the bag (0 = to the end)", "s", ge=0.0, le=1.0e6)
    topics: str = param("regular expression on the topic names to play; empty = every topic")
    exclude: str = param("regular expression on the topic names not to play; empty = none")
    remap: str = param("comma-separated FROM:=TO topic renames (absolute names as recorded)")
    start_paused: bool = param("start paused (services ~/resume, ~/play_next)")
    clock: bool = param("publish /clock from the bag's time (the recorded /clock is then not replayed)")
    clock_frequency: float = param("rate of /clock between messages with 'clock'", "Hz", gt=0.0, le=1000.0)
    qos_overrides: str = param("YAML file {topic: {reliability, durability, depth}}; empty = QoS as recorded")
    wait_for: str = param(
        "comma-separated subscribers to wait for before playing: topic:NAME[=N] "
        "(N subscribers), node:NAME (on a played topic), node:NAME=all (on every one); "
        "empty = start at once"
    )
    wait_timeout: float = param(
        "give up (exit 4) when wait_for does not hold after this long", "s", gt=0.0, le=3600.0
    )


@dataclass(frozen=True)
class FoxgloveParams:
    """config/recorder.yaml ``/**/wbrd_foxglove``."""

    host: str = param("address the Foxglove WebSocket server binds to (localhost only by default)")
    port: int = param(
        "WebSocket port (ws://host:port, Foxglove 'Foxglove WebSocket' connection)", ge=1, le=65535
    )
    topics: str = param("regular expression on the topic names to serve; empty = every topic")
    discovery_period: float = param(
        "topics outside the contract are picked up this often", "s", gt=0.0, le=60.0
    )
    call_timeout: float = param(
        "an operator service (Foxglove Call Service: estop, reset, ...) waits this long for each "
        "ROS service it calls (discovery included) before the operation fails as a time-out",
        "s",
        gt=0.0,
        le=10.0,
    )
    param_timeout: float = param(
        "reading the running nodes' parameters (Foxglove getParameters) waits this long for each "
        "node's ~/list_parameters and ~/get_parameters; a node silent that long is left out",
        "s",
        gt=0.0,
        le=10.0,
    )
