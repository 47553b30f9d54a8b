"""The RotorPy flight study of issue 18 (``benches/flight.py study``, package ``benches/flight_study/``): the grid's
size and coverage, the verdict logic on synthetic flights (a loss is listed with its numbers), the pieces a flight
is built from (turbulence, the figure-eight, min-snap, the peers' state estimate), one real short flight, and the
page and figures rendered from records. Skipped only when RotorPy is not installed."""

from __future__ import annotations

import math

import numpy as np
import pytest
from bench_loader import load_bench

pytest.importorskip("rotorpy", reason="RotorPy is not installed (pip install 'nnftsmc[rotorpy]')")


flight = load_bench("flight.py")
from flight_study import cli, fly, matrix, page, verdicts  # noqa: E402  (on sys.path through benches/flight.py)

import nnftsmc  # noqa: E402
from nnftsmc.integrations.rotorpy import euler_rate_from_body_rate  # noqa: E402

# --- the grid --------------------------------------------------------------------------------------------------


def test_the_full_grid_is_every_combination():
    g = matrix.FULL_GRID
    assert set(g["vehicles"]) == {"hummingbird", "crazyflie", "crazyflie-brushless", "px4-sih"}
    assert set(g["trajectories"]) == {"circle", "circle-fast", "figure8", "minsnap", "step"}
    assert set(g["winds"]) == {"none", "constant", "turbulent"}
    assert set(g["sensing"]) == set(nnftsmc.NOISE_PRESETS)
    assert g["rates"] == (100, 500)
    assert set(g["controllers"]) == {"nn-nftsmc", "indi", "px4", "se3", "se3-tuned"}
    tasks = matrix.grid_tasks(g)
    assert len(tasks) == 4 * 5 * 3 * 4 * 2 * 5 == page.full_grid_size() == len(set(tasks))


def test_the_reduced_grid_covers_every_value_of_every_dimension():
    tasks = matrix.union_tasks(matrix.REDUCED_GRID)
    full = set(matrix.grid_tasks(matrix.FULL_GRID))
    assert set(tasks) <= full and len(tasks) == len(set(tasks))
    for index, dim in enumerate(("vehicles", "trajectories", "winds", "sensing", "rates", "controllers")):
        assert {t[index] for t in tasks} == set(matrix.FULL_GRID[dim]), dim
    # every vehicle × trajectory × controller under the default estimator, calm, 100 Hz; the circles perfect too
    for v in matrix.VEHICLES:
        for c in matrix.STUDY_CONTROLLERS:
            for traj in matrix.STUDY_TRAJECTORIES:
                assert (v, traj, "none", "ekf-mocap", 100, c, matrix.DURATION, None) in tasks
            for traj in ("circle", "circle-fast"):
                assert (v, traj, "none", "perfect", 100, c, matrix.DURATION, None) in tasks


def test_figure_tasks_reuse_the_study_flights():
    study = set(matrix.union_tasks(matrix.REDUCED_GRID))
    tasks = matrix.figure_tasks(["crazyflie"], ["nn-nftsmc", "se3"])
    # × 0 and × 1 of the noise figure and the fast and slow circles of the speed one are the study's own flights
    assert sum(t in study for t in tasks) == 2 * 3
    noise = [t for t in tasks if "*" in t[3]]
    assert {t[3] for t in noise} == {"ekf-mocap*2", "ekf-mocap*3", "ekf-mocap*4"}
    assert {t[7] for t in noise if t[5] == "nn-nftsmc"} == {"ekf-mocap"} and {t[7] for t in noise if t[5] == "se3"} == {None}


def test_se3_tuned_is_skipped_with_a_message_when_missing(monkeypatch, capsys):
    monkeypatch.setattr(matrix.rotorpy_integration, "PEERS", {}, raising=False)
    grids = [dict(matrix.FULL_GRID)]
    assert cli._skip_unavailable(grids) == ["se3-tuned"]
    assert "se3-tuned" not in grids[0]["controllers"] and "se3" in grids[0]["controllers"]
    assert "'se3-tuned' is not available" in capsys.readouterr().err
    # and flown through the hook once a factory is there
    monkeypatch.setattr(matrix.rotorpy_integration, "PEERS", {"se3-tuned": lambda qp, rate: matrix.SE3Control(qp)}, raising=False)
    assert matrix.available(["se3-tuned"]) == (["se3-tuned"], [])
    assert type(matrix.make_controller("se3-tuned", matrix.VEHICLES["crazyflie"].quad_params)).__name__ == "SE3Control"


