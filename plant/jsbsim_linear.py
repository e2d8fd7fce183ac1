"""Linearising a trimmed JSBSim model into the bench's states, and into its aircraft schema.

**Which linearisation and why.** The installed bindings expose ``jsbsim.FGLinearization``,
but it linearises about the *pilot's commands* through the model's own flight-control system
(its inputs are ``ThtlCmd DaCmd DeCmd DrCmd``, normalised, and its ``A`` carries the FCS's
static feedback), in its own states (``Vt Alpha Theta Q Beta Phi P Psi R`` plus latitude,
longitude and altitude). The bench drives surface *positions* with its own FCC, and with
the model's FCS bypassed FGLinearization's input matrix is zero. So the bench takes its own
central-difference Jacobian of JSBSim's own state derivatives (``accelerations/udot-ft_sec2``
... ``accelerations/rdot-rad_sec2`` after ``run_ic``, the same evaluation FGLinearization
makes), in the bench's states ``[u w q theta v p r phi psi]`` (body axes, SI; Euler-angle
rates from the kinematics) and inputs ``[eta xi zeta]`` (bench signs), with altitude held
(the classical small-perturbation assumption: the density gradient's slow coupling into the
phugoid is left out). ``tests/plant/test_jsbsim_linear.py`` checks its ``A`` against
FGLinearization's, converted to these states.

:func:`fitted_derivatives` writes that Jacobian in the bench's schema (``plant.aircraft``):
each row of the bench's ``A = E^-1 A'`` is matched, with ``Zwdot = Mwdot = 0`` (the Jacobian
of a quasi-steady model has no ``w'`` dependence) and the rolling and yawing moments taken
per unit ``Ix`` and ``Iz`` as the model's cross-coupled ``p'`` and ``r'`` rows (so ``Ixz``
is folded into ``L`` and ``N``). What the schema cannot hold is left out and reported by
:meth:`Linearisation.dropped`: ``Xq``, ``X_eta``, ``Yp``, ``Yr``, ``Y_xi`` and the
longitudinal-lateral cross terms (zero at a symmetric trim).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import msgspec
import numpy as np
from numpy.typing import NDArray

from plant.aircraft import LateralDerivatives, LongitudinalDerivatives, MassProperties, Trim
from plant.jsbsim_fdm import (
    FT_M,
    SLUG_FT2_KGM2,
    SLUG_FT3_KG_M3,
    SLUG_KG,
    TrimmedModel,
    bench_position_property,
)
from plant.modes import Mode, lateral_modes_of, longitudinal_modes_of

if TYPE_CHECKING:
    import jsbsim

FloatArray = NDArray[np.float64]

STATE_NAMES = ("u", "w", "q", "theta", "v", "p", "r", "phi", "psi")
INPUT_NAMES = ("eta", "xi", "zeta")
LONGITUDINAL = slice(0, 4)
LATERAL = slice(4, 8)

_STEPS = {
    "u": 0.05,
    "w": 0.05,
    "v": 0.05,
    "p": 1e-3,
    "q": 1e-3,
    "r": 1e-3,
    "phi": 1e-3,
    "theta": 1e-3,
    "psi": 1e-3,
}
"""Central-difference half-steps (m/s, rad/s, rad); surfaces use ``_SURFACE_STEP_RAD``."""
_SURFACE_STEP_RAD = 1e-3

_DERIVATIVES = (
    ("accelerations/udot-ft_sec2", FT_M),
    ("accelerations/wdot-ft_sec2", FT_M),
    ("accelerations/qdot-rad_sec2", 1.0),
    ("accelerations/vdot-ft_sec2", FT_M),
    ("accelerations/pdot-rad_sec2", 1.0),
    ("accelerations/rdot-rad_sec2", 1.0),
)


class Linearisation(msgspec.Struct, frozen=True):
    """``x' = A x + B u`` about the trim, ``x`` = perturbations of :data:`STATE_NAMES`.

    ``x0`` holds the trimmed absolute values (m/s, rad/s, rad). ``mass`` is the model's mass
    and principal moments at the trim; ``ixz_kgm2`` its product of inertia (folded into the
    fitted ``L`` and ``N``). ``trim_positions`` are the mapped surface properties at trim
    (model signs, rad), ``throttle`` the trimmed throttle command.
    """

    a: FloatArray
    b: FloatArray
    x0: FloatArray
    mass: MassProperties
    ixz_kgm2: float
    rho_kg_m3: float
    mach: float
    alpha0_rad: float
    trim_positions: dict[str, float]
    throttle: float

    @property
    def trim(self) -> Trim:
        """The trim in the bench's form (body axes)."""
        return Trim(
            U0_m_s=float(self.x0[0]),
            W0_m_s=float(self.x0[1]),
            theta0_rad=float(self.x0[3]),
            rho_kg_m3=self.rho_kg_m3,
        )

    def dropped(self) -> dict[str, float]:
        """What the bench's schema cannot hold, in its units (force/moment per unit)."""
        m = self.mass.m_kg
        u0, w0 = float(self.x0[0]), float(self.x0[1])
        a, b = self.a, self.b
        return {
            "Xq": m * (a[0, 2] + w0),
            "Xeta": m * b[0, 0],
            "Yp": m * (a[4, 5] - w0),
            "Yr": m * (a[4, 6] + u0),
            "Yxi": m * b[4, 1],
            "max_cross_coupling": float(
                max(np.abs(a[LONGITUDINAL, 4:]).max(), np.abs(a[4:, LONGITUDINAL]).max())
            ),
        }


