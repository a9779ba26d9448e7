"""WBRD lab: the controller loop driven offline (in-process runner, re-drive, Monte Carlo, tuning)."""
