"""A fitted kick outcome model, sampled fast: the physics engine's kicks, summarised.

Design (a location-scale regression with jointly resampled empirical residuals):

- The condition of a kick is ``x = (commanded distance, commanded heading, perception noise)``,
  encoded as ``u = ln(d / 2 m)``, ``h = heading / 30 deg``, ``n = noise / 0.05 m`` and clipped to the
  box the model was fitted on (the model does not extrapolate; a command beyond the trained
  distances is treated like the nearest trained one, as the engine's clamped interpolation time does).
- A kick *misses* (ball moves less than ``moved_min_m`` or no foot contact) with probability
  ``logistic(w_miss . f(x))``; the robot *falls* with probability ``logistic(w_fall . f(x))``
  (ridge-penalised logistic fits with half a pseudo-event either way, so a rate never fit as
  exactly 0 or 1 from a finite sample is kept away from the boundary).
- For kicks that move the ball, the log distance ratio ``ln(d_achieved / d_commanded)``, the heading
  error (deg) and the kick duration (s) each have a mean ``beta . g(x)`` (least squares, quadratic
  features) and a scale ``exp(gamma . k(x))`` (least squares on ``ln |residual|``, linear features).
  The standardised residuals of the training kicks are stored as *triples* and drawn jointly, so
  the shape of the distributions (skew, heavy tails) and the correlation between distance and
  heading errors come from the physics, not from a Gaussian assumption.
- A miss leaves the ball where a training miss left it (a stored miss displacement drawn at
  random; zero when the training kicks had no miss).

Sampling is a few vectorised numpy operations: :meth:`SurrogateKickModel.sample_batch` draws
millions of kicks per second; :meth:`SurrogateKickModel.sample` draws one as a KickResult.
The fitted model lives in ``configs/kick_models/<surface>.json`` (written by
``kicksim fit-kick-model --surface NAME``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from kicksim.errors import ConfigError
from kicksim.outcome.base import (
    KickCommand,
    KickContext,
    KickResult,
    distance_for,
)

FORMAT_VERSION = 3
D_REF_M = 2.0
H_REF_DEG = 30.0
N_REF_M = 0.05

MEAN_FEATURES = ("1", "u", "u2", "u3", "h", "habs", "h2", "uh", "uhabs", "n", "nu", "n2", "nhabs")
SCALE_FEATURES = ("1", "u", "h", "habs", "n", "logn")
LOGN_OFFSET = 0.02
"""``logn = ln(n + 0.02)`` (1 mm of noise): lets a spread grow like a power of the noise."""
EVENT_FEATURES = ("1", "u", "habs", "n")


def encode(distance_m, heading_deg, noise_m):
    """The encoded condition (u, h, n) as float arrays."""
    u = np.log(np.asarray(distance_m, dtype=float) / D_REF_M)
    h = np.asarray(heading_deg, dtype=float) / H_REF_DEG
    n = np.asarray(noise_m, dtype=float) / N_REF_M
    return u, h, n


def features(names, u, h, n) -> np.ndarray:
    """Design matrix (rows: kicks) of the named features of the encoded condition."""
    u, h, n = np.broadcast_arrays(np.atleast_1d(u), np.atleast_1d(h), np.atleast_1d(n))
    cols = {
        "1": lambda: np.ones_like(u),
        "u": lambda: u,
        "u2": lambda: u * u,
        "u3": lambda: u * u * u,
        "h": lambda: h,
        "habs": lambda: np.abs(h),
        "h2": lambda: h * h,
        "uh": lambda: u * h,
        "uhabs": lambda: u * np.abs(h),
        "n": lambda: n,
        "nu": lambda: n * u,
        "n2": lambda: n * n,
        "nhabs": lambda: n * np.abs(h),
        "logn": lambda: np.log(n + LOGN_OFFSET),
    }
    return np.column_stack([cols[k]() for k in names])


def gp_mean(gp: dict, points: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Posterior mean of a residual GP (``lengthscales``, ``signal_var``, ``alpha``) at rows of x."""
    ls = np.asarray(gp["lengthscales"], dtype=float)
    A, B = np.atleast_2d(x) / ls, np.asarray(points, dtype=float) / ls
    d2 = (A * A).sum(1)[:, None] + (B * B).sum(1)[None, :] - 2.0 * (A @ B.T)
    return float(gp["signal_var"]) * (np.exp(-0.5 * np.maximum(d2, 0.0)) @ np.asarray(gp["alpha"], dtype=float))


def model_path_for(surface: str) -> Path:
    from kicksim.paths import config_dir

    return config_dir() / "kick_models" / f"{surface}.json"