def _accelerations(model: TrimmedModel, x: FloatArray, surfaces: FloatArray) -> FloatArray:
    """JSBSim's state derivatives at absolute state ``x`` and mapped positions (model signs),
    as ``[u' w' q' v' p' r']`` in SI."""
    fdm = model.fdm
    u, w, q, theta, v, p, r, phi, psi = (float(value) for value in x)
    fdm["ic/phi-rad"] = phi
    fdm["ic/theta-rad"] = theta
    fdm["ic/psi-true-rad"] = psi
    fdm["ic/u-fps"] = u / FT_M
    fdm["ic/v-fps"] = v / FT_M
    fdm["ic/w-fps"] = w / FT_M
    fdm["ic/p-rad_sec"] = p
    fdm["ic/q-rad_sec"] = q
    fdm["ic/r-rad_sec"] = r
    for mapping, position in zip(model.spec.surfaces, surfaces, strict=True):
        fdm[bench_position_property(mapping.property)] = float(position)
    fdm.run_ic()
    return np.array([fdm[name] * scale for name, scale in _DERIVATIVES])


def _derivative(model: TrimmedModel, x: FloatArray, surfaces: FloatArray) -> FloatArray:
    """``x'`` for the bench's states: JSBSim's accelerations and the Euler kinematics."""
    du, dw, dq, dv, dp, dr = _accelerations(model, x, surfaces)
    _, _, q, theta, _, p, r, phi, _ = (float(value) for value in x)
    sp, cp, ct, tt = math.sin(phi), math.cos(phi), math.cos(theta), math.tan(theta)
    return np.array(
        [
            du,
            dw,
            dq,
            q * cp - r * sp,
            dv,
            dp,
            dr,
            p + (q * sp + r * cp) * tt,
            (q * sp + r * cp) / ct,
        ]
    )


def trimmed_state(fdm: jsbsim.FGFDMExec) -> FloatArray:
    """A model's absolute state ``[u w q theta v p r phi psi]`` now (SI)."""
    return np.array(
        [
            fdm["velocities/u-fps"] * FT_M,
            fdm["velocities/w-fps"] * FT_M,
            fdm["velocities/q-rad_sec"],
            fdm["attitude/theta-rad"],
            fdm["velocities/v-fps"] * FT_M,
            fdm["velocities/p-rad_sec"],
            fdm["velocities/r-rad_sec"],
            fdm["attitude/phi-rad"],
            fdm["attitude/psi-rad"],
        ]
    )


