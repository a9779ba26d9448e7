"""wbrd_tiva_emu: the board firmware's TM4C1294 image (the ELF a lab flashes) executed
under Unicorn with the register model of this package, its UART0 on a pseudo-terminal:
the same serial face as the LaunchPad's debug-USB port, the QEMU board and
``wbrd_board_emulator``. Prints ``PTY <path>`` (and makes ``--link`` a symlink to it), then
runs the chip in real time: chip time follows the host's clock, at most 3 ms ahead of it
(so that a frame exchange runs without a host wake-up per byte); when a busy host leaves it
more than 5 ms behind, the next sleep of the core is stretched to catch up (the firmware
loses those SysTick ticks, as QEMU's guest does: its time runs slow, never fast). Between the PC and the
UART the line runs at 115200 baud (8N1: 87 us a byte), as the real one does
(``--unpaced-line``: at once, as QEMU's UART).

    wbrd_tiva_emu --elf firmware/build/tm4c1294/wbrd_fw.elf --link /tmp/wbrd_tiva

The e-stop loop (PL2, normally closed to GND) starts closed; SIGUSR2 toggles it open /
closed; SIGUSR1 forces a HardFault (as a failing instruction would: fault drills, a HIL
walk's mid-walk fault). ``--dead-crystal`` / ``--pll-never-locks`` start the chip with that clock fault.
One JSON line on stdout per chip reset (``{"t": chip s, "event": "reset", "resc": bits}``)
and per fault (``"event": "fault"``)."""

from __future__ import annotations

import argparse
import json
import os
import select
import signal
import sys
import time
import tty
from typing import List

from .chip import Chip

ESTOP_PORT, ESTOP_PIN = "L", 2
# chip time may run this far ahead of the host's: a frame exchange on the line (2.8 ms) runs
# in one burst instead of one host wake-up per byte, each late on a busy host
LEAD_S = 0.003
# ... and fall this far behind it before a sleeping core's sleep is stretched to catch up
# (``Chip.oversleep``: the firmware loses those SysTick ticks, as QEMU's guest does on a
# busy host; its time then runs slow, never fast)
MAX_LAG_S = 0.005


class PtyServer:
    """A chip whose UART0 is the master side of a pty; ``poll`` is one turn of the loop."""

    def __init__(self, chip: Chip, link: str = "", lead: float = LEAD_S):
        self.chip = chip
        self.lead = lead
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        os.set_blocking(self.master, False)
        self.path = os.ttyname(self.slave)
        if link:
            if os.path.islink(link) or os.path.exists(link):
                os.unlink(link)
            os.symlink(self.path, link)
        chip.uart0.sink = self._send
        self.t0 = time.monotonic() - chip.now
        self.overslept = 0.0  # s of chip time slept through to catch up with the host

    def _send(self, data: bytes) -> None:
        try:
            os.write(self.master, data)
        except OSError:  # nobody reads the port and its buffer is full: the bytes are lost
            pass

    def host_now(self) -> float:
        return time.monotonic() - self.t0

    def poll(self, max_wait: float = 0.01) -> None:
        chip = self.chip
        lag = self.host_now() - chip.now
        if lag > MAX_LAG_S and chip.oversleep(self.host_now() - MAX_LAG_S / 2):
            self.overslept += lag - MAX_LAG_S / 2
        chip.run_until(self.host_now() + self.lead)
        wait = (
            max(0.0, min(chip.next_event() - self.lead - self.host_now(), max_wait)) if chip.sleeping else 0.0
        )
        r, _, _ = select.select([self.master], [], [], wait)
        if r:
            try:
                data = os.read(self.master, 4096)
            except OSError:
                data = b""
            chip.run_until(self.host_now() + self.lead)
            chip.uart0.feed(data)


def main(argv: List[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="wbrd_tiva_emu", description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--elf", required=True, help="the firmware image (firmware/build/tm4c1294/wbrd_fw.elf)")
    ap.add_argument("--link", default="", help="create this symlink to the pty slave")
    ap.add_argument("--dead-crystal", action="store_true", help="the 25 MHz crystal never starts")
    ap.add_argument("--pll-never-locks", action="store_true", help="the PLL never reports lock")
    ap.add_argument(
        "--unpaced-line",
        action="store_true",
        help="bytes cross the line at once (as QEMU's UART), not at 115200 baud",
    )
    a = ap.parse_args(argv)
    chip = Chip(a.elf, crystal_ok=not a.dead_crystal, pll_locks=not a.pll_never_locks)
    chip.uart0.paced = not a.unpaced_line
    loop_open = [False]
    chip.gpio[ESTOP_PORT].external[ESTOP_PIN] = 0  # the loop closed: run

    def on_reset() -> None:
        print(json.dumps({"t": round(chip.now, 6), "event": "reset", "resc": chip.sysctl.resc}), flush=True)

    chip.on_reset.append(on_reset)
    server = PtyServer(chip, a.link)
    print(f"PTY {server.path}", flush=True)
    running = [True]
    toggles = [0]
    signal.signal(signal.SIGTERM, lambda *_: running.__setitem__(0, False))
    signal.signal(signal.SIGINT, lambda *_: running.__setitem__(0, False))
    signal.signal(signal.SIGUSR2, lambda *_: toggles.__setitem__(0, toggles[0] + 1))
    hardfaults = [0]
    signal.signal(signal.SIGUSR1, lambda *_: hardfaults.__setitem__(0, hardfaults[0] + 1))
    faults = 0
    while running[0]:
        while toggles[0]:
            toggles[0] -= 1
            loop_open[0] = not loop_open[0]
            chip.gpio[ESTOP_PORT].external[ESTOP_PIN] = None if loop_open[0] else 0  # open: the pull-up
            print(
                json.dumps({"t": round(chip.now, 6), "event": "estop_loop", "open": loop_open[0]}), flush=True
            )
        if hardfaults[0]:
            hardfaults[0] -= 1
            chip.inject_hardfault()
        server.poll()
        while faults < len(chip.faults):
            t, what, pc = chip.faults[faults]
            print(json.dumps({"t": round(t, 6), "event": "fault", "what": what, "pc": pc}), flush=True)
            faults += 1
    if a.link and os.path.islink(a.link):
        os.unlink(a.link)
    return 0


if __name__ == "__main__":
    sys.exit(main())
