"""nnftsmc.export: results and sweeps to pandas, xarray, CSV and Parquet."""

from __future__ import annotations

import math

import numpy as np
import pytest

pd = pytest.importorskip("pandas", reason="pandas is not installed (pip install 'nnftsmc[export]')")

import nnftsmc  # noqa: E402
from nnftsmc import export  # noqa: E402
from nnftsmc.integrations import sweep  # noqa: E402


@pytest.fixture(scope="module")
def results():
    """Two controllers on sim 3, the second run shorter (so that a sweep has a run that ends early)."""
    a = nnftsmc.simulate(3, "nn-nftsmc", duration=2.0, sample_every=10)
    b = nnftsmc.simulate(3, "se3", duration=1.0, sample_every=10)
    return [a, b]


def test_variables_are_to_pandas_columns_and_the_kept_arrays(results):
    assert list(export.result_frame(results[0]).columns) == list(export.VARIABLES)
    assert export.result_frame(results[0]).equals(results[0].to_pandas())
    # what a sweep record keeps is what the columns are built from
    assert sweep.TRAJECTORY_ARRAYS == ("t",) + tuple(name for name, _ in export._LAYOUT)


def test_summary_frame_has_one_row_per_run(results):
    frame = export.summary_frame(results)
    assert list(frame["run"]) == [0, 1]
    assert list(frame["controller"]) == ["nn-nftsmc", "se3"]
    assert frame["rmse_norm"].tolist() == [r.metrics["rmse_norm"] for r in results]
    assert frame["job.dt"].tolist() == [1e-3, 1e-3]
    for key, value in results[1].summary().items():
        got = frame.loc[1, key]
        assert (isinstance(value, float) and math.isnan(value) and math.isnan(got)) or got == value


def test_trajectory_frame_stacks_runs(results):
    frame = export.trajectory_frame(results)
    assert frame.index.names == ["run", "t"]
    assert frame.shape == (200 + 100, len(export.VARIABLES))
    run1 = frame.loc[1]
    assert np.array_equal(run1.index.to_numpy(), results[1].t)
    assert np.array_equal(run1["z"].to_numpy(), results[1].position[:, 2])
    assert np.array_equal(run1["tau_psi"].to_numpy(), results[1].torque[:, 2])
    assert np.array_equal(run1["saturated"].to_numpy(), results[1].saturated.astype(float))


def test_xarray_is_run_by_time_by_variable(results):
    pytest.importorskip("xarray", reason="xarray is not installed (pip install 'nnftsmc[export]')")
    ds = export.to_xarray(results)
    assert ds["trajectory"].dims == ("run", "time", "variable")
    assert ds["trajectory"].shape == (2, 200, len(export.VARIABLES))
    assert np.array_equal(ds["time"].to_numpy(), results[0].t)
    z = ds["trajectory"].sel(run=0, variable="z").to_numpy()
    assert np.array_equal(z, results[0].position[:, 2])
    # the 1 s run has no samples after 1 s: NaN there, its own samples before
    short = ds["trajectory"].sel(run=1, variable="x").to_numpy()
    assert np.array_equal(short[:100], results[1].position[:, 0])
    assert np.all(np.isnan(short[100:]))
    assert ds["rmse_norm"].to_numpy().tolist() == [r.metrics["rmse_norm"] for r in results]
    assert ds["controller"].to_numpy().tolist() == ["nn-nftsmc", "se3"]
    assert ds["job.dt"].dims == ("run",)
    assert ds["time"].attrs["units"] == "s"


def test_csv_and_parquet_round_trips(results, tmp_path):
    pytest.importorskip("pyarrow", reason="pyarrow is not installed (pip install 'nnftsmc[export]')")
    frame = export.result_frame(results[0])
    back = pd.read_csv(export.write(results[0], tmp_path / "run.csv"), index_col="t")
    pd.testing.assert_frame_equal(back.astype(float), frame.astype(float), check_exact=True)
    pd.testing.assert_frame_equal(pd.read_parquet(export.write(results[0], tmp_path / "run.parquet")), frame)

    summary = export.summary_frame(results)
    pd.testing.assert_frame_equal(pd.read_parquet(export.write(results, tmp_path / "sweep.parquet")), summary)
    csv = pd.read_csv(export.write(results, tmp_path / "sweep.csv"), keep_default_na=False, na_values=[""])
    assert csv["rmse_norm"].tolist() == summary["rmse_norm"].tolist()
    assert csv["controller"].tolist() == summary["controller"].tolist()

    samples = export.trajectory_frame(results)
    pd.testing.assert_frame_equal(pd.read_parquet(export.write(samples, tmp_path / "samples.parquet")), samples)


def test_netcdf_round_trip(results, tmp_path):
    xr = pytest.importorskip("xarray", reason="xarray is not installed (pip install 'nnftsmc[export]')")
    ds = export.to_xarray(results)
    with xr.open_dataset(export.write_netcdf(results, tmp_path / "sweep.nc")) as back:
        back.load()
    xr.testing.assert_identical(back, ds)


def test_sweep_records_export_like_results(results):
    jobs = [
        sweep.make_job({"scenario": 3, "duration": 2.0, "controller": "nn-nftsmc"}),
        sweep.make_job({"scenario": 3, "duration": 1.0, "controller": "se3"}),
    ]
    records = sweep.run_jobs(jobs, keep_trajectories=True, sample_every=10)
    pd.testing.assert_frame_equal(export.trajectory_frame(records), export.trajectory_frame(results))
    frame = export.summary_frame(records)
    assert frame["rmse_norm"].tolist() == [r.metrics["rmse_norm"] for r in results]
    assert frame["job.duration"].tolist() == [2.0, 1.0] and frame["job.scenario"].tolist() == ["3", "3"]


def test_refuses_what_it_cannot_write(results, tmp_path):
    with pytest.raises(ValueError, match=r"\.csv or \.parquet"):
        export.write(results[0], tmp_path / "run.txt")
    with pytest.raises(TypeError, match="result_frame"):
        export.summary_frame(results[0])
    with pytest.raises(TypeError, match="records"):
        export.summary_frame([{"no": "summary"}])
    records = sweep.run_jobs([{"scenario": 3, "duration": 0.5}])
    with pytest.raises(ValueError, match="keep_trajectories"):
        export.trajectory_frame(records)
