"""WBRD bridge: RS-232 protocol to the TI TIVA TM4C1294 board (PWM + direction, vacuum pumps)."""
