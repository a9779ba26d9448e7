"""The first-walk profile in hil (`scripts/walk_twin.sh hil --profile first_walk`, the README's
rehearsal of the first real walk): one cycle walks, every duty the board applied (its
telemetry, `board/state` in the bag) is within the profile's cap of 100 counts, the board
reports that cap in force (the bridge's duty-cap frame: the board clips too) before it drives
anything, and the controller and the bridge ran with the profile's values (the parameters
the recorder stored).

Measured 22 Dec 2026 (WBRD_BAGS=DIR bash scripts/walk_twin.sh hil --profile first_walk): exit 0,
12.2 cm in the cycle, modes idle b switching a switching idle, RMS 0.0151 rad."""

from pathlib import Path

import pytest
import yaml
from rclpy.serialization import deserialize_message

from graph_util import CONFIG, json_report, run_walk
from wbrd_bag.bag_reader import node_parameters, read_messages
from wbrd_interfaces.msg import BoardState

pytestmark = pytest.mark.graph
PROFILE = CONFIG / "profiles" / "first_walk.yaml"


def _params(bag: Path, node: str) -> dict:
    got = node_parameters(bag, node)
    assert got is not None, f"the bag holds no parameters of {node}"
    return next(iter(got.values()))["ros__parameters"]


def test_first_walk_profile_caps_every_applied_duty_and_walks_one_cycle(tmp_path):
    profile = yaml.safe_load(PROFILE.read_text())
    cap = profile["/**/wbrd_controller"]["ros__parameters"]["duty_cap"]
    assert cap == profile["/**/wbrd_bridge"]["ros__parameters"]["duty_cap"] == 100
    r = run_walk(
        "scripts/walk_twin.sh",
        "hil",
        "--profile",
        "first_walk",
        out=tmp_path,
        extra_env={"WBRD_BAGS": str(tmp_path / "bags")},
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    report = json_report(r.stdout)
    assert report["cycles"] == 1 and report["modes"] == ["idle", "b", "switching", "a", "switching", "idle"]
    assert report["advance_m"] >= 0.09, report  # >= 9 cm in the cycle (measured 12.2)
    (bag,) = sorted((tmp_path / "bags").iterdir())
    ctrl, bridge = _params(bag, "wbrd_controller"), _params(bag, "wbrd_bridge")
    assert ctrl["duty_cap"] == bridge["duty_cap"] == cap and ctrl["require_arm"] is True
    assert ctrl["gait"]["phase_duration"] == 6.0 and ctrl["supervisor"]["ts"] == 8.0
    states = [deserialize_message(m.data, BoardState) for m in read_messages(bag, ["/wbrd/board/state"])]
    duties = [abs(d) for s in states for d in s.duty]
    assert len(states) > 200 and max(duties) <= cap, max(duties)
    # the board itself enforced the cap: every report once the bridge's cap frame was applied
    # says 100 is in force, and none drove a duty while its cap was still the compiled 255
    caps = [s.duty_cap for s in states]
    assert caps[-1] == cap and set(caps) <= {cap, 255}, sorted(set(caps))
    assert all(not any(s.duty) for s in states if s.duty_cap != cap)
    assert max(duties) >= 0.5 * cap  # the walk used the authority it had (not a trivially small duty)
