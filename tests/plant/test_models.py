"""Linear models: (3.42) reduction, mass-matrix eigenvalues, ZOH stepping, modes, the plant."""

from __future__ import annotations

import math

import control
import msgspec
import numpy as np
import pytest
import scipy.linalg
from numpy.polynomial import Polynomial

from plant.aircraft import Aircraft, load_aircraft
from plant.aircraft_plant import AircraftPlant, combined_state_space
from plant.discrete import ZohStepper
from plant.lateral import lateral_state_space, pure_roll, pure_yaw
from plant.longitudinal import longitudinal_matrices, longitudinal_state_space
from plant.modes import aircraft_modes
from plant.short_period import book_state_space, q_over_eta
from plant.state import GRAVITY_M_S2, Surfaces

G = GRAVITY_M_S2


def _combat() -> Aircraft:
    return load_aircraft("combat_seed")


def _modes(aircraft: Aircraft) -> dict[str, object]:
    return {m.name: m for m in aircraft_modes(aircraft)}


def test_longitudinal_reduces_to_3_42_entry_by_entry() -> None:
    ac = _combat()
    d, m, iy, u0 = ac.longitudinal, ac.mass.m_kg, ac.mass.Iy_kgm2, ac.trim.U0_m_s
    assert d is not None and d.Zq == d.Zwdot == d.Mwdot == d.Mu == 0.0
    w0 = 3.0  # exercise the W0 term as well
    trim = msgspec.structs.replace(ac.trim, W0_m_s=w0)
    seed_a = np.array(
        [
            [d.Xu / m, d.Xw / m, -w0, -G],
            [d.Zu / m, d.Zw / m, u0, 0.0],
            [0.0, d.Mw / iy, d.Mq / iy, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ]
    )
    seed_b = np.array([[0.0], [d.Zeta / m], [d.Meta / iy], [0.0]])
    ss = longitudinal_state_space(ac.mass, trim, d)
    np.testing.assert_allclose(np.asarray(ss.A), seed_a, rtol=1e-14, atol=0.0)
    np.testing.assert_allclose(np.asarray(ss.B), seed_b, rtol=1e-14, atol=0.0)


def _laplace_roots(e: np.ndarray, a_prime: np.ndarray) -> np.ndarray:
    """Roots of det(s E - A') expanded as a polynomial determinant (Laplace domain)."""

    def det(rows: list[list[Polynomial]]) -> Polynomial:
        if len(rows) == 1:
            return rows[0][0]
        total = Polynomial([0.0])
        for j, entry in enumerate(rows[0]):
            minor = [row[:j] + row[j + 1 :] for row in rows[1:]]
            total = total + (-1) ** j * entry * det(minor)
        return total

    n = e.shape[0]
    mat = [[Polynomial([-a_prime[i, j], e[i, j]]) for j in range(n)] for i in range(n)]
    return det(mat).roots()


def test_mass_matrix_eigenvalues_match_an_independent_solution_of_3_34_to_3_36() -> None:
    ac = load_aircraft("boeing747_cruise")  # Zq, Zwdot and Mwdot all non-zero
    d = ac.longitudinal
    assert d is not None and d.Zq != 0.0 and d.Zwdot != 0.0 and d.Mwdot != 0.0
    trim = msgspec.structs.replace(ac.trim, theta0_rad=math.radians(2.4), W0_m_s=4.0)
    e, a_prime, _, _ = longitudinal_matrices(ac.mass, trim, d)
    ours = np.sort_complex(
        np.linalg.eigvals(np.asarray(longitudinal_state_space(ac.mass, trim, d).A))
    )
    generalized = np.sort_complex(scipy.linalg.eigvals(a_prime, e))
    laplace = np.sort_complex(_laplace_roots(e, a_prime))
    np.testing.assert_allclose(ours, generalized, rtol=1e-9)
    np.testing.assert_allclose(ours, laplace, rtol=1e-6)
    # and the mass-matrix terms matter: dropping them moves the short period
    plain = msgspec.structs.replace(d, Zq=0.0, Zwdot=0.0, Mwdot=0.0)
    plain_evs = np.linalg.eigvals(np.asarray(longitudinal_state_space(ac.mass, trim, plain).A))
    assert np.max(np.abs(np.sort_complex(plain_evs) - ours)) > 1e-3


def test_zoh_stepper_matches_forced_response_over_10_s() -> None:
    system, _ = combined_state_space(_combat())
    dt = 0.01
    t = np.arange(0.0, 10.0 + dt / 2, dt)
    u = np.vstack([0.01 * np.sin(2.0 * t), 0.02 * (t > 1.0), -0.01 * np.cos(0.7 * t) * (t > 3.0)])
    x0 = np.zeros(system.nstates)
    x0[1], x0[5] = 1.0, 0.5
    reference = control.forced_response(system.sample(dt, method="zoh"), t, u, X0=x0)
    expected = np.asarray(reference.states)
    stepper = ZohStepper(system, dt)
    stepper.reset(x0)
    ours = [x0.copy()]
    for k in range(len(t) - 1):
        ours.append(stepper.step(u[:, k]).copy())
    np.testing.assert_allclose(np.array(ours).T, expected, rtol=0.0, atol=1e-9)
    # and the discretisation is exact against the continuous-time solution too
    continuous = control.forced_response(system, t, np.repeat(u[:, :1], len(t), axis=1), X0=x0)
    stepper.reset(x0)
    for _ in range(len(t) - 1):
        stepper.step(u[:, 0])
    np.testing.assert_allclose(stepper.x, np.asarray(continuous.states)[:, -1], atol=1e-6)


def test_book_state_space_realises_the_book_transfer_functions() -> None:
    book = load_aircraft("combat_book").short_period
    assert book is not None
    ss = book_state_space(book)
    w = np.logspace(-1, 2, 25)
    q_ours = control.ss2tf(ss[1, 0])
    np.testing.assert_allclose(
        np.asarray(q_ours(1j * w)).ravel(), np.asarray(q_over_eta(book)(1j * w)).ravel(), rtol=1e-9
    )
    alpha = control.ss2tf(ss[0, 0])
    expected = book.K * book.T2_s / ((1j * w) ** 2 + book.A1 * 1j * w + book.A2)
    np.testing.assert_allclose(np.asarray(alpha(1j * w)).ravel(), expected, rtol=1e-9)


def test_combat_seed_modes_sit_in_the_spec_ranges() -> None:
    modes = _modes(_combat())
    sp, ph = modes["short_period"], modes["phugoid"]
    assert sp.wn_rad_s == pytest.approx(6.0, abs=0.05) and sp.zeta == pytest.approx(0.28, abs=0.01)
    assert ph.period_s > 40.0 and 0.0 < ph.zeta < 0.2
    dutch, roll, spiral = modes["dutch_roll"], modes["roll_subsidence"], modes["spiral"]
    assert 3.0 <= dutch.period_s <= 10.0 and dutch.zeta > 0.0
    assert roll.time_constant_s == pytest.approx(0.5, abs=0.05)
    assert not spiral.stable
    assert -60.0 <= spiral.time_constant_s <= -30.0  # divergent, 0.5-1 min


def test_pure_roll_and_pure_yaw_approximations_and_the_Nv_sign() -> None:
    ac = _combat()
    roll = pure_roll(ac.mass, ac.lateral)
    assert roll.T_R_s == pytest.approx(ac.mass.Ix_kgm2 / -ac.lateral.Lp)
    assert roll.p_step(roll.T_R_s, 0.1) == pytest.approx(
        0.1 * roll.p_ss_per_xi * (1 - math.exp(-1))
    )
    assert _modes(ac)["roll_subsidence"].time_constant_s == pytest.approx(roll.T_R_s, rel=0.05)
    yaw = pure_yaw(ac.mass, ac.trim, ac.lateral)
    assert yaw.wn_rad_s == pytest.approx(_modes(ac)["dutch_roll"].wn_rad_s, rel=0.05)
    assert yaw.zeta == pytest.approx(0.1, abs=0.005)
    # Period and damping both fall as 1/sqrt(V) with the derivatives held.
    fast = pure_yaw(
        ac.mass, msgspec.structs.replace(ac.trim, U0_m_s=4 * ac.trim.U0_m_s), ac.lateral
    )
    assert fast.period_s == pytest.approx(yaw.period_s / 2.0, rel=0.01)
    assert fast.zeta == pytest.approx(yaw.zeta / 2.0, rel=1e-9)
    # Convention: Nv > 0 is weathercock-stable. Flip it and the directional mode diverges.
    flipped = msgspec.structs.replace(
        ac, lateral=msgspec.structs.replace(ac.lateral, Nv=-ac.lateral.Nv)
    )
    a = np.asarray(lateral_state_space(flipped.mass, flipped.trim, flipped.lateral).A)
    assert np.max(np.linalg.eigvals(a).real) > 0.5
    assert math.isnan(pure_yaw(flipped.mass, flipped.trim, flipped.lateral).wn_rad_s)


def test_boeing747_converted_modes_equal_the_sources_own_units() -> None:
    # The report's mass-normalised derivatives in ft/s units, without Ixz, assembled directly.
    g_ft, u0 = 32.174, 871.0
    e = np.diag([1.0, 1.0 - 0.00614, 1.0, 1.0])
    e[2, 1] = 0.000160
    a_prime = np.array(
        [
            [-0.0200, 0.0159, 0.0, -g_ft],
            [-0.0424, -0.401, -6.71 + u0, 0.0],
            [-0.623e-4, -0.00190, -0.401, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ]
    )
    source_long = np.sort_complex(scipy.linalg.eigvals(a_prime, e))
    a_lat = np.array(
        [
            [-0.0605, 0.0, -u0, g_ft],
            [-0.0016, -0.4592, 0.2875, 0.0],
            [0.0011, -0.0118, -0.1465, 0.0],
            [0.0, 1.0, 0.0, 0.0],
        ]
    )
    source_lat = np.sort_complex(np.linalg.eigvals(a_lat))
    modes = _modes(load_aircraft("boeing747_cruise"))
    ours_long = np.sort_complex(
        np.array(modes["short_period"].eigenvalues + modes["phugoid"].eigenvalues)
    )
    ours_lat = np.sort_complex(
        np.array(
            modes["roll_subsidence"].eigenvalues
            + modes["dutch_roll"].eigenvalues
            + modes["spiral"].eigenvalues
        )
    )
    np.testing.assert_allclose(ours_long, source_long, rtol=2e-3, atol=1e-5)
    np.testing.assert_allclose(ours_lat, source_lat, rtol=2e-3, atol=1e-5)
    assert modes["short_period"].period_s < modes["phugoid"].period_s / 10


def test_plant_steady_pull_reads_two_g_and_level_flight_one_g() -> None:
    ac = load_aircraft("combat_book")
    plant = AircraftPlant(ac, 0.01)
    level = plant.reset()
    assert level.nz_g == pytest.approx(1.0, abs=1e-12) and level.az == pytest.approx(-G)
    book = ac.short_period
    assert book is not None
    eta = G / ac.trim.U0_m_s * book.A2 / book.K  # q_ss = g / U0 -> one extra g
    for _ in range(1500):
        state = plant.step(0.01, Surfaces(eta_rad=eta))
    assert state.q == pytest.approx(G / ac.trim.U0_m_s, rel=1e-4)
    # theta has grown by q t, so the gravity share is cos(theta); the manoeuvre share is 1 g.
    assert state.nz_g == pytest.approx(1.0 + math.cos(state.theta), abs=1e-4)
    assert state.alpha == pytest.approx(eta * book.K * book.T2_s / book.A2, rel=1e-4)


def test_plant_step_dt_is_cached_and_exact_for_any_split() -> None:
    plant_a, plant_b = AircraftPlant(_combat(), 0.01), AircraftPlant(_combat(), 0.01)
    surfaces = Surfaces(eta_rad=0.01, xi_rad=0.02, zeta_rad=-0.01)
    for _ in range(100):
        a = plant_a.step(0.01, surfaces)
    for _ in range(200):
        b = plant_b.step(0.005, surfaces)
    np.testing.assert_allclose(plant_a.x, plant_b.x, rtol=1e-9, atol=1e-12)
    assert a.t_s == pytest.approx(b.t_s)
    assert a.phi > 0.0 and a.psi != 0.0  # aileron right rolls right; heading integrates


def test_plant_state_read_now_and_then_equals_the_state_read_every_step() -> None:
    """``advance`` leaves the derived outputs for later: reading them every 7th step gives the
    same states, at those steps, as reading them at every step, and the same final ``x``."""
    every_step, now_and_then = AircraftPlant(_combat(), 0.01), AircraftPlant(_combat(), 0.01)
    for k in range(1, 50):
        surfaces = Surfaces(eta_rad=0.001 * k, xi_rad=-0.002 * k, zeta_rad=0.0005 * k)
        eager = every_step.step(0.01, surfaces)
        now_and_then.advance(0.01, surfaces)
        if k % 7 == 0:
            assert now_and_then.state == eager
            assert now_and_then.state.surfaces == surfaces
    np.testing.assert_array_equal(now_and_then.x, every_step.x)
    assert now_and_then.state == every_step.state
    reset = now_and_then.reset({"q": 0.1})
    assert now_and_then.state is reset and reset.q == pytest.approx(0.1) and reset.t_s == 0.0
