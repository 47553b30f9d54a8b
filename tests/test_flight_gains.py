"""Flight gains from Python: `nnftsmc.flight_gains`, the rigid-body default of `simulate` / `simulate_batch` /
the gym environment, `paper_gains`, the `frame` parameter, and bad input naming the culprit."""

from __future__ import annotations

import math

import numpy as np
import pytest

import nnftsmc

SET_A = nnftsmc.QuadrotorParams.preset("A")


@pytest.mark.parametrize("name", ["nn-nftsmc", "nn-nftsmc-st", "nftsmc", "gftsmc"])
def test_flight_gains_are_a_gains_dict_every_entry_point_accepts(name):
    g = nnftsmc.flight_gains(name, SET_A, 100)
    assert set(g) == set(nnftsmc.default_gains(name))
    assert g["actuator_limits"] == 1.0 and g["motor_lag"] == 1.0
    assert g != nnftsmc.default_gains(name)
    c = nnftsmc.Controller(name, SET_A, g)
    assert c.gains == g
    r = nnftsmc.simulate(3, name, "rigid-body", 0.01, gains=g, duration=2.0)
    assert r.gains == g
    b = nnftsmc.simulate_batch([3], controller=name, plant="rigid-body", dt=0.01, gains=g, duration=2.0)
    assert b.completed[0]


def test_the_rule_follows_the_rate():
    slow = nnftsmc.flight_gains("nn-nftsmc", SET_A, 100)
    fast = nnftsmc.flight_gains("nn-nftsmc", SET_A, 1000)
    # observers within R dt <= 0.3 at every rate
    for g, rate in ((slow, 100), (fast, 1000)):
        assert g["position.observer.r"] / rate <= 0.3 + 1e-12
        assert g["attitude_filter.r"] / rate <= 0.3 + 1e-12
    # at 1 kHz the motor-lag lead lets the attitude loop run faster than at 100 Hz
    assert fast["motor_lead"] > slow["motor_lead"] == 1.0
    assert fast["attitude.beta"][0] < slow["attitude.beta"][0]


def test_simulate_flies_flight_gains_on_the_rigid_body_and_the_paper_set_on_the_paper_plant():
    rigid = nnftsmc.simulate(3, plant="rigid-body", dt=0.01)
    assert rigid.gain_set == "flight"
    # designed for the run's sensing: a perfect state without noise, the estimate's with it
    assert rigid.gains == nnftsmc.flight_gains("nn-nftsmc", SET_A, 100, sensing="perfect")
    assert rigid.completed and rigid.metrics["steady_state_rms_norm"] < 1e-3
    noisy = nnftsmc.simulate(3, plant="rigid-body", dt=0.01, noise={"preset": "ekf-mocap", "seed": 4})
    assert noisy.gains == nnftsmc.flight_gains("nn-nftsmc", SET_A, 100) != rigid.gains
    assert noisy.completed and noisy.metrics["steady_state_rms_norm"] < 1e-2
    paper = nnftsmc.simulate(3, dt=1e-3, duration=1.0)
    assert paper.gain_set == "default" and paper.gains == nnftsmc.default_gains("nn-nftsmc")
    # the paper's set on the rigid body, explicitly
    explicit = nnftsmc.simulate(3, plant="rigid-body", dt=1e-3, duration=1.0, gains=nnftsmc.paper_gains("nn-nftsmc"))
    assert explicit.gains == nnftsmc.default_gains("nn-nftsmc")
    # a user's entry goes over the flight set
    tweaked = nnftsmc.simulate(3, plant="rigid-body", dt=0.01, duration=1.0, gains={"position.k1": 3.0})
    assert tweaked.gain_set == "flight" and tweaked.gains["position.k1"] == [3.0] * 3
    assert tweaked.gains["actuator_limits"] == 1.0
    # baselines without a rule fly their defaults everywhere
    pid = nnftsmc.simulate(3, "pid", "rigid-body", 0.01, duration=1.0)
    assert pid.gain_set == "default"


