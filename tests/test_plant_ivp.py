"""The "paper" plant against an independent integration of SPEC §1.1 by scipy's solve_ivp (DOP853, tight
tolerances) under random piecewise-constant commands and disturbances. Everything below — the model, the
mixer inverse for Ω_r, the friction signs — is written from the SPEC text, not from the Rust code."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import nnftsmc


def spec_rhs(params: nnftsmc.QuadrotorParams, thrust: float, torque, dist_kind: str, d_lin, d_ang,
             gyroscopic: bool = True, signed_friction: bool = True):
    m, (ix, iy, iz) = params.mass, params.inertia
    jr, b, d, l = params.rotor_inertia, params.thrust_coefficient, params.drag_coefficient, params.arm_length
    kfa = np.array(params.angular_drag_quadratic)
    klin = np.array(params.angular_drag_linear)
    kft = np.array(params.translational_drag)
    g = params.gravity
    tp, tt, ts = torque
    # SPEC §1.3 inverse mixer, negative squares clipped to 0; Ω_r = ω1 − ω2 + ω3 − ω4
    sq = np.array([
        thrust / (4 * b) - tt / (2 * l * b) - ts / (4 * d),
        thrust / (4 * b) - tp / (2 * l * b) + ts / (4 * d),
        thrust / (4 * b) + tt / (2 * l * b) - ts / (4 * d),
        thrust / (4 * b) + tp / (2 * l * b) + ts / (4 * d),
    ])
    w = np.sqrt(np.maximum(sq, 0.0))
    omega_r = (w[0] - w[1] + w[2] - w[3]) if gyroscopic else 0.0
    if dist_kind == "force":
        d_lin, d_ang = np.asarray(d_lin) / m, np.asarray(d_ang) / np.array([ix, iy, iz])

    def f(_t, x):
        _, _, _, vx, vy, vz, phi, theta, psi, p, q, r = x
        cf, sf, ct, st, cs, ss = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
        # friction against the motion: Kfa η̇|η̇| (and Set C's linear term k η̇)
        rates = np.array([p, q, r])
        fr = kfa * rates * (np.abs(rates) if signed_friction else rates) + klin * rates
        dp = ((iy - iz) * q * r - fr[0] - jr * omega_r * q + tp) / ix + d_ang[0]
        dq = ((iz - ix) * p * r - fr[1] + jr * omega_r * p + tt) / iy + d_ang[1]
        dr = ((ix - iy) * p * q - fr[2] + ts) / iz + d_ang[2]
        ax = (cf * st * cs + sf * ss) * thrust / m - kft[0] * vx / m + d_lin[0]
        ay = (cf * st * ss - sf * cs) * thrust / m - kft[1] * vy / m + d_lin[1]
        az = cf * ct * thrust / m - g - kft[2] * vz / m + d_lin[2]
        return [vx, vy, vz, ax, ay, az, p, q, r, dp, dq, dr]

    return f


def plant_vector(plant: nnftsmc.Plant) -> np.ndarray:
    return np.concatenate([plant.position, plant.velocity, plant.attitude, plant.attitude_rate])


def fly(preset: str, kind: str, seed: int, **model):
    """Flies the plant and the SPEC model (with `model` variations) side by side; returns the largest
    difference of any state component at the ends of the pieces, and the largest excursion from x0."""
    rng = np.random.default_rng(seed)
    params = nnftsmc.QuadrotorParams.preset(preset).with_uncertainty(0.1, [0.05, -0.05, 0.1])
    dt, steps_per_piece, pieces = 1e-3, 80, 12
    x0 = dict(
        position=rng.uniform(-1, 1, 3),
        velocity=rng.uniform(-0.5, 0.5, 3),
        attitude=rng.uniform(-0.3, 0.3, 3),
        attitude_rate=rng.uniform(-3, 3, 3),
    )
    plant = nnftsmc.Plant(params, "paper")
    plant.reset(**x0)
    x = np.concatenate([x0["position"], x0["velocity"], x0["attitude"], x0["attitude_rate"]])
    inertia = np.array(params.inertia)
    worst = 0.0
    for _ in range(pieces):
        thrust = params.hover_thrust * rng.uniform(0.7, 1.3)
        torque = 0.3 * inertia * rng.uniform(-1, 1, 3)  # angular accelerations of order 0.3 rad/s²
        d_lin = rng.uniform(-0.2, 0.2, 3) * (params.mass if kind == "force" else 1.0)
        d_ang = rng.uniform(-0.2, 0.2, 3) * (inertia if kind == "force" else 1.0)
        for _ in range(steps_per_piece):
            plant.step(thrust, torque, dt, {"kind": kind, "linear": d_lin, "angular": d_ang})
        rhs = spec_rhs(params, thrust, torque, kind, d_lin, d_ang, **model)
        sol = solve_ivp(rhs, (0.0, steps_per_piece * dt), x, method="DOP853", rtol=1e-12, atol=1e-12)
        assert sol.success
        x = sol.y[:, -1]
        worst = max(worst, float(np.max(np.abs(plant_vector(plant) - x))))
    assert plant.t == pytest.approx(pieces * steps_per_piece * dt, abs=1e-12)
    return worst, float(np.max(np.abs(x - np.concatenate(list(x0.values())))))


TOLERANCE = 1e-8  # RK4 at 1 kHz over ~1 s: local error ~ dt⁵ times derivatives of order 1


@pytest.mark.parametrize("preset, kind, seed", [("A", "force", 1), ("A", "acceleration", 2), ("C", "force", 3)])
def test_paper_plant_matches_solve_ivp(preset: str, kind: str, seed: int) -> None:
    worst, moved = fly(preset, kind, seed)
    assert worst < TOLERANCE, worst
    assert moved > 1e-1  # the state travelled far: agreement is not trivial


@pytest.mark.parametrize("variation", [{"gyroscopic": False}, {"signed_friction": False}])
def test_the_comparison_sees_the_gyroscopic_term_and_the_friction_sign(variation) -> None:
    # Set A: the model without Jr Ω_r, or with the literature's φ̇² friction, is far outside the tolerance.
    worst, _ = fly("A", "force", 1, **variation)
    assert worst > 100 * TOLERANCE, worst
