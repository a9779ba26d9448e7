"""A recorder SIGKILLed mid-walk: the launcher sees it die, stops the graph, recovers the bag
itself (what `wbrd_bag recover` does) and says so; rosbags (an independent reader) then opens
the bag with no manual step."""

from __future__ import annotations

import os
import signal
import subprocess

import pytest
from rosbags.rosbag2 import Reader as RosbagsReader

from graph_util import start_graph, wait_for


def _recorder_pid(bag_dir) -> int:
    out = subprocess.run(
        ["pgrep", "-f", f"wbrd_recorder .*output_dir:={bag_dir}"], capture_output=True, text=True
    )
    pids = [int(p) for p in out.stdout.split()]
    return pids[0] if pids else 0


def _mcap_bytes(bag_dir) -> int:
    return sum(p.stat().st_size for p in bag_dir.glob("*/*.mcap"))


@pytest.mark.graph
def test_a_killed_recorder_leaves_a_bag_rosbags_opens(tmp_path):
    bags = tmp_path / "bags"
    proc = start_graph(
        "sim",
        "--cycles",
        "2",
        "--measurement",
        "joint_states",
        "--bag-dir",
        str(bags),
        log_dir=tmp_path / "logs",
    )
    try:
        # the recorder has flushed part of the walk (its flush period is 1 s): kill it then
        wait_for(
            lambda: _recorder_pid(bags) and _mcap_bytes(bags) > 20000, 120, what="a recorded part of the walk"
        )
        os.kill(_recorder_pid(bags), signal.SIGKILL)
        out, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode != 0, out  # the graph stopped because a node died
    assert "node wbrd_recorder exited with" in out and "the recorder died: recovered its bag" in out, out
    (folder,) = [p for p in bags.iterdir() if p.is_dir()]
    assert list(folder.glob("*.mcap.torn")), "the torn original is kept"
    with RosbagsReader(folder) as r:
        n = sum(1 for _ in r.messages())
        assert n == r.message_count > 50
