"""se3-tuned: RotorPy's SE3Control with gains from the project's own tuning search (issue 18, item 4)."""

import math

import numpy as np
import pytest

pytest.importorskip("rotorpy")

from rotorpy.vehicles.crazyflie_params import quad_params as crazyflie  # noqa: E402
from rotorpy.vehicles.hummingbird_params import quad_params as hummingbird  # noqa: E402

from nnftsmc import tuning  # noqa: E402
from nnftsmc.integrations import rotorpy as adapter  # noqa: E402


def test_body_rate_inverts_the_euler_rate_map():
    rng = np.random.default_rng(4)
    for _ in range(20):
        attitude = rng.uniform([-1.0, -1.2, -3.0], [1.0, 1.2, 3.0])
        omega = rng.normal(size=3)
        eta_dot = adapter.euler_rate_from_body_rate(attitude, omega)
        assert np.allclose(adapter.body_rate_from_euler_rate(attitude, eta_dot), omega, atol=1e-12)


def test_make_se3_sets_the_searched_gains_and_names_a_bad_one():
    c = adapter.make_se3(hummingbird, {"kp_pos": 10.0, "kd_att": 30.0})
    zp, zd = adapter.SE3_VERTICAL_RATIO
    assert np.allclose(c.kp_pos, [10.0, 10.0, 10.0 * zp])
    assert np.allclose(c.kd_pos, [4.0, 4.0, 4.0 * zd])  # default kept
    assert c.kd_att == 30.0 and c.kp_att == adapter.se3_default_gains(hummingbird)["kp_att"]
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="gains.kp_att"):
            adapter.make_se3(hummingbird, {"kp_att": bad})


def test_the_defaults_are_rotorpys_own():
    from rotorpy.controllers.quadrotor_control import SE3Control

    ref = SE3Control(dict(crazyflie))
    g = adapter.se3_default_gains(crazyflie)
    assert g == {
        "kp_pos": float(ref.kp_pos[0]),
        "kd_pos": float(ref.kd_pos[0]),
        "kp_att": float(ref.kp_att),
        "kd_att": float(ref.kd_att),
    }
    c = adapter.make_se3(crazyflie)
    assert np.allclose(c.kp_pos, ref.kp_pos) and np.allclose(c.kd_pos, ref.kd_pos)


def test_the_measured_controller_passes_a_perfect_state_and_repeats_a_seeded_one():
    class Echo:
        def update(self, t, state, flat):
            return dict(state)

    state = {"x": np.array([0.1, -0.2, 0.3]), "v": np.array([0.5, 0.0, -0.1]),
             "q": adapter.quaternion_from_euler([0.1, -0.05, 0.4]), "w": np.array([0.2, -0.1, 0.05])}
    perfect = adapter.MeasuredController(Echo())
    assert perfect.update(0.0, state, {})["x"] is state["x"]
    noise = {"velocity": 0.05, "attitude_rate": 0.02, "seed": 9}
    a = adapter.MeasuredController(Echo(), noise)
    b = adapter.MeasuredController(Echo(), noise)
    sa = [a.update(0.01 * i, state, {}) for i in range(3)]
    sb = [b.update(0.01 * i, state, {}) for i in range(3)]
    for x, y in zip(sa, sb):
        assert np.array_equal(x["v"], y["v"]) and np.array_equal(x["w"], y["w"])
    assert not np.allclose(sa[1]["v"], state["v"])
    assert np.allclose(sa[1]["x"], state["x"])  # no position noise asked
    # an update at an earlier time starts a new run: the same draws again
    again = a.update(0.0, state, {})
    assert np.array_equal(again["v"], sa[0]["v"])


def test_the_search_takes_an_evaluator():
    target = {"a": 3.0, "b": 0.2}
    space = (tuning.Gain("a", 0.01, 100.0, 1.0), tuning.Gain("b", 0.01, 100.0, 1.0))

    def evaluator(g):
        c = sum(math.log(g[k] / target[k]) ** 2 for k in target)
        return tuning.Evaluation(dict(g), c, {"only": {"status": "completed"}})

    r = tuning.coordinate_search({"a": 1.0, "b": 1.0}, space=space, evaluator=evaluator)
    assert r.best.cost < r.start.cost
    for k in target:  # within the coarsest step: finer ones improve J by less than MIN_IMPROVEMENT here
        assert abs(math.log(r.best.gains[k] / target[k])) <= math.log(2.0) + 1e-12, r.best.gains


