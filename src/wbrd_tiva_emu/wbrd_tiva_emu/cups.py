"""The two suction cups behind the board: a pump driven on (PL0 rear, PL1 front high) pulls
its cup towards ``level_kpa`` below ambient with time constant ``tau_s``; off (or not
driven) it vents to 0 with the same constant: the first-order cup of the Python board core
(``wbrd_bridge.board.Board``'s defaults, from which the values are taken). The vacuum
sensors on AIN0 (rear) and AIN1 (front) read 0..3.3 V = 0..``full_scale_kpa`` (100 kPa,
firmware/README.md's wiring table) as 12-bit counts."""

from __future__ import annotations

import inspect
import math

from wbrd_bridge.board import Board

_DEFAULTS = inspect.signature(Board).parameters
FULL_SCALE_KPA = 100.0


class Cups:
    def __init__(self, chip, full_scale_kpa: float = FULL_SCALE_KPA):
        self.chip = chip
        self.level_kpa = float(_DEFAULTS["vacuum_level_kpa"].default)
        self.tau_s = float(_DEFAULTS["vacuum_tau_s"].default)
        self.full_scale_kpa = full_scale_kpa
        self.kpa = [0.0, 0.0]
        self._sense()

    def advance(self, dt: float) -> None:
        k = math.exp(-dt / self.tau_s)
        for i in range(2):
            target = self.level_kpa if self.chip.gpio["L"].driven(i) == 1 else 0.0
            self.kpa[i] = target + (self.kpa[i] - target) * k
        self._sense()

    def _sense(self) -> None:
        for i in range(2):
            self.chip.adc0.inputs[i] = round(min(max(self.kpa[i] / self.full_scale_kpa, 0.0), 1.0) * 4095)