def linearise(model: TrimmedModel) -> Linearisation:
    """Central differences about the trim; the model is left re-initialised at the trim."""
    fdm = model.fdm
    x0 = trimmed_state(fdm)
    signs = np.array([m.sign for m in model.spec.surfaces])
    s0 = np.array([model.trim_positions[m.property] for m in model.spec.surfaces])
    mass = MassProperties(
        m_kg=fdm["inertia/mass-slugs"] * SLUG_KG,
        Ix_kgm2=fdm["inertia/ixx-slugs_ft2"] * SLUG_FT2_KGM2,
        Iy_kgm2=fdm["inertia/iyy-slugs_ft2"] * SLUG_FT2_KGM2,
        Iz_kgm2=fdm["inertia/izz-slugs_ft2"] * SLUG_FT2_KGM2,
    )
    extra = {
        "ixz": fdm["inertia/ixz-slugs_ft2"] * SLUG_FT2_KGM2,
        "rho": fdm["atmosphere/rho-slugs_ft3"] * SLUG_FT3_KG_M3,
        "mach": fdm["velocities/mach"],
        "alpha": fdm["aero/alpha-rad"],
        "throttle": fdm["fcs/throttle-cmd-norm"],
    }
    n = len(STATE_NAMES)
    a = np.zeros((n, n))
    for j, name in enumerate(STATE_NAMES):
        h = _STEPS[name]
        step = np.zeros(n)
        step[j] = h
        a[:, j] = (_derivative(model, x0 + step, s0) - _derivative(model, x0 - step, s0)) / (2 * h)
    b = np.zeros((n, len(INPUT_NAMES)))
    for j in range(len(INPUT_NAMES)):
        step = np.zeros(len(INPUT_NAMES))
        step[j] = _SURFACE_STEP_RAD
        plus = _derivative(model, x0, s0 + step)
        minus = _derivative(model, x0, s0 - step)
        b[:, j] = signs[j] * (plus - minus) / (2 * _SURFACE_STEP_RAD)
    _derivative(model, x0, s0)
    return Linearisation(
        a=a,
        b=b,
        x0=x0,
        mass=mass,
        ixz_kgm2=float(extra["ixz"]),
        rho_kg_m3=float(extra["rho"]),
        mach=float(extra["mach"]),
        alpha0_rad=float(extra["alpha"]),
        trim_positions=dict(model.trim_positions),
        throttle=float(extra["throttle"]),
    )


def fitted_derivatives(lin: Linearisation) -> tuple[LongitudinalDerivatives, LateralDerivatives]:
    """The bench's dimensional derivatives whose ``A``, ``B`` match the Jacobian's rows."""
    m, ix, iy, iz = lin.mass.m_kg, lin.mass.Ix_kgm2, lin.mass.Iy_kgm2, lin.mass.Iz_kgm2
    a, b, u0 = lin.a, lin.b, float(lin.x0[0])
    longitudinal = LongitudinalDerivatives(
        Xu=m * a[0, 0],
        Xw=m * a[0, 1],
        Zu=m * a[1, 0],
        Zw=m * a[1, 1],
        Zq=m * (a[1, 2] - u0),
        Zeta=m * b[1, 0],
        Mu=iy * a[2, 0],
        Mw=iy * a[2, 1],
        Mq=iy * a[2, 2],
        Meta=iy * b[2, 0],
    )
    lateral = LateralDerivatives(
        Yv=m * a[4, 4],
        Yzeta=m * b[4, 2],
        Lv=ix * a[5, 4],
        Lp=ix * a[5, 5],
        Lr=ix * a[5, 6],
        Lxi=ix * b[5, 1],
        Lzeta=ix * b[5, 2],
        Nv=iz * a[6, 4],
        Np=iz * a[6, 5],
        Nr=iz * a[6, 6],
        Nxi=iz * b[6, 1],
        Nzeta=iz * b[6, 2],
    )
    return longitudinal, lateral


def linearisation_modes(lin: Linearisation) -> list[Mode]:
    """The modes of the Jacobian itself (longitudinal and lateral blocks, psi left out)."""
    return longitudinal_modes_of(lin.a[LONGITUDINAL, LONGITUDINAL]) + lateral_modes_of(
        lin.a[LATERAL, LATERAL]
    )
