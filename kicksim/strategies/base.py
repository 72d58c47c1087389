"""The strategy interface: observations in, actions out; a registry of strategies by name.

A strategy takes every parameter as an explicit constructor keyword and stores it unchanged
(scikit-learn style), so ``get_params()`` lists them and experiments can write them into result
tables. ``reset(rng)`` starts an episode (stochastic strategies draw only from the generator
given there); ``decide(observation) -> action`` is called once per control cycle.

Observations hold what the robot *believes* (its pose belief with covariance, its ball estimate,
its remembered opponents), never the truth.
"""

from __future__ import annotations

import inspect
from typing import Any

# the observation and the actions, defined in a module compiled with the game loop
from kicksim.strategies.actions import (  # noqa: F401 (re-exported: the strategy interface)
    Action,
    Approach,
    Circle,
    Kick,
    Observation,
    Step,
    Wait,
)


class Strategy:
    """Base class: parameters as constructor keywords, ``get_params``, ``reset``, ``decide``."""

    name: str = ""
    stochastic: bool = True
    """False: ``decide`` draws no random numbers (an episode may then pass ``reset(None)``)."""

    def get_params(self) -> dict[str, Any]:
        """The constructor keywords and their (unchanged) values."""
        sig = inspect.signature(type(self).__init__)
        return {
            k: getattr(self, k)
            for k, p in sig.parameters.items()
            if k != "self" and p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)
        }

    def reset(self, rng=None) -> None:
        """Start an episode; ``rng`` is the only randomness a strategy may use."""
        self.rng = rng

    def decide(self, observation: Observation) -> Action:  # pragma: no cover - interface
        raise NotImplementedError

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"


# --- registry --------------------------------------------------------------------------------
STRATEGY_REFS: dict[str, str] = {
    "first_valid": "kicksim.strategies.game:FirstValidKick",
    "best_valid": "kicksim.strategies.game:BestValidKick",
    "sampling": "kicksim.strategies.game:SamplingKick",
    "aligned": "kicksim.strategies.game:AlignedKick",
    "pass_variable": "kicksim.strategies.passing:VariablePass",
    "pass_fixed": "kicksim.strategies.passing:FixedPass",
    "pass_game": "kicksim.strategies.passing:QuickPass",
    "occupancy": "kicksim.strategies.dribbling:OccupancyDribbling",
}
"""Strategy name -> lazy ``"module:Class"`` reference. Other areas add their own entries."""

STRATEGY_FAMILIES: dict[str, str] = {
    "pass_variable": "passing",
    "pass_fixed": "passing",
    "pass_game": "passing",
    "occupancy": "dribbling",
}
"""Strategy name -> the family it belongs to (absent: ``"game"``): the game kind's
``strategy.name`` offers the ``game`` family."""


def strategy_names(family: str | None = None) -> list[str]:
    """Every registered strategy (sorted), or those of one ``family`` in registration order."""
    if family is None:
        return sorted(STRATEGY_REFS)
    return [n for n in STRATEGY_REFS if STRATEGY_FAMILIES.get(n, "game") == family]


def register_strategy(name: str, ref: str, *, family: str = "game") -> None:
    """Add a strategy by lazy reference; re-registering a name with another reference is an error.

    A strategy of the ``game`` family (the default) can be named by the game kind's
    ``strategy.name`` at once: the config schema reads the registry when it validates."""
    old = STRATEGY_REFS.get(name)
    if old is not None and old != ref:
        raise ValueError(f"strategy {name!r} is already registered as {old}")
    STRATEGY_REFS[name] = ref
    if family != "game":
        STRATEGY_FAMILIES[name] = family


def strategy_class(name: str) -> type[Strategy]:
    from kicksim.toolkit.refs import resolve
    from kicksim.toolkit.schema import did_you_mean

    if name not in STRATEGY_REFS:
        raise KeyError(
            f"unknown strategy {name!r}{did_you_mean(name, STRATEGY_REFS)}; known: {', '.join(strategy_names())}"
        )
    return resolve(STRATEGY_REFS[name])


def make_strategy(name: str, **params) -> Strategy:
    """Build a registered strategy with the given constructor keywords."""
    return strategy_class(name)(**params)
