"""Pose estimation: an Unscented Kalman Filter over (x, y, theta), and two baselines.

Modes (``make_localizer``):

``ukf``
    :class:`UKFLocalizer`: the unscented Kalman filter of ``filterpy.kalman.UnscentedKalmanFilter``
    with ``MerweScaledSigmaPoints`` (alpha 1, beta 2, kappa 0: all weights non-negative but the
    zeroth covariance weight), angle-aware mean (circular mean of theta and of the bearing) and
    residual functions (wrapped to [-pi, pi)), and a state addition that wraps theta - written
    out on floats for this 3-state model (filterpy's general code cost about 0.15 ms a step; the
    tests compare both steps with filterpy's).

    *Predict* composes the estimate with the odometry ``(dx, dy, dtheta)`` (robot frame). The
    process noise is the walking model's own odometry noise
    (:meth:`kicksim.scenarios.walking.WalkParams.odometry_std`) evaluated on the measured
    odometry, times ``process_noise_scale``, plus a tiny floor (``process_floor_m`` and
    ``process_floor_deg`` per predict) that keeps the covariance positive definite while standing.
    Because the odometry's translation noise is isotropic in the robot frame it is the same in
    the field frame, so the additive Q is exact for it.

    *Update*: a frame's detections are associated and gated one by one under the frame's
    predicted estimate, then all accepted ones go into one update with the stacked measurement
    (r_1, b_1, r_2, b_2, ...) and block-diagonal noise (:meth:`UKFLocalizer.fuse`). Measurement
    noise: the perception model's range and bearing noise at the predicted range, times
    ``measurement_noise_scale``. For a linear model this is the same as one update per detection;
    for range and bearing it differs at second order in the sigma-point spread (tested close).

    *Data association and gating*: an identified goal post has one candidate; a goal post of
    known colour but unknown side has the two posts of that goal; a penalty cross or line
    intersection has every landmark of its kind. Each candidate's Mahalanobis distance
    ``d2 = y' S^-1 y`` is computed under the predicted pose with the linearised measurement
    (``S = H P H' + R``). The nearest candidate is used if ``d2`` is inside the chi-square gate
    (``gate_probability``, 2 dof); if another candidate is also inside the gate and within
    ``ambiguity_margin`` of it, the detection is ambiguous and dropped. With ``clutter_test`` it is
    also dropped when a false positive explains it better: ``P_detect * N(y; 0, S)`` below the
    perception's false-positive density of that kind (per m x rad of the view), both copied from
    the perception by :func:`localization_params_from`. Rejected detections
    (false positives, outliers) are counted, never used.

    *Recovery*: a single-hypothesis filter whose estimate is far off (an unlucky start, a wrong
    association) rejects most of the right detections. The filter counts its landmark detections
    in windows of ``recovery_window``; when at least ``recovery_reject_fraction`` of a window was
    rejected, the initial covariance is added to the covariance, so the gate opens again (a mild
    form of "sensor resetting"; counted in ``recoveries``).

    Numerical safety: the covariance is symmetrised after every step; if it stops being positive
    definite it is repaired (eigenvalues floored) before sigma points are drawn. With nothing
    seen the covariance simply grows with the odometry noise.

``oracle``
    The true pose (from ``true_pose_fn``) with zero covariance.

``fixed``
    The paper's simple model: the true pose plus a Gaussian error with standard deviations
    ``fixed_sigma_xy_m`` and ``fixed_sigma_theta_deg``; its covariance is that fixed diagonal, so
    ``belief().sigma_theta`` is ``fixed_sigma_theta_deg`` in radians (r_theta_sigma). The error
    has memory: an Ornstein-Uhlenbeck process per axis with correlation time
    ``fixed_correlation_s``, stepped exactly over the time between frames (each frame passes its
    time ``t_s``); 0 redraws it independently every frame. Normals come from ``rng``
    (:meth:`update`) or from the caller (:meth:`FixedNoiseLocalizer.update_with`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from operator import mul
from typing import Protocol

import numpy as np

from kicksim.core.belief import PoseBelief
from kicksim.core.field import Field
from kicksim.core.geometry import Pose2D, wrap_angle
from kicksim.errors import ConfigError
from kicksim.scenarios.perception import Detection, PerceptionParams
from kicksim.scenarios.walking import WalkParams
from kicksim.toolkit.pickling import reduce_dataclass
from kicksim.toolkit.schema import config_fields, did_you_mean, param, section_from

MODES = ("ukf", "oracle", "fixed")
_TWO_PI = 2.0 * math.pi


def clutter_density_of(perception: PerceptionParams) -> float:
    """False landmark detections of one kind per frame per (m x rad) of the view."""
    kinds = max(1, len(perception.landmark_kinds))
    span_r = max(1e-6, perception.line_max_range_m - perception.min_range_m)
    return (
        perception.landmark_false_positive_rate
        / kinds
        / (span_r * math.radians(perception.fov_deg))
    )


_DEFAULT_PERCEPTION = PerceptionParams()
_DEFAULT_WALK = WalkParams()  # defaults read from instances (a compiled class has no field values)


@dataclass(frozen=True)
class LocalizationParams:
    """Filter settings, including the filter's model of the odometry and sensor noise.

    The model fields (``odometry_*``, ``range_noise_*``, ``bearing_noise_deg``) default to the
    walking and perception defaults; :func:`localization_params_from` copies them from the
    simulated walk and perception so the filter is matched to the noise it faces. The fields made
    with :func:`~kicksim.toolkit.schema.param` are the keys of the ``[localization]`` config
    section (:data:`LOCALIZATION_SECTION`); the others are not configurable.
    """

    mode: str = param(
        "ukf",
        "pose estimate: ukf (filterpy UKF), oracle (true pose, zero covariance), fixed (true pose + fixed Gaussian error, the paper's r_theta_sigma)",
        choices=MODES,
    )
    init_sigma_xy_m: float = param(
        0.10,
        "initial position std (the start estimate is drawn with it)",
        "m",
        min=0.0,
        min_exclusive=True,
    )
    init_sigma_theta_deg: float = param(
        5.0, "initial heading std", "deg", min=0.0, min_exclusive=True
    )
    fixed_sigma_xy_m: float = param(0.15, "fixed mode: position error std", "m", min=0.0)
    fixed_sigma_theta_deg: float = param(
        10.0, "fixed mode: heading error std (r_theta_sigma)", "deg", min=0.0
    )
    fixed_correlation_s: float = param(
        4.0,
        "fixed mode: correlation time of the error (Ornstein-Uhlenbeck per axis; 0: redrawn independently every frame); default one head-scan period (perception.head_pan_period_s), see docs/localization.md",
        "s",
        min=0.0,
    )
    gate_probability: float = param(
        0.99, "chi-square gate of a detection (2 dof)", "", min=0.5, max=0.99999
    )
    ambiguity_margin: float = param(
        12.0,
        "drop an unidentified detection if a second landmark inside the gate is within this Mahalanobis d2 of the best (>= the gate value: only unique associations are used)",
        "",
        min=0.0,
    )
    process_noise_scale: float = param(
        1.0,
        "filter odometry noise / true odometry noise (std ratio)",
        "",
        min=0.0,
        min_exclusive=True,
    )
    measurement_noise_scale: float = param(
        1.0, "filter sensor noise / true sensor noise (std ratio)", "", min=0.0, min_exclusive=True
    )
    recovery_window: int = param(
        10, "landmark detections per recovery check (0: never recover)", "", min=0
    )
    recovery_reject_fraction: float = param(
        0.7,
        "if at least this fraction of a window's detections was rejected, add the initial covariance back (re-localize)",
        "",
        min=0.0,
        max=1.0,
    )
    process_floor_m: float = 1e-4
    process_floor_deg: float = 0.005
    # the filter's model of the walk and the sensors
    odometry_noise_rel: float = _DEFAULT_WALK.odometry_noise_rel
    odometry_turn_noise_rel: float = _DEFAULT_WALK.odometry_turn_noise_rel
    odometry_drift_deg: float = _DEFAULT_WALK.odometry_drift_deg
    odometry_stride_m: float = _DEFAULT_WALK.odometry_stride_m
    odometry_stride_turn_deg: float = _DEFAULT_WALK.odometry_stride_turn_deg
    range_noise_rel: float = _DEFAULT_PERCEPTION.range_noise_rel
    range_noise_min_m: float = _DEFAULT_PERCEPTION.range_noise_min_m
    bearing_noise_deg: float = _DEFAULT_PERCEPTION.bearing_noise_deg
    clutter_test: bool = param(
        True,
        "also reject a detection that is more likely a false positive (perception's rate) than the associated landmark",
        "",
    )
    clutter_density: float = clutter_density_of(_DEFAULT_PERCEPTION)
    detection_probability: float = 1.0 - _DEFAULT_PERCEPTION.landmark_miss_rate

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(
                f"localization mode must be one of {', '.join(MODES)}, not {self.mode!r}"
            )
        if not 0.0 < self.gate_probability < 1.0:
            raise ValueError("gate_probability must be in (0, 1)")
        if not self.fixed_correlation_s >= 0.0:
            raise ValueError("fixed_correlation_s must be >= 0")

    def walk_model(self) -> WalkParams:
        return WalkParams(
            odometry_noise_rel=self.odometry_noise_rel,
            odometry_turn_noise_rel=self.odometry_turn_noise_rel,
            odometry_drift_deg=self.odometry_drift_deg,
            odometry_stride_m=self.odometry_stride_m,
            odometry_stride_turn_deg=self.odometry_stride_turn_deg,
        )

    def to_params(self) -> dict:
        return asdict(self)

    def __reduce__(self):  # pickles compiled too (kicksim.toolkit.pickling)
        return reduce_dataclass(self)


LOCALIZATION_SECTION = section_from(
    LocalizationParams,
    doc="Pose estimation (kicksim.scenarios.localization). The filter's noise model is the walking and perception noise, scaled.",
    order=(
        "mode",
        "init_sigma_xy_m",
        "init_sigma_theta_deg",
        "fixed_sigma_xy_m",
        "fixed_sigma_theta_deg",
        "fixed_correlation_s",
        "gate_probability",
        "ambiguity_margin",
        "recovery_window",
        "recovery_reject_fraction",
        "clutter_test",
        "process_noise_scale",
        "measurement_noise_scale",
    ),
)


def localization_params_from(
    params: dict,
    walk: WalkParams | dict | None = None,
    perception: PerceptionParams | dict | None = None,
) -> LocalizationParams:
    """LocalizationParams from a validated ``[localization]`` table, matched to ``walk`` and
    ``perception`` (dataclasses or validated tables; None: their defaults)."""
    from kicksim.scenarios.perception import perception_params_from
    from kicksim.scenarios.walking import walk_params_from

    if isinstance(walk, dict):
        walk = walk_params_from(walk)
    if isinstance(perception, dict):
        perception = perception_params_from(perception)
    walk = walk or WalkParams()
    perception = perception or PerceptionParams()
    config = config_fields(LocalizationParams)
    kw: dict = {}
    for k, v in params.items():
        if k not in config:
            raise ConfigError(
                f"unknown key{did_you_mean(k, config)}; known keys here: "
                f"{', '.join(sorted(config))}",
                key=f"localization.{k}",
            )
        kw[k] = v
    for k in (
        "odometry_noise_rel",
        "odometry_turn_noise_rel",
        "odometry_drift_deg",
        "odometry_stride_m",
        "odometry_stride_turn_deg",
    ):
        kw[k] = getattr(walk, k)
    for k in ("range_noise_rel", "range_noise_min_m", "bearing_noise_deg"):
        kw[k] = getattr(perception, k)
    kw["clutter_density"] = clutter_density_of(perception)
    kw["detection_probability"] = 1.0 - perception.landmark_miss_rate
    return LocalizationParams(**kw)


class PoseReading(Protocol):
    """What the oracle and fixed localizers read the true pose from: ``x``, ``y``, ``theta``
    (a :class:`Pose2D`, or a mutable pose a scenario updates in place)."""

    @property
    def x(self) -> float: ...
    @property
    def y(self) -> float: ...
    @property
    def theta(self) -> float: ...


class Localizer(Protocol):
    def reset(self, pose: Pose2D, cov: np.ndarray) -> None: ...
    def predict(self, odometry: tuple[float, float, float]) -> None: ...
    def update(self, detections: list[Detection], t_s: float | None = None) -> None: ...
    def belief(self) -> PoseBelief: ...


# --- UKF helpers (angle-aware, plain floats: a 3-state filter is cheaper without arrays) -------


def _wrap(a: float) -> float:
    """An angle wrapped to [-pi, pi)."""
    return (a + math.pi) % _TWO_PI - math.pi


def _state_mean(sigmas: np.ndarray, wm: np.ndarray) -> np.ndarray:
    """Weighted mean of state sigma points (rows), theta as a circular mean."""
    x = np.empty(3)
    x[0] = wm @ sigmas[:, 0]
    x[1] = wm @ sigmas[:, 1]
    x[2] = math.atan2(wm @ np.sin(sigmas[:, 2]), wm @ np.cos(sigmas[:, 2]))
    return x


def _repair_psd(P: np.ndarray, floor: float = 1e-12) -> np.ndarray:
    P = 0.5 * (P + P.T)
    w, v = np.linalg.eigh(P)
    if w.min() > floor and np.all(np.isfinite(w)):
        return P
    w = np.maximum(w, floor)
    return (v * w) @ v.T


# Merwe's scaled sigma points: alpha 1, beta 2, kappa 0 (all mean weights non-negative; a small
# alpha gives large negative weights that break with wrapped angles)
_ALPHA, _BETA, _KAPPA = 1.0, 2.0, 0.0


def _merwe_weights(
    n: int, alpha: float, beta: float, kappa: float
) -> tuple[list[float], list[float], float]:
    """Mean and covariance weights of the 2n + 1 scaled sigma points and the factor ``n + lambda``
    (the points are x +- the columns of sqrt((n + lambda) P)), as filterpy's
    ``MerweScaledSigmaPoints`` computes them (van der Merwe 2004)."""
    lam = alpha**2 * (n + kappa) - n
    c = 0.5 / (n + lam)
    wm = [lam / (n + lam)] + [c] * (2 * n)
    wc = [lam / (n + lam) + (1.0 - alpha**2 + beta)] + [c] * (2 * n)
    return wm, wc, n + lam


def _chol3(P: list[list[float]]) -> tuple[float, ...] | None:
    """Lower Cholesky factor (l00, l10, l20, l11, l21, l22) of a symmetric 3x3, or None if it
    is not positive definite."""
    (a00, a01, a02), (_, a11, a12), (_, _, a22) = P
    if not a00 > 0.0:
        return None
    l00 = math.sqrt(a00)
    l10, l20 = a01 / l00, a02 / l00
    d = a11 - l10 * l10
    if not d > 0.0:
        return None
    l11 = math.sqrt(d)
    l21 = (a12 - l20 * l10) / l11
    d = a22 - l20 * l20 - l21 * l21
    if not d > 0.0:
        return None
    return l00, l10, l20, l11, l21, math.sqrt(d)


class UKFLocalizer:
    """Unscented Kalman filter over (x, y, theta): odometry prediction, gated landmark updates.

    The filter is filterpy's ``UnscentedKalmanFilter`` with ``MerweScaledSigmaPoints`` and the
    angle-aware means and residuals, written out on plain floats for this one 3-state model: a
    frame costs tens of microseconds instead of the hundreds that filterpy's general array code
    takes, all of a frame's detections go into one update, and filterpy (0.8 s to import) is not
    loaded. The tests check the weights, predict and update against filterpy's own.
    """

    def __init__(self, field: Field, params: LocalizationParams | None = None):
        # imported here so that listing experiment kinds (which imports the Sections) stays light
        from scipy.linalg.lapack import dposv

        self._posv = dposv
        self.field = field
        self.params = params or LocalizationParams()
        p = self.params
        self._walk_model = p.walk_model()
        self._wm, self._wc, spread2 = _merwe_weights(3, _ALPHA, _BETA, _KAPPA)
        self._wc_row = np.array(self._wc)
        self._spread = math.sqrt(spread2)
        # the chi-square quantile with 2 dof in closed form (its CDF is 1 - exp(-x / 2))
        self._gate = -2.0 * math.log1p(-p.gate_probability)
        self._sigma_b = math.radians(p.bearing_noise_deg) * p.measurement_noise_scale
        self._floor = (
            p.process_floor_m**2,
            p.process_floor_m**2,
            math.radians(p.process_floor_deg) ** 2,
        )
        lms = field.landmarks()
        self._by_name = {lm.name: [(lm.x, lm.y)] for lm in lms}
        self._by_kind: dict[str, list[tuple[float, float]]] = {}
        self._posts: dict[str, list[tuple[float, float]]] = {}
        for lm in lms:
            self._by_kind.setdefault(lm.kind, []).append((lm.x, lm.y))
            if lm.kind == "goal_post" and lm.goal is not None:  # posts always name their goal
                self._posts.setdefault(lm.goal, []).append((lm.x, lm.y))
        self._init_cov = np.diag(
            [p.init_sigma_xy_m**2, p.init_sigma_xy_m**2, math.radians(p.init_sigma_theta_deg) ** 2]
        )
        self.accepted = 0
        self.rejected = 0
        self.recoveries = 0
        self._window_n = 0
        self._window_rejected = 0
        self.reset(Pose2D(0.0, 0.0, 0.0), self._init_cov)

    def reset(self, pose: Pose2D, cov: np.ndarray) -> None:
        """Start from the estimate ``pose`` with covariance ``cov`` (3x3)."""
        cov = np.asarray(cov, dtype=float)
        if cov.shape != (3, 3):
            raise ValueError(f"cov must be 3x3, got shape {cov.shape}")
        self._x = (float(pose.x), float(pose.y), float(wrap_angle(pose.theta)))
        self._P = _repair_psd(cov.copy()).tolist()
        self.accepted = 0
        self.rejected = 0
        self.recoveries = 0
        self._window_n = 0
        self._window_rejected = 0

    @property
    def x(self) -> np.ndarray:
        """The state estimate (x, y, theta)."""
        return np.array(self._x)

    @property
    def P(self) -> np.ndarray:
        """The state covariance (3x3)."""
        return np.array(self._P)

    def _set_P(self, P) -> None:
        """Store a covariance, symmetrised."""
        P = np.asarray(P, dtype=float)
        self._P = (0.5 * (P + P.T)).tolist()

    # --- the unscented transform ----------------------------------------------------------
    def sigma_points(self) -> list[tuple[float, float, float]]:
        """The 7 sigma points of the current estimate, as filterpy's
        ``MerweScaledSigmaPoints.sigma_points`` draws them: x, x + the columns of
        ``sqrt((n + lambda) P)``, x - them (theta wrapped). A covariance that stopped being
        positive definite is repaired (eigenvalues floored) first."""
        L = _chol3(self._P)
        if L is None:
            self._P = _repair_psd(np.array(self._P)).tolist()
            L = _chol3(self._P)
            if L is None:  # the repair floors the eigenvalues above zero
                raise np.linalg.LinAlgError("state covariance not positive definite after repair")
        c = self._spread
        l00, l10, l20, l11, l21, l22 = (c * v for v in L)
        x0, x1, x2 = self._x
        pi = math.pi
        return [
            (x0, x1, x2),
            (x0 + l00, x1 + l10, (x2 + l20 + pi) % _TWO_PI - pi),
            (x0, x1 + l11, (x2 + l21 + pi) % _TWO_PI - pi),
            (x0, x1, (x2 + l22 + pi) % _TWO_PI - pi),
            (x0 - l00, x1 - l10, (x2 - l20 + pi) % _TWO_PI - pi),
            (x0, x1 - l11, (x2 - l21 + pi) % _TWO_PI - pi),
            (x0, x1, (x2 - l22 + pi) % _TWO_PI - pi),
        ]

    def predict(self, odometry: tuple[float, float, float]) -> None:
        """Move the estimate by the odometry (dx, dy, dtheta) measured in the robot frame."""
        dx, dy, dth = (float(v) for v in odometry)
        sd_xy, sd_th = self._walk_model.odometry_std(dx, dy, dth)
        k = self.params.process_noise_scale
        pi, cos, sin = math.pi, math.cos, math.sin
        cd, sd = cos(dth), sin(dth)
        F = []
        m0 = m1 = ss = cc = 0.0
        for w, (a, b, t) in zip(self._wm, self.sigma_points(), strict=True):
            c, s = cos(t), sin(t)
            fa, fb = a + c * dx - s * dy, b + s * dx + c * dy
            F.append((fa, fb, (t + dth + pi) % _TWO_PI - pi))
            m0 += w * fa
            m1 += w * fb
            ss += w * (s * cd + c * sd)  # sin(t + dth)
            cc += w * (c * cd - s * sd)  # cos(t + dth)
        m2 = math.atan2(ss, cc)
        p00 = p01 = p02 = p11 = p12 = p22 = 0.0
        for w, (a, b, t) in zip(self._wc, F, strict=True):
            d0, d1, d2 = a - m0, b - m1, (t - m2 + pi) % _TWO_PI - pi
            w0, w1 = w * d0, w * d1
            p00 += w0 * d0
            p01 += w0 * d1
            p02 += w0 * d2
            p11 += w1 * d1
            p12 += w1 * d2
            p22 += w * d2 * d2
        fl = self._floor
        q_xy = (k * sd_xy) ** 2
        self._x = (m0, m1, m2)
        self._P = [
            [p00 + (q_xy + fl[0]), p01, p02],
            [p01, p11 + (q_xy + fl[1]), p12],
            [p02, p12, p22 + ((k * sd_th) ** 2 + fl[2])],
        ]

    def fuse(self, landmarks: list[tuple[float, float]], z: list[tuple[float, float]]) -> None:
        """One unscented update with the stacked range/bearing measurements ``z`` (one
        (range, bearing) per landmark) of ``landmarks`` (field coordinates).

        The measurement vector is (r_1, b_1, r_2, b_2, ...), its noise block-diagonal (each
        detection's range and bearing noise, independent of the others): filterpy's
        ``update(z, R, hx)`` with an ``hx`` returning the stacked predictions. For a linear model
        this equals one update per detection; for range and bearing it differs from the
        sequential update at second order in the spread of the sigma points.
        """
        p = self.params
        pi, atan2, hypot, sin, cos = math.pi, math.atan2, math.hypot, math.sin, math.cos
        wm = self._wm
        x0, x1, x2 = self._x
        X = self.sigma_points()
        # rows: the residuals of the 7 sigma points from the mean, first the state's (x, y,
        # theta), then each measurement component's (r_1, b_1, r_2, b_2, ...)
        rows = [
            [a - x0 for a, _, _ in X],
            [b - x1 for _, b, _ in X],
            [(t - x2 + pi) % _TWO_PI - pi for _, _, t in X],
        ]
        y: list[float] = []  # the innovation
        var: list[float] = []  # the diagonal of R
        var_b = self._sigma_b * self._sigma_b
        for (lx, ly), (z_r, z_b) in zip(landmarks, z, strict=True):
            rs = [hypot(lx - a, ly - b) for a, b, _ in X]
            bs = [atan2(ly - b, lx - a) - t for a, b, t in X]
            zr = sum(map(mul, wm, rs))
            zb = atan2(sum(map(mul, wm, map(sin, bs))), sum(map(mul, wm, map(cos, bs))))
            rows.append([r - zr for r in rs])
            rows.append([(b - zb + pi) % _TWO_PI - pi for b in bs])
            y += (z_r - zr, (z_b - zb + pi) % _TWO_PI - pi)
            # measurement noise at the predicted range (the measured range would bias the
            # estimate towards short readings, which get smaller variances)
            s_r = (
                max(p.range_noise_min_m, p.range_noise_rel * hypot(lx - x0, ly - x1))
                * p.measurement_noise_scale
            )
            var += (s_r * s_r, var_b)
        # the joint covariance of (state, measurement) from the weighted residuals: its
        # measurement block plus R is S, its cross block Pxz; K = Pxz S^-1 and the update needs
        # only K Pxz' and K y, i.e. Pxz S^-1 [Pxz' | y]
        M = np.array(rows)
        C = (M * self._wc_row) @ M.T
        n = len(y)
        S = C[3:, 3:]
        S.flat[:: n + 1] += var
        rhs = np.empty((n, 4))
        rhs[:, :3] = C[3:, :3]
        rhs[:, 3] = y
        _, sol, info = self._posv(S, rhs)  # LAPACK's Cholesky solve (S is positive definite)
        if info != 0:
            raise np.linalg.LinAlgError(
                f"innovation covariance not positive definite (info {info})"
            )
        (a0, a1, a2, k0), (b0, b1, b2, k1), (c0, c1, c2, k2) = (C[:3, 3:] @ sol).tolist()
        self._x = (x0 + k0, x1 + k1, (x2 + k2 + pi) % _TWO_PI - pi)
        # P - K S K' = P - K Pxz', symmetrised
        (p00, p01, p02), (_, p11, p12), (_, _, p22) = self._P
        q01, q02, q12 = p01 - 0.5 * (a1 + b0), p02 - 0.5 * (a2 + c0), p12 - 0.5 * (b2 + c1)
        self._P = [[p00 - a0, q01, q02], [q01, p11 - b1, q12], [q02, q12, p22 - c2]]

    # --- data association -----------------------------------------------------------------
    def _candidates(self, det: Detection) -> list[tuple[float, float]]:
        if det.landmark is not None:
            return self._by_name.get(det.landmark, [])
        if det.kind == "goal_post":
            if det.goal is not None:
                return self._posts.get(det.goal, [])
            return self._by_kind.get("goal_post", [])
        return self._by_kind.get(det.kind, [])

    def _associate(self, det: Detection, var_r: float) -> tuple[float, float] | None:
        """The landmark ``det`` is associated with under the current estimate, or None.

        ``d2 = y' S^-1 y`` with the linearised measurement ``S = H P H' + R`` for each candidate,
        written out for the 2x2 case (``R = diag(var_r, var_b)``). A candidate whose range
        innovation alone puts it outside the gate is skipped before the rest is computed:
        ``d2 >= y_r^2 / S_rr`` and ``S_rr <= var_r + P_xx + P_yy``, so it could be neither the
        association nor a rival inside the gate.
        """
        x0, y0, th = self._x
        (p00, p01, p02), (_, p11, p12), (_, _, p22) = self._P
        var_b = self._sigma_b * self._sigma_b
        gate = self._gate
        range_bound = gate * (var_r + p00 + p11)
        zr, zb = det.range_m, det.bearing_rad
        pi, atan2, sqrt = math.pi, math.atan2, math.sqrt
        best = None
        best_d2 = second_d2 = math.inf
        best_det = 0.0
        for lx, ly in self._candidates(det):
            dx, dy = lx - x0, ly - y0
            q = dx * dx + dy * dy
            if q < 1e-8:
                continue
            r = sqrt(q)
            y1 = zr - r
            if y1 * y1 > range_bound:
                continue
            # H = [[a, b, 0], [c, d, -1]]
            a, b, c, d = -dx / r, -dy / r, dy / q, -dx / q
            pa = a * p00 + b * p01  # (H P)[0, :2]; (H P)[0, 2] = a p02 + b p12
            pb = a * p01 + b * p11
            s11 = a * pa + b * pb + var_r
            s12 = c * pa + d * pb - (a * p02 + b * p12)
            hc0 = c * p00 + d * p01 - p02
            hc1 = c * p01 + d * p11 - p12
            hc2 = c * p02 + d * p12 - p22
            s22 = c * hc0 + d * hc1 - hc2 + var_b
            y2 = (zb - (atan2(dy, dx) - th) + pi) % _TWO_PI - pi
            det_s = s11 * s22 - s12 * s12
            d2 = (s22 * y1 * y1 - 2.0 * s12 * y1 * y2 + s11 * y2 * y2) / det_s
            if d2 < best_d2:  # the first of equals wins
                second_d2, best_d2, best, best_det = best_d2, d2, (lx, ly), det_s
            elif d2 < second_d2:
                second_d2 = d2
        if best is None or best_d2 > gate:
            return None
        if second_d2 <= gate and second_d2 - best_d2 < self.params.ambiguity_margin:
            return None
        p = self.params
        if p.clutter_test and p.clutter_density > 0.0:
            like = math.exp(-0.5 * best_d2) / (2.0 * math.pi * math.sqrt(max(best_det, 1e-300)))
            if p.detection_probability * like < p.clutter_density:
                return None
        return best

    def update(self, detections: list[Detection], t_s: float | None = None) -> None:  # noqa: ARG002 (Localizer's signature; the UKF needs no frame time)
        """Fuse one frame's landmark detections (ball and robot detections are ignored) in one
        update. Each is associated and gated under the frame's predicted estimate; the accepted
        ones are stacked (:meth:`fuse`). ``t_s`` is not needed (the predict carries the time)."""
        p = self.params
        lms: list[tuple[float, float]] = []
        zs: list[tuple[float, float]] = []
        for det in detections:
            if det.kind in ("ball", "robot"):
                continue
            s_r = (
                max(p.range_noise_min_m, p.range_noise_rel * det.range_m)
                * p.measurement_noise_scale
            )
            lm = self._associate(det, s_r * s_r)
            if p.recovery_window:
                self._window_n += 1
                self._window_rejected += lm is None
                if self._window_n >= p.recovery_window:
                    if self._window_rejected >= p.recovery_reject_fraction * self._window_n:
                        self._set_P(np.array(self._P) + self._init_cov)
                        self.recoveries += 1
                    self._window_n = self._window_rejected = 0
            if lm is None:
                self.rejected += 1
                continue
            lms.append(lm)
            zs.append((det.range_m, det.bearing_rad))
        if lms:
            self.fuse(lms, zs)
            self.accepted += len(lms)

    def belief(self) -> PoseBelief:
        x0, x1, x2 = self._x
        return PoseBelief(x0, x1, _wrap(x2), np.array(self._P))


_ZERO_COV = np.zeros((3, 3))
_ZERO_COV.flags.writeable = False  # shared by every oracle belief (read-only)
_FIXED_BLOCK = 64  # fixed-mode errors drawn per block


class OracleLocalizer:
    """The true pose with zero covariance (baseline without localization error)."""

    def __init__(self, true_pose_fn: Callable[[], PoseReading]):
        self._true = true_pose_fn

    def reset(self, pose: Pose2D, cov: np.ndarray) -> None:
        pass

    def predict(self, odometry: tuple[float, float, float]) -> None:
        pass

    def update(self, detections: list[Detection], t_s: float | None = None) -> None:
        pass

    def belief(self) -> PoseBelief:
        t = self._true()
        return PoseBelief(t.x, t.y, wrap_angle(t.theta), _ZERO_COV)


class FixedNoiseLocalizer:
    """True pose plus a Gaussian error of fixed size (the paper's r_theta_sigma), with memory.

    With ``fixed_correlation_s`` = 0 the error is redrawn independently every frame. With a
    correlation time ``tau`` > 0 each axis follows an Ornstein-Uhlenbeck process whose stationary
    std is ``fixed_sigma_xy_m`` / ``fixed_sigma_theta_deg``, advanced by its exact discretisation
    over the true time ``dt`` since the previous frame: ``e <- rho e + sqrt(1 - rho^2) sd n`` with
    ``rho = exp(-dt / tau)`` and ``n`` standard normal, so the autocorrelation at lag ``s`` is
    ``exp(-s / tau)`` whatever the frame spacing. The first frame after :meth:`reset` draws from
    the stationary distribution. Frames must then say their time (``t_s``).
    """

    def __init__(
        self,
        true_pose_fn: Callable[[], PoseReading],
        params: LocalizationParams,
        rng: np.random.Generator,
    ):
        self._true = true_pose_fn
        self._rng = rng
        s_xy, s_th = params.fixed_sigma_xy_m, math.radians(params.fixed_sigma_theta_deg)
        self._sd = np.array([s_xy, s_xy, s_th])
        self._sdl = self._sd.tolist()
        self._cov = np.diag(self._sd**2)
        self._cov.flags.writeable = False  # shared by every belief (read-only)
        self._tau = float(params.fixed_correlation_s)
        self._t_last: float | None = None  # time of the last frame since reset (tau > 0)
        self._ou_steps: dict[float, tuple[float, float, float, float]] = {}  # dt -> _ou_step(dt)
        self._err: list[float] = [0.0, 0.0, 0.0]
        # per-frame errors are drawn in blocks of rows: the same numbers as one draw per frame,
        # as long as nothing else draws from the generator between frames (the episode draws
        # the initial estimate before reset, which draws singly and starts a new block)
        self._block: list[list[float]] = []
        self._k = 0
        self._draw_one()

    def _draw_one(self) -> None:
        self._err = (self._sd * self._rng.standard_normal(3)).tolist()
        self._block, self._k = [], 0

    def _normals(self) -> list[float]:
        k = self._k
        if k >= len(self._block):
            self._block = self._rng.standard_normal((_FIXED_BLOCK, 3)).tolist()
            k = 0
        self._k = k + 1
        return self._block[k]

    def reset(self, pose: Pose2D, cov: np.ndarray) -> None:  # noqa: ARG002 (Localizer's signature; the error is drawn anew)
        self._draw_one()
        self._t_last = None

    def update_with(self, n0: float, n1: float, n2: float, t_s: float | None = None) -> None:
        """A new frame at game time ``t_s`` whose error is advanced with the given standard
        normals (the game takes them from the frame-indexed localization stream): ``sd * n`` with
        no memory, else one Ornstein-Uhlenbeck step over the time since the previous frame."""
        sd = self._sdl
        if self._tau <= 0.0:
            self._err = [sd[0] * n0, sd[1] * n1, sd[2] * n2]
            return
        if t_s is None:
            raise ValueError(
                "FixedNoiseLocalizer with fixed_correlation_s > 0 needs each frame's "
                "time: update_with(n0, n1, n2, t_s)"
            )
        t_s = float(t_s)
        last = self._t_last
        if last is None:  # first frame since reset: the stationary distribution
            self._err = [sd[0] * n0, sd[1] * n1, sd[2] * n2]
        else:
            dt = t_s - last
            if dt < 0.0:
                raise ValueError(f"frame time went back from {last} s to {t_s} s")
            step = self._ou_steps.get(dt)
            if step is None:
                step = self._ou_step(dt)
            rho, q0, q1, q2 = step
            e = self._err
            self._err = [rho * e[0] + q0 * n0, rho * e[1] + q1 * n1, rho * e[2] + q2 * n2]
        self._t_last = t_s

    def _ou_step(self, dt: float) -> tuple[float, float, float, float]:
        """The Ornstein-Uhlenbeck step over ``dt``: ``rho`` and each axis's ``sqrt(1 - rho^2) sd``
        (the game's frames are a few distinct spacings, so each is computed once)."""
        rho = math.exp(-dt / self._tau)
        q = math.sqrt(max(0.0, 1.0 - rho * rho))
        sd = self._sdl
        step = (rho, q * sd[0], q * sd[1], q * sd[2])
        if len(self._ou_steps) < 256:
            self._ou_steps[dt] = step
        return step

    def predict(self, odometry: tuple[float, float, float]) -> None:
        pass

    def update(self, detections: list[Detection], t_s: float | None = None) -> None:  # noqa: ARG002 (Localizer's signature; the fixed error ignores detections)
        """A new frame at time ``t_s`` (needed when the error has memory), normals from ``rng``."""
        n = self._normals()
        if self._tau <= 0.0:
            sd = self._sdl
            self._err = [sd[0] * n[0], sd[1] * n[1], sd[2] * n[2]]
        else:
            self.update_with(n[0], n[1], n[2], t_s)

    def belief(self) -> PoseBelief:
        t = self._true()
        e = self._err
        return PoseBelief(
            t.x + e[0], t.y + e[1], (t.theta + e[2] + math.pi) % _TWO_PI - math.pi, self._cov
        )


def make_localizer(
    mode: str,
    field: Field,
    params: LocalizationParams | None,
    rng: np.random.Generator | None,
    true_pose_fn: Callable[[], PoseReading] | None = None,
) -> Localizer:
    """A localizer of ``mode`` ("ukf", "oracle" or "fixed").

    ``oracle`` and ``fixed`` need ``true_pose_fn`` (returns the current true pose); ``fixed``
    draws its errors from ``rng`` (pass ``streams.sensors``).
    """
    params = params or LocalizationParams()
    if mode == "ukf":
        return UKFLocalizer(field, params)
    if mode in ("oracle", "fixed"):
        if true_pose_fn is None:
            raise ValueError(f"localizer mode {mode!r} needs true_pose_fn")
        if mode == "oracle":
            return OracleLocalizer(true_pose_fn)
        if rng is None:
            raise ValueError("localizer mode 'fixed' needs rng")
        return FixedNoiseLocalizer(true_pose_fn, params, rng)
    raise ValueError(f"unknown localizer mode {mode!r}; known: {', '.join(MODES)}")


def nees(belief: PoseBelief, truth: Pose2D) -> float:
    """Normalised estimation error squared of a belief against the truth (3 dof)."""
    e = np.array([belief.x - truth.x, belief.y - truth.y, wrap_angle(belief.theta - truth.theta)])
    return float(e @ np.linalg.solve(belief.cov, e))
