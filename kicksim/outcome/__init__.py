"""Kick outcome models: what happens to the ball when the robot kicks.

``KickOutcomeModel.sample(command, context, rng) -> KickResult``. Implementations: ``physics``
(PyBullet, :mod:`kicksim.outcome.physics`), ``surrogate`` (fitted from physics runs,
:mod:`kicksim.outcome.surrogate`) and ``parametric`` (Gaussian, :mod:`kicksim.outcome.parametric`).
Use :func:`kicksim.outcome.base.make_kick_model` to build one by name.
"""
