"""WBRD camera node: marker-centroid joint angles (paper Algorithm 1 done right)."""
