"""Argument types shared by the subcommands (argparse reports their errors with exit code 2)."""

from __future__ import annotations

import argparse


def int_at_least(minimum: int):
    """A whole number >= minimum."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"expected a number >= {minimum}, got {v}")
        return v

    return parse


def float_list(text: str) -> list[float]:
    """Comma-separated numbers, at least one: ``0.5,1.0,2``."""
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise argparse.ArgumentTypeError("expected at least one number")
    return vals
