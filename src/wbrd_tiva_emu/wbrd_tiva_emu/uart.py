"""UART0 (datasheet chapter 16; offsets and bits as in TivaWare ``inc/hw_uart.h``), base
0x4000C000, gated by RCGCUART bit 0, interrupt 5 (vector 21).

Modelled: DR, FR (RXFE, RXFF, TXFF, TXFE, BUSY), IBRD/FBRD, LCRH (WLEN, PEN, STP2, FEN),
CTL (UARTEN, TXE, RXE), IFLS, IM/RIS/MIS/ICR (RX, TX, RT, OE), CC (system clock or PIOSC).
Both 16-byte FIFOs at the line's pace (brought up to date at every access and event: the
run loop stops only where the firmware can see a change its interrupt mask asks for): a
byte takes (start + data + parity + stop bits) /
baud; the UART's baud is its clock / (16 (IBRD + FBRD / 64)). The PC's end of the line
(``feed``: bytes in; ``sink``: bytes out) runs at ``line_baud`` (115200); when the UART's
rate is off by more than 2.5 % (a wrong clock) every byte both ways is garbled: the PC
receives its bitwise complement and DR reads it with FE set (``baud_faults``).
RX interrupt at the IFLS level, RT after 32 bit times without a new byte, TX when the
FIFO drains to its IFLS level, OE when a byte arrives at a full FIFO (the byte is lost).

``paced = False`` (an unpaced line, as QEMU's UART is): bytes cross the line at once,
the PC's entering the RX FIFO as soon as it has room, the UART's leaving as they are
written (the TX FIFO never fills); the FIFO levels, time-out and baud check still apply.

Not modelled: break, 9-bit mode, modem lines, DMA, high-speed (HSE) mode, loopback."""

from __future__ import annotations

from collections import deque
from typing import Callable, Deque, List, Optional, Tuple

from .peripheral import Peripheral

DR, RSR, FR, ILPR, IBRD, FBRD, LCRH, CTL, IFLS, IM, RIS, MIS, ICR, CC = (
    0x000, 0x004, 0x018, 0x020, 0x024, 0x028, 0x02C, 0x030, 0x034, 0x038, 0x03C, 0x040, 0x044, 0xFC8,
)  # fmt: skip
FR_BUSY, FR_RXFE, FR_TXFF, FR_RXFF, FR_TXFE = 1 << 3, 1 << 4, 1 << 5, 1 << 6, 1 << 7
INT_RX, INT_TX, INT_RT, INT_OE = 1 << 4, 1 << 5, 1 << 6, 1 << 10
DR_FE, DR_OE = 1 << 8, 1 << 11
CTL_UARTEN, CTL_TXE, CTL_RXE = 1 << 0, 1 << 8, 1 << 9
LEVELS = [2, 4, 8, 12, 14]  # IFLS 1/8 .. 7/8 of 16
FIFO = 16
BAUD_TOLERANCE = 0.025


