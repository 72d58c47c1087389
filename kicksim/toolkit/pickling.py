"""Pickling of frozen dataclasses that works compiled and interpreted.

A frozen dataclass compiled by mypyc (kicksim/compiled.py) cannot be unpickled the default way:
its generated ``__setstate__`` assigns the fields one by one, which a frozen dataclass refuses.
Such a class defines ``__reduce__`` as ``return reduce_dataclass(self)``: pickle then rebuilds it
through its constructor (fields declared ``init=False`` are recomputed by ``__post_init__``).
"""

from __future__ import annotations

import dataclasses


def reduce_dataclass(obj) -> tuple:
    """``(type, constructor arguments)`` of a dataclass instance, for ``__reduce__``."""
    return (
        type(obj),
        tuple(getattr(obj, f.name) for f in dataclasses.fields(obj) if f.init),
    )
