"""Exact zero-order-hold discretisation and a numpy stepper for linear models.

The discretisation (python-control's ``StateSpace.sample``) is done once per model and ``dt``,
outside the hot loop, and kept in the disk cache of :mod:`plant.model_cache`: with the cache
warm, python-control is not even imported. Each step is then two small matrix-vector products
in numpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from plant.errors import ModelError
from plant.model_cache import StateSpaceMatrices, cached_state_space

if TYPE_CHECKING:
    import control

FloatArray = NDArray[np.float64]


def zoh_discretise(
    a: ArrayLike, b: ArrayLike, c: ArrayLike, d: ArrayLike, dt_s: float
) -> StateSpaceMatrices:
    """``(Ad, Bd, C, D)`` of ``x' = A x + B u, y = C x + D u`` with ``u`` held over ``dt_s``.

    Cached on disk; a miss imports python-control and runs ``StateSpace.sample(dt, "zoh")``.
    """
    if not (dt_s > 0.0 and np.isfinite(dt_s)):
        raise ModelError(f"step length must be a positive finite number, got {dt_s!r}")
    dt = float(dt_s)
    continuous = tuple(np.asarray(m, dtype=np.float64) for m in (a, b, c, d))

    def sample() -> tuple[FloatArray, ...]:
        import control

        discrete = control.ss(*continuous).sample(dt, method="zoh")
        return discrete.A, discrete.B, discrete.C, discrete.D

    return cached_state_space(f"zoh dt={dt!r}", continuous, sample)


class ZohStepper:
    """Steps ``x' = A x + B u`` exactly over ``dt_s`` with ``u`` held constant (ZOH).

    Parameters
    ----------
    system
        Continuous-time python-control ``StateSpace``.
    dt_s
        Step length in seconds, fixed for the life of the stepper.
    """

    def __init__(self, system: control.StateSpace, dt_s: float) -> None:
        import control  # the caller has it already: ``system`` is one of its objects

        if not control.isctime(system, strict=True):
            raise ModelError("ZohStepper needs a continuous-time system")
        self.dt_s = dt_s
        self.ad, self.bd, self.c, self.d = zoh_discretise(
            system.A, system.B, system.C, system.D, dt_s
        )
        self.x: FloatArray = np.zeros(self.ad.shape[0])

    def reset(self, x0: FloatArray | None = None) -> FloatArray:
        """Set the state (zeros by default) and return it."""
        if x0 is None:
            self.x = np.zeros(self.ad.shape[0])
        else:
            x0 = np.asarray(x0, dtype=np.float64)
            if x0.shape != (self.ad.shape[0],):
                raise ModelError(f"initial state must have shape ({self.ad.shape[0]},)")
            self.x = x0.copy()
        return self.x

    def step(self, u: FloatArray) -> FloatArray:
        """Advance one ``dt_s`` with input ``u`` held constant; return the new state."""
        self.x = self.ad @ self.x + self.bd @ u
        return self.x

    def output(self, u: FloatArray) -> FloatArray:
        """The system output ``C x + D u`` at the current state."""
        out: FloatArray = self.c @ self.x + self.d @ u
        return out
