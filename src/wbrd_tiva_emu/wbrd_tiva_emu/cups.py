"""The two suction cups behind the board: a pump driven on (PL0 rear, PL1 front high) pulls
its cup towards the cup model's level below ambient with its time constant; off (or not
driven) it vents to 0 with the same constant: the first-order cup of the Python board core,
with its values (config/bridge.yaml, ``wbrd_board``: ``vacuum_model_kpa``,
``vacuum_model_tau``). The vacuum sensors on AIN0 (rear) and AIN1 (front) read
0..3.3 V = 0..``vacuum_full_scale_kpa`` as 12-bit counts (the firmware's wiring table)."""

from __future__ import annotations

import math

from wbrd_bridge.board import board_params
from wbrd_common import config as cfg


class Cups:
    def __init__(self, chip):
        self.chip = chip
        p = board_params()
        self.level_kpa = p["vacuum_level_kpa"]
        self.tau_s = p["vacuum_tau_s"]
        raw = cfg.load_param_file(cfg.config_dir() / "bridge.yaml", "wbrd_board")
        self.full_scale_kpa = float(raw["vacuum_full_scale_kpa"])
        self.kpa = [0.0, 0.0]
        self._dt = 0.0
        self._sense()

    def advance(self, dt: float) -> None:
        """``dt`` s more; the sensors are read at most once per 100 us of chip time."""
        self._dt += dt
        if self._dt < 1e-4:
            return
        k = math.exp(-self._dt / self.tau_s)
        self._dt = 0.0
        port = self.chip.gpio["L"]
        for i in range(2):
            target = self.level_kpa if port.driven(i) == 1 else 0.0
            self.kpa[i] = target + (self.kpa[i] - target) * k
        self._sense()

    def _sense(self) -> None:
        for i in range(2):
            self.chip.adc0.inputs[i] = round(min(max(self.kpa[i] / self.full_scale_kpa, 0.0), 1.0) * 4095)
