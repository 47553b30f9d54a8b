"""The public API contract: names, constructors, array shapes and orders, and that `simulate` is exactly the
loop a user would write with `Plant` and `Controller`."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import nnftsmc
from nnftsmc import scenarios


def test_public_names_exist() -> None:
    for name in ("QuadrotorParams", "Plant", "Controller", "ControlOutput", "simulate", "SimulationResult",
                 "controllers", "plants", "default_gains", "scenarios", "ParameterError"):
        assert hasattr(nnftsmc, name), name
    assert callable(nnftsmc.scenarios.paper) and callable(nnftsmc.scenarios.load)
    assert nnftsmc.plotting.save_figures is not None  # lazily imported
    assert issubclass(nnftsmc.ParameterError, ValueError)


def test_controllers_are_names_simulate_accepts() -> None:
    names = nnftsmc.controllers()
    assert names and len(set(names)) == len(names) and all(isinstance(n, str) for n in names)
    assert "nn-nftsmc" in names and names[0] == "nn-nftsmc"
    assert nnftsmc.plants() == ["paper", "rigid-body"]
    for name in names:
        gains = nnftsmc.default_gains(name)
        assert gains and all(isinstance(v, (float, list)) for v in gains.values())
        r = nnftsmc.simulate(3, name, duration=0.05)
        assert r.controller == name and len(r) == 50


def test_quadrotor_params() -> None:
    a = nnftsmc.QuadrotorParams.preset("A")
    assert a == nnftsmc.QuadrotorParams.preset() and a.mass == 0.486
    assert a.inertia == (3.8278e-3, 3.8278e-3, 7.6566e-3)
    assert nnftsmc.QuadrotorParams.preset("B").mass == 0.74 and nnftsmc.QuadrotorParams.preset("C").mass == 2.0
    # keyword constructor: mass and inertia required, the rest Set A, ω_max = √3 ω_hover of the new mass
    p = nnftsmc.QuadrotorParams(mass=1.2, inertia=(0.01, 0.011, 0.02), arm_length=0.3)
    assert (p.mass, p.inertia, p.arm_length) == (1.2, (0.01, 0.011, 0.02), 0.3)
    assert p.thrust_coefficient == a.thrust_coefficient and p.gravity == 9.81
    assert p.rotor_speed_max == pytest.approx(math.sqrt(3 * 1.2 * 9.81 / (4 * a.thrust_coefficient)))
    with pytest.raises(TypeError):
        nnftsmc.QuadrotorParams(1.2, (0.01, 0.01, 0.02))  # type: ignore[misc]  (keywords only)
    assert nnftsmc.QuadrotorParams(**p.to_dict()) == p
    assert pickle.loads(pickle.dumps(p)) == p
    q = p.replace(mass=1.5)
    assert q.mass == 1.5 and q.rotor_speed_max == p.rotor_speed_max and p.mass == 1.2
    u = a.with_uncertainty(0.15, -0.15)
    assert u.mass == pytest.approx(0.486 * 1.15) and u.inertia[2] == pytest.approx(7.6566e-3 * 0.85)
    with pytest.raises(AttributeError):
        a.mass = 2.0  # type: ignore[misc]  (immutable)


def test_plant_state_orders(set_a) -> None:
    plant = nnftsmc.Plant(set_a, model="paper")
    assert plant.model == "paper" and plant.t == 0.0
    np.testing.assert_array_equal(plant.position, np.zeros(3))
    plant.reset(position=[1.0, 2.0, 3.0], attitude=[0.1, 0.2, 0.3], velocity=[4.0, 5.0, 6.0], attitude_rate=[0.4, 0.5, 0.6])
    np.testing.assert_array_equal(plant.position, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(plant.velocity, [4.0, 5.0, 6.0])
    np.testing.assert_allclose(plant.attitude, [0.1, 0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(plant.attitude_rate, [0.4, 0.5, 0.6], atol=1e-12)
    assert set(plant.state) == {"position", "velocity", "attitude", "attitude_rate"}
    # read-only properties
    with pytest.raises(AttributeError):
        plant.position = np.zeros(3)  # type: ignore[misc]


@pytest.mark.parametrize("model", ["paper", "rigid-body"])
def test_plant_step_moves_the_right_axes(set_a, model: str) -> None:
    plant = nnftsmc.Plant(set_a, model)
    plant.reset(position=[0.0, 0.0, 1.0])
    hover = set_a.hover_thrust
    for _ in range(100):
        plant.step(hover * 1.2, [0.0, 0.0, 0.0], 1e-3)
    assert plant.t == pytest.approx(0.1)
    assert plant.velocity[2] > 0 and abs(plant.velocity[0]) < 1e-9 and abs(plant.velocity[1]) < 1e-9
    # a roll torque turns φ only; a yaw torque ψ only
    for axis in range(3):
        plant.reset(position=[0.0, 0.0, 1.0])
        torque = np.zeros(3)
        torque[axis] = 1e-3
        for _ in range(50):
            plant.step(hover, torque, 1e-3)
        rates = plant.attitude_rate
        assert rates[axis] > 0, (model, axis, rates)
        others = np.delete(np.abs(rates), axis)
        assert np.all(others < 1e-3 * rates[axis]), (model, axis, rates)


def test_only_the_rigid_body_saturates(set_a) -> None:
    # three times the hover thrust is the rotors' limit (SPEC §1.4); ten times cannot be realised
    assert nnftsmc.Plant(set_a, "rigid-body").step(10 * set_a.hover_thrust, [0, 0, 0], 1e-3) is True
    assert nnftsmc.Plant(set_a, "rigid-body").step(set_a.hover_thrust, [0, 0, 0], 1e-3) is False
    assert nnftsmc.Plant(set_a, "paper").step(10 * set_a.hover_thrust, [0, 0, 0], 1e-3) is False


def test_plant_disturbance_kinds(set_a) -> None:
    # A force of m·a on x accelerates like an acceleration of a.
    a = nnftsmc.Plant(set_a)
    b = nnftsmc.Plant(set_a)
    for p in (a, b):
        p.reset(position=[0.0, 0.0, 1.0])
    for _ in range(100):
        a.step(set_a.hover_thrust, [0, 0, 0], 1e-3, {"kind": "force", "linear": [set_a.mass * 0.5, 0, 0]})
        b.step(set_a.hover_thrust, [0, 0, 0], 1e-3, {"kind": "acceleration", "linear": [0.5, 0, 0]})
    np.testing.assert_allclose(a.velocity, b.velocity, atol=1e-12)
    assert a.velocity[0] == pytest.approx(0.05, rel=1e-3)


SHAPES3 = ("position", "velocity", "attitude", "attitude_rate", "position_ref", "attitude_ref", "torque",
           "controller_position_ref", "virtual_control", "disturbance_linear", "disturbance_angular")


def test_simulate_result_shapes_and_orders() -> None:
    s = scenarios.paper(3)
    r = nnftsmc.simulate(s, "nn-nftsmc", "paper", dt=2e-3, duration=1.0)
    n = 500
    assert len(r) == n and r.t.shape == (n,) and r.thrust.shape == (n,) and r.saturated.shape == (n,)
    assert r.saturated.dtype == np.bool_
    for name in SHAPES3:
        assert getattr(r, name).shape == (n, 3), name
        assert getattr(r, name).dtype == np.float64
    for key, arr in r.diagnostics.items():
        assert arr.shape == (n, 3), key
    np.testing.assert_allclose(r.t, np.arange(n) * 2e-3, atol=1e-12)
    # the reference columns are x, y, z as the scenario defines them; yaw is attitude_ref's third column
    ref = s.reference(r.t)
    np.testing.assert_array_equal(r.position_ref, ref["position"])
    np.testing.assert_array_equal(r.attitude_ref[:, 2], ref["yaw"])
    np.testing.assert_array_equal(r.controller_position_ref, ref["position"])  # not a set-point scenario
    # the first sample is the scenario's initial state: x = y = z = 0.5, ψ = 0.5 (attitude order φ, θ, ψ)
    np.testing.assert_allclose(r.position[0], [0.5, 0.5, 0.5])
    np.testing.assert_allclose(r.attitude[0], [0.0, 0.0, 0.5], atol=1e-12)
    d = s.disturbance_at(r.t)
    np.testing.assert_array_equal(r.disturbance_linear, d["linear"])
    np.testing.assert_array_equal(r.disturbance_angular, d["angular"])
    assert r.status == "completed" and r.completed and r.diverged_at is None and r.divergence is None
    assert r.steps == n
    np.testing.assert_allclose(r.position_error, r.position - r.position_ref)
    # results are read-only
    with pytest.raises(ValueError):
        r.position[0, 0] = 1.0


def test_metrics_match_the_recorded_arrays() -> None:
    r = nnftsmc.simulate(3, duration=2.0)
    m = r.metrics
    e = r.position_error
    for key in ("rmse", "iae", "ise", "itae", "max_error", "steady_state_rms", "attitude_rmse", "overshoot"):
        assert np.asarray(m[key]).shape == (3,), key
    for key in ("effort", "chattering", "high_frequency_share"):
        assert np.asarray(m[key]).shape == (4,), key
    np.testing.assert_allclose(m["rmse"], np.sqrt(np.mean(e**2, axis=0)), rtol=1e-9)
    np.testing.assert_allclose(m["iae"], np.sum(np.abs(e), axis=0) * 1e-3, rtol=1e-9)
    np.testing.assert_allclose(m["max_error"], np.max(np.abs(e), axis=0), rtol=1e-12)
    np.testing.assert_allclose(m["effort"][0], np.sum(r.thrust**2) * 1e-3, rtol=1e-9)
    np.testing.assert_allclose(m["chattering"][1], np.sum(np.abs(np.diff(r.torque[:, 0]))) / 2.0, rtol=1e-9)
    assert m["duration"] == pytest.approx(2.0)
    assert np.all(np.isnan(m["overshoot"]))  # not a set-point scenario
    assert np.all((m["high_frequency_share"] >= 0) & (m["high_frequency_share"] <= 1))
    flat = r.summary()
    assert flat["rmse_x"] == m["rmse"][0] and flat["effort_tau_psi"] == m["effort"][3]
    assert flat["attitude_rmse_psi"] == m["attitude_rmse"][2] and flat["status"] == "completed"


def test_the_metrics_of_the_samples_are_computed_when_first_read(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []
    share = nnftsmc.SimulationResult._high_frequency_share
    monkeypatch.setattr(nnftsmc.SimulationResult, "_high_frequency_share", lambda self: calls.append(1) or share(self))
    r = nnftsmc.simulate(3, duration=2.0)
    assert calls == []  # a run whose metrics are never read pays no FFT
    m = r.metrics
    assert calls == [1] and r.metrics is m and calls == [1]  # once, then kept
    assert np.array_equal(m["high_frequency_share"], share(r)) and "overshoot" in m
    r.metrics = {"rmse_norm": 1.0}  # still an attribute one may set
    assert r.metrics == {"rmse_norm": 1.0}


def test_sample_every_keeps_every_kth_step_and_the_metrics() -> None:
    full = nnftsmc.simulate(3, duration=1.0)
    thin = nnftsmc.simulate(3, duration=1.0, sample_every=10)
    assert len(thin) == 100
    np.testing.assert_array_equal(thin.position, full.position[::10])
    np.testing.assert_array_equal(thin.metrics["rmse"], full.metrics["rmse"])
    assert np.all(np.isnan(thin.metrics["high_frequency_share"]))


def test_setpoint_scenarios_smooth_the_reference_for_the_controller() -> None:
    r = nnftsmc.simulate(1, duration=12.0, sample_every=10)
    k = np.searchsorted(r.t, 10.0)
    # the raw x set-point jumps from 0.6 to 0.3 m at t = 10 s; what the controller gets moves continuously
    assert r.position_ref[k - 1, 0] == 0.6 and r.position_ref[k, 0] == 0.3
    smoothed = r.controller_position_ref[k - 1 :, 0]
    assert np.max(np.abs(np.diff(smoothed))) < 0.01 and smoothed[-1] < 0.35
    assert r.metrics["overshoot"].shape == (3,) and np.all(np.isfinite(r.metrics["overshoot"]))


def test_to_pandas() -> None:
    pytest.importorskip("pandas")
    r = nnftsmc.simulate(3, duration=0.2)
    df = r.to_pandas()
    assert len(df) == 200 and df.index.name == "t"
    assert list(df.columns[:3]) == ["x", "y", "z"] and "psi_ref" in df and "tau_theta" in df
    np.testing.assert_array_equal(df["theta"].to_numpy(), r.attitude[:, 1])
    np.testing.assert_array_equal(df["tau_theta"].to_numpy(), r.torque[:, 1])


def test_simulate_accepts_a_path_and_a_number(tmp_path) -> None:
    path = tmp_path / "s.toml"
    path.write_text("duration = 0.1\n[initial]\nposition = [0, 0, 1]\n[reference]\nz = 1.0\n")
    r = nnftsmc.simulate(path)
    assert r.scenario.name == "s" and len(r) == 100
    assert nnftsmc.simulate(str(path)).scenario.name == "s"
    assert nnftsmc.simulate(2, duration=0.01).scenario.name == "paper2"


@pytest.mark.parametrize("name", nnftsmc.controllers())
def test_simulate_is_the_loop_a_user_writes_with_plant_and_controller(name: str, set_a) -> None:
    """`Controller.update` per step on a `Plant` gives exactly `simulate`'s run (non-set-point scenario)."""
    s = scenarios.paper(3)
    dt, n = 1e-3, 300
    r = nnftsmc.simulate(s, name, "paper", dt, duration=n * dt)
    plant = nnftsmc.Plant(set_a.with_uncertainty(s.mass_error, s.inertia_error), "paper")
    plant.reset(**{k: getattr(s.initial, k) for k in ("position", "velocity", "attitude", "attitude_rate")})
    controller = nnftsmc.Controller(name, params=set_a)
    assert controller.name == name and controller.gains == nnftsmc.default_gains(name)
    t = np.arange(n) * dt
    ref = s.reference(t)
    dist = s.disturbance_at(t)
    for k in range(n):
        np.testing.assert_array_equal(plant.position, r.position[k])
        np.testing.assert_array_equal(plant.attitude, r.attitude[k])
        reference = {key: ref[key][k] for key in ref}
        out = controller.update(t[k], plant, reference)
        assert out.thrust == r.thrust[k]
        np.testing.assert_array_equal(out.torque, r.torque[k])
        np.testing.assert_array_equal(out.attitude_command[:2], r.attitude_ref[k, :2])
        np.testing.assert_array_equal(out.diagnostics["position"]["s"], r.diagnostics["position.s"][k])
        saturated = plant.step(out.thrust, out.torque, dt,
                               {"kind": dist["kind"], "linear": dist["linear"][k], "angular": dist["angular"][k]})
        controller.set_saturated(saturated)
    thrust, torque = out  # the command unpacks
    assert thrust == out.thrust and torque.shape == (3,)


