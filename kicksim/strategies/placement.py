"""Final alignment: where the ball must lie, relative to the robot, before a kick is taken.

The kick engine accepts the ball anywhere inside its measured ball-placement envelope
(:mod:`kicksim.robot.envelope`, ``configs/kick_models/envelope.json``) around the nominal spot of
the kicking leg and heading (:func:`kicksim.robot.kick_config.default_ball_position`). A strategy
says how precisely it wants the ball placed (:class:`Placement`):

* ``envelope`` (the paper's game behaviour, Section II: "handle variance in the ball's starting
  position ... reduces the need to align carefully"): the ball *estimate* must lie inside the
  envelope's rectangle shrunk by ``margin_m`` on every side (a margin for the estimate's own
  error); the robot steps to the nearest such point.
* ``spot`` (the careful behaviour of the paper's Section IV): the estimate must lie within
  ``margin_m`` of one point, the nominal spot moved just far enough into the envelope to keep
  ``margin_m`` from its edges. The measured envelope's near edge lies only 5 mm behind the
  nominal spot (the toe stands there), so at 0 deg the point is 5 mm ahead of the spot. Why not
  farther in: a ball ahead of the spot is kicked shorter (the swing's forward bound; about 10% at
  2 cm), and in the passing challenge keeping two margins (the point 1.5 cm ahead) completed 0.58
  of 100 paired episodes against 0.79 with one margin and 0.81 at the spot itself, which missed
  7% of its kicks (4% with one margin; sigma_theta 10 deg, surrogate kicks, Wilson intervals
  0.48-0.67, 0.70-0.86, 0.72-0.87).

:class:`BallPlacement` answers, for a ball estimate in the robot frame, whether the placement
holds and, if not, the robot-frame displacement of the robot that would make it hold. Moving the
robot forward by ``dx`` moves the ball ``dx`` back in the robot frame. The episode executes that
displacement as fine walking steps (:meth:`kicksim.scenarios.walking.Walker.fine_step_xy`), each
taking a step period; the kick itself is then drawn at the ball's TRUE offset, so an estimate
that was wrong gives a worse kick or a miss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from kicksim.robot.envelope import BallEnvelope, nominal_spot, shipped_envelope, within
from kicksim.toolkit.pickling import reduce_dataclass

PLACEMENT_MODES = ("envelope", "spot")


@dataclass(frozen=True)
class Placement:
    """How precisely a strategy places the ball before kicking (see the module docstring)."""

    mode: str = "envelope"
    margin_m: float = 0.01

    def __post_init__(self):
        if self.mode not in PLACEMENT_MODES:
            raise ValueError(
                f"placement mode must be one of {', '.join(PLACEMENT_MODES)}, not {self.mode!r}"
            )
        if not (math.isfinite(self.margin_m) and self.margin_m >= 0.0):
            raise ValueError(f"placement margin must be finite and >= 0, got {self.margin_m!r}")

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


def _clamp_into(v: float, lo: float, hi: float) -> float:
    """v clamped to [lo, hi]; the middle of the two when the range is empty (lo > hi)."""
    if lo > hi:
        return 0.5 * (lo + hi)
    return lo if v < lo else (hi if v > hi else v)


class BallPlacement:
    """Placement checks against an envelope (default: the shipped one)."""

    def __init__(self, envelope: BallEnvelope | None = None):
        self.envelope = envelope if envelope is not None else shipped_envelope()
        self._bounds: dict[tuple[str, float], tuple[float, float, float, float]] = {}

    def legs_for(self, heading_rad: float) -> tuple[str, ...]:
        """The legs whose envelope holds this relative heading."""
        h = math.degrees(heading_rad)
        out = []
        for leg in ("left", "right"):
            if leg in self.envelope.legs:
                lo, hi = self.envelope.heading_range_deg(leg)
                if lo - 1e-6 <= h <= hi + 1e-6:
                    out.append(leg)
        return tuple(out)

    def bounds(self, leg: str, heading_rad: float) -> tuple[float, float, float, float]:
        """(dx_min, dx_max, dy_min, dy_max) of the allowed offsets from the nominal spot (m); NaN
        when the leg cannot kick this heading."""
        key = (leg, heading_rad)
        b = self._bounds.get(key)
        if b is None:
            b = self.envelope.bounds(leg, heading_rad)
            if len(self._bounds) > 4096:
                self._bounds.clear()
            self._bounds[key] = b
        return b

    def displacement(
        self, leg: str, heading_rad: float, ball_rel: tuple[float, float], placement: Placement
    ) -> tuple[float, float] | None:
        """The robot-frame displacement (dx, dy) of the robot that puts the ball estimate
        ``ball_rel`` where ``placement`` wants it for this leg and heading: (0, 0) when it is
        there already; None when the leg cannot kick the heading or the envelope shrunk by the
        margin is empty (then only the nominal spot itself will do: the displacement to it)."""
        sx, sy = nominal_spot(leg, heading_rad)
        ox, oy = ball_rel[0] - sx, ball_rel[1] - sy  # the ball's offset from the spot
        x0, x1, y0, y1 = self.bounds(leg, heading_rad)
        if math.isnan(x0):
            return None
        m = placement.margin_m
        if placement.mode == "spot":
            tx, ty = _clamp_into(0.0, x0 + m, x1 - m), _clamp_into(0.0, y0 + m, y1 - m)
            if math.hypot(ox - tx, oy - ty) <= m:
                return 0.0, 0.0
            return ox - tx, oy - ty
        # envelope: the nearest point of the rectangle shrunk by the margin (an axis too narrow
        # for the margin: its middle)
        tx, ty = _clamp_into(ox, x0 + m, x1 - m), _clamp_into(oy, y0 + m, y1 - m)
        return ox - tx, oy - ty

    def contains(self, leg: str, heading_rad: float, ball_rel: tuple[float, float]) -> bool:
        """Whether the ball at ``ball_rel`` (robot frame) lies inside the envelope (no margin)."""
        return within(self.bounds(leg, heading_rad), nominal_spot(leg, heading_rad), ball_rel)

    def best_leg(
        self,
        heading_rad: float,
        ball_rel: tuple[float, float],
        placement: Placement,
        preferred: str | None = None,
    ) -> tuple[str, tuple[float, float]] | None:
        """The leg needing the smallest displacement for this heading (``preferred`` when the
        command fixes it) and that displacement; None when no leg can kick the heading."""
        legs = (preferred,) if preferred is not None else self.legs_for(heading_rad)
        best = None
        for leg in legs:
            d = self.displacement(leg, heading_rad, ball_rel, placement)
            if d is None:
                continue
            n = math.hypot(*d)
            if best is None or n < best[0]:
                best = (n, leg, d)
        if best is None:
            return None
        return best[1], best[2]
