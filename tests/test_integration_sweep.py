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


# --- run_jobs (the batch runner) against run_job (one simulate per run) ---------------------------------------


def _mixed_jobs():
    """Different controllers, plants, mass and inertia errors, scenarios (a set-point one, one as data with its
    own duration), nominal parameters, gains, and two dt groups interleaved; one run diverges mid-way."""
    short = sweep.scenario_data(paper(2).replace(name="short", duration=1.5))
    return [
        {"scenario": 3, "controller": "nn-nftsmc", "duration": 2.0, "mass_error": -0.2},
        {"scenario": 3, "controller": "se3", "plant": "rigid-body", "dt": 2e-3, "duration": 2.0,
         "inertia_error": [0.1, 0.0, 0.2]},
        {"scenario": 1, "controller": "pid", "duration": 6.0},  # set-point steps: overshoot from the samples
        {"scenario": 3, "controller": "nn-nftsmc", "plant": "rigid-body", "duration": 2.0, "mass_error": 0.8,
         "gains": nnftsmc.paper_gains("nn-nftsmc", {"attitude.observer.r": 1000.0})},  # the paper's law with an
        # attitude observer past its discrete stability limit (R dt = 1): tilts over at 0.61 s
        {"scenario": short, "controller": "sosmc", "dt": 2e-3, "gains": {"altitude.k1": 3.0},
         "params": nnftsmc.QuadrotorParams.preset("B").to_dict()},
        {"scenario": 3, "controller": "gftsmc", "duration": 2.0, "initial_position": [0.3, -0.2, 0.1]},
        {"scenario": 3, "controller": "nftsmc", "dt": 2e-3, "duration": 2.0, "mass_error": 0.15},
    ]  # fmt: skip


def _per_run_records(jobs, *, keep_trajectories, sample_every, first_run=0):
    """The records as run_jobs built them before the batch runner: one run_job each."""
    records = []
    for i, job in enumerate(jobs):
        result = sweep.run_job(job, sample_every=sample_every)
        trajectory = {n: np.array(getattr(result, n)) for n in sweep.TRAJECTORY_ARRAYS} if keep_trajectories else None
        records.append(
            {"run": first_run + i, "job": sweep.make_job(job), "summary": result.summary(), "trajectory": trajectory}
        )
    return records


def _assert_same_records(got, want):
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert list(g) == list(w)
        assert g["run"] == w["run"] and g["job"] == w["job"]
        assert list(g["summary"]) == list(w["summary"])  # the same columns in the same order
        for key, value in w["summary"].items():
            other = g["summary"][key]
            assert type(other) is type(value), key
            if isinstance(value, float) and np.isnan(value):
                assert np.isnan(other), key
            else:
                assert other == value, (w["run"], key, other, value)  # exact: the runs are bit-identical
        if w["trajectory"] is None:
            assert g["trajectory"] is None
            continue
        assert list(g["trajectory"]) == list(w["trajectory"])
        for name, arr in w["trajectory"].items():
            other = g["trajectory"][name]
            assert other.dtype == arr.dtype and other.shape == arr.shape, name
            assert np.array_equal(other, arr), (w["run"], name)