def test_controller_gains_and_reset() -> None:
    name = nnftsmc.controllers()[0]
    defaults = nnftsmc.default_gains(name)
    key, value = next(iter(defaults.items()))
    new = [2.0 * v for v in value] if isinstance(value, list) else 2.0 * value
    c = nnftsmc.Controller(name, gains={key: new})
    assert c.gains[key] == new
    state = {"position": [0, 0, 1], "velocity": [0, 0, 0], "attitude": [0, 0, 0], "attitude_rate": [0, 0, 0]}
    first = c.update(0.0, state, {"position": [0.1, 0, 1]})
    c.update(0.5, state, {"position": [0.1, 0, 1]})
    c.reset()
    again = c.update(0.0, state, {"position": [0.1, 0, 1]})
    assert again.thrust == first.thrust
    np.testing.assert_array_equal(again.torque, first.torque)


def test_simulate_releases_the_gil() -> None:
    """Another Python thread runs while a simulation runs in Rust. With a long switch interval the spinning
    thread gets the GIL only when the main thread gives it up: during the call, only if the binding released
    it (`py.detach`)."""
    import sys
    import threading

    from nnftsmc import _nnftsmc

    scenario = scenarios.paper(2).to_dict()
    count = 0
    stop = threading.Event()

    def spin() -> None:
        nonlocal count
        while not stop.is_set():
            count += 1

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1.0)  # longer than the run below (about 0.1 s)
    worker = threading.Thread(target=spin)
    try:
        worker.start()
        before = count
        raw = _nnftsmc.simulate(scenario, sample_every=100)  # 120 000 steps
        during = count - before
    finally:
        stop.set()
        worker.join()
        sys.setswitchinterval(interval)
    assert raw["status"]["status"] == "completed"
    assert during > 1000, during


def test_simulation_results_annotations_are_the_records_arrays() -> None:
    # the class annotations (for type checkers) name the arrays the core's record gives, in its order
    assert tuple(nnftsmc.SimulationResult.__annotations__) == nnftsmc.SimulationResult._ARRAYS
    assert nnftsmc.SimulationResult._ARRAYS + nnftsmc.SimulationResult._DIAGNOSTICS == tuple(
        name for name, *_ in nnftsmc._nnftsmc.RECORD
    )
