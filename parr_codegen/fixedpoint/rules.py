"""The one fixed-point rule, owned here and followed by the C templates and the Python model alike.

* A value is an int32 `q` standing for the real `q * 2**-frac` (a Q-format with `frac` fraction bits).
* Products are exact in 64 bits, then shifted right by `s` with **floor** rounding (towards -infinity):
  `floor(a*b / 2**s)`. The C does this without implementation-defined behaviour (see templates/_runtime.c.j2);
  the error of one product is in [0, 1) LSB of the result, accounted for as 1 LSB.
* Sums are exact (the generator proves they cannot overflow).
* Constants are rounded to nearest when they are quantised at generation time.
"""

from __future__ import annotations

import math

import numpy as np

INT32_MAX = 2**31 - 1
INT32_MIN = -(2**31)
#: largest magnitude a proven range may reach: one LSB short of int32, so a floor can never reach 2**31
SAFE_MAX = 2**31 - 2


def frac_for_range(max_abs: float, cap: int = 62) -> int:
    """The most fraction bits with which a value of magnitude <= max_abs fits an int32 (SAFE_MAX)."""
    if max_abs <= 0:
        return cap
    f = math.floor(math.log2(SAFE_MAX / max_abs))
    while max_abs * 2.0**f > SAFE_MAX:   # guard the log's rounding
        f -= 1
    return min(f, cap)


def quantize(value: float, frac: int) -> int:
    """Round a real constant to the nearest int32 in Q(frac); raises if it does not fit."""
    q = int(round(value * 2.0**frac))
    if not INT32_MIN <= q <= INT32_MAX:
        raise OverflowError(f"constant {value!r} does not fit Q{frac}")
    return q


def mul_floor(a: np.ndarray, b: np.ndarray | int, shift: int) -> np.ndarray:
    """floor(a*b / 2**shift) on int64 arrays: numpy's >> on signed integers is an arithmetic (floor) shift."""
    return (np.asarray(a, dtype=np.int64) * np.int64(b)) >> np.int64(shift)
