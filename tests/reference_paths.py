"""Reference paths for the avoidance tests, independent of the planner (closed forms)."""

from __future__ import annotations

import numpy as np


class Straight:
    """A straight reference path along +x from the origin."""

    def __init__(self, length: float = 2000.0):
        self.length = length

    def evaluate(self, s):
        s = np.asarray(s, float)
        return s, np.zeros_like(s), np.zeros_like(s), np.zeros_like(s)


class Arc:
    """A left-turning circular arc of radius R about (0, R), starting at the origin heading +x."""

    def __init__(self, R: float = 900.0, length: float = 2000.0):
        self.R = R
        self.length = length

    def evaluate(self, s):
        a = np.asarray(s, float) / self.R
        return self.R * np.sin(a), self.R * (1 - np.cos(a)), a, np.full_like(a, 1 / self.R)
