"""What a strategy sees (:class:`Observation`) and what it answers (the actions), once per
control cycle. Re-exported by :mod:`kicksim.strategies.base`, the strategy interface.

They live in a module of their own because the episodes build one observation and one action
per camera frame: this module is compiled with the game loop (kicksim/compiled.py), the
strategies that use it are not.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from mypy_extensions import mypyc_attr

from kicksim.core.belief import OpponentEstimate, PoseBelief
from kicksim.core.geometry import NATIVE as _NATIVE  # see there
from kicksim.core.geometry import Pose2D
from kicksim.outcome.base import KickCommand
from kicksim.toolkit.pickling import reduce_dataclass

_set = object.__setattr__


# other scenarios extend the observation in interpreted code (DribblingObservation)
@mypyc_attr(allow_interpreted_subclasses=True)
@dataclass(frozen=True, init=False)
class Observation:
    """What a strategy sees in one control cycle (field frame, beliefs only).

    ``ball_xy`` is the robot's estimate of the ball's field position (None: not known);
    ``opponents`` the remembered opponents with the time each was last seen.
    """

    t_s: float
    robot: PoseBelief
    ball_xy: tuple[float, float] | None
    # the default stays declared here: an interpreted subclass's generated __init__ reads it
    opponents: tuple[OpponentEstimate, ...] = ()

    def __init__(
        self,
        t_s: float,
        robot: PoseBelief,
        ball_xy: tuple[float, float] | None,
        opponents: tuple[OpponentEstimate, ...] = (),
    ) -> None:
        if _NATIVE:
            self.t_s = t_s  # type: ignore[misc]
            self.robot = robot  # type: ignore[misc]
            self.ball_xy = ball_xy  # type: ignore[misc]
            self.opponents = opponents  # type: ignore[misc]
        else:
            _set(self, "t_s", t_s)
            _set(self, "robot", robot)
            _set(self, "ball_xy", ball_xy)
            _set(self, "opponents", opponents)

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


# --- actions ---------------------------------------------------------------------------------
@dataclass(frozen=True, init=False)
class Approach:
    """Walk to ``target`` (a pose in the robot's belief frame)."""

    target: Pose2D
    reason: str

    def __init__(self, target: Pose2D, reason: str = "") -> None:
        if _NATIVE:
            self.target = target  # type: ignore[misc]
            self.reason = reason  # type: ignore[misc]
        else:
            _set(self, "target", target)
            _set(self, "reason", reason)

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


@dataclass(frozen=True, init=False)
class Circle:
    """Circle the ball at ``radius_m``, facing it, until the robot->ball direction is ``target_heading_rad``."""

    ball_xy: tuple[float, float]
    radius_m: float
    target_heading_rad: float
    reason: str

    def __init__(
        self,
        ball_xy: tuple[float, float],
        radius_m: float,
        target_heading_rad: float,
        reason: str = "",
    ) -> None:
        if _NATIVE:
            self.ball_xy = ball_xy  # type: ignore[misc]
            self.radius_m = radius_m  # type: ignore[misc]
            self.target_heading_rad = target_heading_rad  # type: ignore[misc]
            self.reason = reason  # type: ignore[misc]
        else:
            _set(self, "ball_xy", ball_xy)
            _set(self, "radius_m", radius_m)
            _set(self, "target_heading_rad", target_heading_rad)
            _set(self, "reason", reason)

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


@dataclass(frozen=True)
class Kick:
    """Execute a kick. ``name`` is the kick list entry; ``decision`` what led to it (if any)."""

    command: KickCommand
    name: str
    reason: str = ""
    decision: Any = None

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


@dataclass(frozen=True, init=False)
class Step:
    """Fine alignment before a kick: move the robot by ``(dx_m, dy_m)`` in its own frame (x
    forward, y left) and turn by ``dtheta_rad``. The episode takes one fine step towards it per
    control cycle, within the walk's fine-step limits, each taking the fine-step period
    (:meth:`kicksim.scenarios.walking.Walker.fine_step_xy`)."""

    dx_m: float
    dy_m: float
    dtheta_rad: float
    reason: str

    def __init__(self, dx_m: float, dy_m: float, dtheta_rad: float = 0.0, reason: str = "") -> None:
        if _NATIVE:
            self.dx_m = dx_m  # type: ignore[misc]
            self.dy_m = dy_m  # type: ignore[misc]
            self.dtheta_rad = dtheta_rad  # type: ignore[misc]
            self.reason = reason  # type: ignore[misc]
        else:
            _set(self, "dx_m", dx_m)
            _set(self, "dy_m", dy_m)
            _set(self, "dtheta_rad", dtheta_rad)
            _set(self, "reason", reason)

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


@dataclass(frozen=True)
class Wait:
    """Stand still this cycle."""

    reason: str = ""

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


Action = Approach | Circle | Step | Kick | Wait
