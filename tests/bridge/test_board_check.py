"""wbrd_board_check: its verdict (the pure core, wbrd_bridge.board_check) on hand-made
readings, and the command itself over a real pty against the board emulator — plausible on a
sound board, and one clear FAIL line naming the cup on a board whose vacuum sensor is broken
(``wbrd_board_emulator --broken-vacuum``) or naming the e-stop while it is pressed. The QEMU
board's run: tests/firmware/test_board_check_firmware.py.

Measured (``bash scripts/test.sh -q tests/bridge/test_board_check.py -s``, the emulator on
this 2-core box): telemetry rate 9.9 Hz over 9-10 frames; vacuum 0 kPa with the pumps off
0.6 s, 60 kPa (the model's level, sealed) with them on; 0 corrupt and 0 refused frames; the
check takes about 3 s."""

import dataclasses
import re
import signal
import subprocess

import pytest

from graph_util import NO_DDS, ROOT, board_emulator, executable, json_report, ros_env, wait_for
from wbrd_bridge.board_check import Limits, Readings, evaluate, load_limits, report_lines
from wbrd_bridge.protocol import RESET_POWER_ON, RESET_UNKNOWN, RESET_WATCHDOG, Boot, Info
from wbrd_common import config as cfg

LIM = load_limits()


def good() -> Readings:
    return Readings(
        port="/dev/null",
        info=Info(3, 255, "v1-2-gabcdef0"),
        rate_hz=10.0,
        rate_frames=10,
        boot=Boot(RESET_POWER_ON),
        duty_cap=255,
        estop_input=False,
        vacuum_off=(0, 1),
        sealed_off=(False, False),
        vacuum_on=(60, 58),
        sealed_on=(True, True),
        board_errors=0,
        board_rejected=0,
        board_totals=(3, 0),
    )


def failed(r: Readings) -> dict:
    return {c.name: c.problem for c in evaluate(r, LIM) if not c.ok}


def test_limits_come_from_config():
    """The cups' thresholds are the board's own (config/bridge.yaml wbrd_board), the rest the
    wbrd_board_check section."""
    assert (LIM.seal_on_kpa, LIM.seal_off_kpa) == (40.0, 25.0)
    assert (LIM.params.rate_min_hz, LIM.params.rate_max_hz, LIM.params.settle) == (7.0, 13.0, 0.6)
    assert LIM.protocol == 3


def test_a_sound_board_passes_every_check():
    checks = evaluate(good(), LIM)
    assert [c.name for c in checks] == [
        "firmware",
        "telemetry rate",
        "reset cause",
        "e-stop input",
        "rear cup vacuum",
        "front cup vacuum",
        "vacuum sensors",
        "link",
    ]
    assert all(c.ok for c in checks)
    assert report_lines(checks)[-1] == "board check: PASSED (8 of 8 plausible)"
    # QEMU's reset-cause register reads 0: "unknown" is no alarm
    assert not failed(dataclasses.replace(good(), boot=Boot(RESET_UNKNOWN)))


@pytest.mark.parametrize(
    "change, name, words",
    [
        (dict(vacuum_on=(0, 58), sealed_on=(False, True)), "rear cup vacuum", "0 kPa with its pump on"),
        (
            dict(vacuum_off=(0, 100), sealed_off=(False, True)),
            "front cup vacuum",
            "100 kPa with its pump off",
        ),
        (dict(vacuum_on=(39, 58)), "rear cup vacuum", "need >= 40"),
        (dict(vacuum_off=(26, 0)), "rear cup vacuum", "need <= 25"),
        (dict(saturated=True), "vacuum sensors", "at its rail"),
        (dict(info=Info(2, 255, "old")), "firmware", "protocol v2, this PC v3"),
        (dict(info=None), "firmware", "no answer"),
        (dict(rate_hz=6.9), "telemetry rate", "outside the plausible 7..13 Hz"),
        (dict(rate_hz=13.1), "telemetry rate", "outside"),
        (dict(rate_hz=None), "telemetry rate", "fewer than 2"),
        (dict(driven_by_other=True), "telemetry rate", "another program drives it"),
        (dict(boot=Boot(RESET_WATCHDOG, 34)), "reset cause", "a lab must look at"),
        (dict(boot=Boot(RESET_POWER_ON, 0, 2)), "reset cause", "a lab must look at"),
        (dict(fault=True), "reset cause", "fault"),
        (dict(boot=None), "reset cause", "no boot frame"),
        (dict(estop_input=True), "e-stop input", "pressed"),
        (dict(board_errors=1), "link", "lost or refused"),
        (dict(board_rejected=2), "link", "lost or refused"),
        (dict(pc_crc_errors=1), "link", "lost or refused"),
        (dict(pumps_skipped="the operator declined"), "front cup vacuum", "the operator declined"),
    ],
)
def test_each_implausible_reading_fails_its_check_alone(change, name, words):
    bad = failed(dataclasses.replace(good(), **change))
    if name.endswith("cup vacuum") and "pumps_skipped" in change:
        assert set(bad) == {"rear cup vacuum", "front cup vacuum"}
    else:
        assert set(bad) == {name}, bad
    assert words in bad[name], bad[name]


