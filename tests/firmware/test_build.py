"""The firmware build's own promises: the flash target's dry run prints the lm4flash command
for the TM4C1294 image (and fails clearly when there is no LaunchPad), the image stays under
32 KiB, and the board constants come from config/bridge.yaml (firmware/tools/gen_config.py)."""

import shutil
import subprocess
import sys

import yaml
from boards import FIRMWARE, TM4C_ELF, need

from wbrd_common import config as cfg

GEN = FIRMWARE / "tools" / "gen_config.py"


def make(*args, **kw):
    return subprocess.run(["make", "-s", "-C", str(FIRMWARE), *args], capture_output=True, text=True, **kw)


def test_flash_dry_run_prints_the_command_and_the_image_is_small():
    need(shutil.which("arm-none-eabi-gcc") is not None, "arm-none-eabi-gcc not installed")
    r = make("flash", "FLASH_DRY_RUN=1", check=True)
    assert r.stdout.splitlines()[-1] == f"lm4flash -v {TM4C_ELF.with_suffix('.bin')}"
    text, data = (int(v) for v in (TM4C_ELF.parent / "size.txt").read_text().splitlines()[1].split()[:2])
    assert 0 < text + data < 32 * 1024


def test_flash_without_a_launchpad_says_so():
    need(shutil.which("arm-none-eabi-gcc") is not None, "arm-none-eabi-gcc not installed")
    r = make("flash")
    assert r.returncode != 0
    assert "flash: no EK-TM4C1294XL connected" in r.stderr or "flash: lm4flash is not installed" in r.stderr


def test_board_constants_are_generated_from_config(tmp_path):
    src = cfg.config_dir() / "bridge.yaml"
    out = tmp_path / "wbrd_config.h"
    subprocess.run([sys.executable, str(GEN), str(src), str(out)], check=True)
    rows = [line.split() for line in out.read_text().splitlines() if line.startswith("#define WBRD_")]
    defines = {r[1]: int(r[2].rstrip("u")) for r in rows if len(r) >= 3 and r[2][0].isdigit()}
    p = yaml.safe_load(src.read_text())["/**/wbrd_board"]["ros__parameters"]
    assert defines["WBRD_WATCHDOG_MS"] == round(p["watchdog"] * 1000)
    assert defines["WBRD_SEAL_ON_Q8"] == round(p["seal_on_kpa"] * 256)
    assert defines["WBRD_SEAL_OFF_Q8"] == round(p["seal_off_kpa"] * 256)
    assert defines["WBRD_HW_WATCHDOG_MS"] == round(p["hw_watchdog_stage"] * 1000)
    assert defines["WBRD_DUTY_CAP"] == p["duty_cap"]
    bad = dict(p, seal_off_kpa=p["seal_on_kpa"])
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump({"/**/wbrd_board": {"ros__parameters": bad}}))
    r = subprocess.run(
        [sys.executable, str(GEN), str(tmp_path / "bad.yaml"), str(tmp_path / "x.h")],
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and "seal_off_kpa < seal_on_kpa" in r.stderr