class Uart0(Peripheral):
    name = "UART0"
    base = 0x4000C000
    gate = ("UART", 0)
    irq = 5
    known = {DR, RSR, FR, ILPR, IBRD, FBRD, LCRH, CTL, IFLS, IM, RIS, MIS, ICR, CC}

    def __init__(self, chip, line_baud: float = 115200.0, paced: bool = True):
        self.chip = chip
        self.line_baud = line_baud
        self.paced = paced
        self.sink: Callable[[bytes], None] = lambda b: None
        self.line: Deque[int] = deque()  # bytes the PC sent, not yet in the FIFO
        self.baud_faults: List[Tuple[float, float]] = []  # (t, UART baud) of garbled bytes
        super().__init__()

    def reset(self) -> None:
        super().reset()
        self.regs[CTL] = CTL_TXE | CTL_RXE
        self.rx: Deque[int] = deque()
        self.tx: Deque[int] = deque()
        self.ris = 0
        self.tx_head_done: Optional[float] = None  # when the byte on the wire is out
        self.rx_next_at: Optional[float] = None  # when the next byte of ``line`` lands
        self.rt_at: Optional[float] = None
        self._advanced = -1.0
        self.configure()

    # ---------------------------------------------------------------- line timing
    def configure(self) -> None:
        """Recompute the line settings from LCRH, IBRD/FBRD, IFLS, CC and the clock (after a
        write to one of them or a clock change): they are read at every byte."""
        lcrh = self.reg(LCRH)
        self._bits = 1 + 5 + (lcrh >> 5 & 3) + (lcrh >> 1 & 1) + (2 if lcrh >> 3 & 1 else 1)
        div = self.reg(IBRD) + self.reg(FBRD) / 64
        clk = 16e6 if self.reg(CC) & 0xF == 5 else self.chip.sysctl.sysclk_hz
        self._baud = clk / (16 * div) if div else 0.0
        self._depth = FIFO if lcrh & (1 << 4) else 1
        self._txl = LEVELS[min(self.reg(IFLS) & 7, 4)] if self._depth > 1 else 0
        self._rxl = LEVELS[min(self.reg(IFLS) >> 3 & 7, 4)] if self._depth > 1 else 1
        self._ok = bool(self._baud) and abs(self._baud / self.line_baud - 1) <= BAUD_TOLERANCE

    def frame_bits(self) -> int:
        return self._bits

    def baud(self) -> float:
        return self._baud

    def _garbled(self) -> bool:
        if self._ok:
            return False
        self.baud_faults.append((self.chip.now, self._baud))
        return True

    def _fifo_depth(self) -> int:
        return self._depth

    def _on(self, bit: int) -> bool:
        ctl = self.reg(CTL)
        return bool(ctl & CTL_UARTEN and ctl & bit)

    def feed(self, data: bytes) -> None:
        """Bytes from the PC onto the line (they reach the FIFO one frame time apart)."""
        self.line.extend(data)
        if not self.paced:
            self._fill()
            return
        if self.rx_next_at is None and self.line:
            self.rx_next_at = self.chip.now + self.frame_bits() / self.line_baud

    def _fill(self) -> None:
        """Unpaced line: the PC's bytes enter the FIFO as soon as it has room."""
        while self.line and self._on(CTL_RXE) and len(self.rx) < self._depth:
            byte = self.line.popleft()
            self.rx.append(byte ^ 0xFF | DR_FE if self._garbled() else byte)
            self.rt_at = self.chip.now  # the time-out at once: nothing more is on its way

    def next_event(self) -> float:
        """The next time the firmware can see a change it is waiting for: the RX FIFO
        reaching its interrupt level, the receive time-out, the TX FIFO draining to its
        level (only those the interrupt mask enables; the FIFOs are brought up to date
        lazily at every access, ``advance``)."""
        im, t = self.reg(IM), float("inf")
        if not self.paced:
            return self.rt_at if self.rt_at is not None and im & INT_RT else t
        if self.line and self.rx_next_at is not None and im & (INT_RX | INT_OE):
            need = max(self._rx_level() - len(self.rx), 1)
            t = self.rx_next_at + (min(need, len(self.line)) - 1) * self.frame_bits() / self.line_baud
        if self.rt_at is not None and im & INT_RT:
            t = min(t, self.rt_at)
        if self.tx and self.tx_head_done is not None and im & INT_TX and len(self.tx) > self._tx_level():
            t = min(
                t, self.tx_head_done + (len(self.tx) - self._tx_level() - 1) / self.baud() * self.frame_bits()
            )
        return t

    def advance(self, now: float) -> None:
        """Everything on the line up to chip time ``now``: bytes out to the PC (one sink
        call), bytes in from the PC into the FIFO, the receive time-out."""
        self._advanced = now
        if not self.paced:
            self._fill()
            if self.rt_at is not None and self.rt_at <= now:
                self.rt_at = None
                if self.rx:
                    self.ris |= INT_RT
            return
        out = bytearray()
        while self.tx and self.tx_head_done is not None and self.tx_head_done <= now:
            t = self.tx_head_done
            byte = self.tx.popleft()
            out.append(byte ^ 0xFF if self._garbled() else byte)
            if len(self.tx) + 1 > self._tx_level() >= len(self.tx):
                self.ris |= INT_TX
            b = self.baud()
            self.tx_head_done = t + self.frame_bits() / b if self.tx and b else None
        if out:
            self.sink(bytes(out))
        while self.line and self.rx_next_at is not None and self.rx_next_at <= now:
            t = self.rx_next_at
            byte = self.line.popleft()
            self.rx_next_at = t + self.frame_bits() / self.line_baud if self.line else None
            if not self._on(CTL_RXE):
                continue  # receiver off: the byte is lost
            if len(self.rx) >= self._fifo_depth():
                self.ris |= INT_OE
                continue
            self.rx.append(byte ^ 0xFF | DR_FE if self._garbled() else byte)
            self.rt_at = t + 32 / self.line_baud
        if self.rt_at is not None and self.rt_at <= now:
            self.rt_at = None
            if self.rx:
                self.ris |= INT_RT

    def _tx_level(self) -> int:
        return self._txl

    def _rx_level(self) -> int:
        return self._rxl

    def raw_status(self) -> int:
        return self.ris | (INT_RX if len(self.rx) >= self._rxl else 0)

    def irq_line(self) -> bool:
        return bool(self.raw_status() & self.regs.get(IM, 0))

    # ---------------------------------------------------------------- registers
    def read(self, off: int, size: int) -> int:
        if self._advanced != self.chip.now:
            self.advance(self.chip.now)
        if off == DR:
            if not self.rx:
                return 0
            value = self.rx.popleft()
            if not self.paced:
                self._fill()
            if not self.rx:
                self.ris &= ~INT_RT
            return value
        if off == FR:
            fr = FR_RXFE if not self.rx else 0
            fr |= FR_RXFF if len(self.rx) >= self._fifo_depth() else 0
            fr |= FR_TXFF if len(self.tx) >= self._fifo_depth() else 0
            fr |= FR_TXFE if not self.tx else FR_BUSY
            return fr
        if off == RIS:
            return self.raw_status()
        if off == MIS:
            return self.raw_status() & self.reg(IM)
        return super().read(off, size)

    def write(self, off: int, size: int, value: int) -> None:
        if self._advanced != self.chip.now:
            self.advance(self.chip.now)
        if off == DR:
            if not self.paced:
                if self._on(CTL_TXE):
                    self.sink(bytes([value & 0xFF ^ (0xFF if self._garbled() else 0)]))
                return
            if self._on(CTL_TXE) and len(self.tx) < self._fifo_depth():
                self.tx.append(value & 0xFF)
                if self.tx_head_done is None and self.baud():
                    self.tx_head_done = self.chip.now + self.frame_bits() / self.baud()
            return
        if off == ICR:
            self.ris &= ~value
            return
        if off in (FR, RIS, MIS):
            return
        super().write(off, size, value)
        if off in (LCRH, IBRD, FBRD, IFLS, CC):
            self.configure()
