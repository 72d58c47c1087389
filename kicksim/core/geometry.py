"""Planar geometry in the field frame (origin at the centre, x to the opponent goal, y left).

SI units: metres and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np

from kicksim.toolkit.pickling import reduce_dataclass


def wrap_angle(a):
    """Wrap an angle (float, or array of angles) to [-pi, pi)."""
    if isinstance(a, float | int):  # fast path for scalars (np.float64 is a float)
        return (float(a) + math.pi) % (2.0 * math.pi) - math.pi
    if np.ndim(a) == 0:
        return (float(a) + math.pi) % (2.0 * math.pi) - math.pi
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def angle_diff(a, b):
    """Smallest signed difference a - b, wrapped to [-pi, pi)."""
    return wrap_angle(a - b)


#: This module runs compiled by mypyc (kicksim/compiled.py; compiled modules load all or none).
#: Compiled, the per-frame frozen dataclasses (here, in core.belief and in strategies.actions)
#: set their fields directly in their own __init__: a native slot write, where the
#: dataclass-generated __init__ of a frozen class costs about 15 times as much. Interpreted, a
#: frozen dataclass refuses that, so they go through object.__setattr__ as the generated
#: __init__ does. Either way the instances stay frozen. Their defaults are their __init__'s (the
#: field declarations carry none, unless an interpreted subclass's generated __init__ needs it).
NATIVE: Final = not __file__.endswith(".py")
_set = object.__setattr__


@dataclass(frozen=True, init=False)
class Pose2D:
    """A pose in the plane: position (m) and heading (rad)."""

    x: float
    y: float
    theta: float

    def __init__(self, x: float, y: float, theta: float) -> None:
        if NATIVE:
            self.x = x  # type: ignore[misc]
            self.y = y  # type: ignore[misc]
            self.theta = theta  # type: ignore[misc]
        else:
            _set(self, "x", x)
            _set(self, "y", y)
            _set(self, "theta", theta)

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.theta])

    def to_world(self, px: float, py: float) -> tuple[float, float]:
        """Point given in this pose's frame, expressed in the world frame."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return self.x + c * px - s * py, self.y + s * px + c * py

    def to_local(self, wx: float, wy: float) -> tuple[float, float]:
        """World point expressed in this pose's frame."""
        dx, dy = wx - self.x, wy - self.y
        c, s = math.cos(self.theta), math.sin(self.theta)
        return c * dx + s * dy, -s * dx + c * dy

    def bearing_to(self, wx: float, wy: float) -> float:
        """Bearing (rad, relative to the heading) of a world point."""
        return wrap_angle(math.atan2(wy - self.y, wx - self.x) - self.theta)

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)
