"""The launcher's replay and Foxglove options become the player's / bridge's parameters
(one place for CLI options: wbrd_launch.launcher -> graph_plan)."""

import pytest

from graph_util import CONFIG, ROOT
from wbrd_launch import graph_plan, launcher


def _params(argv):
    s = launcher.parse_args(argv, environ={})
    nodes = graph_plan.plan(s.mode, s.options, config=CONFIG, use_ros2=False)
    out = {}
    for n in nodes:
        a = list(n.argv)
        out[n.name] = [a[i + 1] for i, x in enumerate(a) if x == "-p"]
    return out


def test_replay_options_reach_the_player():
    bag = str(ROOT / "bags" / "gait_hadrc_1cycle")
    p = _params(
        [
            "replay",
            "--bag",
            bag,
            "--rate",
            "2",
            "--loop",
            "--start-offset",
            "1.5",
            "--play-duration",
            "3",
            "--topics",
            "joint_states|[a]ctuation",
            "--exclude",
            "camera/",
            "--remap",
            "/wbrd/a:=/wbrd/b",
            "--start-paused",
            "--clock",
            "--wait-for",
            "node:wbrd_controller",
            "--wait-for",
            "topic:joint_states=2",
        ]
    )
    player = p["wbrd_player"]
    assert f"bag:={bag}" in player and "rate:=2.0" in player and "loop:=true" in player
    assert "start_offset:=1.5" in player and "duration:=3.0" in player
    assert 'topics:="joint_states|[a]ctuation"' in player  # quoted: a regex is not a YAML list
    assert 'exclude:="camera/"' in player and 'remap:="/wbrd/a:=/wbrd/b"' in player
    assert "start_paused:=true" in player and "clock:=true" in player
    # the recorder runs, so the player waits for it on every played topic, and for what was asked
    assert 'wait_for:="node:wbrd_recorder=all,node:wbrd_controller,topic:joint_states=2"' in player
    assert "wbrd_recorder" in p


def test_no_record_waits_only_for_what_was_asked():
    p = _params(["replay", "--bag", str(ROOT / "bags" / "gait_hadrc_1cycle"), "--no-record"])
    assert p["wbrd_player"][-1] == 'wait_for:=""' and "wbrd_recorder" not in p


def test_foxglove_option_starts_the_bridge_in_any_mode():
    p = _params(["sim", "--foxglove", "--foxglove-port", "9001"])
    assert p["wbrd_foxglove"][-1] == "port:=9001"
    assert "wbrd_foxglove" not in _params(["sim"])


@pytest.mark.parametrize(
    "argv,err",
    [
        (["--start-offset", "x"], "--start-offset"),
        (["--topics", "["], "--topics"),
        (["--remap", "a=b"], "--remap"),
        (["--wait-for", "somebody"], "--wait-for"),
        (["--foxglove-port", "70000"], "--foxglove-port"),
    ],
)
def test_bad_replay_options_are_usage_errors(argv, err):
    with pytest.raises(launcher.UsageError, match=err):
        launcher.parse_args(["replay", "--bag", str(ROOT / "bags" / "gait_hadrc_1cycle"), *argv], environ={})