def test_simulate_takes_the_gain_set_and_the_rate_like_montecarlo():
    # the paper's set on the rigid body by name, the same run as spelling every default out
    by_name = nnftsmc.simulate(3, plant="rigid-body", dt=1e-3, duration=1.0, gain_set="default")
    spelled = nnftsmc.simulate(3, plant="rigid-body", dt=1e-3, duration=1.0, gains=nnftsmc.paper_gains("nn-nftsmc"))
    assert by_name.gain_set == "default" and by_name.gains == nnftsmc.default_gains("nn-nftsmc")
    assert np.array_equal(by_name.position, spelled.position)
    # the flight rule for another rate than 1/dt (a 100 Hz design flown at 200 Hz), and on the paper plant
    other = nnftsmc.simulate(3, plant="rigid-body", dt=0.005, duration=1.0, rate=100.0)
    assert other.gain_set == "flight" and other.gains == nnftsmc.flight_gains("nn-nftsmc", SET_A, 100, sensing="perfect")
    forced = nnftsmc.simulate(3, dt=0.01, duration=1.0, gain_set="flight")
    assert forced.gain_set == "flight" and forced.gains == nnftsmc.flight_gains("nn-nftsmc", SET_A, 100, sensing="perfect")
    for kwargs, name in ((dict(gain_set="paper"), "gain_set"), (dict(rate=0.0), "rate"), (dict(rate=float("nan")), "rate"),
                         (dict(gain_set="flight", controller="pid"), "controller")):
        with pytest.raises(ValueError, match=name):
            nnftsmc.simulate(3, plant="rigid-body", dt=0.01, duration=0.1, **kwargs)


def test_run_gains_is_simulates_rule_for_other_loops():
    from nnftsmc._nnftsmc import run_gains
    g, where = run_gains("nn-nftsmc", "rigid-body", params=SET_A, rate=100.0, noise="ekf-mocap")
    assert where == "flight" and g == nnftsmc.flight_gains("nn-nftsmc", SET_A, 100)
    assert run_gains("nn-nftsmc", "rigid-body", 0.01) == run_gains("nn-nftsmc", "rigid-body", rate=100.0)
    assert run_gains("nn-nftsmc", "rigid-body", 0.01, gain_set="default") == (nnftsmc.default_gains("nn-nftsmc"), "default")
    assert run_gains("pid", "rigid-body", rate=100.0)[1] == "default"
    for kwargs, name in ((dict(), "dt"), (dict(rate=-1.0), "rate"), (dict(dt=0.0), "dt"), (dict(dt=0.01, gain_set="x"), "gain_set")):
        with pytest.raises(ValueError, match=name):
            run_gains("nn-nftsmc", "rigid-body", **kwargs)


def test_simulate_batch_says_which_gains_each_run_flew():
    b = nnftsmc.simulate_batch(
        [3, 3, 3], controller=["nn-nftsmc", "nn-nftsmc", "pid"], plant=["rigid-body", "paper", "rigid-body"],
        dt=0.01, duration=1.0,
    )  # fmt: skip
    assert b.gain_set == ["flight", "default", "default"]
    one = nnftsmc.simulate(3, plant="rigid-body", dt=0.01, duration=1.0)
    assert b.metrics["rmse_norm"][0] == one.metrics["rmse_norm"]


def test_the_gym_environment_starts_its_base_law_from_the_flight_gains_on_the_rigid_body():
    pytest.importorskip("gymnasium", reason="gymnasium is not installed (pip install 'nnftsmc[gym]')")
    from nnftsmc.integrations import gym
    env = gym.TrackingEnv(3, mode="residual", plant="rigid-body", dt=0.005)
    assert env.gain_set == "flight"
    assert env.gains == nnftsmc.flight_gains("nn-nftsmc", SET_A, 200, sensing="perfect")
    noisy = gym.TrackingEnv(3, mode="residual", plant="rigid-body", dt=0.005, noise="mocap")
    assert noisy.gains == nnftsmc.flight_gains("nn-nftsmc", SET_A, 200, sensing="mocap")
    paper = gym.TrackingEnv(3, mode="residual", plant="paper")
    assert paper.gain_set == "default"


def test_x_frames_round_trip_and_have_more_roll_authority():
    x = SET_A.replace(frame="x")
    assert x.frame == "x" and SET_A.frame == "plus"
    assert nnftsmc.QuadrotorParams(**x.to_dict()) == x
    gx = nnftsmc.flight_gains("nn-nftsmc", x, 100)
    gp = nnftsmc.flight_gains("nn-nftsmc", SET_A, 100)
    # the X frame's √2 more roll authority raises the authority-bound attitude bandwidth
    assert gx["attitude.beta"][0] <= gp["attitude.beta"][0]


