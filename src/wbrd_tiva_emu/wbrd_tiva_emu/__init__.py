"""wbrd_tiva_emu: the board firmware's TM4C1294 image, executed.

(full docstring: see the end of this work)"""
