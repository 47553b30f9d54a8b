"""The RotorPy adapter against the real RotorPy (skipped only when RotorPy is not installed).

The flight test flies RotorPy's AscTec Hummingbird (its rotor drag, induced inflow, translational lift and
parasitic drag on, 5 ms motor lag, X frame) around RotorPy's circular trajectory in RotorPy's sinusoidal wind,
with the NN-NFTSMC's default gains, and bounds the tracking error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

rotorpy = pytest.importorskip("rotorpy", reason="RotorPy is not installed (pip install 'nnftsmc[rotorpy]')")

from rotorpy.controllers.quadrotor_control import SE3Control  # noqa: E402
from rotorpy.environments import Environment  # noqa: E402
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj  # noqa: E402
from rotorpy.vehicles.hummingbird_params import quad_params as hummingbird  # noqa: E402
from rotorpy.vehicles.multirotor import Multirotor, quat_dot  # noqa: E402
from rotorpy.wind.default_winds import SinusoidWind  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

import nnftsmc  # noqa: E402
from nnftsmc.integrations.rotorpy import (  # noqa: E402
    RotorPyController,
    euler_from_quaternion,
    euler_rate_from_body_rate,
    initial_state_on,
    params_from_rotorpy,
    quaternion_from_euler,
    reference_from_flat,
    state_from_rotorpy,
)

SIM_RATE = 200  # Hz: RotorPy's loop rate, our control rate
TRANSIENT = 2.0  # s: the start, where the attitude filter and the adaptation settle


def circle() -> ThreeDCircularTraj:
    """1 m radius at 1 m altitude, 0.2 Hz: 1.26 m/s, 1.58 m/s² centripetal."""
    return ThreeDCircularTraj(
        center=np.array([0.0, 0.0, 1.0]), radius=np.array([1.0, 1.0, 0.0]), freq=np.array([0.2, 0.2, 0.0])
    )


def fly(controller, *, t_final: float, wind=None, abstraction: str = "cmd_ctbm", rate: int = SIM_RATE) -> dict:
    traj = circle()
    vehicle = Multirotor(
        hummingbird, initial_state=initial_state_on(traj, hummingbird), control_abstraction=abstraction
    )
    env = Environment(vehicle=vehicle, controller=controller, trajectory=traj, wind_profile=wind, sim_rate=rate)
    return env.run(t_final=t_final, terminate=False)


def gusts() -> SinusoidWind:
    return SinusoidWind(amplitudes=np.array([2.0, 2.0, 0.5]), frequencies=np.array([0.3, 0.2, 0.5]))


def tracking_error(result: dict) -> np.ndarray:
    return np.linalg.norm(result["state"]["x"] - result["flat"]["x"], axis=1)


# --- parameters and conventions ------------------------------------------------------------------------------


def test_hummingbird_parameters_map_to_ours():
    p = params_from_rotorpy(hummingbird)
    assert p.mass == hummingbird["mass"]
    assert p.inertia == (hummingbird["Ixx"], hummingbird["Iyy"], hummingbird["Izz"])
    assert p.thrust_coefficient == hummingbird["k_eta"] and p.drag_coefficient == hummingbird["k_m"]
    assert p.motor_time_constant == hummingbird["tau_m"]
    assert (p.rotor_speed_min, p.rotor_speed_max) == (hummingbird["rotor_speed_min"], hummingbird["rotor_speed_max"])
    # X frame, rotors 0.17 m from the centre
    assert p.frame == "x"
    assert p.arm_length == pytest.approx(0.17, rel=1e-9)  # RotorPy writes 1/√2 to 11 digits
    # our hover thrust is RotorPy's weight
    assert p.hover_thrust == pytest.approx(hummingbird["mass"] * 9.81, rel=1e-12)
    # rotor drag linearised at hover: 4 k_d ω_h, ω_h = √(m g / 4 k_eta) ≈ 469 rad/s
    hover = math.sqrt(0.5 * 9.81 / (4 * 5.57e-6))
    assert p.translational_drag == pytest.approx((4 * 1.19e-4 * hover, 4 * 1.19e-4 * hover, 4 * 2.32e-4 * hover))
    assert params_from_rotorpy(hummingbird, aero=False).translational_drag == (0.0, 0.0, 0.0)
    assert p.rotor_inertia == 0.0 and p.angular_drag_quadratic == (0.0, 0.0, 0.0)


def test_euler_angles_agree_with_scipy_and_round_trip():
    rng = np.random.default_rng(7)
    for _ in range(200):
        att = rng.uniform([-math.pi, -1.5, -math.pi], [math.pi, 1.5, math.pi])
        q = quaternion_from_euler(att)
        # scipy's intrinsic ZYX is (ψ, θ, φ); RotorPy reads q with scipy as [i, j, k, w]
        expected = Rotation.from_euler("ZYX", att[::-1]).as_quat()
        assert np.allclose(q, expected) or np.allclose(q, -expected)
        assert np.allclose(euler_from_quaternion(q), att, atol=1e-12)


def test_euler_rates_match_rotorpys_quaternion_kinematics():
    # Integrate RotorPy's own q̇ (body rate ω) over a short time: the Euler angles must move by η̇ dt.
    rng = np.random.default_rng(11)
    for _ in range(50):
        att = rng.uniform([-1.0, -1.0, -3.0], [1.0, 1.0, 3.0])
        w = rng.uniform(-2.0, 2.0, 3)
        q = quaternion_from_euler(att)
        h = 1e-6
        q_plus = q + h * quat_dot(q, w)
        q_minus = q - h * quat_dot(q, w)
        finite_difference = (euler_from_quaternion(q_plus) - euler_from_quaternion(q_minus)) / (2 * h)
        assert np.allclose(euler_rate_from_body_rate(att, w), finite_difference, atol=1e-6)


def test_state_and_reference_conversion():
    att = np.array([0.1, -0.2, 0.3])
    state = {"x": [1.0, 2.0, 3.0], "v": [0.1, 0.2, 0.3], "q": 2.0 * quaternion_from_euler(att), "w": [0.0, 0.0, 0.5]}
    ours = state_from_rotorpy(state)
    assert np.allclose(ours["position"], [1, 2, 3]) and np.allclose(ours["velocity"], [0.1, 0.2, 0.3])
    assert np.allclose(ours["attitude"], att)  # q need not be normalised
    assert np.allclose(ours["attitude_rate"], euler_rate_from_body_rate(att, [0.0, 0.0, 0.5]))
    flat = circle().update(1.0)
    ref = reference_from_flat(flat)
    assert np.array_equal(ref["position"], flat["x"]) and np.array_equal(ref["acceleration"], flat["x_ddot"])
    assert ref["yaw_acceleration"] == 0.0
    assert reference_from_flat({"x": [0, 0, 1], "x_dot": [0, 0, 0], "x_ddot": [0, 0, 0]})["yaw"] == 0.0


def test_unsupported_abstraction_is_refused():
    with pytest.raises(ValueError, match="control_abstraction"):
        RotorPyController(hummingbird, control_abstraction="cmd_ctbr")
    with pytest.raises(ValueError, match="unknown controller"):
        RotorPyController(hummingbird, "no-such-law")


def test_hover_command_is_the_weight_and_unsaturated():
    c = RotorPyController(hummingbird)
    assert c.gain_set == "flight"
    # at rest exactly on a constant reference: the command is the weight, no moment, rotors at hover speed
    state = {"x": np.array([0.0, 0.0, 1.0]), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.zeros(3)}
    flat = {"x": np.array([0.0, 0.0, 1.0]), "x_dot": np.zeros(3), "x_ddot": np.zeros(3), "yaw": 0.0, "yaw_dot": 0.0}
    cmd = c.update(0.0, state, flat)
    assert cmd["cmd_thrust"] == pytest.approx(0.5 * 9.81, rel=1e-9)
    assert np.allclose(cmd["cmd_moment"], 0.0, atol=1e-12)
    hover = math.sqrt(0.5 * 9.81 / (4 * 5.57e-6))
    assert np.allclose(cmd["cmd_motor_speeds"], hover, rtol=1e-9)
    assert np.allclose(cmd["cmd_q"], [0, 0, 0, 1])
    assert not c.last_saturated
    # rolling at 20 rad/s: the paper's law asks for a braking moment beyond the rotors (negative rotor thrusts)
    paper = RotorPyController(hummingbird, gains=nnftsmc.paper_gains("nn-nftsmc"))
    assert paper.gain_set == "flight"  # the paper's entries went over the flight set, every key of it
    paper.update(0.0, {**state, "w": np.zeros(3)}, flat)
    spin = {**state, "w": np.array([20.0, 0.0, 0.0])}
    cmd = paper.update(0.005, spin, flat)
    assert cmd["cmd_moment"][0] < 0 and np.any(cmd["cmd_motor_thrusts"] < 0)
    assert paper.last_saturated
    # the flight gains brake as hard as the rotors can, and no harder: every rotor inside its range
    cmd = c.update(0.005, spin, flat)
    assert cmd["cmd_moment"][0] < 0
    assert np.all(cmd["cmd_motor_thrusts"] >= -1e-9)
    assert np.all(cmd["cmd_motor_speeds"] <= hummingbird["rotor_speed_max"] * (1 + 1e-9))
    assert not c.last_saturated


# --- flying RotorPy's vehicle ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def gusty_circle() -> dict:
    return fly(RotorPyController(hummingbird), t_final=10.0, wind=gusts())


def test_nn_nftsmc_tracks_rotorpys_circle_in_wind(gusty_circle):
    """Measured (RotorPy 3.0.0, 200 Hz, the adapter's default design: for ``ekf-mocap`` with the rule's 4×
    sensing margin, a perfect state flown): RMS 5.9 mm after 2 s; designed for the perfect state it flies
    (``sensing="perfect"``), 0.95 mm and max 2.0 mm after 2 s, max 2.9 cm in the first 2 s."""
    r = gusty_circle
    assert r["exit"].name == "TIMEOUT"  # ran the full 10 s: no fly-away, over-speed or over-spin exit
    assert r["time"][-1] == pytest.approx(10.0)
    e = tracking_error(r)
    after = r["time"] >= TRANSIENT
    assert math.sqrt(np.mean(e[after] ** 2)) < 1e-2
    exact = fly(RotorPyController(hummingbird, sensing="perfect"), t_final=10.0, wind=gusts())
    e_exact = tracking_error(exact)
    assert math.sqrt(np.mean(e_exact[exact["time"] >= TRANSIENT] ** 2)) < 2e-3
    assert e[after].max() < 1.5e-2
    assert e.max() < 0.1
    # the rotors never hit their limits along the way (measured: 151 to 652 rad/s of 0 to 1500)
    speeds = r["state"]["rotor_speeds"]
    assert speeds.min() > hummingbird["rotor_speed_min"] and speeds.max() < hummingbird["rotor_speed_max"]


def test_nn_nftsmc_beats_rotorpys_own_se3_controller_on_the_same_flight(gusty_circle):
    """RotorPy's SE3Control (its default gains) gives RMS 13.7 cm after 2 s on this flight: ours is > 10×
    smaller."""
    ours = tracking_error(gusty_circle)
    theirs_result = fly(SE3Control(hummingbird), t_final=10.0, wind=gusts())
    theirs = tracking_error(theirs_result)
    after = gusty_circle["time"] >= TRANSIENT
    rms_ours = math.sqrt(np.mean(ours[after] ** 2))
    rms_theirs = math.sqrt(np.mean(theirs[theirs_result["time"] >= TRANSIENT] ** 2))
    assert rms_theirs > 10 * rms_ours


def test_motor_speed_abstraction_flies_the_same_as_thrust_and_moments():
    a = fly(RotorPyController(hummingbird), t_final=1.0, abstraction="cmd_ctbm")
    b = fly(
        RotorPyController(hummingbird, control_abstraction="cmd_motor_speeds"),
        t_final=1.0,
        abstraction="cmd_motor_speeds",
    )
    assert np.allclose(a["state"]["x"], b["state"]["x"], atol=1e-9)
    assert np.allclose(a["control"]["cmd_motor_speeds"], b["control"]["cmd_motor_speeds"], rtol=1e-9)


def test_at_100_hz_the_flight_gains_fly_where_the_paper_gains_diverge():
    """The paper's gains are tuned for 1 kHz and 200 Hz on a plant without rotor limits; at RotorPy's default
    100 Hz they diverge on the gusty circle, where the default flight gains (designed for 100 Hz and an EKF with
    the rule's 4× sensing margin) hold it within millimetres (measured: RMS 5.4 mm after 2 s; docs/FLIGHT_STUDY.md
    has the whole study)."""
    paper = fly(RotorPyController(hummingbird, gains=nnftsmc.paper_gains("nn-nftsmc")), t_final=10.0, wind=gusts(), rate=100)
    flight = fly(RotorPyController(hummingbird), t_final=10.0, wind=gusts(), rate=100)
    after = flight["time"] >= TRANSIENT
    e = tracking_error(flight)
    assert flight["exit"].name == "TIMEOUT" and math.sqrt(np.mean(e[after] ** 2)) < 1e-2 and e[after].max() < 1.5e-2
    assert tracking_error(paper).max() > 1.0


def test_a_second_run_with_the_same_controller_starts_afresh():
    c = RotorPyController(hummingbird)
    first = fly(c, t_final=1.0)
    second = fly(c, t_final=1.0)  # RotorPy restarts at t = 0: the law resets instead of refusing
    assert np.array_equal(first["state"]["x"], second["state"]["x"])


@pytest.mark.parametrize("name", ["se3", "pid"])
def test_other_laws_plug_in_too(name):
    """Our geometric SE(3) and cascaded PID through the same adapter, 3 s on the calm circle."""
    r = fly(RotorPyController(hummingbird, name), t_final=3.0)
    assert r["exit"].name == "TIMEOUT"
    e = tracking_error(r)
    assert e.max() < 0.1  # measured: se3 2.4 cm, pid 3.6 cm


def test_the_flight_gains_for_an_estimate_hold_the_circle_under_its_velocity_noise_at_100_hz():
    """Issue 18: velocity noise of 2 cm/s on the state the law is given. Designed for a perfect state the law
    left the 0.5 m envelope (measured 380 mm RMS over 10 s); designed for the default estimator (the adapter's
    default) 2.9 mm. Calm air, RotorPy 3.0, aerodynamics on."""
    noise = {"velocity": 0.02, "seed": 3}
    default = RotorPyController(hummingbird, noise=noise, sensing="ekf-mocap")
    assert default.sensor.noise["velocity"] == 0.02
    r = fly(default, t_final=10.0, rate=100)
    e = tracking_error(r)[r["time"] >= TRANSIENT]
    assert r["exit"].name == "TIMEOUT" and math.sqrt(np.mean(e**2)) < 1e-2
    blind = fly(RotorPyController(hummingbird, noise=noise, sensing="perfect"), t_final=10.0, rate=100)
    e_blind = tracking_error(blind)[blind["time"] >= TRANSIENT]
    assert math.sqrt(np.mean(e_blind**2)) > 10 * math.sqrt(np.mean(e**2))
    with pytest.raises(ValueError, match="sensing"):
        RotorPyController(hummingbird, "pid", sensing="mocap")
