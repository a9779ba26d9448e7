"""wbrd_board_check against the C firmware in QEMU (lm3s6965evb) and against the TM4C1294
image itself under the instruction-set emulator (wbrd_tiva_emu), each board's serial on a
pty (tests/firmware/boards.py ``Qemu``, ``Tiva``): every check plausible, the info frame
carries the build identity the image was built with.

Measured (``bash scripts/test.sh -q tests/firmware/test_board_check_firmware.py -s``, host
time, the box loaded by three other test runs): QEMU 8.4-9.7 Hz over 10 frames (its clock
follows the host's and lags under load), the TM4C1294 image 10.0 Hz (its chip clock is
paced to the host's); the check's plausible range is 7..13 Hz. Reset cause unknown on QEMU
(its RESC reads 0: no alarm), power-on on the TM4C1294 model; vacuum 0 kPa pumps off, 60 kPa
sealed pumps on (the ports' cup model); 0 corrupt, 0 refused frames."""

import subprocess

import pytest
from boards import Qemu, Tiva, build_in_image

from graph_util import NO_DDS, executable, json_report, ros_env
from wbrd_bridge.protocol import RESET_POWER_ON, RESET_UNKNOWN


@pytest.fixture(params=[Qemu, Tiva], ids=["qemu", "tiva"])
def board(request, tmp_path):
    b = request.param(tmp_path)
    yield b
    b.close()


def test_board_check_passes_on_the_firmware(board):
    # the fixture's own fd stays open and unread: every byte the board sends goes to the check
    port = board.path if isinstance(board, Qemu) else str(board.link)
    r = subprocess.run(
        [str(executable("wbrd_bridge", "wbrd_board_check")), "--port", port, "--yes", "--json"],
        capture_output=True,
        text=True,
        timeout=60,
        env=ros_env(NO_DDS),
        stdin=subprocess.DEVNULL,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    rep = json_report(r.stdout)
    got = rep["readings"]
    print(f"\nboard check on {board.name}: {got}")
    assert "board check: PASSED (8 of 8 plausible)" in r.stdout
    # host time: measured 8.4-9.7 Hz with the other helpers loading this 2-core box (the
    # firmware's 100 ms period in QEMU's host-paced clock); bounded by the check's own range
    assert 7.0 <= got["rate_hz"] <= 13.0
    assert (got["info"]["protocol"], got["info"]["compiled_cap"]) == (3, 255)
    assert build_in_image(got["info"]["build"], board.image), got["info"]
    cause = RESET_UNKNOWN if isinstance(board, Qemu) else RESET_POWER_ON  # QEMU's RESC reads 0
    assert got["boot"]["cause"] == cause and got["boot"]["clock"] == 0
    assert got["vacuum_off"] == [0, 0] and got["vacuum_on"][0] >= 55 and got["sealed_on"] == [True, True]
    assert (got["board_errors"], got["board_rejected"], got["pc_crc_errors"]) == (0, 0, 0)
    assert got["duty_cap"] == 255
