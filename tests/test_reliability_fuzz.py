"""No Rust panic ever crosses into Python: hypothesis drives the public API with 13 000 generated cases —
NaN, infinities, huge and tiny numbers, huge integers, wrong types, wrong shapes and dtypes, malformed scenario
dicts and TOML text — and sees only results or ``ValueError`` / ``TypeError``.

A panic would surface as ``pyo3_runtime.PanicException``, a ``BaseException``: :func:`call` lets it (and any
other exception) through, so it fails the test. Where an oracle is cheap the tests also check the result: a
successful call with numbers was given valid numbers, a successful run never holds a NaN.

The run lengths are bounded (``duration ≤ 0.02 s``, ``dt ≥ 1e-4 s`` when valid) so the 13 000 cases take
seconds; dt values that are positive but absurdly small are included only where they must be rejected.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Dict

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import nnftsmc
from nnftsmc import _nnftsmc, scenarios

ALLOWED = (ValueError, TypeError)
A = nnftsmc.QuadrotorParams.preset("A")
NAMES = nnftsmc.controllers()
SIM3 = scenarios.paper(3)
FAST = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def call(f: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``f(*args, **kwargs)``, or the ``ValueError`` / ``TypeError`` it raised (anything else propagates)."""
    try:
        return f(*args, **kwargs)
    except ALLOWED as e:
        if isinstance(e, nnftsmc.ParameterError):
            assert isinstance(e.parameter, str), repr(e)
            assert str(e), "an error without a message"
        return e


def failed(r: Any) -> bool:
    return isinstance(r, ALLOWED)


# --- strategies -----------------------------------------------------------------------------------------

SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324, -5e-324, 1e-300, 1e300,
           2.2250738585072014e-308, 1.0, -1.0]
numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(SPECIAL),
    st.integers(-(2**70), 2**70),
    st.integers(-3, 3),
    st.floats(min_value=-10.0, max_value=10.0),
)
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=6),
    st.binary(max_size=4),
    st.complex_numbers(allow_nan=True, allow_infinity=True),
    st.just(object()),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
    st.sets(st.integers(), max_size=3),
)
scalars = st.one_of(numbers, junk)
arrays = st.one_of(
    hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=2, max_side=4),
               elements=st.floats(allow_nan=True, allow_infinity=True)),
    hnp.arrays(st.sampled_from([np.int64, np.int8, np.bool_, np.complex128, np.float32]),
               st.sampled_from([(3,), (1, 3), (2,), (4,)])),
)
vectors = st.one_of(
    st.lists(numbers, min_size=3, max_size=3),
    st.lists(st.floats(-5, 5), min_size=3, max_size=3),
    st.lists(scalars, max_size=5),
    st.tuples(numbers, numbers, numbers),
    arrays,
    scalars,
)
values = st.one_of(scalars, vectors)
names = st.one_of(st.sampled_from(NAMES + nnftsmc.plants()), st.text(max_size=12), junk)

PARAM_FIELDS = list(A.to_dict())
STATE_KEYS = ["position", "velocity", "attitude", "attitude_rate"]
REFERENCE_KEYS = ["position", "velocity", "acceleration", "yaw", "yaw_rate", "yaw_acceleration"]


def gain_keys() -> st.SearchStrategy[str]:
    keys = sorted({k for n in NAMES for k in nnftsmc.default_gains(n)})
    return st.one_of(st.sampled_from(keys), st.text(max_size=10))


def mapping(keys: st.SearchStrategy[str], vals: st.SearchStrategy[Any]) -> st.SearchStrategy[Dict[str, Any]]:
    return st.dictionaries(keys, vals, max_size=4)


def mostly_valid_vector() -> st.SearchStrategy[Any]:
    return st.one_of(st.lists(st.floats(-2, 2), min_size=3, max_size=3), vectors)


states = st.fixed_dictionaries({}, optional={k: mostly_valid_vector() for k in STATE_KEYS})
references = st.fixed_dictionaries(
    {}, optional={k: (mostly_valid_vector() if k in REFERENCE_KEYS[:3] else st.one_of(st.floats(-1, 1), scalars))
                  for k in REFERENCE_KEYS})
# positive dts below 1e-4 only where the run length makes them invalid (a valid 1e-12 would fly for hours)
dts = st.one_of(st.floats(1e-4, 1e-2), st.sampled_from([0.0, -1e-3, math.nan, math.inf, -math.inf, 5e-324,
                                                         1e-300, 1e-20, 1e300, 1e3]), junk)
