"""WBRD pybullet twin: plant, pumps, contact sensing, DC motors, marker camera, lock-step sim node."""