def test_the_authority_is_the_cores():
    a = SET_A.authority()
    w2 = SET_A.hover_rotor_speed**2  # Set A: ω_max² = 3 ω_h², ω_min = 0, so every rotor moves by ω_h²
    assert a["thrust_max"] == pytest.approx(3 * SET_A.hover_thrust, rel=1e-12) and a["thrust_min"] == 0.0
    assert a["torque"][0] == pytest.approx(2 * SET_A.arm_length * SET_A.thrust_coefficient * w2, rel=1e-12)
    assert a["torque"][2] == pytest.approx(4 * SET_A.drag_coefficient * w2, rel=1e-12)
    assert SET_A.replace(frame="x").authority()["torque"][0] == pytest.approx(math.sqrt(2) * a["torque"][0])
    with pytest.raises(nnftsmc.ParameterError) as e:
        SET_A.replace(rotor_speed_max=0.5 * SET_A.hover_rotor_speed).authority()
    assert e.value.parameter == "rotor_speed_max"


@pytest.mark.parametrize("rate", [0, -100, math.nan, math.inf])
def test_bad_rates_are_named(rate):
    with pytest.raises(nnftsmc.ParameterError) as e:
        nnftsmc.flight_gains("nn-nftsmc", SET_A, rate)
    assert e.value.parameter == "rate"


def test_bad_names_and_vehicles_without_authority_are_named():
    with pytest.raises(nnftsmc.ParameterError) as e:
        nnftsmc.flight_gains("lqr", SET_A, 100)
    assert e.value.parameter == "controller"
    with pytest.raises(nnftsmc.ParameterError) as e:
        nnftsmc.flight_gains("pid", SET_A, 100)
    assert e.value.parameter == "name" and "no flight rule" in str(e.value)
    weak = SET_A.replace(rotor_speed_max=0.9 * SET_A.hover_rotor_speed)
    with pytest.raises(nnftsmc.ParameterError) as e:
        nnftsmc.flight_gains("nn-nftsmc", weak, 100)
    assert e.value.parameter == "rotor_speed_max"
    # the rigid-body default needs the authority too: the same error from simulate
    with pytest.raises(nnftsmc.ParameterError) as e:
        nnftsmc.simulate(3, plant="rigid-body", params=weak, duration=1.0)
    assert e.value.parameter == "rotor_speed_max"
    with pytest.raises(nnftsmc.ParameterError) as e:
        SET_A.replace(frame="hexa")
    assert e.value.parameter == "frame"
    with pytest.raises(nnftsmc.ParameterError) as e:
        nnftsmc.flight_gains("nn-nftsmc", SET_A, "fast")
    assert e.value.parameter == "rate"


def test_a_flight_command_stays_within_the_rotors():
    """Rolling at 20 rad/s: the paper's law asks for more torque than the rotors have, the flight law for no
    more (its command is what the allocation realises)."""
    state = {"position": [0, 0, 1], "velocity": [0, 0, 0], "attitude": [0, 0, 0], "attitude_rate": [0, 0, 0]}
    ref = {"position": [0, 0, 1]}
    paper = nnftsmc.Controller("nn-nftsmc", SET_A)
    flight = nnftsmc.Controller("nn-nftsmc", SET_A, nnftsmc.flight_gains("nn-nftsmc", SET_A, 1000))
    spin = {**state, "attitude_rate": [20.0, 0, 0]}
    for c in (paper, flight):
        c.update(0.0, state, ref)
    wild = paper.update(1e-3, spin, ref)
    tame = flight.update(1e-3, spin, ref)
    w2 = SET_A.hover_rotor_speed**2
    most = SET_A.arm_length * SET_A.thrust_coefficient * SET_A.rotor_speed_max**2  # one rotor full, its twin off
    assert abs(wild.torque[0]) > most
    assert abs(tame.torque[0]) <= most * (1 + 1e-9) and tame.torque[0] < 0
    assert np.isfinite(tame.thrust) and tame.thrust <= 4 * SET_A.thrust_coefficient * SET_A.rotor_speed_max**2
    assert w2 > 0
