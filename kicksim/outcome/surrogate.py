"""A conditional empirical kick outcome model: physics kicks on a grid of conditions, resampled.

Design (see docs/calibration.md):

- The condition of a kick is ``(commanded distance, commanded heading, perception noise)``. The model
  holds, for every node of a Cartesian grid of conditions (e.g. 7 distances 0.5-3.5 m x 5 headings
  -30..30 deg x 3 noise levels), the physics kicks run there (e.g. 20): achieved distance, achieved
  heading, whether the ball moved, whether the robot fell, kick duration.
- **At a grid node** a draw is one stored kick of that node, chosen uniformly: distance, heading,
  miss and fall come together from one physics kick (their joint distribution is the physics').
- **Between nodes** (and for the one-kick path too) the condition has 8 neighbouring nodes with
  multilinear weights (in ln distance, heading and noise). An *anchor* node is drawn with
  probability equal to its weight and one of its kicks is drawn: that kick decides miss, fall and
  duration (so those rates interpolate linearly), and gives the quantile ranks ``(q_d, q_h)`` of its
  distance ratio ``ln(d / d_node)`` and heading error among the anchor's moved kicks. The result
  is the weighted mean of the neighbours' empirical quantile functions at those ranks (quantile-wise
  interpolation, the Wasserstein mean of the neighbouring distributions; the anchor's rank pair
  carries the distance-heading dependence). At a node this returns the stored kick exactly.
- Conditions outside the grid are clamped to it (the model does not extrapolate; a command beyond
  the longest trained distance saturates like the engine's clamped interpolation time).
- A miss leaves the ball where that stored physics miss left it.

Sampling is vectorised numpy: :meth:`SurrogateKickModel.sample_batch` draws millions of kicks per
second; :meth:`SurrogateKickModel.sample` draws one as a KickResult. The model lives in
``configs/kick_models/<surface>.json`` (written by ``kicksim fit-kick-model --surface NAME``).
"""

from __future__ import annotations

import bisect
import json
import math
from pathlib import Path

import numpy as np

from kicksim.errors import ConfigError
from kicksim.outcome.base import (
    INTERPOLATION_TIME_MAX_S,
    INTERPOLATION_TIME_MIN_S,
    KickCommand,
    KickContext,
    KickResult,
    distance_for,
)

FORMAT_VERSION = 4


def model_path_for(surface: str) -> Path:
    from kicksim.paths import config_dir

    return config_dir() / "kick_models" / f"{surface}.json"


def _wrap_deg(x):
    return (np.asarray(x, dtype=float) + 180.0) % 360.0 - 180.0


def _axis_position(x: np.ndarray, axis: np.ndarray):
    """Lower node index and fraction of x on a sorted axis (clamped to its ends)."""
    if len(axis) == 1:
        return np.zeros(x.shape, dtype=np.int64), np.zeros(x.shape)
    xc = np.clip(x, axis[0], axis[-1])
    i = np.clip(np.searchsorted(axis, xc, side="right") - 1, 0, len(axis) - 2)
    t = (xc - axis[i]) / (axis[i + 1] - axis[i])
    return i, t


def _scalar_position(x: float, axis: list[float]) -> tuple[int, float]:
    """:func:`_axis_position` for one value, on a plain list."""
    n = len(axis)
    if n == 1:
        return 0, 0.0
    x = min(max(x, axis[0]), axis[-1])
    i = min(max(bisect.bisect_right(axis, x) - 1, 0), n - 2)
    return i, (x - axis[i]) / (axis[i + 1] - axis[i])


def _scalar_quantile(sorted_values: list[float], m: int, q: float) -> float:
    """:meth:`SurrogateKickModel._quantile` for one node and rank."""
    pos = min(max(q * m - 0.5, 0.0), float(max(m - 1, 0)))
    i = min(int(pos), max(m - 2, 0))
    lo, hi = sorted_values[i], sorted_values[min(i + 1, max(m - 1, 0))]
    return lo + (pos - i) * (hi - lo)


