"""wbrd_bringup: pump test, polarity and dead zone of each joint, over a real pty, against the
board emulator's joint model (a reversed motor and dead zones simulated) and against the HIL
twin (pybullet plant, rendered camera, vision node); the direction flip it writes, applied by
the bridge; safe state on every exit."""

from __future__ import annotations

import json
import math
import shutil
import signal
import subprocess
import time
from pathlib import Path
from typing import List

import numpy as np
import pytest
import yaml

from graph_util import (
    CONFIG,
    NO_DDS,
    NodeProcess,
    board_emulator,
    executable,
    json_report,
    node_args,
    ros_env,
    wait_for,
)
from wbrd_bridge import bringup as bu
from wbrd_bridge.board_emulator import JointPlant
from wbrd_bridge.params import BridgeParams
from wbrd_common import config as cfg
from wbrd_common import ros as wros
from wbrd_common import typed_config as tc

ROBOT = cfg.load_robot(CONFIG)


# ---------------------------------------------------------------- pure parts
def test_load_of_the_free_side_by_hand():
    g = 9.81
    # joint 5, rear cup holding: link 6 (0.12 kg) at half its 0.100 m
    assert bu.load_moment(ROBOT, np.zeros(5), 5, bu.REAR) == pytest.approx(0.12 * g * 0.05)
    # joint 1, front cup holding: link 1, the mirror image
    assert bu.load_moment(ROBOT, np.zeros(5), 1, bu.FRONT) == pytest.approx(0.12 * g * 0.05)
    # joint 3, rear holding: links 4, 5 (0.15 kg, 0.129 m) and 6
    m3 = 0.15 * 0.0645 + 0.15 * (0.129 + 0.0645) + 0.12 * (0.258 + 0.05)
    assert bu.load_moment(ROBOT, np.zeros(5), 3, bu.REAR) == pytest.approx(m3 * g)
    # lifted 90 deg the free side hangs under the joint: no moment left
    q = np.zeros(5)
    q[4] = -math.pi / 2
    assert bu.load_moment(ROBOT, q, 5, bu.REAR) == pytest.approx(0.0, abs=1e-12)
    # through the nominal motor: 12 V / 255 counts, 2 ohm, eta N kt = 1.75 N m / A
    assert bu.load_duty(ROBOT, np.zeros(5), 5, bu.REAR) == pytest.approx(
        0.12 * g * 0.05 * 2 / 1.75 * 255 / 12
    )
    assert [bu.holding_cup(j) for j in range(1, 6)] == [bu.FRONT, bu.FRONT, bu.REAR, bu.REAR, bu.REAR]


def test_onset_of_a_smooth_and_of_a_cut_off_dead_band():
    smooth = [(d, 0.2 * max(d - 7.4, 0.0)) for d in range(0, 16, 2)]
    assert bu.onset(smooth) == pytest.approx(7.4, abs=0.1)
    jump = [(d, 0.0 if d < 20 else 2.7) for d in range(0, 22, 2)]
    assert 18.0 < bu.onset(jump) < 20.0  # just below the level that moved
    assert bu.combined_dead_zone(
        [bu.JointResult(j, True, dead_zone=v) for j, v in zip(range(1, 6), [0.0, 0.0, 12.0, 20.0, 14.0])]
    ) == pytest.approx(12.0)


def test_joint_plant_reversed_motor_dead_zone_and_floor():
    p = JointPlant(ROBOT, reverse=[2], dead_zone=[0, 0, 0, 20, 0])
    p.step([0, 40, 0, 0, 0], (0, 1), 0.1)  # reversed: +40 lifts joint 2 (angle falls)
    assert p.q[1] < -math.radians(3)
    p.step([0, 0, 0, -19, 0], (1, 0), 0.5)  # inside joint 4's dead band: nothing
    assert p.q[3] == 0.0
    p.step([0, 0, 0, -21, 0], (1, 0), 0.5)  # beyond it: lifts
    assert p.q[3] < -math.radians(1)
    p.step([0, 0, 0, 60, 0], (1, 0), 1.0)  # driven down: the floor stops it at 0
    assert p.q[3] == 0.0
    before = p.q.copy()
    p.step([40] * 5, (1, 1), 1.0)  # both cups holding: a closed chain, nothing moves
    assert np.array_equal(p.q, before)


