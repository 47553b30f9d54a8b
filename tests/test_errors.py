"""Bad input raises ValueError (ParameterError) naming the parameter: NaN, wrong shape, unknown names,
non-positive dt or mass — and never lets a Rust panic through."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nnftsmc
from nnftsmc import scenarios

A = nnftsmc.QuadrotorParams.preset("A")
NAN = math.nan


def raises_naming(parameter: str, fn, *args, **kwargs) -> None:
    with pytest.raises(ValueError) as info:
        fn(*args, **kwargs)
    assert isinstance(info.value, nnftsmc.ParameterError), type(info.value)
    assert info.value.parameter == parameter, (info.value.parameter, str(info.value))
    assert parameter in str(info.value)


@pytest.mark.parametrize(
    "kwargs, parameter",
    [
        (dict(mass=NAN, inertia=(1, 1, 1)), "mass"),
        (dict(mass=0.0, inertia=(1, 1, 1)), "mass"),
        (dict(mass=-1.0, inertia=(1, 1, 1)), "mass"),
        (dict(mass=1.0, inertia=(1, 1)), "inertia"),
        (dict(mass=1.0, inertia=(1, NAN, 1)), "inertia"),
        (dict(mass=1.0, inertia=(1, 1, 0)), "inertia"),
        (dict(mass=1.0, inertia="abc"), "inertia"),
        (dict(mass=1.0, inertia=(1, 1, 1), gravity=-9.81), "gravity"),
        (dict(mass=1.0, inertia=(1, 1, 1), rotor_inertia=-1.0), "rotor_inertia"),
        (dict(mass=1.0, inertia=(1, 1, 1), rotor_speed_min=1e6), "rotor_speed_min"),
        (dict(mass=1.0, inertia=(1, 1, 1), colour="red"), "colour"),
    ],
)
def test_quadrotor_params(kwargs, parameter: str) -> None:
    raises_naming(parameter, nnftsmc.QuadrotorParams, **kwargs)


def test_params_methods() -> None:
    raises_naming("preset", nnftsmc.QuadrotorParams.preset, "D")
    raises_naming("mass", A.replace, mass=-2.0)
    raises_naming("mass_error", A.with_uncertainty, -1.0, 0.0)
    raises_naming("inertia_error", A.with_uncertainty, 0.0, [0.0, NAN, 0.0])
    raises_naming("inertia_error", A.with_uncertainty, 0.0, [0.0, 0.0])


def test_plant() -> None:
    raises_naming("plant", nnftsmc.Plant, A, "wobbly")
    p = nnftsmc.Plant(A)
    raises_naming("thrust", p.step, NAN, [0, 0, 0], 1e-3)
    raises_naming("torque", p.step, 1.0, [0, 0], 1e-3)
    raises_naming("torque", p.step, 1.0, [0, math.inf, 0], 1e-3)
    raises_naming("torque", p.step, 1.0, np.zeros((1, 3)), 1e-3)
    for dt in (0.0, -1e-3, NAN, math.inf):
        raises_naming("dt", p.step, 1.0, [0, 0, 0], dt)
    raises_naming("disturbance.kind", p.step, 1.0, [0, 0, 0], 1e-3, {"kind": "wind"})
    raises_naming("disturbance.linear", p.step, 1.0, [0, 0, 0], 1e-3, {"linear": [1, 2]})
    raises_naming("disturbance", p.step, 1.0, [0, 0, 0], 1e-3, {"angular": [NAN, 0, 0]})
    raises_naming("disturbance.torque", p.step, 1.0, [0, 0, 0], 1e-3, {"torque": [0, 0, 0]})
    raises_naming("position", p.reset, position=[NAN, 0, 0])
    raises_naming("attitude_rate", p.reset, attitude_rate=[0, 0, 0, 0])
    assert p.t == 0.0  # nothing was stepped


NAMES = nnftsmc.controllers()


def test_controller() -> None:
    raises_naming("controller", nnftsmc.Controller, "magic")
    c = nnftsmc.Controller(NAMES[0])
    good = {"position": [0, 0, 1], "velocity": [0, 0, 0], "attitude": [0, 0, 0], "attitude_rate": [0, 0, 0]}
    raises_naming("t", c.update, NAN, good, {"position": [0, 0, 1]})
    raises_naming("position", c.update, 0.0, dict(good, position=[NAN, 0, 1]), {"position": [0, 0, 1]})
    raises_naming("state.velocity", c.update, 0.0, dict(good, velocity=[0, 0]), {"position": [0, 0, 1]})
    raises_naming("state.velocity", c.update, 0.0, {"position": [0, 0, 1]}, {"position": [0, 0, 1]})
    raises_naming("reference.position", c.update, 0.0, good, {"velocity": [0, 0, 0]})
    raises_naming("reference.yaw", c.update, 0.0, good, {"position": [0, 0, 1], "yaw": NAN})
    raises_naming("reference.jerk", c.update, 0.0, good, {"position": [0, 0, 1], "jerk": [0, 0, 0]})
    c.update(1.0, good, {"position": [0, 0, 1]})
    raises_naming("t", c.update, 0.5, good, {"position": [0, 0, 1]})


@pytest.mark.parametrize("name", NAMES)
def test_gains(name: str) -> None:
    raises_naming("no.such.gain", nnftsmc.Controller, name, gains={"no.such.gain": 1.0})
    raises_naming("no.such.gain", nnftsmc.simulate, 3, name, gains={"no.such.gain": 1.0})
    key = next(iter(nnftsmc.default_gains(name)))
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        nnftsmc.Controller(name, gains={key: NAN})
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        nnftsmc.Controller(name, gains={key: [1.0, 2.0]})
    raises_naming('gains["x"]', nnftsmc.Controller, name, gains={"x": "big"})


def test_simulate() -> None:
    raises_naming("controller", nnftsmc.simulate, 3, "magic")
    raises_naming("plant", nnftsmc.simulate, 3, plant="wobbly")
    for dt in (0.0, -1e-3, NAN):
        raises_naming("dt", nnftsmc.simulate, 3, dt=dt)
    raises_naming("dt", nnftsmc.simulate, 3, dt=1.0, duration=0.5)
    raises_naming("duration", nnftsmc.simulate, 3, duration=-1.0)
    raises_naming("duration", nnftsmc.simulate, scenarios.paper(3).replace(duration=0.0))
    raises_naming("mass_error", nnftsmc.simulate, scenarios.paper(3).replace(mass_error=NAN))
    raises_naming("sample_every", nnftsmc.simulate, 3, sample_every=0)
    raises_naming("max_tilt", nnftsmc.simulate, 3, envelope={"max_tilt": -1.0})
    raises_naming("envelope.max_tlit", nnftsmc.simulate, 3, envelope={"max_tlit": 1.0})
    raises_naming("settling_band", nnftsmc.simulate, 3, settling_band=0.0)
    raises_naming("setpoint_filter.r", nnftsmc.simulate, 1, setpoint_filter={"r": -3.0})
    with pytest.raises(ValueError, match="scenario"):
        nnftsmc.simulate(object())  # type: ignore[arg-type]


def test_scenario_dicts_name_the_path() -> None:
    good = scenarios.paper(3).to_dict()
    bad = dict(good, reference=dict(good["reference"], x=[]))
    raises_naming("reference.x", nnftsmc._nnftsmc.check_scenario, bad)
    bad = dict(good, initial=dict(good["initial"], attitude=[0.0, 0.0]))
    raises_naming("initial.attitude", nnftsmc._nnftsmc.check_scenario, bad)
    bad = dict(good, extra=1)
    raises_naming("scenario.extra", nnftsmc._nnftsmc.check_scenario, bad)
    segs = good["reference"]["y"]
    bad = dict(good, reference=dict(good["reference"], y=[segs[1], segs[0]]))
    raises_naming("reference.y", nnftsmc._nnftsmc.check_scenario, bad)
    raises_naming("n", nnftsmc._nnftsmc.paper_scenario, 7)
    raises_naming("t", scenarios.paper(1).reference, [0.0, NAN])


VECTOR_ARGS = st.sampled_from(["position", "velocity", "attitude", "attitude_rate"])
BAD_NUMBER = st.sampled_from([math.nan, math.inf, -math.inf])


@settings(max_examples=60, deadline=None)
@given(name=VECTOR_ARGS, index=st.integers(0, 2), bad=BAD_NUMBER)
def test_any_non_finite_state_component_is_named(name: str, index: int, bad: float) -> None:
    v = [0.1, 0.2, 0.3]
    v[index] = bad
    raises_naming(name, nnftsmc.Plant(A).reset, **{name: v})


@settings(max_examples=60, deadline=None)
@given(name=VECTOR_ARGS, length=st.integers(0, 6).filter(lambda n: n != 3))
def test_any_wrong_length_is_named(name: str, length: int) -> None:
    raises_naming(name, nnftsmc.Plant(A).reset, **{name: [0.0] * length})


@settings(max_examples=40, deadline=None)
@given(thrust=st.floats(allow_nan=True, allow_infinity=True), torque=st.lists(st.floats(), min_size=3, max_size=3),
       dt=st.floats(allow_nan=True, allow_infinity=True))
def test_plant_step_never_panics(thrust: float, torque, dt: float) -> None:
    """Any floats either step the plant or raise ParameterError; nothing else (no PanicException)."""
    p = nnftsmc.Plant(A)
    try:
        p.step(thrust, torque, dt)
    except nnftsmc.ParameterError as e:
        assert e.parameter in ("thrust", "torque", "dt")
    else:
        assert all(map(math.isfinite, [thrust, *torque])) and math.isfinite(dt) and dt > 0