def check(link, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(executable("wbrd_bridge", "wbrd_board_check")), "--port", str(link), "--json", *args],
        capture_output=True,
        text=True,
        timeout=60,
        env=ros_env(NO_DDS),
        stdin=subprocess.DEVNULL,
    )


@pytest.fixture
def emulator(request, tmp_path):
    proc, link, applied = board_emulator(tmp_path, *getattr(request, "param", ()))
    yield proc, link, applied
    proc.terminate()
    proc.wait(10)


def test_passes_on_the_emulator_and_never_drives_a_motor(emulator):
    proc, link, applied = emulator
    r = check(link, "--yes")
    assert r.returncode == 0, r.stdout + r.stderr
    rep = json_report(r.stdout)
    got = rep["readings"]
    print(f"\nboard check on the emulator: {got}")
    assert rep["ok"] and all(c["ok"] for c in rep["checks"])
    assert 9.0 <= got["rate_hz"] <= 11.0  # measured 9.9 Hz (the emulator's 10 Hz); 10 % margin
    assert got["info"] == {"protocol": 3, "compiled_cap": 255, "build": "python-board-core"}
    assert got["boot"] == {"cause": RESET_POWER_ON, "vector": 0, "clock": 0}
    assert got["vacuum_off"] == [0, 0] and got["vacuum_on"] == [60, 60]  # the model: 60 e^-6 rounds to 0
    assert got["sealed_on"] == [True, True] and got["estop_input"] is False
    assert (got["board_errors"], got["board_rejected"], got["pc_crc_errors"]) == (0, 0, 0)
    assert "board check: PASSED (8 of 8 plausible)" in r.stdout
    frames = [a for a in applied if "seq" in a]
    assert len(frames) >= 20  # the re-arm, the e-stop probe, 0.6 s pumps off, 0.6 s on, the last
    assert all(a["enable"] is False and a["duty"] == [0] * 5 for a in frames)
    assert {tuple(a["pumps"]) for a in frames} == {(0, 0), (1, 1)}


@pytest.mark.parametrize("emulator", [("--broken-vacuum", "rear")], indirect=True)
def test_fails_naming_the_cup_whose_sensor_reads_zero(emulator):
    _, link, _ = emulator
    r = check(link, "--yes")
    assert r.returncode == 1
    fails = [ln for ln in r.stdout.splitlines() if ln.startswith("FAIL")]
    assert fails == [
        "FAIL rear cup vacuum: 0 kPa with its pump on (need >= 40, sealed): its sensor reads 0 (broken, "
        "unplugged), the pump or hose leaks, or the cup is not held on a surface"
    ]
    assert json_report(r.stdout)["readings"]["vacuum_on"] == [0, 60]


@pytest.mark.parametrize("emulator", [("--broken-vacuum", "front:rail")], indirect=True)
def test_fails_naming_the_cup_whose_sensor_sits_at_its_rail(emulator):
    _, link, _ = emulator
    r = check(link, "--yes")
    assert r.returncode == 1
    fails = [ln.split(":")[0] for ln in r.stdout.splitlines() if ln.startswith("FAIL")]
    assert fails == ["FAIL front cup vacuum", "FAIL vacuum sensors"]
    assert "100 kPa with its pump off (need <= 25)" in r.stdout
    assert json_report(r.stdout)["readings"]["vacuum_off"] == [0, 100]


