"""WBRD controller: ESO, H-ADRC with barrier constraints and adaptive gains, PD/PID, hybrid pump supervisor."""
