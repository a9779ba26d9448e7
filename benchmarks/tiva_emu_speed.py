"""How fast the TM4C1294 image runs under ``wbrd_tiva_emu`` (Unicorn + the register
model), in host seconds per second of chip time: the board idle (armed, telemetry at
10 Hz, 1 kHz SysTick), the board answering a command every 4 ms (the line paced at 115200
baud), and a hung main loop (busy at 120 MHz until WDT0 resets the chip). Real time needs
the first two well under 1 on the machine that serves the pty.

Prints, as the LAST line of stdout, one JSON object: host_s_per_chip_s_{idle,exchanges,hang}.

    make -C firmware tm4c1294 && .venv/bin/python benchmarks/tiva_emu_speed.py
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from wbrd_bridge.protocol import encode_command, stop_frame
from wbrd_tiva_emu.chip import Chip

ELF = Path(__file__).resolve().parents[1] / "firmware" / "build" / "tm4c1294" / "wbrd_fw.elf"


def chip() -> Chip:
    c = Chip(ELF)
    c.gpio["L"].external[2] = 0  # the e-stop loop closed
    c.run(0.05)
    c.uart0.feed(stop_frame(1))
    c.run(0.01)
    return c


def main() -> None:
    out = {}
    c = chip()
    t = time.perf_counter()
    c.run(1.0)
    out["host_s_per_chip_s_idle"] = round(time.perf_counter() - t, 3)
    c = chip()
    t = time.perf_counter()
    for s in range(2, 202):  # 200 exchanges, 0.8 s of chip time
        c.uart0.feed(encode_command([10, 0, 0, 0, -10], (1, 0), s & 0xFF))
        c.run(0.004)
    out["host_s_per_chip_s_exchanges"] = round((time.perf_counter() - t) / 0.8, 3)
    c = chip()
    c.uc.mem_write(0x20030000, b"\xfe\xe7")  # "b ." in free SRAM
    c.inject_pc(0x20030000)
    t0, t = c.now, time.perf_counter()
    c.run(0.15)  # busy until the WDT0 interrupt (100 ms), then spinning in its handler
    out["host_s_per_chip_s_hang"] = round((time.perf_counter() - t) / (c.now - t0), 3)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
