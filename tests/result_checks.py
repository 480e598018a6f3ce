"""Assertions on study results shared by the tests."""

from __future__ import annotations

import dataclasses

import numpy as np


def assert_same_result(a, b):
    """Every field of two result dataclasses equal: arrays bit for bit, with their dtype."""
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y), f.name
        else:
            assert x == y, f.name
