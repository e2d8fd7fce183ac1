"""A JSBSim aircraft's linearisation written as a bench linear aircraft file (TOML).

The file is an ordinary ``configs/aircraft`` file (``plant.aircraft``): mass and principal
moments, the trim in body axes, the dimensional derivatives fitted to the Jacobian
(``plant.jsbsim_linear.fitted_derivatives``) and the same PCUs; its comments say where it
came from and what the bench's schema could not hold.
"""

from __future__ import annotations

import math

from plant.aircraft import Aircraft
from plant.errors import ModelError


def _number(value: float) -> str:
    """A float TOML reads back to the same double."""
    return repr(float(value))


def linear_aircraft_toml(aircraft: Aircraft) -> str:
    """The text of the linear aircraft file of a JSBSim ``aircraft``."""
    model = aircraft.jsbsim
    if model is None or aircraft.longitudinal is None:
        raise ModelError(f"{aircraft.name} is not a JSBSim aircraft: nothing to linearise")
    lin, spec = model.linearisation, model.spec
    cond = spec.condition
    speed = f"{cond.tas_m_s} m/s true" if cond.tas_m_s is not None else f"Mach {cond.mach}"
    dropped = lin.dropped()
    positions = ", ".join(f"{p} = {v:.6g} rad" for p, v in lin.trim_positions.items())
    lines = [
        f"# Linearised by `hilbench linearize` from {aircraft.source_path.name} (JSBSim model",
        f"# {spec.model!r}) trimmed in level flight at {cond.altitude_m} m, {speed}:",
        f"# Mach {lin.mach:.4f}, alpha {math.degrees(lin.alpha0_rad):.4f} deg,"
        f" throttle {lin.throttle:.4f}, {positions}.",
        "# Central-difference Jacobian of JSBSim's state derivatives (plant/jsbsim_linear.py),",
        "# altitude held. Body axes at trim; L and N are the model's p' and r' rows times Ix and",
        f"# Iz (its Ixz = {lin.ixz_kgm2:.6g} kg m^2 folded in). Not held by this schema, left out:",
        f"# Xq = {dropped['Xq']:.6g} N s/rad, Xeta = {dropped['Xeta']:.6g} N/rad,"
        f" Yp = {dropped['Yp']:.6g} N s/rad,",
        f"# Yr = {dropped['Yr']:.6g} N s/rad, Yxi = {dropped['Yxi']:.6g} N/rad; largest"
        f" longitudinal-lateral cross term {dropped['max_cross_coupling']:.3g} (SI).",
        f'name = "{aircraft.name}_linear"',
        f'reference = "linearisation of {aircraft.name} ({aircraft.reference})"'.replace("\\", "/"),
        "",
        "[mass]",
    ]
    mass = aircraft.require_mass()
    lines += [
        f"m_kg = {_number(mass.m_kg)}",
        f"Ix_kgm2 = {_number(mass.Ix_kgm2)}",
        f"Iy_kgm2 = {_number(mass.Iy_kgm2)}",
        f"Iz_kgm2 = {_number(mass.Iz_kgm2)}",
        "",
        "[trim]",
        f"U0_m_s = {_number(aircraft.trim.U0_m_s)}",
        f"W0_m_s = {_number(aircraft.trim.W0_m_s)}",
        f"theta0_deg = {_number(math.degrees(aircraft.trim.theta0_rad))}",
        f"rho_kg_m3 = {_number(lin.rho_kg_m3)}",
        "",
        "[longitudinal]",
    ]
    lines += [
        f"{name} = {_number(getattr(aircraft.longitudinal, name))}"
        for name in aircraft.longitudinal.__struct_fields__
    ]
    lines += ["", "[lateral]"]
    lines += [
        f"{name} = {_number(getattr(aircraft.lateral, name))}"
        for name in aircraft.lateral.__struct_fields__
    ]
    for surface, spec_act in aircraft.actuators.items():
        lines += [
            "",
            f"[actuators.{surface}]",
            f"tau_s = {_number(spec_act.tau_s)}",
            f"limit_deg = {_number(math.degrees(spec_act.limit_rad))}",
            f"rate_limit_dps = {_number(math.degrees(spec_act.rate_limit_rad_s))}",
        ]
    return "\n".join(lines) + "\n"
