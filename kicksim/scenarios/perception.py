"""Simulated perception: landmark, ball and robot detections in the robot frame, with noise.

One call is one camera frame. A feature is *in view* when its bearing from the body lies within
half the camera's horizontal field of view of the head yaw, and its range within the limits of its
kind. Each feature in view is missed with the kind's miss rate; the rest are reported with range
noise ``N(0, max(range_noise_min_m, range_noise_rel * r))`` and bearing noise
``N(0, bearing_noise_deg)``. Bearings are reported relative to the body heading (the head yaw is
known from its joint encoder). On top, a Poisson number of false positives (mean: the false
positive rate per frame) appears at random ranges and bearings inside the view.

Identification: goal posts are told apart by goal colour always; left from right only when both
posts of that goal are seen in the same frame (``post_side_needs_both = true``), otherwise the
detection carries the goal but no landmark name. Penalty crosses and line intersections are never
identified (``landmark = None``): the filter associates them. Occlusion is not modelled.

Head: the head pans in a triangle wave between +-``head_pan_deg`` with period
``head_pan_period_s`` (0 amplitude: head fixed forward); a caller can pass ``head_yaw`` to look
elsewhere (at the ball, say).

Defaults: the 2010 Nao (V3.x) camera has a 58 deg diagonal, about 47.8 deg horizontal, field of view
(Aldebaran V3 documentation); ranges, noise and rates are round assumptions of the order reported
by 2010 SPL team reports (goal posts seen across the field, lines up to a few metres).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from kicksim.core.field import Field, Landmark
from kicksim.core.geometry import Pose2D, wrap_angle
from kicksim.toolkit.pickling import reduce_dataclass
from kicksim.toolkit.schema import param, params_from, section_from

_TWO_PI = 2.0 * math.pi
_BEHIND_HALF_FOV_MAX = math.radians(80.0)
"""Below this half field of view a landmark behind the camera cannot be in view (a 10 deg margin
over the 90 deg the test stands for, far beyond any rounding of the bearing)."""

LANDMARK_KINDS = ("goal_post", "penalty_cross", "corner_L", "junction_T", "cross_X")


@dataclass(frozen=True)
class PerceptionParams:
    """Camera, head, range limits, noise and error rates (config units).

    Each field is also a key of the ``[perception]`` config section (:data:`PERCEPTION_SECTION`,
    made from these fields)."""

    fov_deg: float = param(47.8, "camera horizontal field of view", "deg", min=1.0, max=360.0)
    head_pan_deg: float = param(
        60.0, "head scan amplitude (0: head fixed forward)", "deg", min=0.0, max=120.0
    )
    head_pan_period_s: float = param(
        4.0, "period of one head scan", "s", min=0.0, min_exclusive=True
    )
    min_range_m: float = param(0.2, "landmarks closer than this are not seen", "m", min=0.0)
    goal_post_max_range_m: float = param(6.0, "goal posts seen up to this range", "m", min=0.0)
    line_max_range_m: float = param(
        3.0, "penalty crosses and line intersections seen up to this range", "m", min=0.0
    )
    ball_max_range_m: float = param(3.5, "ball seen up to this range", "m", min=0.0)
    robot_max_range_m: float = param(3.0, "robots seen up to this range", "m", min=0.0)
    range_noise_rel: float = param(
        0.10, "range noise std relative to the range", "", min=0.0, max=1.0
    )
    range_noise_min_m: float = param(
        0.03, "range noise std floor", "m", min=0.0, min_exclusive=True
    )
    bearing_noise_deg: float = param(
        3.0, "bearing noise std", "deg", min=0.0, min_exclusive=True, max=45.0
    )
    landmark_miss_rate: float = param(
        0.3, "probability a landmark in view is not detected", "", min=0.0, max=1.0
    )
    landmark_false_positive_rate: float = param(
        0.05, "mean false landmark detections per frame", "", min=0.0, max=10.0
    )
    ball_miss_rate: float = param(
        0.1, "probability the ball in view is not detected", "", min=0.0, max=1.0
    )
    ball_false_positive_rate: float = param(
        0.01, "mean false ball detections per frame", "", min=0.0, max=10.0
    )
    robot_miss_rate: float = param(
        0.2, "probability a robot in view is not detected", "", min=0.0, max=1.0
    )
    robot_false_positive_rate: float = param(
        0.02, "mean false robot detections per frame", "", min=0.0, max=10.0
    )
    landmark_kinds: tuple[str, ...] = param(
        LANDMARK_KINDS, "landmark kinds the vision reports", "", choices=LANDMARK_KINDS
    )
    post_side_needs_both: bool = param(
        True, "tell left from right post only when both posts of a goal are in view"
    )

    def __post_init__(self) -> None:
        if not isinstance(self.landmark_kinds, tuple):
            raise TypeError(
                "PerceptionParams.landmark_kinds must be a tuple (perception_params_from "
                "converts a config list)"
            )
        for k in self.landmark_kinds:
            if k not in LANDMARK_KINDS:
                raise ValueError(f"unknown landmark kind {k!r}; known: {', '.join(LANDMARK_KINDS)}")
        for name in ("landmark_miss_rate", "ball_miss_rate", "robot_miss_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"PerceptionParams.{name} must be in [0, 1]")
        if not 0.0 < self.fov_deg <= 360.0:
            raise ValueError("PerceptionParams.fov_deg must be in (0, 360]")

    @property
    def bearing_sigma_rad(self) -> float:
        return math.radians(self.bearing_noise_deg)

    def range_sigma(self, r: float) -> float:
        """Range noise std (m) at range ``r``."""
        return max(self.range_noise_min_m, self.range_noise_rel * r)

    def head_yaw(self, t: float) -> float:
        """Head yaw (rad, relative to the body) of the scan at time ``t``."""
        a = math.radians(self.head_pan_deg)
        if a == 0.0 or self.head_pan_period_s <= 0.0:
            return 0.0
        ph = (t / self.head_pan_period_s) % 1.0
        # triangle wave 0 -> +a -> -a -> 0
        tri = 4.0 * ph if ph < 0.25 else (2.0 - 4.0 * ph if ph < 0.75 else 4.0 * ph - 4.0)
        return a * tri

    def to_params(self) -> dict:
        d = asdict(self)
        d["landmark_kinds"] = list(self.landmark_kinds)
        return d

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


PERCEPTION_SECTION = section_from(
    PerceptionParams,
    doc="Camera, head, range limits, noise and error rates (kicksim.scenarios.perception.PerceptionParams).",
)


def perception_params_from(params: dict) -> PerceptionParams:
    """PerceptionParams from a validated ``[perception]`` table (missing keys take the defaults;
    a key that is not a perception key is a ConfigError naming it)."""
    return params_from(PerceptionParams, params, section="perception")


@dataclass(frozen=True)
class Detection:
    """One observation in the robot (body) frame."""

    kind: str  # a landmark kind ("goal_post", ...), "ball" or "robot"
    range_m: float
    bearing_rad: float
    landmark: str | None = None  # landmark name when identified, else None
    goal: str | None = None  # "opponent"/"own" for goal posts (told apart by colour)

    def local_xy(self) -> tuple[float, float]:
        """The detection as a point in the robot frame."""
        return self.range_m * math.cos(self.bearing_rad), self.range_m * math.sin(self.bearing_rad)

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


class GeneratorDraws:
    """Scalar draws straight from a ``numpy.random.Generator``, one call per number, in the
    order asked for: ``normal()``, ``uniform()`` and ``poisson(lam)`` are the generator's own
    ``standard_normal``, ``random`` and ``poisson`` (bound methods, no extra call layer)."""

    __slots__ = ("rng", "normal", "uniform", "poisson")

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.normal = rng.standard_normal
        self.uniform = rng.random
        self.poisson = rng.poisson

    def normal3(self) -> tuple[float, float, float]:
        n = self.rng.standard_normal(3)
        return float(n[0]), float(n[1]), float(n[2])


class BufferedDraws:
    """Scalar draws from a ``numpy.random.Generator`` taken in blocks (the episode loop's fast path).

    Standard normals and uniforms on [0, 1) come from their own blocks of ``block`` numbers, each
    refilled from the generator when used up, so the numbers depend only on the generator's seed
    and the order of the calls (same seed, same numbers). Poisson counts are drawn by inversion
    from one uniform (exact for any rate).
    """

    __slots__ = ("rng", "block", "_n", "_i", "_u", "_j")

    def __init__(self, rng: np.random.Generator, block: int = 256):
        self.rng = rng
        self.block = int(block)
        self._n: list[float] = []
        self._i = 0
        self._u: list[float] = []
        self._j = 0

    def normal(self) -> float:
        i = self._i
        if i >= len(self._n):
            self._n = self.rng.standard_normal(self.block).tolist()
            i = 0
        self._i = i + 1
        return self._n[i]

    def normal3(self) -> tuple[float, float, float]:
        """Three standard normals (the next three of :meth:`normal`)."""
        i = self._i
        n = self._n
        if i + 3 > len(n):
            return self.normal(), self.normal(), self.normal()
        self._i = i + 3
        return n[i], n[i + 1], n[i + 2]

    def uniform(self) -> float:
        j = self._j
        if j >= len(self._u):
            self._u = self.rng.random(self.block).tolist()
            j = 0
        self._j = j + 1
        return self._u[j]

    def poisson(self, lam: float) -> int:
        if lam <= 0.0:
            return 0
        return _poisson_inversion(self.uniform(), lam)


class FrameDraws:
    """Scalar draws indexed by a frame number (the game's per-frame noise), cheap per frame.

    Each frame has ``normals`` standard normals and ``uniforms`` uniforms of its own, taken in the
    order asked for; they are drawn for ``block`` frames at a time from a
    :class:`kicksim.toolkit.seeding.FrameStream` (block ``b`` of lane ``lane`` at counter
    ``(0, b, lane, 0)``), so frame ``k``'s numbers depend only on the stream, the lane and ``k``,
    never on what earlier frames drew. A frame that asks for more numbers than its slots (a
    rare false positive) takes the rest from its own overflow sequence (counter
    ``(0, k, lane, 1)``). Poisson counts are drawn by inversion from one uniform, as in
    :class:`BufferedDraws`. :meth:`at` selects the frame and returns the object.
    """

    __slots__ = (
        "_fs",
        "_lane",
        "_nn",
        "_nu",
        "_block",
        "_first",
        "_N",
        "_U",
        "_n",
        "_u",
        "_i",
        "_j",
        "_frame",
        "_ovf",
    )

    def __init__(self, frames, lane: int, normals: int, uniforms: int, block: int = 64):
        self._fs = frames
        self._lane = int(lane)
        self._nn, self._nu = int(normals), int(uniforms)
        self._block = int(block)
        self._first = -(1 << 62)  # the first frame of the block held (none yet)
        self._N: list = []
        self._U: list = []
        self._n: list = []
        self._u: list = []
        self._i = self._j = 0
        self._frame = -1
        self._ovf = -1

    def at(self, frame: int) -> FrameDraws:
        frame = int(frame)
        r = frame - self._first
        if not 0 <= r < self._block:  # a frame of another block: draw that block
            r = self._load_block(frame)
        self._n = self._N[r]
        self._u = self._U[r]
        self._i = self._j = 0
        self._frame = frame
        return self

    def _load_block(self, frame: int) -> int:
        """Draw the block holding ``frame``; returns the frame's row in it."""
        block = self._block
        b, r = divmod(frame, block)
        rng = self._fs.at(b, self._lane).rng
        self._N = rng.standard_normal((block, self._nn)).tolist() if self._nn else [[]] * block
        self._U = rng.random((block, self._nu)).tolist() if self._nu else [[]] * block
        self._first = b * block
        return r

    def _overflow(self):
        if self._ovf != self._frame:
            self._fs.at(self._frame, self._lane, 1)
            self._ovf = self._frame
        return self._fs.rng

    def normal(self) -> float:
        i = self._i
        if i < len(self._n):
            self._i = i + 1
            return self._n[i]
        return float(self._overflow().standard_normal())

    def normal3(self) -> tuple[float, float, float]:
        i = self._i
        n = self._n
        if i + 3 <= len(n):
            self._i = i + 3
            return n[i], n[i + 1], n[i + 2]
        return self.normal(), self.normal(), self.normal()

    def uniform(self) -> float:
        j = self._j
        if j < len(self._u):
            self._j = j + 1
            return self._u[j]
        return float(self._overflow().random())

    def poisson(self, lam: float) -> int:
        if lam <= 0.0:
            return 0
        return _poisson_inversion(self.uniform(), lam)


def _poisson_inversion(u: float, lam: float) -> int:
    """The Poisson(lam) count whose CDF first exceeds the uniform ``u``."""
    p = math.exp(-lam)
    k, cdf = 0, p
    while u >= cdf and k < 10_000:
        k += 1
        p *= lam / k
        cdf += p
        if p == 0.0:  # the tail underflowed: u sits in the last representable bin
            break
    return k


def as_draws(rng) -> GeneratorDraws | BufferedDraws | FrameDraws:
    """``rng`` as a draws object (a Generator is wrapped, draws objects pass through)."""
    if isinstance(rng, GeneratorDraws | BufferedDraws | FrameDraws):
        return rng
    return GeneratorDraws(rng)


class Perception:
    """Detections from the true pose (the only place perception sees the truth)."""

    def __init__(self, field: Field, params: PerceptionParams | None = None):
        self.field = field
        self.params = params or PerceptionParams()
        p = self.params
        self._landmarks: list[Landmark] = [
            lm for lm in field.landmarks() if lm.kind in p.landmark_kinds
        ]
        self._xy = np.array([[lm.x, lm.y] for lm in self._landmarks]).reshape(-1, 2)
        self._max_r = np.array(
            [
                p.goal_post_max_range_m if lm.kind == "goal_post" else p.line_max_range_m
                for lm in self._landmarks
            ]
        )
        self._half_fov = math.radians(p.fov_deg) / 2.0
        self._sig_b = p.bearing_sigma_rad
        # the per-frame detectors' parameters as plain floats (read every frame)
        self._ball_max_r = p.ball_max_range_m
        self._robot_max_r = p.robot_max_range_m
        self._ball_miss = p.ball_miss_rate
        self._robot_miss = p.robot_miss_rate
        self._range_min, self._range_rel = p.range_noise_min_m, p.range_noise_rel
        self._ball_fp = p.ball_false_positive_rate
        self._robot_fp = p.robot_false_positive_rate
        # (x, y, max range, landmark, goal of a goal post else None) for landmarks()
        self._landmark_ranges = [
            (lm.x, lm.y, mr, lm, lm.goal if lm.kind == "goal_post" else None)
            for lm, mr in zip(self._landmarks, self._max_r.tolist(), strict=True)
        ]

    def _head(self, t: float, head_yaw: float | None) -> float:
        return self.params.head_yaw(t) if head_yaw is None else float(head_yaw)

    def in_view(
        self,
        true_pose: Pose2D,
        head: float,
        wx: float,
        wy: float,
        max_range: float,
        min_range: float = 0.0,
    ) -> tuple[bool, float, float]:
        """(visible, range, body bearing) of a world point."""
        dx, dy = wx - true_pose.x, wy - true_pose.y
        r = math.hypot(dx, dy)
        b = wrap_angle(math.atan2(dy, dx) - true_pose.theta)
        half = math.radians(self.params.fov_deg) / 2.0
        ok = min_range <= r <= max_range and abs(wrap_angle(b - head)) <= half
        return ok, r, b

    def _false(self, head: float, max_range: float, rate: float, rng) -> list[tuple[float, float]]:
        if rate <= 0.0:
            return []
        k = int(rng.poisson(rate))
        half = math.radians(self.params.fov_deg) / 2.0
        out = []
        for _ in range(k):
            r = float(rng.uniform(self.params.min_range_m, max(self.params.min_range_m, max_range)))
            b = wrap_angle(head + float(rng.uniform(-half, half)))
            out.append((r, b))
        return out

    def landmarks(
        self, true_pose: Pose2D, t: float, rng: np.random.Generator, head_yaw: float | None = None
    ) -> list[Detection]:
        """Landmark detections of one frame at time ``t``."""
        p = self.params
        head = self._head(t, head_yaw)
        seen: list[tuple[Landmark, float, float]] = []
        posts_in_view: dict[str, int] = {}
        # in_view() written out over the landmark list (the same arithmetic, so the same
        # detections), the bearing only for landmarks within range
        x, y, th = true_pose.x, true_pose.y, true_pose.theta
        lo, half, pi = p.min_range_m, self._half_fov, math.pi
        hypot, atan2 = math.hypot, math.atan2
        # a landmark behind the camera (more than 90 deg off its axis) is out of a view narrower
        # than that whatever its range: skipped before the range and bearing are computed
        behind_check = half < _BEHIND_HALF_FOV_MAX
        cx, cy = math.cos(th + head), math.sin(th + head)
        for lx, ly, mr, lm, goal in self._landmark_ranges:
            dx, dy = lx - x, ly - y
            if behind_check and dx * cx + dy * cy < 0.0:
                continue
            r = hypot(dx, dy)
            if not lo <= r <= mr:
                continue
            b = (atan2(dy, dx) - th + pi) % _TWO_PI - pi
            if abs((b - head + pi) % _TWO_PI - pi) > half:
                continue
            if goal is not None:  # a goal post
                posts_in_view[goal] = posts_in_view.get(goal, 0) + 1
            seen.append((lm, r, b))
        out: list[Detection] = []
        if seen:
            # one uniform per landmark in view (missed below the miss rate), then two normals per
            # detection: drawn as arrays, the same numbers as one call each in this order
            miss = p.landmark_miss_rate
            seen = [
                v for v, u in zip(seen, rng.random(len(seen)).tolist(), strict=True) if not u < miss
            ]
            noise = rng.standard_normal(2 * len(seen)).tolist() if seen else []
            r_min, r_rel, s_b = p.range_noise_min_m, p.range_noise_rel, self._sig_b
            for k, (lm, r, b) in enumerate(seen):
                rn = max(0.01, r + max(r_min, r_rel * r) * noise[2 * k])
                bn = (b + s_b * noise[2 * k + 1] + pi) % _TWO_PI - pi
                if lm.kind == "goal_post":
                    identified = (
                        not p.post_side_needs_both or posts_in_view.get(lm.goal or "", 0) >= 2
                    )
                    out.append(
                        Detection("goal_post", rn, bn, lm.name if identified else None, lm.goal)
                    )
                else:
                    out.append(Detection(lm.kind, rn, bn))
        if p.landmark_kinds:
            for r, b in self._false(head, p.line_max_range_m, p.landmark_false_positive_rate, rng):
                kind = p.landmark_kinds[int(rng.integers(len(p.landmark_kinds)))]
                goal = ("opponent", "own")[int(rng.integers(2))] if kind == "goal_post" else None
                out.append(Detection(kind, r, b, None, goal))
        return out

    def ball(
        self, true_pose: Pose2D, ball_xy, t: float, rng, head_yaw: float | None = None
    ) -> Detection | None:
        """The ball detection of one frame, or None (not in view, missed).

        A false ball is reported only when the real one is not detected. ``rng``: a numpy
        Generator or a draws object (:class:`BufferedDraws`).
        """
        head = self._head(t, head_yaw)
        rb = self.ball_rb(
            true_pose.x,
            true_pose.y,
            true_pose.theta,
            float(ball_xy[0]),
            float(ball_xy[1]),
            head,
            as_draws(rng),
        )
        return None if rb is None else Detection("ball", rb[0], rb[1])

    def ball_rb(
        self, x: float, y: float, th: float, bx: float, by: float, head: float, draws
    ) -> tuple[float, float] | None:
        """:meth:`ball` on plain floats (true pose, true ball, head yaw): (range, bearing) or None."""
        dx, dy = bx - x, by - y
        r = math.hypot(dx, dy)
        if r <= self._ball_max_r:
            b = (math.atan2(dy, dx) - th + math.pi) % _TWO_PI - math.pi
            if abs((b - head + math.pi) % _TWO_PI - math.pi) <= self._half_fov:
                if draws.uniform() >= self._ball_miss:
                    return (
                        max(0.01, r + max(self._range_min, self._range_rel * r) * draws.normal()),
                        (b + self._sig_b * draws.normal() + math.pi) % _TWO_PI - math.pi,
                    )
        rate = self._ball_fp
        if rate > 0.0:
            k = draws.poisson(rate)
            if k:
                false = self._false_rb(head, self._ball_max_r, k, draws)
                return false[0]
        return None

    def robots(
        self,
        true_pose: Pose2D,
        robots_xy: list[tuple[float, float]],
        t: float,
        rng,
        head_yaw: float | None = None,
    ) -> list[Detection]:
        """Robot detections of one frame (no team colour: every robot given is an opponent)."""
        head = self._head(t, head_yaw)
        return [
            Detection("robot", r, b)
            for r, b in self.robots_rb(
                true_pose.x, true_pose.y, true_pose.theta, robots_xy, head, as_draws(rng)
            )
        ]

    def robots_rb(
        self, x: float, y: float, th: float, robots_xy, head: float, draws
    ) -> list[tuple[float, float]]:
        """:meth:`robots` on plain floats: (range, bearing) of each detection."""
        out = []
        max_r, half = self._robot_max_r, self._half_fov
        for ox, oy in robots_xy:
            dx, dy = ox - x, oy - y
            r = math.hypot(dx, dy)
            if r > max_r:
                continue
            b = (math.atan2(dy, dx) - th + math.pi) % _TWO_PI - math.pi
            if (
                abs((b - head + math.pi) % _TWO_PI - math.pi) <= half
                and draws.uniform() >= self._robot_miss
            ):
                out.append(
                    (
                        max(0.01, r + max(self._range_min, self._range_rel * r) * draws.normal()),
                        (b + self._sig_b * draws.normal() + math.pi) % _TWO_PI - math.pi,
                    )
                )
        rate = self._robot_fp
        if rate > 0.0:
            k = draws.poisson(rate)
            if k:
                out.extend(self._false_rb(head, max_r, k, draws))
        return out

    def _false_rb(self, head: float, max_range: float, k: int, draws) -> list[tuple[float, float]]:
        """``k`` false positives at uniform ranges and bearings inside the view."""
        lo = self.params.min_range_m
        hi = max(lo, max_range)
        half = self._half_fov
        out = []
        for _ in range(k):
            r = lo + (hi - lo) * draws.uniform()
            b = (head + half * (2.0 * draws.uniform() - 1.0) + math.pi) % _TWO_PI - math.pi
            out.append((r, b))
        return out
