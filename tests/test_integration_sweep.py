"""nnftsmc.integrations.sweep: jobs as plain data, Monte Carlo and grid generators, the local runner."""

from __future__ import annotations

import json

import numpy as np
import pytest

import nnftsmc
from nnftsmc.integrations import sweep
from nnftsmc.scenarios import paper


def test_make_job_merges_gains_and_refuses_unknown_keys():
    job = sweep.make_job({"scenario": 2, "gains": {"position.k1": 4.0}}, **{"gains.attitude.k1": [50.0, 50.0, 60.0]})
    assert job == {"scenario": 2, "gains": {"position.k1": 4.0, "attitude.k1": [50.0, 50.0, 60.0]}}
    assert sweep.make_job()["scenario"] == 3
    with pytest.raises(ValueError, match="not a job key"):
        sweep.make_job(controler="se3")


def test_grid_is_the_product_last_axis_fastest():
    jobs = sweep.grid_jobs({"scenario": 3}, controller=["nn-nftsmc", "se3"], mass_error=[-0.1, 0.0, 0.1])
    assert [(j["controller"], j["mass_error"]) for j in jobs] == [
        ("nn-nftsmc", -0.1), ("nn-nftsmc", 0.0), ("nn-nftsmc", 0.1), ("se3", -0.1), ("se3", 0.0), ("se3", 0.1),
    ]  # fmt: skip
    with pytest.raises(ValueError, match="list of values"):
        sweep.grid_jobs(controller="se3")


def test_monte_carlo_draws_are_reproducible_bounded_and_plain():
    a = sweep.monte_carlo_jobs(
        50, {"scenario": 3}, mass_error=(-0.2, 0.1), inertia_error=(0.0, 0.3), initial_position_noise=0.05, seed=4
    )
    b = sweep.monte_carlo_jobs(
        50,
        {"scenario": 3, "controller": "se3"},
        mass_error=(-0.2, 0.1),
        inertia_error=(0.0, 0.3),
        initial_position_noise=0.05,
        seed=4,
    )
    c = sweep.monte_carlo_jobs(50, {"scenario": 3}, mass_error=(-0.2, 0.1), seed=5)
    masses = np.array([j["mass_error"] for j in a])
    inertias = np.array([j["inertia_error"] for j in a])
    offsets = np.array([j["initial_position"] for j in a]) - np.array(paper(3).initial.position)
    assert masses.min() >= -0.2 and masses.max() <= 0.1 and masses.std() > 0.05
    assert inertias.min() >= 0.0 and inertias.max() <= 0.3 and inertias.shape == (50, 3)
    assert np.abs(offsets).max() <= 0.05 and np.abs(offsets).max() > 0.03
    # the same seed gives the same draws whatever the controller: paired comparisons
    assert [j["mass_error"] for j in b] == list(masses) and all(j["controller"] == "se3" for j in b)
    assert [j["mass_error"] for j in c] != list(masses)
    assert json.loads(json.dumps(a)) == a  # plain data
    with pytest.raises(ValueError, match="positive number of runs"):
        sweep.monte_carlo_jobs(0)


def test_a_job_runs_what_it_says():
    p = nnftsmc.QuadrotorParams.preset("B")
    job = sweep.make_job(
        {
            "scenario": 3,
            "controller": "se3",
            "plant": "rigid-body",
            "dt": 2e-3,
            "duration": 3.0,
            "params": p.to_dict(),
            "mass_error": 0.1,
            "inertia_error": [0.0, 0.1, 0.2],
            "initial_position": [0.4, 0.5, 0.6],
        }
    )
    got = sweep.run_job(job, sample_every=1)
    ini = paper(3).initial
    sc = paper(3).replace(
        mass_error=0.1,
        inertia_error=(0.0, 0.1, 0.2),
        initial=nnftsmc.scenarios.InitialState(
            position=(0.4, 0.5, 0.6), velocity=ini.velocity, attitude=ini.attitude, attitude_rate=ini.attitude_rate
        ),
    )
    want = nnftsmc.simulate(sc, "se3", "rigid-body", 2e-3, params=p, duration=3.0)
    assert np.array_equal(got.position, want.position)
    assert got.metrics["rmse_norm"] == want.metrics["rmse_norm"]
    assert np.array_equal(got.position[0], [0.4, 0.5, 0.6])


def test_a_scenario_travels_as_data():
    sc = paper(2).replace(name="mine", duration=2.0)
    data = sweep.scenario_data(sc)
    assert json.loads(json.dumps(data)) == data
    record = sweep.run_jobs(
        [{"scenario": data, "gains": {"position.k1": 6.0}}], keep_trajectories=True, sample_every=1
    )[0]
    want = nnftsmc.simulate(sc, gains={"position.k1": 6.0})
    assert record["summary"]["scenario"] == "mine"
    assert np.array_equal(record["trajectory"]["position"], want.position)
    assert record["summary"]["rmse_norm"] == want.metrics["rmse_norm"]


def test_run_numbers_and_chunks():
    records = sweep.run_chunk(7, [{"duration": 0.2}, {"duration": 0.3}])
    assert [r["run"] for r in records] == [7, 8] and all(r["trajectory"] is None for r in records)
    assert [r["summary"]["duration"] for r in records] == pytest.approx([0.2, 0.3])
    parts = sweep.chunks([{"k": i} for i in range(5)], 2)
    assert [(start, len(c)) for start, c in parts] == [(0, 2), (2, 2), (4, 1)]
    with pytest.raises(ValueError, match="chunk_size"):
        sweep.chunks([], 0)