@pytest.mark.parametrize("keep_trajectories, sample_every", [(False, 10), (True, 10), (True, 7), (False, 1), (True, 1)])
def test_run_jobs_through_the_batch_runner_equals_one_run_job_per_run(monkeypatch, keep_trajectories, sample_every):
    jobs = _mixed_jobs()
    want = _per_run_records(jobs, keep_trajectories=keep_trajectories, sample_every=sample_every, first_run=3)

    calls = []

    def batch(*args, **kwargs):
        calls.append((args[3], kwargs["duration"], kwargs["keep"], len(args[0])))
        return nnftsmc.simulate_batch(*args, **kwargs)

    def no_simulate(*args, **kwargs):
        raise AssertionError("run_jobs fell back to simulate")

    monkeypatch.setattr(sweep, "simulate_batch", batch)
    monkeypatch.setattr(sweep, "simulate", no_simulate)
    got = sweep.run_jobs(jobs, keep_trajectories=keep_trajectories, sample_every=sample_every, first_run=3)
    _assert_same_records(got, want)

    # one batch per (dt, duration, whether samples are needed), in the order the groups first appear
    needs_samples = keep_trajectories or sample_every == 1
    expected = [
        (1e-3, 2.0, "trajectories" if needs_samples else "metrics", 3),
        (2e-3, 2.0, "trajectories" if needs_samples else "metrics", 2),
        (1e-3, 6.0, "trajectories", 1),  # the set-point scenario keeps its samples for the overshoot
        (2e-3, None, "trajectories" if needs_samples else "metrics", 1),
    ]
    assert calls == expected
    # what the comparison covers: a diverged run, a set-point overshoot, the high-frequency share
    summaries = [r["summary"] for r in want]
    assert summaries[3]["status"] == "diverged" and summaries[3]["diverged_at"] > 0.2
    assert [s["status"] for i, s in enumerate(summaries) if i != 3] == ["completed"] * 6
    assert summaries[2]["overshoot_x"] > 0.1
    assert np.isnan(summaries[0]["overshoot_x"])
    assert np.isfinite(summaries[0]["high_frequency_share_U"]) == (sample_every == 1)
    if keep_trajectories:
        steps = want[3]["summary"]["diverged_at"] / 1e-3
        assert len(got[3]["trajectory"]["t"]) == np.ceil(round(steps) / sample_every)


def test_run_jobs_cuts_batches_to_the_memory_budget(monkeypatch):
    jobs = _mixed_jobs()
    sizes = []

    def batch(*args, **kwargs):
        sizes.append(len(args[0]))
        return nnftsmc.simulate_batch(*args, **kwargs)

    monkeypatch.setattr(sweep, "simulate_batch", batch)
    # room for two runs of 2 s at dt = 1 ms, every 10th sample: 201 rows of 25 values each
    monkeypatch.setattr(sweep, "_TRAJECTORY_BUDGET", 2 * 202 * 25)
    got = sweep.run_jobs(jobs, keep_trajectories=True, sample_every=10)
    assert sizes == [2, 1, 2, 1, 1]
    _assert_same_records(got, _per_run_records(jobs, keep_trajectories=True, sample_every=10))


def test_a_failing_job_raises_what_it_raises_alone():
    good = {"scenario": 3, "duration": 0.5}
    bad = {"scenario": 3, "duration": 0.5, "gains": {"position.k1": -1.0}}
    with pytest.raises(ValueError) as alone:
        sweep.run_job(bad)
    with pytest.raises(type(alone.value)) as in_batch:
        sweep.run_jobs([good, bad, good])
    assert str(in_batch.value) == str(alone.value)
    assert in_batch.value.parameter == alone.value.parameter == "position.k1"
    with pytest.raises(ValueError, match="controller"):
        sweep.run_jobs([good, {**good, "controller": "nope"}])
    with pytest.raises(ValueError, match="threads"):
        sweep.run_jobs([good], threads=-1)
    assert sweep.run_jobs([]) == []


def test_sensor_noise_passes_through_as_simulate_batch_seeds_it():
    jobs = sweep.grid_jobs({"scenario": 3, "duration": 1.0}, controller=["nn-nftsmc", "nftsmc"])
    noise = {"position": 0.01, "velocity": 0.02, "seed": 7}
    quiet = sweep.run_jobs(jobs)
    noisy = sweep.run_jobs(jobs, noise=noise)
    again = sweep.run_jobs(jobs, noise=noise)
    other = sweep.run_jobs(jobs, noise={**noise, "seed": 8})
    rmse = lambda records: [r["summary"]["rmse_norm"] for r in records]  # noqa: E731
    assert rmse(noisy) != rmse(quiet)
    assert rmse(noisy) == rmse(again)
    assert rmse(noisy) != rmse(other)
    # run r draws from seed + r: as simulate_batch does, as run_job with that seed, and however chunked
    batch = nnftsmc.simulate_batch([3, 3], ["nn-nftsmc", "nftsmc"], duration=1.0, noise=noise)
    assert rmse(noisy) == list(batch.metrics["rmse_norm"])
    assert rmse(noisy)[1] == sweep.run_job(jobs[1], noise={**noise, "seed": 8}).metrics["rmse_norm"]
    assert rmse(sweep.run_chunk(1, jobs[1:], noise=noise)) == rmse(noisy)[1:]