durations = st.one_of(st.floats(1e-4, 0.02), st.sampled_from([0.0, -1.0, math.nan, math.inf]),
                      junk.filter(lambda v: v is not None))


def finite_arrays(result: nnftsmc.SimulationResult) -> bool:
    return all(np.all(np.isfinite(getattr(result, n))) for n in result._ARRAYS) and all(
        np.all(np.isfinite(v)) for v in result.diagnostics.values())


# --- the API, call by call ------------------------------------------------------------------------------

@settings(FAST, max_examples=1500)
@given(mass=scalars, inertia=vectors, field=st.sampled_from(PARAM_FIELDS + ["colour"]), value=values)
def test_quadrotor_params(mass, inertia, field, value) -> None:
    r = call(nnftsmc.QuadrotorParams, mass=mass, inertia=inertia, **{field: value} if field not in ("mass", "inertia") else {})
    if not failed(r):
        assert math.isfinite(r.mass) and r.mass > 0 and all(math.isfinite(v) and v > 0 for v in r.inertia)


@settings(FAST, max_examples=1500)
@given(preset=st.one_of(st.sampled_from(["A", "B", "C"]), names), field=st.sampled_from(PARAM_FIELDS),
       value=values, mass_error=scalars, inertia_error=values)
def test_quadrotor_params_methods(preset, field, value, mass_error, inertia_error) -> None:
    call(nnftsmc.QuadrotorParams.preset, preset)
    call(scenarios.paper, mass_error)
    call(scenarios.builtin, mass_error)
    call(A.replace, **{field: value})
    r = call(A.with_uncertainty, mass_error, inertia_error)
    if not failed(r):
        assert r.mass > 0 and min(r.inertia) > 0 and math.isfinite(r.mass)


@settings(FAST, max_examples=2000)
@given(model=st.one_of(st.sampled_from(["paper", "rigid-body"]), names), reset=states,
       thrust=st.one_of(st.floats(0, 20), scalars), torque=mostly_valid_vector(), dt=dts,
       disturbance=st.one_of(st.none(), mapping(st.sampled_from(["kind", "linear", "angular", "force"]),
                                                st.one_of(st.sampled_from(["force", "acceleration"]), values))))
def test_plant(model, reset, thrust, torque, dt, disturbance) -> None:
    plant = call(nnftsmc.Plant, A, model)
    if failed(plant):
        return
    call(plant.reset, **reset)
    r = call(plant.step, thrust, torque, dt, disturbance)
    if not failed(r):
        # accepted only with a real positive dt and a finite thrust
        assert isinstance(r, bool)
        assert math.isfinite(float(dt)) and float(dt) > 0 and math.isfinite(float(thrust)), (dt, thrust)


@settings(FAST, max_examples=2000)
@given(name=st.one_of(st.sampled_from(NAMES), names), params=st.one_of(st.just(A), st.none(), junk),
       gains=st.one_of(st.none(), mapping(gain_keys(), values)),
       t=st.one_of(st.floats(0, 1), scalars), state=states, reference=references)
def test_controller(name, params, gains, t, state, reference) -> None:
    c = call(nnftsmc.Controller, name, params, gains)
    if failed(c):
        return
    for k in range(2):
        out = call(c.update, t if k == 0 else 2.0, state, reference)
        if not failed(out):
            assert isinstance(out.thrust, float) and np.asarray(out.torque).shape == (3,)


