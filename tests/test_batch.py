"""``simulate_batch`` gives, run for run, exactly what ``simulate`` gives, on any number of threads."""

from __future__ import annotations

import numpy as np
import pytest

import nnftsmc
from nnftsmc.batch import TRAJECTORY_COLUMNS

# 1.5 s of each case keeps the test short; the rigid body stops some of them early (diverged runs included)
DURATION = 1.5


def cases():
    sim3 = nnftsmc.scenarios.paper(3)
    draws = [sim3.replace(mass_error=m) for m in (-0.2, 0.0, 0.2)]
    scenarios, controllers, plants = [], [], []
    for plant in nnftsmc.plants():
        for controller in ("nn-nftsmc", "pid", "sosmc"):
            for s in [nnftsmc.scenarios.paper(1), *draws]:
                scenarios.append(s)
                controllers.append(controller)
                plants.append(plant)
    return scenarios, controllers, plants


def test_batch_equals_simulate_run_for_run() -> None:
    scenarios, controllers, plants = cases()
    batch = nnftsmc.simulate_batch(
        scenarios, controllers, plants, duration=DURATION, keep="trajectories", sample_every=3
    )
    assert len(batch) == len(scenarios)
    assert not batch.completed.all() and batch.completed.any()
    for i, (s, c, p) in enumerate(zip(scenarios, controllers, plants)):
        one = nnftsmc.simulate(s, c, p, duration=DURATION, sample_every=3)
        assert batch.status[i] == one.status and batch.divergence[i] == one.divergence
        assert batch.steps[i] == one.steps
        if one.diverged_at is None:
            assert np.isnan(batch.diverged_at[i])
        else:
            assert batch.diverged_at[i] == one.diverged_at
        for key, value in batch.metrics.items():
            np.testing.assert_array_equal(value[i], one.metrics[key], err_msg=f"run {i}: {key}")
        run = batch.trajectory(i)
        assert len(run["t"]) == len(one.t)
        np.testing.assert_array_equal(run["t"], one.t)
        np.testing.assert_array_equal(np.column_stack([run["x"], run["y"], run["z"]]), one.position)
        np.testing.assert_array_equal(np.column_stack([run["roll"], run["pitch"], run["yaw"]]), one.attitude)
        np.testing.assert_array_equal(run["thrust"], one.thrust)
        np.testing.assert_array_equal(
            np.column_stack([run["roll_cmd"], run["pitch_cmd"], run["yaw_ref"]]), one.attitude_ref
        )
        np.testing.assert_array_equal(run["saturated"].astype(bool), one.saturated)
        # rows after the run's end stay NaN
        assert np.isnan(batch.trajectories[i, len(one.t) :]).all()


def test_thread_counts_give_identical_results_and_metrics_only_keeps_no_samples() -> None:
    scenarios, controllers, plants = cases()
    results = [
        nnftsmc.simulate_batch(scenarios, controllers, plants, duration=DURATION, threads=k) for k in (1, 2, 0)
    ]
    for r in results:
        assert r.trajectories is None
        np.testing.assert_array_equal(r.steps, results[0].steps)
        for key in r.metrics:
            np.testing.assert_array_equal(r.metrics[key], results[0].metrics[key])
    with pytest.raises(ValueError, match="metrics only"):
        results[0].trajectory(0)


def test_single_values_broadcast_and_gains_and_params_go_per_run() -> None:
    base = nnftsmc.simulate_batch(3, duration=0.5)
    assert len(base) == 1
    one = nnftsmc.simulate(3, duration=0.5)
    np.testing.assert_array_equal(base.metrics["rmse"][0], one.metrics["rmse"])
    gains = [{"position.k1": 4.0}, None]
    params = [nnftsmc.QuadrotorParams.preset("B"), None]
    batch = nnftsmc.simulate_batch(2, gains=gains, params=params, duration=0.5)
    for i in range(2):
        alone = nnftsmc.simulate(2, gains=gains[i], params=params[i], duration=0.5)
        np.testing.assert_array_equal(batch.metrics["iae"][i], alone.metrics["iae"])
    assert not np.array_equal(batch.metrics["iae"][0], batch.metrics["iae"][1])


def test_errors_name_the_run_or_the_option() -> None:
    with pytest.raises(ValueError, match="one length"):
        nnftsmc.simulate_batch([1, 2], ["pid", "pid", "pid"])
    with pytest.raises(nnftsmc.ParameterError) as e:
        nnftsmc.simulate_batch([3, 3], gains=[None, {"position.k1": -1.0}], duration=0.1)
    # the gains convert; the controller's validation rejects them when run 1 is built
    assert e.value.parameter == "jobs[1]" and "position.k1" in str(e.value)
    with pytest.raises(nnftsmc.ParameterError):
        nnftsmc.simulate_batch(3, "lqr")
    with pytest.raises(nnftsmc.ParameterError) as e:
        nnftsmc.simulate_batch(3, duration=0.1, threads=-1)
    assert e.value.parameter == "threads"
    with pytest.raises(ValueError, match="keep"):
        nnftsmc.simulate_batch(3, keep="everything")
    bad = nnftsmc.scenarios.paper(3).replace(mass_error=-2.0)
    with pytest.raises(nnftsmc.ParameterError) as e:
        nnftsmc.simulate_batch([3, bad], duration=0.1)
    assert e.value.parameter == "mass_error"


def test_columns_match_the_core() -> None:
    r = nnftsmc.simulate_batch(3, duration=0.01, keep="trajectories")
    assert r.columns == TRAJECTORY_COLUMNS
    assert r.trajectories.shape == (1, 10, len(TRAJECTORY_COLUMNS))
    assert np.isfinite(r.trajectories).all()