def test_fails_while_the_estop_is_pressed_and_without_a_terminal_asks_for_yes(emulator):
    proc, link, applied = emulator
    proc.send_signal(signal.SIGUSR2)  # the board's e-stop button
    wait_for(lambda: any(a.get("event") == "estop_input" and a["on"] for a in applied), 10, what="button")
    r = check(link)  # no --yes, stdin not a terminal: the pumps stay as they are
    assert r.returncode == 1
    fails = [ln for ln in r.stdout.splitlines() if ln.startswith("FAIL")]
    assert fails == [
        "FAIL e-stop input: the e-stop is pressed (or its loop is open): release it, or check its wiring "
        "to the board",
        "FAIL rear cup vacuum: not checked: stdin is not a terminal and --yes was not given",
        "FAIL front cup vacuum: not checked: stdin is not a terminal and --yes was not given",
    ]
    assert {tuple(a["pumps"]) for a in applied if "seq" in a} == {(1, 1)}


def test_a_missing_port_exits_2_with_a_clear_line(tmp_path):
    r = check(tmp_path / "nothing")
    assert r.returncode == 2
    assert r.stderr.startswith(f"wbrd_board_check: cannot open {tmp_path / 'nothing'}:")


def test_limits_refuse_a_bad_section(tmp_path):
    text = (cfg.config_dir() / "bridge.yaml").read_text()
    (tmp_path / "bridge.yaml").write_text(text.replace("rate_min_hz: 7.0", "rate_min_hz: 14.0"))
    with pytest.raises(Exception, match="rate_min_hz < rate_max_hz"):
        load_limits(tmp_path)
    assert isinstance(LIM, Limits)


def test_the_readme_block_as_typed(tmp_path):
    """The README's board-check block, run by bash from the repository root as a user types
    it (its /tmp/wbrd_tiva moved into this test's directory): the sound emulator passes, the
    one with a broken rear sensor fails naming the rear cup."""
    readme = (ROOT / "README.md").read_text()
    (block,) = [b for b in re.findall(r"```bash\n(.*?)```", readme, re.S) if "wbrd_board_check" in b]
    script = block.replace("/tmp/wbrd_tiva", str(tmp_path / "tiva"))
    r = subprocess.run(
        ["bash", "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120, env=ros_env(NO_DDS)
    )
    out = r.stdout
    assert out.count("board check: PASSED (8 of 8 plausible)") == 1, out + r.stderr
    assert out.count("board check: FAILED (7 of 8 plausible)") == 1, out + r.stderr
    assert "FAIL rear cup vacuum: 0 kPa with its pump on" in out


def test_ctrl_c_with_the_pumps_off_leaves_both_pumps_holding(emulator):
    """Fault injected: Ctrl-C (SIGINT) while the check has both pumps off. The check sends the
    safe frame at once (both pumps holding, every PWM off) and exits 130; the board's last
    accepted frame is that one, before its watchdog (0.25 s) would have done the same."""
    proc, link, applied = emulator
    cmd = [str(executable("wbrd_bridge", "wbrd_board_check")), "--port", str(link), "--yes"]
    chk = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, text=True, env=ros_env(NO_DDS), stdin=subprocess.DEVNULL
    )
    try:
        wait_for(lambda: any(a.get("pumps") == [0, 0] for a in applied), 20, what="the pumps off")
        chk.send_signal(signal.SIGINT)
        out, _ = chk.communicate(timeout=20)
    finally:
        if chk.poll() is None:
            chk.kill()
            chk.wait(10)
    assert chk.returncode == 130, out
    assert "interrupted; sent the safe frame" in out
    wait_for(lambda: any(a.get("event") == "watchdog" for a in applied), 5, what="the watchdog trip")
    frames = [a for a in applied if "seq" in a]
    assert frames[-1]["pumps"] == [1, 1] and frames[-1]["enable"] is False and frames[-1]["duty"] == [0] * 5
    trip = [a for a in applied if a.get("event") == "watchdog"][-1]
    assert trip["pumps"] == [1, 1] and trip["duty"] == [0] * 5
    assert trip["t"] - frames[-1]["t"] >= 0.245  # the board's 0.25 s watchdog (host time: a lower bound)
