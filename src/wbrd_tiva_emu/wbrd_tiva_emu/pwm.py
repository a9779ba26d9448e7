"""PWM0 (datasheet chapter 23; offsets as in TivaWare ``inc/hw_pwm.h``), base
0x40028000, gated by RCGCPWM bit 0. Four generators (0x40 + 0x40 g): CTL, LOAD, COUNT,
CMPA, CMPB, GENA, GENB; ENABLE (output enable per MnPWMn), INVERT, CC.

``high_counts(n)`` is the high time of output MnPWMn per period, in PWM clock counts, from
the generator's actions (GENA / GENB: 0 nothing, 1 invert, 2 low, 3 high at the events
LOAD, ZERO, CMPA down, CMPB down of a count-down generator, CTL.MODE = 0, as the firmware
sets it); 0 while the output, its generator or the PWM clock is off. ``duty(n)`` is that
over the period (LOAD + 1). Count-up/down mode is reported as not modelled (None).

Not modelled: the counter itself (COUNT reads 0), dead-band, fault inputs, interrupts and
ADC triggers, the synchronous update of LOAD/CMP at zero (values take effect at once)."""

from __future__ import annotations

from typing import Optional

from .peripheral import Peripheral

CTL, SYNC, ENABLE, INVERT, CC = 0x000, 0x004, 0x008, 0x00C, 0xFC8
G_CTL, G_LOAD, G_COUNT, G_CMPA, G_CMPB, G_GENA, G_GENB = 0x00, 0x10, 0x14, 0x18, 0x1C, 0x20, 0x24


def gen_off(g: int, reg: int) -> int:
    return 0x40 + 0x40 * g + reg


class Pwm0(Peripheral):
    name = "PWM0"
    base = 0x40028000
    gate = ("PWM", 0)

    def __init__(self) -> None:
        self.known = {CTL, SYNC, ENABLE, INVERT, CC} | {
            gen_off(g, r) for g in range(4) for r in (G_CTL, G_LOAD, G_COUNT, G_CMPA, G_CMPB, G_GENA, G_GENB)
        }
        super().__init__()

    def enabled(self, n: int) -> bool:
        return bool(self.reg(ENABLE) >> n & 1)

    def compare(self, n: int) -> int:
        """CMPA (even outputs) or CMPB (odd) of output n's generator."""
        return self.reg(gen_off(n // 2, G_CMPB if n % 2 else G_CMPA)) & 0xFFFF

    def load(self, n: int) -> int:
        return self.reg(gen_off(n // 2, G_LOAD)) & 0xFFFF

    def high_counts(self, n: int) -> Optional[int]:
        g = n // 2
        ctl = self.reg(gen_off(g, G_CTL))
        if not (self.enabled(n) and ctl & 1):
            return 0
        if ctl >> 1 & 1:
            return None  # count-up/down mode: not modelled
        gen = self.reg(gen_off(g, G_GENB if n % 2 else G_GENA))
        load = self.load(n)
        cmpa, cmpb = self.reg(gen_off(g, G_CMPA)) & 0xFFFF, self.reg(gen_off(g, G_CMPB)) & 0xFFFF
        # one period of the down counter: LOAD at count = load ... ZERO at count = 0; the
        # level set at each event holds until the next (count-down events in time order)
        events = [(load, gen >> 2 & 3)]  # ACTLOAD
        for cmp, shift in ((cmpa, 6), (cmpb, 10)):  # ACTCMPAD, ACTCMPBD
            if cmp <= load:  # at the same count as LOAD, the compare action wins (assumed)
                events.append((cmp, gen >> shift & 3))
        events.append((0, gen & 3))  # ACTZERO
        events.sort(key=lambda e: -e[0])  # stable: LOAD before a compare at the same count
        level, high = 0, 0
        for _ in range(2):  # the second period starts from the level the first left
            high = 0
            for i, (count, act) in enumerate(events):
                level = {0: level, 1: 1 - level, 2: 0, 3: 1}[act]
                nxt = events[i + 1][0] if i + 1 < len(events) else -1  # ZERO lasts one count
                high += level * (count - nxt)
        if self.reg(INVERT) >> n & 1:
            high = load + 1 - high
        return high

    def duty(self, n: int) -> Optional[float]:
        h = self.high_counts(n)
        return None if h is None else h / (self.load(n) + 1)
