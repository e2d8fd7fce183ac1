"""Damping and frequency of the dominant oscillatory mode, measured from a recorded response.

A free response sampled at ``dt`` obeys ``y[k] = a1 y[k-1] + a2 y[k-2] + c`` for a
second-order mode settling to a constant; a least-squares fit gives the discrete poles ``z``,
and ``s = ln(z)/dt`` gives ``omega_n = |s|`` and ``zeta = -Re(s)/|s|``. This measures what the
simulated aircraft did, independently of the model's own eigenvalues.
"""

from __future__ import annotations

import cmath

import msgspec
import numpy as np
from numpy.typing import NDArray


class ModeEstimate(msgspec.Struct, frozen=True):
    """Damping ratio and natural frequency of the fitted oscillation."""

    zeta: float
    wn_rad_s: float


def estimate_mode(response: NDArray[np.float64], dt_s: float) -> ModeEstimate | None:
    """Fit a second-order free response; ``None`` if it is not an oscillation (real poles)."""
    y = np.asarray(response, dtype=np.float64)
    if y.size < 8 or np.ptp(y) == 0.0:
        return None
    regressors = np.column_stack([y[1:-1], y[:-2], np.ones(y.size - 2)])
    (a1, a2, _offset), *_ = np.linalg.lstsq(regressors, y[2:], rcond=None)
    discriminant = complex(a1 * a1 + 4.0 * a2)
    z = (a1 + cmath.sqrt(discriminant)) / 2.0
    if abs(z.imag) < 1e-12 or abs(z) == 0.0:
        return None
    s = cmath.log(z) / dt_s
    wn = abs(s)
    return ModeEstimate(zeta=-s.real / wn, wn_rad_s=wn)


def measure_mode(
    t_s: NDArray[np.float64], y: NDArray[np.float64], start_s: float, window_s: float
) -> ModeEstimate | None:
    """Fit the response ``y(t)`` over ``[start_s, start_s + window_s)`` (the free part)."""
    mask = (t_s >= start_s) & (t_s < start_s + window_s)
    if np.count_nonzero(mask) < 8:
        return None
    dt = float(np.median(np.diff(t_s[mask])))
    return estimate_mode(y[mask], dt)
