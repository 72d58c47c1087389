"""The kick region of the paper's Section III (Table II, Fig. 3): where a kick may end.

Pure float geometry (no numpy) so that Algorithm 1 can test 11 kicks x 2 landing points many
thousands of times a second. Field frame: origin at the centre, x towards the target (opponent)
goal, y left; SI units inside (m, rad). Config files use the keys of :data:`CONFIG_KEYS` (m, deg,
s), converted by :meth:`RegionParams.from_config`.

How each rule of the paper is read here (the paper gives words and a figure, no formulas or
numbers; the defaults below are our choices, documented in ``docs/game_strategy.md``):

* **Edge buffer** (m): a band of this width inside each side line is invalid:
  valid needs ``|y| <= half_width - edge_buffer``.
* **Post angle** (deg): the funnel stem. Two lines start at the goal posts (post centres, on the
  goal line) and open back into the field at ``post_angle`` to the x axis; valid needs
  ``|y| <= post_y + (goal_line_x - x) * tan(post_angle)``. The region therefore narrows towards the
  target goal and keeps the ball out of the corners.
* **Opening angle** (deg): "always kick forwards at a minimum of the given angle": the direction
  from the ball to the landing point must rise at least ``opening_angle`` above the line through
  the ball parallel to the goal line, i.e. ``dx >= |dy| tan(opening_angle)``.
* **Inside post buffer** (m): "minimum distance inside each goal post that the robot should aim":
  the large gap kick aims this far inside the inner edge of the near post when no opponent stands
  between the posts. (It is an aiming margin; the margin for heading error is r_theta_sigma.)
* **Goal**: a landing point is *in the goal* when the straight path from the ball crosses the goal
  line with the whole ball between the posts (``|y| <= post_inner_y - ball_radius``) and the
  landing point is past the line. Such a point is valid (the net stops the ball) although it
  lies off the field.
* **Shooting radius** (m): with the ball within this distance of the centre of the target goal
  line, only kicks into the goal are valid (Fig. 3b).
* **Own goal radius** (m): no kick may end within this distance of the centre of the own goal
  line (never across the face of the own goal).
* **Corner behaviour** (Fig. 3c): with the ball less than ``corner_zone_depth`` from the target
  goal line and outside the funnel, an extra area in front of the goal
  (``goal_line_x - corner_area_depth <= x <= goal_line_x``, ``|y| <= corner_area_half_width``)
  becomes valid and the opening angle does not apply to it, so the robot can centre the ball.
* **Opponents** (Section III-B): everything behind an opponent as seen from the ball (the cone of
  its disc of radius ``opponent_radius``) and up to ``opponent_front_buffer`` (0.20 m) in front of
  it is invalid. Opponents count while remembered, ``opponent_memory`` (6 s) after last seen.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, NamedTuple

from kicksim.core.field import Field
from kicksim.toolkit.pickling import reduce_dataclass
from kicksim.toolkit.schema import config_fields, param

_new = tuple.__new__  # builds a NamedTuple without its Python-level __new__

# Reasons a landing point (or a kick) is invalid, in the order they are checked.
SHOOTING_RADIUS = "shooting_radius"
OUT_OF_REGION = "out_of_region"  # beyond the field's lines (and not into the goal)
EDGE_BUFFER = "edge_buffer"
POST_ANGLE = "post_angle"  # outside the funnel that narrows towards the goal
OPENING_ANGLE = "opening_angle"
OWN_GOAL = "own_goal"
OPPONENT = "opponent"
KICK_ENGINE_LIMIT = "kick_engine_limit"  # a heading the kick engine cannot realise (gap kicks)

REASONS = (
    SHOOTING_RADIUS,
    OUT_OF_REGION,
    EDGE_BUFFER,
    POST_ANGLE,
    OPENING_ANGLE,
    OWN_GOAL,
    OPPONENT,
    KICK_ENGINE_LIMIT,
)


@dataclass(frozen=True)
class RegionParams:
    """Table II's six parameters plus the opponent shadow and the corner area, in SI units.

    Defaults are ours (the paper publishes none): see the module docstring. Each field is a key
    of the ``[region]`` config section in config units (m, deg, s; the key names its unit): the
    section (``kicksim.kinds.game.REGION_SECTION``) is made from these fields, and
    ``configs/region/paper_default.toml`` is checked equal to it by the test suite.
    """

    edge_buffer_m: float = param(
        0.30,
        "Table II edge buffer: invalid band inside each side line",
        "m",
        min=0.0,
        max=2.0,
        from_config=float,
    )
    post_angle_rad: float = param(
        30.0,
        "Table II post angle: funnel lines from the posts open back into the field at this angle to the x axis",
        "deg",
        min=0.0,
        max=89.0,
        key="post_angle_deg",
        from_config=math.radians,
    )
    opening_angle_rad: float = param(
        30.0,
        "Table II opening angle: a kick must rise at least this much above the goal-line direction",
        "deg",
        min=0.0,
        max=89.0,
        key="opening_angle_deg",
        from_config=math.radians,
    )
    inside_post_buffer_m: float = param(
        0.10,
        "Table II inside post buffer: the large gap kick aims this far inside the near post when no opponent is between the posts",
        "m",
        min=0.0,
        max=0.7,
        from_config=float,
    )
    shooting_radius_m: float = param(
        1.20,
        "Table II shooting radius: ball this close to the target goal centre -> only kicks into the goal",
        "m",
        min=0.0,
        max=8.0,
        from_config=float,
    )
    own_goal_radius_m: float = param(
        1.00,
        "Table II own goal radius: no kick may end this close to the own goal centre",
        "m",
        min=0.0,
        max=8.0,
        from_config=float,
    )
    opponent_front_buffer_m: float = param(
        0.20,
        "invalid distance in front of an opponent (paper: 20 cm)",
        "m",
        min=0.0,
        max=2.0,
        from_config=float,
    )
    opponent_memory_s: float = param(
        6.0,
        "opponents count this long after last seen (paper: 6 s)",
        "s",
        min=0.0,
        max=600.0,
        from_config=float,
    )
    opponent_radius_m: float = param(
        0.15, "half the width an opponent blocks", "m", min=0.0, max=1.0, from_config=float
    )
    corner_behaviour: bool = param(
        True, "Fig. 3(c): from the corners an area in front of the goal is valid", from_config=bool
    )
    corner_zone_depth_m: float = param(
        1.00,
        "ball this close to the target end line and outside the funnel is in a corner",
        "m",
        min=0.0,
        max=6.0,
        from_config=float,
    )
    corner_area_depth_m: float = param(
        1.00,
        "depth of the extra corner area in front of the goal line",
        "m",
        min=0.0,
        max=6.0,
        from_config=float,
    )
    corner_area_half_width_m: float = param(
        0.70, "half width of the extra corner area", "m", min=0.0, max=2.0, from_config=float
    )

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if isinstance(value, float) and (value < 0 or not math.isfinite(value)):
                raise ValueError(
                    f"region parameter {name} must be a finite number >= 0, got {value}"
                )
        if self.post_angle_rad >= math.pi / 2:
            raise ValueError("post angle must be below 90 deg")
        if self.opening_angle_rad >= math.pi / 2:
            raise ValueError("opening angle must be below 90 deg")

    @classmethod
    def from_config(cls, cfg: dict[str, Any]) -> RegionParams:
        """Build from config keys in m/deg/s (see :data:`CONFIG_KEYS`); unknown keys are an error."""
        kw = {}
        for key, value in cfg.items():
            if key not in CONFIG_KEYS:
                raise KeyError(f"unknown region key {key!r}; known: {', '.join(CONFIG_KEYS)}")
            attr, conv = CONFIG_KEYS[key]
            kw[attr] = conv(value)
        return cls(**kw)

    def to_config(self) -> dict[str, Any]:
        """The config-unit view (inverse of :meth:`from_config`)."""
        out = {}
        for key, (attr, _) in CONFIG_KEYS.items():
            v = getattr(self, attr)
            out[key] = math.degrees(v) if key.endswith("_deg") else v
        return out

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


CONFIG_KEYS: dict[str, tuple[str, Callable[[Any], Any]]] = {
    key: (name, cf.from_config or float) for key, (name, cf) in config_fields(RegionParams).items()
}
"""Config key (unit in the name) -> RegionParams attribute (SI) and its conversion (made from
RegionParams' fields)."""


class Gaps(NamedTuple):
    """Gaps between the goal posts and an opponent standing between them, seen from the ball.

    Bearings are world angles (rad) from the ball. ``opponent_bearing`` is None when no opponent
    stands between the posts; then ``large_heading`` aims inside the near post and
    ``small_heading`` at the centre of the goal, and ``small_gap`` is 0.
    """

    left_post_bearing: float
    right_post_bearing: float
    opponent_bearing: float | None
    large_gap: float
    small_gap: float
    large_heading: float
    small_heading: float
    large_side: str  # "left" or "right": side of the goal the large gap kick aims at


@dataclass(frozen=True)
class KickRegion:
    """The region rules bound to one field; ``check(...)`` is the paper's check_kick_region."""

    params: RegionParams = field(default_factory=RegionParams)
    field: Field = field(default_factory=Field)
    # constants of the rules, made from params and field in __post_init__ (typed here; not
    # arguments, not compared, not in the repr)
    _hl: float = dataclasses.field(init=False, repr=False, compare=False)
    _hw: float = dataclasses.field(init=False, repr=False, compare=False)
    _goal_x: float = dataclasses.field(init=False, repr=False, compare=False)
    _goal_reach_x: float = dataclasses.field(init=False, repr=False, compare=False)
    _mouth_y: float = dataclasses.field(init=False, repr=False, compare=False)
    _aim_y: float = dataclasses.field(init=False, repr=False, compare=False)
    _post_y: float = dataclasses.field(init=False, repr=False, compare=False)
    _post_x: float = dataclasses.field(init=False, repr=False, compare=False)
    _post_inner_y: float = dataclasses.field(init=False, repr=False, compare=False)
    _edge_y: float = dataclasses.field(init=False, repr=False, compare=False)
    _tan_post: float = dataclasses.field(init=False, repr=False, compare=False)
    _tan_open: float = dataclasses.field(init=False, repr=False, compare=False)
    _shoot_r2: float = dataclasses.field(init=False, repr=False, compare=False)
    _own_r2: float = dataclasses.field(init=False, repr=False, compare=False)

    def __post_init__(self):
        f, p = self.field, self.params
        # Precomputed constants, stored with object.__setattr__ on the frozen dataclass.
        c = {
            "_hl": f.half_length,
            "_hw": f.half_width,
            "_goal_x": f.half_length,  # goal line (line centre)
            "_goal_reach_x": f.outer_half_length + f.spec.ball_radius_m,  # whole ball over the line
            "_mouth_y": max(0.0, f.post_inner_y - f.spec.ball_radius_m),
            "_aim_y": max(0.0, f.post_inner_y - p.inside_post_buffer_m),
            "_post_y": f.post_centre_y,
            "_post_x": f.post_x,
            "_post_inner_y": f.post_inner_y,
            "_edge_y": f.half_width - p.edge_buffer_m,
            "_tan_post": math.tan(p.post_angle_rad),
            "_tan_open": math.tan(p.opening_angle_rad),
            "_shoot_r2": p.shooting_radius_m**2,
            "_own_r2": p.own_goal_radius_m**2,
        }
        for k, v in c.items():
            object.__setattr__(self, k, v)

    @property
    def goal_reach_x(self) -> float:
        """x beyond which the whole ball is over the target goal line (the line's outer edge
        plus a ball radius): a landing point short of it is not a goal."""
        return self._goal_reach_x

    # --- zones of the ball ---
    def in_shooting_radius(self, bx: float, by: float) -> bool:
        dx = bx - self._goal_x
        return dx * dx + by * by <= self._shoot_r2

    def funnel_half_width(self, x: float) -> float:
        """|y| limit of the post-angle funnel at x (before the edge buffer)."""
        return self._post_y + (self._goal_x - x) * self._tan_post

    def in_corner(self, bx: float, by: float) -> bool:
        """Ball close to the target end line and outside the funnel (Fig. 3c)."""
        p = self.params
        return (
            p.corner_behaviour
            and bx >= self._goal_x - p.corner_zone_depth_m
            and abs(by) > self.funnel_half_width(bx)
        )

    def in_corner_area(self, px: float, py: float) -> bool:
        p = self.params
        return (
            self._goal_x - p.corner_area_depth_m <= px <= self._goal_x
            and abs(py) <= p.corner_area_half_width_m
        )

    def enters_goal(self, bx: float, by: float, px: float, py: float) -> bool:
        """The straight path from the ball to P crosses the target goal line between the posts."""
        if px < self._goal_reach_x:
            return False
        gx = self._goal_x
        if bx >= gx:
            return abs(by) <= self._mouth_y
        t = (gx - bx) / (px - bx)
        return abs(by + t * (py - by)) <= self._mouth_y

    # --- the check ---
    def check(self, bx: float, by: float, px: float, py: float, opponents=()) -> str | None:
        """Why a ball kicked from (bx, by) may not end at (px, py), or None when it may.

        ``opponents`` is a sequence of (x, y) of the opponents that currently count (remembered
        within ``opponent_memory``; see :meth:`active_opponents`).
        """
        return self.check_from(
            bx, by, px, py, opponents, self.in_shooting_radius(bx, by), self.in_corner(bx, by)
        )

    def check_from(
        self, bx: float, by: float, px: float, py: float, opponents, shooting: bool, corner: bool
    ) -> str | None:
        """:meth:`check` with the ball's zones given (``in_shooting_radius``, ``in_corner``), for
        callers that check many landing points from one ball position."""
        if px < self._goal_reach_x or not self.enters_goal(bx, by, px, py):  # not into the goal
            if shooting:
                return SHOOTING_RADIUS
            ay = abs(py)
            if px > self._goal_x or px < -self._hl or ay > self._hw:
                return OUT_OF_REGION
            if ay > self._edge_y:
                return EDGE_BUFFER
            if not (corner and self.in_corner_area(px, py)):
                if ay > self._post_y + (self._goal_x - px) * self._tan_post:
                    return POST_ANGLE
                dx = px - bx
                if dx < abs(py - by) * self._tan_open:
                    return OPENING_ANGLE
            ox = px + self._hl
            if ox * ox + py * py <= self._own_r2:
                return OWN_GOAL
        if opponents and self.shadowed(bx, by, px, py, opponents):
            return OPPONENT
        return None

    def arc_reason(
        self,
        bx: float,
        by: float,
        d: float,
        w: float,
        r: float,
        opponents=(),
        include_ends: bool = False,
    ) -> str | None:
        """Why some landing point ``d`` from the ball at a heading within ``(w - r, w + r)`` is
        invalid, or None when all are (``include_ends``: the two ends ``w +- r`` too).

        Exact, not sampled: every boundary of the region (lines, circles, rays, opponent cones)
        meets the circle of radius ``d`` around the ball at angles computed in closed form; the
        validity is constant between consecutive crossings, so one check per piece decides.
        A kick valid for some ``r`` is therefore valid for every smaller ``r``.
        """
        offs = []
        for phi in self._crossings(bx, by, d, opponents):
            delta = (phi - w + math.pi) % (2.0 * math.pi) - math.pi
            if -r < delta < r:
                offs.append(delta)
        offs.sort()
        edges = [-r, *offs, r]
        probes = [0.5 * (edges[i] + edges[i + 1]) for i in range(len(edges) - 1)]
        if include_ends:
            probes = [-r, r, *probes]
        cos, sin, check = math.cos, math.sin, self.check_from
        shooting, corner = self.in_shooting_radius(bx, by), self.in_corner(bx, by)
        for delta in probes:
            a = w + delta
            why = check(bx, by, bx + d * cos(a), by + d * sin(a), opponents, shooting, corner)
            if why is not None:
                return why
        return None

    def _crossings(self, bx: float, by: float, d: float, opponents) -> list[float]:
        """Angles (world, rad) at which the circle of radius d around the ball meets a boundary."""
        out: list[float] = []
        if d <= 0.0:
            return out
        p = self.params
        acos, asin, atan2 = math.acos, math.asin, math.atan2
        for c in (
            self._goal_x,
            -self._hl,
            self._goal_reach_x,
            self._goal_x - p.corner_area_depth_m,
        ):
            q = (c - bx) / d
            if -1.0 <= q <= 1.0:
                a = acos(q)
                out += (a, -a)
        hwc = p.corner_area_half_width_m
        for c in (self._hw, -self._hw, self._edge_y, -self._edge_y, hwc, -hwc):
            q = (c - by) / d
            if -1.0 <= q <= 1.0:
                a = asin(q)
                out += (a, math.pi - a)
        # funnel lines: T x + s y = post_y + T goal_x, for s = +1 (left) and -1 (right)
        tp = self._tan_post
        k = self._post_y + tp * self._goal_x
        rn = math.hypot(tp, 1.0)
        for sgn in (1.0, -1.0):
            q = (k - (tp * bx + sgn * by)) / (d * rn)
            if -1.0 <= q <= 1.0:
                alpha = atan2(sgn, tp)
                a = acos(q)
                out += (alpha + a, alpha - a)
        # opening-angle rays and the rays through the edges of the goal mouth
        half_open = 0.5 * math.pi - p.opening_angle_rad
        out += (half_open, -half_open)
        out += (
            atan2(self._mouth_y - by, self._goal_x - bx),
            atan2(-self._mouth_y - by, self._goal_x - bx),
        )
        # own-goal circle
        dx, dy = -self._hl - bx, -by
        dd = math.hypot(dx, dy)
        r0 = p.own_goal_radius_m
        if dd > 0.0 and r0 > 0.0:
            q = (d * d + dd * dd - r0 * r0) / (2.0 * d * dd)
            if -1.0 <= q <= 1.0:
                alpha = atan2(dy, dx)
                a = acos(q)
                out += (alpha + a, alpha - a)
        # opponent cones
        ro = p.opponent_radius_m
        for ox, oy in opponents:
            do = math.hypot(ox - bx, oy - by)
            if do <= 1e-9:
                continue
            alpha = atan2(oy - by, ox - bx)
            half = asin(ro / do) if do > ro else 0.5 * math.pi
            out += (alpha + half, alpha - half)
        return out

    def shadowed(self, bx: float, by: float, px: float, py: float, opponents) -> bool:
        """P lies behind an opponent, or less than the front buffer before it, seen from the ball."""
        r = self.params.opponent_radius_m
        buf = self.params.opponent_front_buffer_m
        dpx, dpy = px - bx, py - by
        dp = math.hypot(dpx, dpy)
        for ox, oy in opponents:
            dox, doy = ox - bx, oy - by
            do = math.hypot(dox, doy)
            if do <= 1e-9 or dp < do - buf:
                continue
            dot = dox * dpx + doy * dpy
            if do <= r:  # the ball touches the opponent: its whole half-plane is blocked
                if dot > 0.0:
                    return True
                continue
            cos_half = math.sqrt(1.0 - (r / do) ** 2)
            if dot > cos_half * do * dp:
                return True
        return False

    def active_opponents(self, opponents, t_s: float) -> list[tuple[float, float]]:
        """(x, y) of remembered opponents (OpponentEstimate-like) seen within the memory time."""
        mem = self.params.opponent_memory_s
        return [(o.x, o.y) for o in opponents if t_s - o.seen_at_s <= mem]

    # --- gaps around the keeper (Section III-B) ---
    def gaps(self, bx: float, by: float, opponents=()) -> Gaps:
        """Bearings to both posts and to an opponent between them; the two gap-kick headings.

        The opponent considered is the one between the posts (by bearing, and in front of the
        ball) nearest to the centre of the goal. The gap between an opponent and a post is the
        angle between their bearings; each gap kick aims at the middle of its gap. A tie goes to
        the left.
        """
        px = self._post_x
        py = self._post_y
        bl = math.atan2(py - by, px - bx)
        br = math.atan2(-py - by, px - bx)
        centre = math.atan2(-by, self._goal_x - bx)
        best = None
        best_d2 = math.inf
        for ox, oy in opponents:
            if ox <= bx:
                continue
            bo = math.atan2(oy - by, ox - bx)
            if br < bo < bl:
                d2 = (ox - self._goal_x) ** 2 + oy * oy
                if d2 < best_d2:
                    best, best_d2 = bo, d2
        if best is None:
            side = 1.0 if by >= 0.0 else -1.0
            aim = math.atan2(side * self._aim_y - by, self._goal_x - bx)
            return _new(
                Gaps, (bl, br, None, bl - br, 0.0, aim, centre, "left" if side > 0 else "right")
            )
        gap_l = bl - best
        gap_r = best - br
        mid_l = 0.5 * (bl + best)
        mid_r = 0.5 * (best + br)
        if gap_l >= gap_r:
            return _new(Gaps, (bl, br, best, gap_l, gap_r, mid_l, mid_r, "left"))
        return _new(Gaps, (bl, br, best, gap_r, gap_l, mid_r, mid_l, "right"))

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)