def test_a_peer_without_a_controller_for_a_rate_skips_those_cells_only(monkeypatch):
    def only_100(quad_params, rate):
        if rate != 100.0:
            raise ValueError(f"rate: none at {rate}")
        return matrix.SE3Control(quad_params)

    monkeypatch.setattr(matrix.rotorpy_integration, "PEERS", {"se3-tuned": only_100}, raising=False)
    tasks = matrix.grid_tasks(dict(vehicles=["crazyflie"], trajectories=["circle"], winds=["none"],
                                   sensing=["perfect"], rates=[100, 500], controllers=["se3", "se3-tuned", "nn-nftsmc"]))
    assert matrix.unavailable_cells(tasks) == [("se3-tuned", "crazyflie", 500)]


def test_bad_study_command_lines_are_argparse_errors(capsys):
    for argv in (["--sensing", "gps"], ["--sensing", "mocap*-1"], ["--trajectories", "spiral"],
                 ["--controllers", "lqr"], ["--from-json", "x.json", "--rates", "100"]):
        with pytest.raises(SystemExit) as e:
            cli.study_main(argv)
        assert e.value.code == 2
    assert "error:" in capsys.readouterr().err


# --- the pieces ------------------------------------------------------------------------------------------------


def test_vehicle_authority_sets_the_fast_manoeuvres():
    v = matrix.VEHICLES
    assert v["hummingbird"].thrust_to_weight == pytest.approx(10.2, abs=0.1)
    assert v["px4-sih"].thrust_to_weight == pytest.approx(2.04, abs=0.01)
    assert v["hummingbird"].fast_acceleration == pytest.approx(1.5 * 9.81)  # the cap
    assert 0.45 * 9.81 < v["crazyflie"].fast_acceleration < 0.55 * 9.81
    assert matrix.minsnap_speed("hummingbird") == pytest.approx(1.5, abs=0.05)
    f = matrix.circle_frequency("hummingbird", "circle-fast")
    assert (2 * math.pi * f) ** 2 * v["hummingbird"].circle_radius == pytest.approx(1.5 * 9.81)
    assert matrix.circle_frequency("crazyflie", "circle@0.25") == pytest.approx(
        matrix.circle_frequency("crazyflie", "circle-fast") * 0.5)


def test_figure_eight_derivatives_and_forward_heading():
    e = matrix.figure8_of("px4-sih")
    h = 1e-5
    for t in np.linspace(0.0, 6.0, 13):
        a, b = e.update(t - h), e.update(t + h)
        d = e.update(t)
        for key, dkey in (("x", "x_dot"), ("x_dot", "x_ddot"), ("x_ddot", "x_dddot"), ("x_dddot", "x_ddddot")):
            assert np.allclose((b[key] - a[key]) / (2 * h), d[dkey], atol=1e-4 * (1 + np.abs(d[dkey]).max()))
        dyaw = math.remainder(b["yaw"] - a["yaw"], 2 * math.pi) / (2 * h)
        assert dyaw == pytest.approx(d["yaw_dot"], rel=1e-5, abs=1e-6)
        assert (b["yaw_dot"] - a["yaw_dot"]) / (2 * h) == pytest.approx(d["yaw_ddot"], rel=1e-4, abs=1e-4)
        assert d["yaw"] == pytest.approx(math.atan2(d["x_dot"][1], d["x_dot"][0]))
    # its heading turns at A ω / B at the lobes' ends
    assert abs(e.update(math.pi / (2 * e.omega))["yaw_dot"]) == pytest.approx(e.a * e.omega / e.b)


def test_minsnap_path_passes_its_waypoints_from_rest():
    traj = matrix.make_trajectory("crazyflie", "minsnap")
    points = np.array(matrix.CIRCLE_CENTER) + 0.5 * np.array(matrix.MINSNAP_WAYPOINTS)
    start = traj.update(0.0)
    assert np.allclose(start["x"], points[0]) and np.allclose(start["x_dot"], 0.0)
    end = traj.update(60.0)
    assert np.allclose(end["x"], points[-1]) and np.allclose(end["x_dot"], 0.0, atol=1e-9)