class SurrogateKickModel:
    """Samples kick outcomes from the physics kicks stored on a grid of conditions of one surface.

    ``surface`` selects ``configs/kick_models/<surface>.json``; ``model_path`` overrides the file.
    A missing file is a ConfigError naming it and the command that makes it.
    """

    name = "surrogate"

    def __init__(self, surface: str = "competition_carpet", model_path: str | Path | None = None,
                 *, document: dict | None = None):
        self.surface = surface
        self.model_path = model_path
        if document is None:
            path = Path(model_path) if model_path else model_path_for(surface)
            if not path.is_file():
                raise ConfigError(
                    f"no fitted kick model for surface {surface!r}; make it with "
                    f"`kicksim fit-kick-model --surface {surface}`",
                    source=str(path),
                )
            try:
                document = json.loads(path.read_text(encoding="utf-8"))
            except (json.JSONDecodeError, UnicodeDecodeError) as e:
                raise ConfigError(f"not a valid kick model file: {e}", source=str(path)) from None
            self._source = str(path)
        else:
            self._source = "<document>"
        self._load(document)

    @classmethod
    def from_document(cls, document: dict) -> SurrogateKickModel:
        return cls(surface=document.get("surface", "?"), document=document)

    def get_params(self) -> dict:
        return {"surface": self.surface, "model_path": self.model_path}

    # -- loading ---------------------------------------------------------------------------------
    def _load(self, doc: dict) -> None:
        if doc.get("format_version") != FORMAT_VERSION:
            raise ConfigError(
                f"kick model format {doc.get('format_version')!r}, expected {FORMAT_VERSION}; refit it "
                f"with `kicksim fit-kick-model --surface {self.surface}`",
                source=self._source,
            )
        try:
            self.document = doc
            g = doc["grid"]
            self.distances_m = np.array(g["distance_m"], dtype=float)
            self.headings_deg = np.array(g["heading_deg"], dtype=float)
            self.noises_m = np.array(g["perception_noise_m"], dtype=float)
            shape = (len(self.distances_m), len(self.headings_deg), len(self.noises_m))
            nodes = doc["nodes"]
            n_nodes = shape[0] * shape[1] * shape[2]
            if len(nodes) != n_nodes:
                raise ValueError(f"{len(nodes)} nodes for a grid of {n_nodes}")
            kmax = max(len(nd["distance_m"]) for nd in nodes)
            cal = doc["calibration"]
            self._cal_a, self._cal_b = float(cal["a"]), float(cal["b"])
            self._leg_left_positive = bool(doc.get("leg_left_for_positive_heading", True))
        except (KeyError, TypeError, ValueError) as e:
            raise ConfigError(f"malformed kick model file ({e!r})", source=self._source) from None
        for axis in (self.distances_m, self.headings_deg, self.noises_m):
            if axis.ndim != 1 or len(axis) == 0 or np.any(np.diff(axis) <= 0):
                raise ConfigError("kick model grid axes must be increasing", source=self._source)
        if np.any(self.distances_m <= 0):
            raise ConfigError("kick model grid distances must be positive", source=self._source)
        self._log_d_axis = np.log(self.distances_m)
        self._shape = shape
        J = n_nodes
        # per node, per stored kick (padded to kmax)
        self._count = np.zeros(J, dtype=np.int64)
        self._dist = np.zeros((J, kmax))
        self._head = np.zeros((J, kmax))
        self._moved = np.zeros((J, kmax), dtype=bool)
        self._fell = np.zeros((J, kmax), dtype=bool)
        self._elapsed = np.zeros((J, kmax))
        self._qd = np.zeros((J, kmax))   # quantile rank of the kick's distance among the node's moved
        self._qh = np.zeros((J, kmax))   # ... and of its heading error
        self._sorted_lr = np.zeros((J, kmax))  # node's moved kicks: sorted ln(d / d_node)
        self._sorted_he = np.zeros((J, kmax))  # sorted heading error (deg)
        self._n_moved = np.zeros(J, dtype=np.int64)
        try:
            for j, nd in enumerate(nodes):
                id_, ih, inn = np.unravel_index(j, shape)
                d = np.asarray(nd["distance_m"], dtype=float)
                h = np.asarray(nd["heading_deg"], dtype=float)
                mv = np.asarray(nd["moved"], dtype=bool)
                fl = np.asarray(nd["fell"], dtype=bool)
                el = np.asarray(nd["elapsed_s"], dtype=float)
                k = len(d)
                if k == 0 or not (len(h) == len(mv) == len(fl) == len(el) == k):
                    raise ValueError(f"node {j}: kick arrays of unequal or zero length")
                self._count[j] = k
                self._dist[j, :k], self._head[j, :k] = d, h
                self._moved[j, :k], self._fell[j, :k], self._elapsed[j, :k] = mv, fl, el
                m = int(mv.sum())
                self._n_moved[j] = m
                if m:
                    lr = np.log(np.maximum(d[mv], 1e-9) / self.distances_m[id_])
                    he = _wrap_deg(h[mv] - self.headings_deg[ih])
                    od, oh = np.argsort(lr, kind="stable"), np.argsort(he, kind="stable")
                    self._sorted_lr[j, :m], self._sorted_he[j, :m] = lr[od], he[oh]
                    self._sorted_lr[j, m:], self._sorted_he[j, m:] = lr[od][-1], he[oh][-1]
                    rd, rh = np.empty(m), np.empty(m)
                    rd[od], rh[oh] = (np.arange(m) + 0.5) / m, (np.arange(m) + 0.5) / m
                    idx = np.flatnonzero(mv)
                    self._qd[j, idx], self._qh[j, idx] = rd, rh
        except (KeyError, TypeError, ValueError) as e:
            raise ConfigError(f"malformed kick model file ({e!r})", source=self._source) from None
        # plain-Python copies for the one-kick path
        self._axes_l = (self._log_d_axis.tolist(), self.headings_deg.tolist(), self.noises_m.tolist())
        self._count_l = self._count.tolist()
        self._n_moved_l = self._n_moved.tolist()
        self._kicks_l = [list(zip(self._dist[j].tolist(), self._head[j].tolist(), self._moved[j].tolist(),
                                  self._fell[j].tolist(), self._elapsed[j].tolist(), self._qd[j].tolist(),
                                  self._qh[j].tolist(), strict=True)) for j in range(J)]
        self._sorted_lr_l = self._sorted_lr.tolist()
        self._sorted_he_l = self._sorted_he.tolist()

    # -- interpolation ---------------------------------------------------------------------------
    def neighbours(self, distance_m, heading_deg, noise_m):
        """The 8 neighbouring node indices and multilinear weights of conditions (arrays (N, 8))."""
        ld = np.log(np.maximum(np.asarray(distance_m, dtype=float), 1e-9))
        i0, t0 = _axis_position(ld, self._log_d_axis)
        i1, t1 = _axis_position(np.asarray(heading_deg, dtype=float), self.headings_deg)
        i2, t2 = _axis_position(np.asarray(noise_m, dtype=float), self.noises_m)
        n0, n1, n2 = self._shape
        nodes, weights = [], []
        for a in (0, 1):
            ia = np.minimum(i0 + a, n0 - 1)
            wa = t0 if a else 1.0 - t0
            for b in (0, 1):
                ib = np.minimum(i1 + b, n1 - 1)
                wb = t1 if b else 1.0 - t1
                for c in (0, 1):
                    ic = np.minimum(i2 + c, n2 - 1)
                    wc = t2 if c else 1.0 - t2
                    nodes.append((ia * n1 + ib) * n2 + ic)
                    weights.append(wa * wb * wc)
        return np.stack(nodes, axis=1), np.stack(weights, axis=1)

    def _quantile(self, table: np.ndarray, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Empirical quantile (linear between order statistics at ranks (i + 0.5) / m) of each
        row's node, at ranks q."""
        m = self._n_moved[nodes]
        pos = np.clip(q * m - 0.5, 0.0, np.maximum(m - 1, 0).astype(float))
        i = np.minimum(pos.astype(np.int64), np.maximum(m - 2, 0))
        f = pos - i
        lo = table[nodes, i]
        hi = table[nodes, np.minimum(i + 1, np.maximum(m - 1, 0))]
        return lo + f * (hi - lo)

    def box(self) -> dict:
        return {"distance_m": [float(self.distances_m[0]), float(self.distances_m[-1])],
                "heading_deg": [float(self.headings_deg[0]), float(self.headings_deg[-1])],
                "perception_noise_m": [float(self.noises_m[0]), float(self.noises_m[-1])]}

    # -- sampling --------------------------------------------------------------------------------
    def sample_batch(self, distance_m, heading_rad, perception_noise_m, rng: np.random.Generator,
                     *, interpolation_time_s=None) -> dict[str, np.ndarray]:
        """Draw kicks for arrays (or scalars, broadcast) of commands; a dict of equal-length arrays.

        Keys: rest_dx_m, rest_dy_m, distance_m, heading_rad, contact, moved, fell, elapsed_s,
        interpolation_time_s. Where ``interpolation_time_s`` is given (not NaN), the command is the
        distance the model's calibration assigns to that time.
        """
        dist, head, noise = np.broadcast_arrays(
            np.atleast_1d(np.asarray(distance_m, dtype=float)),
            np.atleast_1d(np.asarray(heading_rad, dtype=float)),
            np.atleast_1d(np.asarray(perception_noise_m, dtype=float)),
        )
        size = dist.shape[0]
        t_given = None
        if interpolation_time_s is not None:
            t_given = np.broadcast_to(np.atleast_1d(np.asarray(interpolation_time_s, dtype=float)), (size,))
            dist = np.where(np.isfinite(t_given), np.exp((t_given - self._cal_b) / self._cal_a) / 1000.0, dist)
        d_eff = np.clip(dist, self.distances_m[0], self.distances_m[-1])
        h_deg = np.clip(np.degrees(head), self.headings_deg[0], self.headings_deg[-1])
        nodes, w = self.neighbours(d_eff, h_deg, noise)
        u = rng.random((2, size))
        # anchor node: drawn with probability equal to its weight
        cw = np.cumsum(w, axis=1)
        a = np.minimum((u[0][:, None] * cw[:, -1:] >= cw).sum(axis=1), 7)
        ja = nodes[np.arange(size), a]
        k = np.minimum((u[1] * self._count[ja]).astype(np.int64), self._count[ja] - 1)
        moved = self._moved[ja, k]
        fell = self._fell[ja, k]
        elapsed = self._elapsed[ja, k]
        qd, qh = self._qd[ja, k], self._qh[ja, k]
        # quantile-wise interpolation over the neighbours that have moved kicks
        has = self._n_moved[nodes] > 0
        wm = np.where(has, w, 0.0)
        wm = wm / np.maximum(wm.sum(axis=1, keepdims=True), 1e-300)
        lr = np.zeros(size)
        he = np.zeros(size)
        for c in range(8):
            nc = nodes[:, c]
            lr += wm[:, c] * self._quantile(self._sorted_lr, nc, qd)
            he += wm[:, c] * self._quantile(self._sorted_he, nc, qh)
        d_out = d_eff * np.exp(lr)
        h_out = np.radians(h_deg + he)
        miss_d, miss_h = self._dist[ja, k], np.radians(self._head[ja, k])
        d_all = np.where(moved, d_out, miss_d)
        h_all = np.where(moved, h_out, miss_h)
        dx, dy = d_all * np.cos(h_all), d_all * np.sin(h_all)
        t = np.clip(self._cal_a * np.log(np.maximum(dist, 1e-9) * 1000.0) + self._cal_b,
                    INTERPOLATION_TIME_MIN_S, INTERPOLATION_TIME_MAX_S)
        if t_given is not None:
            t = np.where(np.isfinite(t_given), t_given, t)
        return {
            "rest_dx_m": dx,
            "rest_dy_m": dy,
            "distance_m": d_all,
            "heading_rad": np.arctan2(np.sin(h_all), np.cos(h_all)),
            "contact": moved.copy(),
            "moved": moved,
            "fell": fell,
            "elapsed_s": elapsed,
            "interpolation_time_s": t,
        }

    def sample(self, command: KickCommand, context: KickContext, rng: np.random.Generator) -> KickResult:
        """One kick, as a KickResult: the same model and the same draws as a one-element
        :meth:`sample_batch` (plain-Python arithmetic, fast for one kick at a time)."""
        if context.surface != self.surface and self.model_path is None:
            raise ConfigError(
                f"this surrogate was fitted on surface {self.surface!r}, the kick is on "
                f"{context.surface!r}; build SurrogateKickModel(surface={context.surface!r})",
                key="surface",
            )
        t_cmd = command.interpolation_time_s
        dist = command.distance_m
        if t_cmd is not None:
            dist = math.exp((t_cmd - self._cal_b) / self._cal_a) / 1000.0
        if not dist > 0:
            raise ValueError(f"commanded distance must be positive, got {dist}")
        head = command.heading_rad
        leg = command.leg or (
            ("left" if head > 0 else "right") if self._leg_left_positive
            else ("right" if head > 0 else "left")
        )
        if t_cmd is None:
            t = min(max(self._cal_a * math.log(dist * 1000.0) + self._cal_b, INTERPOLATION_TIME_MIN_S),
                    INTERPOLATION_TIME_MAX_S)
        else:
            t = float(t_cmd)
        ax_d, ax_h, ax_n = self._axes_l
        d_eff = min(max(dist, self.distances_m[0]), self.distances_m[-1])
        h_deg = min(max(math.degrees(head), ax_h[0]), ax_h[-1])
        i0, t0 = _scalar_position(math.log(d_eff), ax_d)
        i1, t1 = _scalar_position(h_deg, ax_h)
        i2, t2 = _scalar_position(float(context.perception_noise_m), ax_n)
        n0, n1, n2 = self._shape
        corners = []
        for a in (0, 1):
            ia, wa = min(i0 + a, n0 - 1), (t0 if a else 1.0 - t0)
            for b in (0, 1):
                ib, wb = min(i1 + b, n1 - 1), (t1 if b else 1.0 - t1)
                for c in (0, 1):
                    corners.append(((ia * n1 + ib) * n2 + min(i2 + c, n2 - 1),
                                    wa * wb * (t2 if c else 1.0 - t2)))
        u0, u1 = rng.random(2)  # the draws of a one-element sample_batch, in its order
        total = sum(w for _, w in corners)
        x, acc, anchor = u0 * total, 0.0, 0
        for idx, (_, w) in enumerate(corners):
            acc += w
            if x >= acc:
                anchor = idx + 1
        ja = corners[min(anchor, 7)][0]
        cnt = self._count_l[ja]
        dd, hh, moved, fell, elapsed, qd, qh = self._kicks_l[ja][min(int(u1 * cnt), cnt - 1)]
        if not moved:
            return KickResult.from_displacement(dd * math.cos(math.radians(hh)), dd * math.sin(math.radians(hh)),
                                                contact=False, fell=bool(fell), elapsed_s=elapsed,
                                                interpolation_time_s=t, leg=leg)
        wsum = sum(w for j, w in corners if self._n_moved_l[j] > 0)
        lr = he = 0.0
        for j, w in corners:
            m = self._n_moved_l[j]
            if m == 0 or w == 0.0:
                continue
            w /= wsum
            lr += w * _scalar_quantile(self._sorted_lr_l[j], m, qd)
            he += w * _scalar_quantile(self._sorted_he_l[j], m, qh)
        d_out = d_eff * math.exp(lr)
        h_out = math.radians(h_deg + he)
        h_out = math.atan2(math.sin(h_out), math.cos(h_out))
        return KickResult(
            rest_dx_m=d_out * math.cos(h_out), rest_dy_m=d_out * math.sin(h_out),
            distance_m=d_out, heading_rad=h_out, contact=True, fell=bool(fell), elapsed_s=elapsed,
            interpolation_time_s=t, leg=leg,
        )

    def commanded_distance_for_time(self, interpolation_time_s: float) -> float:
        return distance_for(interpolation_time_s, self._cal_a, self._cal_b)