def test_missing_table_entries_are_named(tmp_path):
    empty = tmp_path / "none.json"
    with pytest.raises(ValueError, match="no tuned SE3Control gains for 'hummingbird@100'"):
        adapter.se3_tuned_gains("hummingbird", 100, path=empty)
    table = adapter.load_se3_table()
    if table:
        key = sorted(table)[0]
        vehicle = key.split("@")[0]
        with pytest.raises(ValueError, match="cached: "):
            adapter.se3_tuned_gains(vehicle, 12345.0)
        with pytest.raises(ValueError, match="quad_params: mass"):
            adapter.se3_tuned_gains(vehicle, float(key.split("@")[1]), {**hummingbird, "mass": 123.0})
    with pytest.raises(ValueError, match="vehicle: 'nope'"):
        adapter.se3_vehicles(["nope"])


needs_table = pytest.mark.skipif(
    not adapter.SE3_TABLE.exists(),
    reason="no cached se3-tuned table: python -m nnftsmc.integrations.rotorpy tune-se3 writes it",
)


@needs_table
def test_the_cached_table_holds_every_vehicle_at_100_hz_and_improves_on_the_defaults():
    table = adapter.load_se3_table()
    for vehicle, (quad_params, _) in adapter.se3_vehicles().items():
        entry = table[f"{vehicle}@100"]
        assert entry["mass"] == float(quad_params["mass"])
        assert entry["default_gains"] == adapter.se3_default_gains(quad_params)
        assert math.isfinite(entry["cost"]) and entry["cost"] <= entry["default_cost"]
        g = adapter.se3_tuned_gains(vehicle, 100, quad_params)
        assert set(g) == {s.key for s in adapter.SE3_SEARCH_SPACE}
        for s in adapter.SE3_SEARCH_SPACE:
            assert s.low <= g[s.key] <= s.high


@needs_table
def test_a_cached_entry_is_reproduced_by_its_objective():
    """The table is what the objective gives: re-flying the cached Crazyflie gains gives the cached J."""
    entry = adapter.load_se3_table()["crazyflie@100"]
    ev = adapter.evaluate_se3(crazyflie, entry["gains"], 100, scale=adapter.SE3_VEHICLES["crazyflie"][1])
    assert ev.completed
    assert ev.cost == pytest.approx(entry["cost"], abs=1e-9)
    assert isinstance(adapter.se3_tuned(crazyflie, "crazyflie", 100).kp_att, float)


@needs_table
def test_the_study_finds_se3_tuned_by_mass_and_rate():
    """PEERS['se3-tuned'] (the flight study's factory) picks the cached entry of the vehicle with that mass."""
    assert adapter.PEERS["se3-tuned"] is adapter.se3_tuned_for
    for vehicle, (quad_params, _) in adapter.se3_vehicles().items():
        se3 = adapter.se3_tuned_for(quad_params, 100)
        assert se3.kp_att == adapter.se3_tuned_gains(vehicle, 100)["kp_att"]
    with pytest.raises(ValueError, match="quad_params: no tuned SE3Control gains for a 123.0 kg vehicle at 100 Hz"):
        adapter.se3_tuned_for({**crazyflie, "mass": 123.0}, 100)
    with pytest.raises(ValueError, match="at 12345 Hz"):
        adapter.se3_tuned_for(crazyflie, 12345.0)


def test_a_rejected_gain_costs_infinity_without_flying():
    ev = adapter.evaluate_se3(crazyflie, {**adapter.se3_default_gains(crazyflie), "kd_pos": -1.0}, 100)
    assert ev.cost == math.inf and not ev.completed
    assert "gains.kd_pos" in ev.runs["circle"]["status"]


def test_the_flight_metrics_are_the_objectives():
    class Exit:
        def __init__(self, name):
            self.name = name

    t = np.linspace(0.0, 4.0, 401)
    e = np.zeros((t.size, 3))
    e[:, 0] = 0.01
    e[t < 1.0, 1] = 0.1
    result = {
        "time": t,
        "state": {"x": e + 1.0},
        "flat": {"x": np.ones((t.size, 3))},
        "control": {"cmd_thrust": np.where(t < 2.0, 1.0, 2.0), "cmd_moment": np.zeros((t.size, 3))},
        "exit": Exit("TIMEOUT"),
    }
    m = adapter.se3_flight_metrics(result, steady_window=2.0)
    assert m["status"] == "completed"
    assert m["steady"] == pytest.approx(0.01)
    assert m["tv_u"] == pytest.approx(1.0 / 4.0)
    assert m["tv_tau"] == 0.0
    assert m["rmse"] > m["steady"] and m["itae"] > 0
    result["state"]["x"][200, 2] += 2.0
    assert "error" in adapter.se3_flight_metrics(result)["status"]
    result["exit"] = Exit("CRASH")
    assert adapter.se3_flight_metrics(result)["status"] == "ended: CRASH"