def test_turbulence_is_seeded_rate_independent_and_has_its_statistics():
    w = matrix.make_wind("turbulent")
    again = matrix.make_wind("turbulent")
    t = np.arange(0.0, 100.0, 0.01)
    samples = np.array([w.update(ti, np.zeros(3)) for ti in t])
    assert np.array_equal(samples[::7], np.array([again.update(ti, np.ones(3)) for ti in t[::7]]))
    assert np.allclose(samples.mean(axis=0), matrix.TURBULENCE_MEAN, atol=0.35)
    assert np.allclose(samples.std(axis=0), matrix.TURBULENCE_SIGMA, rtol=0.25)
    # the correlation over one correlation time is about 1/e
    g = samples[:, 0] - samples[:, 0].mean()
    lag = int(matrix.TURBULENCE_TIME / 0.01)
    assert np.corrcoef(g[:-lag], g[lag:])[0, 1] == pytest.approx(math.exp(-1), abs=0.1)
    other = matrix.TurbulentWind(matrix.TURBULENCE_MEAN, matrix.TURBULENCE_SIGMA, matrix.TURBULENCE_TIME, seed=8)
    assert not np.allclose(other.update(3.0), w.update(3.0))
    with pytest.raises(ValueError, match="sigma"):
        matrix.TurbulentWind((0, 0, 0), (1, -1, 1), 1.0, 0)
    with pytest.raises(ValueError, match="correlation_time"):
        matrix.TurbulentWind((0, 0, 0), (1, 1, 1), float("nan"), 0)


def test_sensing_names_and_scaling():
    assert matrix.noise_of("perfect") is None and matrix.noise_of("ekf-mocap*0") is None
    base, doubled = matrix.noise_of("ekf-mocap"), matrix.noise_of("ekf-mocap*2")
    assert doubled["velocity"]["white"] == pytest.approx(2 * base["velocity"]["white"])
    assert doubled["velocity"]["correlation_time"] == base["velocity"]["correlation_time"]
    assert doubled["seed"] == base["seed"]
    with pytest.raises(ValueError, match="sensing"):
        matrix.parse_sensing("gps")


def test_the_peers_estimate_is_the_one_our_laws_get():
    rng = np.random.default_rng(3)
    for _ in range(20):
        attitude = rng.uniform(-1.0, 1.0, 3) * np.array([1.2, 1.2, 3.0])
        body = rng.normal(size=3)
        rates = euler_rate_from_body_rate(attitude, body)
        assert np.allclose(matrix.body_rate_from_euler_rate(attitude, rates), body, atol=1e-12)

    class Echo:
        def update(self, t, state, flat):
            return state

    noise = matrix.noise_of("ekf-mocap")
    peer = matrix.EstimatedState(Echo(), noise)
    sensor = nnftsmc.Sensor(noise)
    state = {"x": np.array([0.1, 0.2, 1.0]), "v": np.array([0.5, 0.0, 0.0]), "q": np.array([0.0, 0.0, 0.0, 1.0]),
             "w": np.zeros(3)}
    for t in (0.0, 0.01, 0.02):
        seen = peer.update(t, state, None)
        ours = sensor.measure(matrix.state_from_rotorpy(state), 0.0 if t == 0 else 0.01)
        assert np.allclose(seen["x"], ours["position"]) and np.allclose(seen["v"], ours["velocity"])
        assert not np.allclose(seen["v"], state["v"])


def test_a_lost_flight_stops_at_the_bound():
    class Hover:
        def update(self, t, state, flat):
            return {}

    guard = fly._LastTime(Hover(), fly.LOST_BOUND)
    guard.update(0.0, {"x": np.zeros(3)}, {"x": np.array([0.0, 0.0, 4.9])})
    with pytest.raises(fly.FlightLost):
        guard.update(0.1, {"x": np.zeros(3)}, {"x": np.array([0.0, 0.0, 5.1])})


def test_a_deadline_in_the_past_flies_nothing():
    task = ("crazyflie", "circle", "none", "perfect", 100, "se3", 3.0, None)
    seen = []
    assert fly.fly_all([task, task], 1, seen.append, in_order=True, deadline=0.0) == [{}, {}] and seen == []


# --- one real flight -------------------------------------------------------------------------------------------


def test_one_real_short_flight_of_the_study():
    task = ("hummingbird", "figure8", "turbulent", "ekf-mocap", 100, "nn-nftsmc", 2.6, None)
    record = fly.fly_task(task)
    assert matrix.task_of(record) == task
    assert record["exit"] == "TIMEOUT" and record["finite"] and record["error"] is None
    assert record["completes"], record
    assert 0.0 < record["rms_after"] < matrix.COMPLETION_BOUND


# --- verdicts and the page, on synthetic flights ---------------------------------------------------------------


def _f(controller, rms, *, completes=True, trajectory="circle", sensing="ekf-mocap", exit="TIMEOUT"):
    return {"vehicle": "crazyflie", "trajectory": trajectory, "wind": "none", "sensing": sensing, "rate": 100,
            "controller": controller, "duration": 6.0, "exit": exit, "finite": True, "end_time": 6.0,
            "rms_after": rms, "max_after": None if rms is None else 2 * rms, "completes": completes,
            "error": None, "warnings": [], "cpu_time": 1.0, "wall_time": 1.0}


