"""What counts as a number where an argument expects one: one test for every layer.

An argument that takes a number takes a Python ``int`` or ``float`` and numpy's scalars alike
(``np.int64`` from a count, ``np.float32`` from an image), and refuses a ``bool``: ``True`` is
an ``int`` to Python, but a flag passed where a count or a threshold belongs is a mistake to
name, not the number 1. Complex numbers are not real numbers. Each caller keeps its own range
and its own message, which names the argument.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["is_real_number", "is_whole_number"]


def is_real_number(value) -> bool:
    """Whether ``value`` is a real number: an int or float of Python or numpy, not a bool.

    NaN and infinity are real numbers here; a caller that needs a finite one checks that too.

    Examples
    --------
    >>> [is_real_number(v) for v in (1, 0.5, np.float32(2), np.int64(3))]
    [True, True, True, True]
    >>> [is_real_number(v) for v in (True, np.True_, 1j, "1", None)]
    [False, False, False, False, False]
    """
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def is_whole_number(value) -> bool:
    """Whether ``value`` is an integer of Python or numpy, not a bool (``2.0`` is not one).

    Examples
    --------
    >>> [is_whole_number(v) for v in (3, np.int64(3), np.uint8(3))]
    [True, True, True]
    >>> [is_whole_number(v) for v in (True, 3.0, np.float64(3), "3")]
    [False, False, False, False]
    """
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_)