class SurrogateKickModel:
    """Samples kick outcomes from a model fitted to physics kicks on one surface.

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
            box = doc["box"]
            self._dmin, self._dmax = box["distance_m"]
            self._hmin, self._hmax = box["heading_deg"]
            self._nmin, self._nmax = box["perception_noise_m"]
            self._beta = np.array(doc["mean"], dtype=float)      # (n_mean_features, 3)
            gp = doc.get("gp") or {"points": [], "targets": [None, None, None]}
            pts = np.array(gp["points"], dtype=float).reshape(-1, 3)
            self._gp = []
            for g in gp["targets"]:
                if g is None:
                    self._gp.append(None)
                    continue
                ls = np.array(g["lengthscales"], dtype=float)
                B = pts / ls
                w = float(g["signal_var"]) * np.array(g["alpha"], dtype=float)
                if w.shape != (len(pts),) or ls.shape != (3,):
                    raise ValueError("gp arrays have the wrong shape")
                self._gp.append((ls, B, (B * B).sum(1), w))
            self._gamma = np.array(doc["scale"], dtype=float)    # (n_scale_features, 3)
            self._resid = np.array(doc["residuals"], dtype=float)  # (m, 3)
            self._w_miss = np.array(doc["miss"], dtype=float)
            self._w_fall = np.array(doc["fall"], dtype=float)
            miss_xy = np.array(doc.get("miss_displacements_m", []), dtype=float).reshape(-1, 2)
            self._miss_xy = miss_xy if miss_xy.size else np.zeros((1, 2))
            self._miss_elapsed_s = float(doc["miss_elapsed_s"])
            cal = doc["calibration"]
            self._cal_a, self._cal_b = float(cal["a"]), float(cal["b"])
            self._leg_left_positive = bool(doc.get("leg_left_for_positive_heading", True))
        except (KeyError, TypeError, ValueError) as e:
            raise ConfigError(f"malformed kick model file ({e!r})", source=self._source) from None
        if self._beta.shape != (len(MEAN_FEATURES), 3) or self._gamma.shape != (len(SCALE_FEATURES), 3) \
                or self._resid.ndim != 2 or self._resid.shape[1] != 3 or len(self._resid) == 0:
            raise ConfigError("kick model arrays have the wrong shape", source=self._source)
        if self._w_miss.shape != (len(EVENT_FEATURES),) or self._w_fall.shape != (len(EVENT_FEATURES),):
            raise ConfigError("kick model event weights have the wrong shape", source=self._source)
        # plain-Python copies for the one-kick path
        self._beta_l = [tuple(self._beta[:, j].tolist()) for j in range(3)]
        self._gamma_l = [tuple(self._gamma[:, j].tolist()) for j in range(3)]
        self._resid_l = [tuple(r) for r in self._resid.tolist()]
        self._miss_l = [tuple(r) for r in self._miss_xy.tolist()]
        self._w_miss_l = tuple(self._w_miss.tolist())
        self._w_fall_l = tuple(self._w_fall.tolist())
        self._has_gp = any(g is not None for g in self._gp)
        if self._has_gp:
            self._build_gp_table()

    # -- sampling --------------------------------------------------------------------------------
    def expected(self, distance_m, heading_deg, noise_m):
        """Per-condition means of (ln distance ratio, heading error deg, duration s) and scales."""
        d = np.clip(np.asarray(distance_m, dtype=float), self._dmin, self._dmax)
        hd = np.clip(np.asarray(heading_deg, dtype=float), self._hmin, self._hmax)
        nm = np.clip(np.asarray(noise_m, dtype=float), self._nmin, self._nmax)
        u, h, n = encode(d, hd, nm)
        mu = features(MEAN_FEATURES, u, h, n) @ self._beta
        if self._has_gp:
            mu = mu + self._gp_interp(np.column_stack(np.broadcast_arrays(
                np.atleast_1d(u), np.atleast_1d(h), np.atleast_1d(n))))
        scale = np.exp(features(SCALE_FEATURES, u, h, n) @ self._gamma)
        p_miss = _logistic(features(EVENT_FEATURES, u, h, n) @ self._w_miss)
        p_fall = _logistic(features(EVENT_FEATURES, u, h, n) @ self._w_fall)
        return d, hd, mu, scale, p_miss, p_fall

    GP_GRID_STEP = 0.04
    """Spacing (encoded units) of the table the GP corrections are interpolated from; a quarter of
    the shortest lengthscale the fit allows, so trilinear interpolation is within about 1% of the
    GP's amplitude."""

    def _build_gp_table(self) -> None:
        """Tabulate the GP corrections on a grid over the box once; sampling interpolates them."""
        lo = np.array([math.log(self._dmin / D_REF_M), self._hmin / H_REF_DEG, self._nmin / N_REF_M])
        hi = np.array([math.log(self._dmax / D_REF_M), self._hmax / H_REF_DEG, self._nmax / N_REF_M])
        counts = np.maximum(2, np.ceil((hi - lo) / self.GP_GRID_STEP).astype(int) + 1)
        axes = [np.linspace(lo[k], hi[k], counts[k]) for k in range(3)]
        mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        self._gp_lo = lo
        self._gp_step = np.where(hi > lo, (hi - lo) / (counts - 1), 1.0)
        self._gp_counts = counts
        self._gp_table = self._gp_correction(mesh).reshape(*counts, 3)
        self._gp_flat = self._gp_table.ravel().tolist()
        self._gp_lo_l = lo.tolist()
        self._gp_step_l = self._gp_step.tolist()
        self._gp_counts_l = [int(c) for c in counts]

    def _gp_interp_scalar(self, x: tuple[float, float, float]) -> list[float]:
        """:meth:`_gp_interp` for one condition, in plain Python (the one-kick path)."""
        idx, frac = [], []
        for k in range(3):
            c = self._gp_counts_l[k]
            f = min(max((x[k] - self._gp_lo_l[k]) / self._gp_step_l[k], 0.0), c - 1.0)
            i = min(int(f), max(c - 2, 0))
            idx.append(i)
            frac.append(f - i)
        c1, c2 = self._gp_counts_l[1], self._gp_counts_l[2]
        out = [0.0, 0.0, 0.0]
        T = self._gp_flat
        for a in (0, 1):
            ia = min(idx[0] + a, self._gp_counts_l[0] - 1)
            wa = frac[0] if a else 1.0 - frac[0]
            for b in (0, 1):
                ib = min(idx[1] + b, c1 - 1)
                wb = frac[1] if b else 1.0 - frac[1]
                for c in (0, 1):
                    ic = min(idx[2] + c, c2 - 1)
                    w = wa * wb * (frac[2] if c else 1.0 - frac[2])
                    base = ((ia * c1 + ib) * c2 + ic) * 3
                    out[0] += w * T[base]
                    out[1] += w * T[base + 1]
                    out[2] += w * T[base + 2]
        return out

    def _gp_interp(self, x: np.ndarray) -> np.ndarray:
        """Trilinear interpolation of the tabulated GP corrections at encoded conditions x."""
        f = (x - self._gp_lo) / self._gp_step
        f = np.clip(f, 0.0, self._gp_counts - 1)
        i0 = np.minimum(f.astype(int), np.maximum(self._gp_counts - 2, 0))
        t = f - i0
        i1 = np.minimum(i0 + 1, self._gp_counts - 1)
        T = self._gp_table
        out = np.zeros((len(x), 3))
        for a in (0, 1):
            ia = i1[:, 0] if a else i0[:, 0]
            wa = t[:, 0] if a else 1 - t[:, 0]
            for b in (0, 1):
                ib = i1[:, 1] if b else i0[:, 1]
                wb = t[:, 1] if b else 1 - t[:, 1]
                for c in (0, 1):
                    ic = i1[:, 2] if c else i0[:, 2]
                    wc = t[:, 2] if c else 1 - t[:, 2]
                    out += (wa * wb * wc)[:, None] * T[ia, ib, ic]
        return out

    def _gp_correction(self, x: np.ndarray) -> np.ndarray:
        """The residual GPs' posterior means at encoded conditions x (rows), in chunks."""
        out = np.zeros((len(x), 3))
        for j, g in enumerate(self._gp):
            if g is None:
                continue
            ls, B, b2, w = g
            for s in range(0, len(x), 8192):
                A = x[s:s + 8192] / ls
                d2 = (A * A).sum(1)[:, None] + b2[None, :] - 2.0 * (A @ B.T)
                out[s:s + 8192, j] = np.exp(-0.5 * np.maximum(d2, 0.0)) @ w
        return out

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
        if interpolation_time_s is not None:
            t_given = np.broadcast_to(np.atleast_1d(np.asarray(interpolation_time_s, dtype=float)), (size,))
            has_t = np.isfinite(t_given)
            dist = np.where(has_t, np.exp((t_given - self._cal_b) / self._cal_a) / 1000.0, dist)
        else:
            t_given = None
        head_deg = np.degrees(head)
        d_eff, _, mu, scale, p_miss, p_fall = self.expected(dist, head_deg, noise)
        u_miss = rng.random(size)
        u_fall = rng.random(size)
        idx = rng.integers(0, len(self._resid), size)
        midx = rng.integers(0, len(self._miss_xy), size)
        z = self._resid[idx]
        val = mu + scale * z
        d_out = d_eff * np.exp(val[:, 0])
        h_out = head + np.radians(val[:, 1])
        elapsed = val[:, 2]
        miss = u_miss < p_miss
        dx = np.where(miss, self._miss_xy[midx, 0], d_out * np.cos(h_out))
        dy = np.where(miss, self._miss_xy[midx, 1], d_out * np.sin(h_out))
        d_all = np.hypot(dx, dy)
        h_all = np.where(d_all > 0, np.arctan2(dy, dx), 0.0)
        t = self._cal_a * np.log(np.maximum(dist, 1e-9) * 1000.0) + self._cal_b
        t = np.clip(t, 0.05, 0.5)
        if t_given is not None:
            t = np.where(np.isfinite(t_given), t_given, t)
        return {
            "rest_dx_m": dx,
            "rest_dy_m": dy,
            "distance_m": d_all,
            "heading_rad": h_all,
            "contact": ~miss,
            "moved": ~miss,
            "fell": u_fall < p_fall,
            "elapsed_s": np.where(miss, self._miss_elapsed_s, elapsed),
            "interpolation_time_s": t,
        }

    def sample(self, command: KickCommand, context: KickContext, rng: np.random.Generator) -> KickResult:
        """One kick, as a KickResult (scalar arithmetic: the same model as :meth:`sample_batch`,
        drawn from ``rng`` in a different order, so the two do not give identical numbers)."""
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
        d = min(max(dist, self._dmin), self._dmax)
        hd = min(max(math.degrees(head), self._hmin), self._hmax)
        nm = min(max(context.perception_noise_m, self._nmin), self._nmax)
        u, h, n = math.log(d / D_REF_M), hd / H_REF_DEG, nm / N_REF_M
        ah = abs(h)
        fm = (1.0, u, u * u, u * u * u, h, ah, h * h, u * h, u * ah, n, n * u, n * n, n * ah)
        fs = (1.0, u, h, ah, n, math.log(n + LOGN_OFFSET))
        fe = (1.0, u, ah, n)
        draws = rng.random(4)
        p_miss = _logistic_scalar(_dot(fe, self._w_miss_l))
        p_fall = _logistic_scalar(_dot(fe, self._w_fall_l))
        fell = bool(draws[1] < p_fall)
        if t_cmd is None:
            t = min(max(self._cal_a * math.log(dist * 1000.0) + self._cal_b, 0.05), 0.5)
        else:
            t = float(t_cmd)
        leg = command.leg or (
            ("left" if head > 0 else "right") if self._leg_left_positive
            else ("right" if head > 0 else "left")
        )
        if draws[0] < p_miss:
            dx, dy = self._miss_l[min(int(draws[3] * len(self._miss_l)), len(self._miss_l) - 1)]
            return KickResult.from_displacement(dx, dy, contact=False, fell=fell,
                                                elapsed_s=self._miss_elapsed_s,
                                                interpolation_time_s=t, leg=leg)
        z = self._resid_l[min(int(draws[2] * len(self._resid_l)), len(self._resid_l) - 1)]
        corr = self._gp_interp_scalar((u, h, n)) if self._has_gp else (0.0, 0.0, 0.0)
        vals = [_dot(fm, self._beta_l[j]) + float(corr[j]) + math.exp(_dot(fs, self._gamma_l[j])) * z[j]
                for j in range(3)]
        dd = d * math.exp(vals[0])
        hh = head + math.radians(vals[1])
        return KickResult(
            rest_dx_m=dd * math.cos(hh), rest_dy_m=dd * math.sin(hh), distance_m=dd,
            heading_rad=hh, contact=True, fell=fell, elapsed_s=vals[2],
            interpolation_time_s=t, leg=leg,
        )

    def commanded_distance_for_time(self, interpolation_time_s: float) -> float:
        return distance_for(interpolation_time_s, self._cal_a, self._cal_b)


def _dot(a, b) -> float:
    return sum(x * y for x, y in zip(a, b, strict=True))


def _logistic_scalar(z: float) -> float:
    return 1.0 / (1.0 + math.exp(-min(max(z, -50.0), 50.0)))


def _logistic(z):
    return 1.0 / (1.0 + np.exp(-np.clip(z, -50, 50)))