def test_study_verdicts():
    win = [_f("nn-nftsmc", 0.002), _f("indi", 0.005), _f("se3", 0.004), _f("px4", 0.6, completes=False)]
    (cell,) = verdicts.study_verdicts(win)
    assert cell["best_peer"] == "se3" and cell["ratio"] == pytest.approx(0.5)
    assert cell["passes"] and cell["aim"] and cell["completing_peers"] == ["indi", "se3"]
    # an RMS above the best peer's is a loss, however small
    (cell,) = verdicts.study_verdicts([_f("nn-nftsmc", 0.0041), _f("se3", 0.004)])
    assert not cell["passes"] and cell["rms_passes"] is False and cell["completes_passes"]
    # not completing where a peer completes is a loss; where none completes it is not
    (cell,) = verdicts.study_verdicts([_f("nn-nftsmc", 0.7, completes=False), _f("indi", 0.01)])
    assert not cell["completes_passes"] and cell["rms_passes"] is None and not cell["passes"]
    (cell,) = verdicts.study_verdicts([_f("nn-nftsmc", 0.7, completes=False), _f("indi", 0.9, completes=False)])
    assert cell["passes"] and cell["none_completes"] and cell["best_peer"] is None
    # cells are per sensing; a cell without NN-NFTSMC or without a peer is not judged
    cells = verdicts.study_verdicts([_f("nn-nftsmc", 0.001), _f("se3", 0.01), _f("nn-nftsmc", 0.001, sensing="mocap"),
                                     _f("se3", 0.01, sensing="perfect")])
    assert [c["sensing"] for c in cells] == ["ekf-mocap"]


def _meta(jobs=2):
    return {"kind": "study", "command": "python benches/flight.py study", "date": "2000-01-01 00:00 UTC",
            "wall_time": 10.0, "jobs": jobs, "grid": "reduced", "grids": [dict(matrix.FULL_GRID)],
            "skipped": ["se3-tuned"], "duration": 6.0, "load_before": [1.0, 1.0, 1.0],
            "load_after": [2.0, 2.0, 2.0], "machine": flight.machine()}


def test_the_page_lists_every_loss_with_its_numbers(tmp_path):
    flights = [_f("nn-nftsmc", 0.002), _f("se3", 0.004), _f("indi", 0.003),
               _f("nn-nftsmc", 0.012, trajectory="step"), _f("se3", 0.004, trajectory="step"),
               _f("indi", 0.0081, trajectory="step")]
    path = tmp_path / "study.json"
    page.write_json(path, _meta(), flights)
    out = tmp_path / "FLIGHT_STUDY.md"
    assert cli.main(["study", "--from-json", str(path), "--out", str(out)]) == 1  # a cell is lost
    text = out.read_text()
    assert text == page.render_study(*page.read_json(path)) + "\n"
    assert "| nn-nftsmc completes wherever a peer completes | 2 / 2 |" in text
    assert "| nn-nftsmc RMS ≤ the best completing peer's | 1 / 2 |" in text
    losses = text.split("## Where NN-NFTSMC loses (computed)")[1].split("##")[0]
    assert "| crazyflie | `step` | `none` | `ekf-mocap` | 100 | RMS above the best peer's | 12 | se3 4 mm | 3 |" in losses
    assert "indi 8.1" in losses and "`circle`" not in losses
    assert "se3-tuned" in text and "(fixed text)" in text
    # 2400 flights in the full grid, and no time estimate without a 500 Hz flight
    assert "2400 flights" in text and "no estimate" in text and "planned flights not flown" not in text
    # a run its deadline stopped says so
    partial = page.render_study(dict(_meta(), planned=10), flights)
    assert "**4 of its 10 planned flights not flown**" in partial


def test_figures_are_drawn_from_records(tmp_path):
    flights = []
    for c, base in (("nn-nftsmc", 0.002), ("se3", 0.006)):
        flights.append(dict(_f(c, base, sensing="perfect")))
        flights.append(dict(_f(c, 2 * base)))
        for k in (2, 3, 4):
            flights.append(dict(_f(c, k * base, sensing=f"ekf-mocap*{k}"), design=None if c == "se3" else "ekf-mocap"))
        for k in ("circle@0.25", "circle@0.5", "circle-fast"):
            flights.append(dict(_f(c, base * 3, trajectory=k, sensing="perfect"), completes=k != "circle-fast"))
    assert [p for p, _ in matrix.figure_point(flights[0])] == ["noise", "speed"]
    written = page.figures(flights, tmp_path)
    assert [p.name for p in written] == ["flight_noise.png", "flight_speed.png"]
    assert all(p.stat().st_size > 10_000 for p in written)
