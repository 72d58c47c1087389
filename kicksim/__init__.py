"""kicksim: Monte Carlo experiments for robot-soccer kicking under uncertainty.

Implements the system of Barrett, Genter, Hester, Quinlan and Stone, "Controlled Kicking under
Uncertainty" (UT Austin Villa, RoboCup 2010): a parameterised kick engine for the Nao, the game
kick-selection strategy (kick region, Algorithm 1) and the challenge strategies, run as batches of
reproducible trials.
"""

__version__ = "0.1.0"