@settings(FAST, max_examples=2000)
@given(
    scenario=st.one_of(st.sampled_from([1, 2, 3]), st.integers(-3, 8), st.integers(-(2**70), 2**70), st.builds(
        lambda f, v: SIM3.replace(**{f: v}),
        st.sampled_from(["mass_error", "inertia_error", "duration", "steady_state_window", "setpoint"]),
        values), junk.filter(lambda v: not isinstance(v, str))),
    controller=st.one_of(st.sampled_from(NAMES), names),
    plant=st.one_of(st.sampled_from(["paper", "rigid-body"]), names),
    dt=dts, duration=durations,
    gains=st.one_of(st.none(), mapping(gain_keys(), values)),
    envelope=st.one_of(st.none(), mapping(st.sampled_from(["max_tilt", "max_speed", "max_tracking_error",
                                                           "max_saturation_time", "max_tlit"]), values)),
    settling_band=st.one_of(st.none(), scalars),
    setpoint_filter=st.one_of(st.none(), mapping(st.sampled_from(["r", "a1", "a2", "b1", "b2", "q"]), values)),
    noise=st.one_of(st.none(), mapping(st.sampled_from(["position", "velocity", "attitude", "attitude_rate",
                                                        "seed", "acceleration"]), st.one_of(values, st.integers(-2, 2**70)))),
    sample_every=st.one_of(st.integers(-2, 50), st.just(2**70), scalars),
    max_memory=st.one_of(st.none(), st.integers(-2, 2**70), scalars),
    stream=st.booleans(),
    chunk_size=st.one_of(st.integers(-2, 50), st.just(2**70), scalars),
)
def test_simulate(scenario, controller, plant, dt, duration, gains, envelope, settling_band, setpoint_filter,
                  noise, sample_every, max_memory, stream, chunk_size) -> None:
    chunks: list = []
    streaming = {"on_chunk": chunks.append, "chunk_size": chunk_size} if stream else {}
    r = call(nnftsmc.simulate, scenario, controller, plant, dt, duration=duration, gains=gains,
             envelope=envelope, settling_band=settling_band, setpoint_filter=setpoint_filter, noise=noise,
             sample_every=sample_every, max_memory=max_memory, **streaming)
    if not failed(r):
        # never a silent NaN: a run that went non-finite stops with a status, its data up to then finite
        assert finite_arrays(r), (r.status, r.divergence)
        assert r.status in ("completed", "diverged")
        assert (r.status == "diverged") == (r.divergence is not None)
        if stream:
            # streamed: the samples are in the chunks, each finite, none left in the result
            assert len(r) == 0
            assert sum(len(c["t"]) for c in chunks) == -(-r.steps // sample_every)
            assert all(np.all(np.isfinite(v)) for c in chunks for v in c.values())


def paths(d: Any, prefix: tuple = ()) -> list:
    out = [prefix] if prefix else []
    if isinstance(d, dict):
        for k, v in d.items():
            out += paths(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out += paths(v, prefix + (i,))
    return out


SIM3_DICT = SIM3.to_dict()
SIM3_PATHS = paths(SIM3_DICT)


def mutate(path: tuple, value: Any, action: str) -> Dict[str, Any]:
    import copy

    d = copy.deepcopy(SIM3_DICT)
    node = d
    for k in path[:-1]:
        node = node[k]
    last = path[-1]
    if action == "delete":
        del node[last]
    elif action == "extra" and isinstance(node, dict):
        node["unexpected"] = value
    else:
        node[last] = value
    return d


@settings(FAST, max_examples=2000)
@given(path=st.sampled_from(SIM3_PATHS), value=values, action=st.sampled_from(["set", "set", "delete", "extra"]),
       t=st.one_of(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4), arrays, scalars))
def test_scenario_dicts(path, value, action, t) -> None:
    d = mutate(path, value, action)
    checked = call(_nnftsmc.check_scenario, d)
    call(_nnftsmc.reference, d, t)
    call(_nnftsmc.disturbance, d, t)
    if not failed(checked):
        r = call(_nnftsmc.reference, checked, np.array([0.0, 1.0]))
        assert not failed(r)


TOML_KEYS = ["duration", "mass_error", "inertia_error", "setpoint", "steady_state_window", "name", "x"]
toml_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(2**70), 2**70).map(str),
    st.sampled_from(["'pi'", "'pi/0'", "'1e999'", "'2*pi + 4'", "'__import__(\"os\")'", "[1, 2]", "[]", "{}",
                     "true", "'((((1))))'", "{ sin = { amplitude = 1.0 } }", "[ { start = 2.0 }, { start = 1.0 } ]"]),
    st.text(max_size=8).map(repr),
)
toml_docs = st.one_of(
    st.text(max_size=60),
    st.lists(st.tuples(st.sampled_from(TOML_KEYS), toml_values), max_size=5).map(
        lambda kv: "\n".join(f"{k} = {v}" for k, v in kv)),
    st.lists(st.tuples(st.sampled_from(["[reference]", "[initial]", "[disturbance]", ""]),
                       st.sampled_from(["x", "y", "z", "yaw", "position", "kind", "linear", "angular", "q"]),
                       toml_values), max_size=4).map(
        lambda rows: "duration = 1.0\n" + "\n".join(f"{h}\n{k} = {v}" for h, k, v in rows)),
)


@settings(FAST, max_examples=2000)
@given(text=toml_docs)
def test_scenario_text(text: str) -> None:
    s = call(scenarios.loads, text)
    if not failed(s):
        assert isinstance(s, scenarios.Scenario)
        assert math.isfinite(s.duration) and s.duration > 0
