"""What a robot believes: the observation types strategies decide on (never the truth)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kicksim.core.geometry import NATIVE as _NATIVE  # see there
from kicksim.core.geometry import Pose2D
from kicksim.toolkit.pickling import reduce_dataclass

_set = object.__setattr__


@dataclass(frozen=True, init=False)
class PoseBelief:
    """A pose estimate with its 3x3 covariance over (x [m], y [m], theta [rad])."""

    x: float
    y: float
    theta: float
    cov: np.ndarray  # default (None): zeros, in __init__

    def __init__(self, x: float, y: float, theta: float, cov: np.ndarray | None = None) -> None:
        if cov is None:
            cov = np.zeros((3, 3))
        if _NATIVE:
            self.x = x  # type: ignore[misc]
            self.y = y  # type: ignore[misc]
            self.theta = theta  # type: ignore[misc]
            self.cov = cov  # type: ignore[misc]
        else:
            _set(self, "x", x)
            _set(self, "y", y)
            _set(self, "theta", theta)
            _set(self, "cov", cov)

    @property
    def pose(self) -> Pose2D:
        return Pose2D(self.x, self.y, self.theta)

    @property
    def sigma_theta(self) -> float:
        """Standard deviation of the heading estimate (rad): r_theta_sigma of Algorithm 1."""
        return math.sqrt(max(0.0, float(self.cov[2, 2])))

    @property
    def sigma_xy(self) -> float:
        """Root of the mean position variance (m)."""
        return math.sqrt(max(0.0, 0.5 * float(self.cov[0, 0] + self.cov[1, 1])))

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


@dataclass(frozen=True)
class OpponentEstimate:
    """A remembered opponent: field position and when it was last seen (s, episode time)."""

    x: float
    y: float
    seen_at_s: float

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)