def test_results_are_written_into_the_config_lines(tmp_path):
    shutil.copytree(CONFIG, tmp_path / "config")
    d = tmp_path / "config"
    written = bu.write_results(d, {2: True, 5: False}, 7.25)
    assert sorted(Path(w).name for w in written) == ["bridge.yaml", "control.yaml"]
    for name in ("bridge.yaml", "control.yaml"):
        old, new = (CONFIG / name).read_text().splitlines(), (d / name).read_text().splitlines()
        changed = [(a, b) for a, b in zip(old, new) if a != b]
        assert len(old) == len(new) and len(changed) == 1, changed  # one line, its comment kept
        assert changed[0][1].split("#")[1] == changed[0][0].split("#")[1]
    bridge = cfg.load_param_file(d / "bridge.yaml", "wbrd_bridge")
    assert tc.build(BridgeParams, bridge).direction_flip == (False, True, False, False, False)
    ctl = cfg.load_param_file(d / "control.yaml", "wbrd_controller")
    assert ctl["hadrc"]["dead_zone_comp"] == 7.2 or ctl["hadrc"]["dead_zone_comp"] == 7.3
    with pytest.raises(ValueError, match="not found"):
        bu.set_yaml_value("a:\n  b: 1\n", ["a", "c"], "2")


# ---------------------------------------------------------------- over a pty
class Emulator:
    """wbrd_board_emulator with its joint model, as its own process; the JSON lines it prints."""

    def __init__(self, tmp_path: Path, domain: int, *args: str):
        self.lines: List[dict]
        self.proc, self.link, self.lines = board_emulator(tmp_path, *args, domain=domain)

    def applied(self) -> List[dict]:
        return [x for x in list(self.lines) if "seq" in x]

    def stop(self) -> None:
        self.proc.terminate()
        self.proc.wait(10)


