"""Experiment kinds: one module each, defining ``KIND``. Keep these modules light (no pybullet)."""
