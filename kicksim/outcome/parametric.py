"""A parametric Gaussian kick outcome model, for tests and quick studies.

Achieved distance: commanded x LogNormal(0, sigma_rel) (multiplicative error, never negative);
heading: commanded + Normal(0, sigma_heading); misses with probability ``p_miss`` (ball stays),
falls with probability ``p_fall``. A ball that the context places outside the kick engine's
ball-placement envelope (``configs/kick_models/envelope.json``) is missed, as the physics misses
it; without a ball position in the context the ball is on its spot.

Defaults: the physics kicks of the fitted competition-carpet kick model with the ball on its
nominal spot and 1 cm of Check Ball noise (``SurrogateKickModel.spread_at_spot(0.01)``; the
suite's ``test_parametric_defaults_are_the_fitted_model_spread`` keeps them in step with the
shipped model): heading RMS error 5.59 deg, distance std 0.171 in ln(achieved / commanded), no
miss and no fall among its 150 kicks there, median kick time 2.05 s.
"""

from __future__ import annotations

import math

import numpy as np

from kicksim.outcome.base import (
    KICK_INSIDE_MAX_DEG,
    KickCommand,
    KickContext,
    KickResult,
    interpolation_time_for,
)

_INSIDE = math.radians(KICK_INSIDE_MAX_DEG)


class ParametricKickModel:
    name = "parametric"

    def __init__(
        self,
        *,
        distance_sigma_rel: float = 0.171,
        heading_sigma_deg: float = 5.59,
        p_miss: float = 0.0,
        p_fall: float = 0.0,
        kick_duration_s: float = 2.05,
        calibration_a: float = -0.215,
        calibration_b: float = 1.824,
        envelope=None,
    ):
        if distance_sigma_rel < 0 or heading_sigma_deg < 0:
            raise ValueError("noise must be >= 0")
        if not (0 <= p_miss <= 1 and 0 <= p_fall <= 1):
            raise ValueError("probabilities must be in [0, 1]")
        self.distance_sigma_rel = distance_sigma_rel
        self.heading_sigma_deg = heading_sigma_deg
        self.p_miss = p_miss
        self.p_fall = p_fall
        self.kick_duration_s = kick_duration_s
        self.calibration_a = calibration_a
        self.calibration_b = calibration_b
        self.envelope = envelope

    def _in_envelope(self, leg: str, heading_rad: float, x: float, y: float) -> bool:
        from kicksim.robot.envelope import nominal_spot, shipped_envelope, within

        env = self.envelope if self.envelope is not None else shipped_envelope()
        return within(env.bounds(leg, heading_rad), nominal_spot(leg, heading_rad), (x, y))

    @property
    def heading_sigma_rad(self) -> float:
        return math.radians(self.heading_sigma_deg)

    def sample(
        self, command: KickCommand, context: KickContext, rng: np.random.Generator
    ) -> KickResult:
        if command.kind != "forward":
            raise ValueError(f"the parametric kick model has no {command.kind} kick")
        u_miss, u_fall, z_d, z_h = (
            rng.random(),
            rng.random(),
            rng.standard_normal(),
            rng.standard_normal(),
        )
        t = command.interpolation_time_s or interpolation_time_for(
            command.distance_m, self.calibration_a, self.calibration_b
        )
        fell = bool(u_fall < self.p_fall)
        bx_m, by_m = context.ball_x_m, context.ball_y_m
        given = bx_m is not None and by_m is not None
        if command.leg:
            leg = command.leg
        elif given:
            leg = (
                "left"
                if (
                    command.heading_rad > _INSIDE
                    or (command.heading_rad >= -_INSIDE and by_m is not None and by_m >= 0)
                )
                else "right"
            )
        else:
            leg = "left" if command.heading_rad > 0 else "right"
        if (
            bx_m is not None
            and by_m is not None
            and not self._in_envelope(leg, command.heading_rad, bx_m, by_m)
        ):
            u_miss = -1.0  # the foot cannot reach the ball where it lies
        if u_miss < self.p_miss or u_miss < 0.0:
            return KickResult(
                0.0,
                0.0,
                0.0,
                0.0,
                contact=False,
                fell=fell,
                elapsed_s=self.kick_duration_s,
                interpolation_time_s=t,
                leg=leg,
            )
        d = command.distance_m * math.exp(self.distance_sigma_rel * z_d)
        h = command.heading_rad + self.heading_sigma_rad * z_h
        return KickResult(
            d * math.cos(h),
            d * math.sin(h),
            d,
            h,
            contact=True,
            fell=fell,
            elapsed_s=self.kick_duration_s,
            interpolation_time_s=t,
            leg=leg,
        )