def _bringup(port, domain, config_dir, *args, **kw):
    return subprocess.Popen(
        [
            str(executable("wbrd_bridge", "wbrd_bringup")),
            "--port",
            str(port),
            "--config-dir",
            str(config_dir),
            *args,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        text=True,
        env=ros_env(domain),
        # Ctrl-C reaches it even when the suite runs in a background job (which ignores SIGINT,
        # and a child inherits that: bringup then ran on through the SIGINT of the test below)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        **kw,
    )


def _report(stdout: str) -> dict:
    return json_report(stdout)


def _assert_left_safe(emu: Emulator):
    """The last frame the board applied is the safe one (its line may trail the reply)."""
    wait_for(
        lambda: (
            bool(emu.applied())
            and emu.applied()[-1]["duty"] == [0] * 5
            and emu.applied()[-1]["pumps"] == [1, 1]
            and emu.applied()[-1]["enable"] is False
        ),
        5,
        what=f"the safe frame last (last applied: {emu.applied()[-1:]})",
    )


@pytest.mark.graph
def test_bringup_detects_a_reversed_motor_and_the_dead_zones_on_the_emulator(domain, tmp_path):
    """Joint 2 wired reversed, dead zones 20 and 13 counts on joints 4 and 5: the flip is
    found and written, the dead zones are measured to within one ramp step (2 counts)."""
    shutil.copytree(CONFIG, tmp_path / "config")
    emu = Emulator(tmp_path, domain, "--joint-states", "--reverse", "2", "--dead-zone", "0,0,0,20,13")
    try:
        p = _bringup(emu.link, domain, tmp_path / "config", "--yes", "--trace", str(tmp_path / "trace.jsonl"))
        out, err = p.communicate(timeout=300)
        _assert_left_safe(emu)
    finally:
        emu.stop()
    assert p.returncode == 0, err
    rep = _report(out)
    print(
        json.dumps(
            {j["joint"]: [j["threshold"], j["onset"], j["load_duty"], j["dead_zone"]] for j in rep["joints"]}
        )
    )
    assert rep["ok"] and rep["direction_flip"] == [False, True, False, False, False]
    dz = {j["joint"]: j for j in rep["joints"]}
    assert 20.0 - 2 <= dz[4]["dead_zone"] <= 20.0 and not dz[4]["masked"]
    assert 13.0 - 2 <= dz[5]["dead_zone"] <= 14.0 and not dz[5]["masked"]
    for j in (1, 2, 3):  # no dead band: the motion starts at the load's duty (model: exact)
        assert dz[j]["masked"] and dz[j]["dead_zone"] == 0.0
        assert dz[j]["onset"] == pytest.approx(dz[j]["load_duty"], abs=1.0)
    assert rep["dead_zone_comp"] == 0.0  # the median of 0, 0, 0, ~20, ~13
    assert [pp["ok"] and pp["seal_frames"] <= 5 and not pp["sealed_off"] for pp in rep["pumps"]] == [
        True,
        True,
    ]
    bridge = yaml.safe_load((tmp_path / "config" / "bridge.yaml").read_text())
    assert bridge["/**/wbrd_bridge"]["ros__parameters"]["direction_flip"] == [
        False,
        True,
        False,
        False,
        False,
    ]
    ctl = yaml.safe_load((tmp_path / "config" / "control.yaml").read_text())
    assert ctl["/**/wbrd_controller"]["ros__parameters"]["hadrc"]["dead_zone_comp"] == 0.0
    # every jog was one joint at a time, at most the jog duty, with one cup holding
    trace = [json.loads(x) for x in (tmp_path / "trace.jsonl").read_text().splitlines()]
    moving = [e for e in trace if any(e["duty_raw"])]
    assert moving and all(sum(1 for d in e["duty_raw"] if d) == 1 for e in moving)
    assert max(abs(d) for e in moving for d in e["duty_raw"]) <= 80
    assert all(sum(e["pumps"]) >= 1 for e in trace)


@pytest.mark.graph
def test_the_written_flip_makes_the_reversed_motor_follow_the_contract(domain, ros, tmp_path):
    """The bridge with direction_flip on joint 2 against the emulator whose joint 2 is wired
    reversed: a negative duty (a lift) lowers the angle, board/state reports the contract's
    sign, the board drives the negated duty."""
    emu = Emulator(tmp_path, domain, "--joint-states", "--reverse", "2")
    bridge = NodeProcess(
        "wbrd_bridge",
        "wbrd_bridge",
        node_args(
            "wbrd_bridge", "-p", f"port:={emu.link}", "-p", "direction_flip:=[false,true,false,false,false]"
        ),
        domain,
        tmp_path,
    )
    states, q = [], []
    wros.create_sub(ros.node, "board/state", states.append)
    wros.create_sub(ros.node, "joint_states", lambda m: q.append(wros.joint_arrays(m)))
    cmd = wros.create_pub(ros.node, "actuation")
    try:
        wait_for(
            lambda: cmd.get_subscription_count() > 0 and emu.applied() and q,
            30,
            ros.spin,
            "bridge + emulator",
        )
        q0 = q[-1][1]
        # drive the lift (20 Hz, fresh stamps) until the angle has moved 3 deg either way or
        # 10 s passed: the sign it moved in is the assertion, not how fast a loaded box is
        k, end = 0, time.monotonic() + 10.0
        while time.monotonic() < end and abs(math.degrees(q[-1][1] - q0)) < 3.0:
            stamp = ros.node.get_clock().now().to_msg()  # fresh: older ones are refused as stale
            cmd.publish(wros.actuation_msg(stamp, [0, -40, 0, 0, 0], (0, 1)))
            k += 1
            t_next = time.monotonic() + 0.05
            while time.monotonic() < t_next:
                ros.spin(0.01)
        wait_for(lambda: any(list(m.duty) == [0, -40, 0, 0, 0] for m in states), 10, ros.spin, "board/state")
    finally:
        bridge.stop()
        emu.stop()
    driven = [a["duty"] for a in emu.applied() if a["enable"]]
    assert driven and all(d == [0, 40, 0, 0, 0] for d in driven)  # the board drives the negated duty
    assert math.degrees(q[-1][1] - q0) < -3.0  # ... and the reversed motor lifts: the contract's sign


@pytest.mark.graph
def test_ctrl_c_leaves_the_board_safe_and_writes_nothing(domain, tmp_path):
    shutil.copytree(CONFIG, tmp_path / "config")
    emu = Emulator(tmp_path, domain, "--joint-states", "--dead-zone", "30")
    try:
        p = _bringup(emu.link, domain, tmp_path / "config", "--yes", "--no-pumps")
        wait_for(lambda: any(any(a["duty"]) for a in emu.applied()), 60, what="a jog")
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        _assert_left_safe(emu)
    finally:
        emu.stop()
    assert p.returncode == 130, err
    assert "interrupted: safe state" in err and _report(out)["aborted"] == "interrupted"
    for name in ("bridge.yaml", "control.yaml"):
        assert (tmp_path / "config" / name).read_text() == (CONFIG / name).read_text()


@pytest.mark.graph
def test_dry_run_sends_nothing_and_no_camera_is_a_clear_error(domain, tmp_path):
    shutil.copytree(CONFIG, tmp_path / "config")
    emu = Emulator(tmp_path, domain)  # no joint model: nobody publishes joint_states
    try:
        dry = _bringup(emu.link, domain, tmp_path / "config", "--dry-run")
        out, _ = dry.communicate(timeout=60)
        assert dry.returncode == 0 and "joint 3: rear cup holds" in out and emu.applied() == []
        p = _bringup(emu.link, domain, tmp_path / "config", "--yes", "--no-pumps", "--wait", "2")
        out, err = p.communicate(timeout=60)
        # without --yes and without a terminal: refused before anything is sent
        ask = _bringup(emu.link, domain, tmp_path / "config")
        _, ask_err = ask.communicate(timeout=60)
        _assert_left_safe(emu)
    finally:
        emu.stop()
    assert p.returncode == 1 and "no joint_states for 2.0 s: is the camera node running" in err, err
    assert ask.returncode == 2 and "pass --yes" in ask_err
    assert (tmp_path / "config" / "bridge.yaml").read_text() == (CONFIG / "bridge.yaml").read_text()


@pytest.mark.graph
def test_nothing_moves_without_a_yes_at_the_prompt(domain, tmp_path):
    """On a terminal: 'n' skips a step, 'q' quits (exit 130); no duty was ever sent."""
    import os

    shutil.copytree(CONFIG, tmp_path / "config")
    emu = Emulator(tmp_path, domain, "--joint-states")
    master, slave = os.openpty()
    try:
        p = subprocess.Popen(
            [
                str(executable("wbrd_bridge", "wbrd_bringup")),
                "--port",
                str(emu.link),
                "--config-dir",
                str(tmp_path / "config"),
            ],
            stdin=slave,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=ros_env(domain),
        )
        os.write(master, b"n\nn\nq\n")  # rear pump: no, front pump: no, joint 1: quit
        out, err = p.communicate(timeout=120)
        _assert_left_safe(emu)
    finally:
        os.close(master)
        os.close(slave)
        emu.stop()
    assert p.returncode == 130, err
    assert err.count("[y/n/q]") == 3 and _report(out)["pumps"] == [] and _report(out)["joints"] == []
    assert not any(any(a["duty"]) for a in emu.applied())
    assert (tmp_path / "config" / "bridge.yaml").read_text() == (CONFIG / "bridge.yaml").read_text()


@pytest.mark.graph
@pytest.mark.slow
def test_bringup_against_the_hil_twin(domain, tmp_path):
    """The twin behind the serial link (plant + board core on a pty), its images through the
    vision node: every motor's polarity as the contract, both cups seal, and a 12-count dead
    zone on joint 5 (the twin's cut-off dead band) measured to within one ramp step."""
    shutil.copytree(CONFIG, tmp_path / "config")
    link = tmp_path / "tiva"
    cam = NodeProcess(
        "wbrd_vision", "wbrd_camera", node_args("wbrd_camera", "-p", "source:=topic"), domain, tmp_path
    )
    sim = NodeProcess(
        "wbrd_sim",
        "wbrd_sim",
        node_args(
            "wbrd_sim",
            "-p",
            "measurement:=image",
            "-p",
            f"hil.link:={link}",
            "-p",
            "errors.joint_dead_zone:=[0.0,0.0,0.0,0.0,12.0]",
        ),
        domain,
        tmp_path,
    )
    try:
        wait_for(link.exists, 60, what="the twin's pty\n" + sim.log())
        p = _bringup(link, domain, tmp_path / "config", "--yes")
        out, err = p.communicate(timeout=600)
    finally:
        sim.stop()
        cam.stop()
    assert p.returncode == 0, err + sim.log()[-2000:]
    rep = _report(out)
    print(
        json.dumps(
            {j["joint"]: [j["threshold"], j["onset"], j["load_duty"], j["dead_zone"]] for j in rep["joints"]}
        )
    )
    assert rep["direction_flip"] == [False] * 5
    assert all(pp["ok"] for pp in rep["pumps"]) and len(rep["pumps"]) == 2
    j5 = rep["joints"][4]
    assert not j5["masked"] and 12.0 - 2 <= j5["dead_zone"] <= 12.0 + 2
    assert all(j["jog_duty_raw"] == -40 and j["jog_deg"] < -2.0 for j in rep["joints"])


def test_thresholds_come_from_config_and_flags_are_range_checked(tmp_path):
    """The bring-up's thresholds live in config/bridge.yaml (section wbrd_bringup): a changed
    value reaches the plan; a flag overrides it for one run; a value out of its range is a
    clear error (exit 2, the key and the range named) before any port is opened."""
    cfg_dir = tmp_path / "config"
    shutil.copytree(CONFIG, cfg_dir)
    text = (cfg_dir / "bridge.yaml").read_text()
    assert "    jog_duty: 40 " in text
    (cfg_dir / "bridge.yaml").write_text(text.replace("    jog_duty: 40 ", "    jog_duty: 30 "))

    def dry(*args):
        return _bringup("/dev/null", NO_DDS, cfg_dir, "--dry-run", *args).communicate(timeout=60)

    out, _ = dry()
    assert "-30 (then +30 if it did not move)" in out
    out, _ = dry("--jog-duty", "25", "--ramp-max", "60")
    assert "-25 (then +25 if it did not move)" in out and "ramp 0..60" in out
    p = _bringup("/dev/null", NO_DDS, cfg_dir, "--dry-run", "--jog-duty", "300")
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2 and "jog_duty" in err and "[1, 255]" in err, err
    (cfg_dir / "bridge.yaml").write_text(text.replace("    ramp_hold: 4 ", "    ramp_hold: 0 "))
    p = _bringup("/dev/null", NO_DDS, cfg_dir, "--dry-run")
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2 and "ramp_hold" in err and "bridge.yaml" in err, err
