"""Sweeps on a real dask.distributed LocalCluster (skipped only when dask.distributed is not installed)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

distributed = pytest.importorskip(
    "dask.distributed", reason="dask.distributed is not installed (pip install 'nnftsmc[dask]')"
)
pd = pytest.importorskip("pandas", reason="pandas is not installed")

from nnftsmc import export  # noqa: E402
from nnftsmc.integrations import sweep  # noqa: E402
from nnftsmc.integrations.dask import main, run_sweep  # noqa: E402


@pytest.fixture(scope="module")
def client():
    # two worker processes on the loopback interface, one thread each
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def jobs():
    return sweep.grid_jobs(
        {"scenario": 3, "duration": 2.0}, controller=["nn-nftsmc", "se3", "pid"], mass_error=[-0.1, 0.1]
    )


def test_cluster_sweep_equals_the_local_one(client):
    progress = []
    with distributed.get_task_stream(client) as stream:
        remote = run_sweep(
            client,
            jobs(),
            chunk_size=2,
            keep_trajectories=True,
            sample_every=20,
            on_progress=lambda d, n: progress.append((d, n)),
        )
    local = sweep.run_jobs(jobs(), keep_trajectories=True, sample_every=20)
    assert [r["run"] for r in remote] == list(range(6))
    assert [r["job"] for r in remote] == [r["job"] for r in local]
    pd.testing.assert_frame_equal(export.summary_frame(remote), export.summary_frame(local))
    pd.testing.assert_frame_equal(export.trajectory_frame(remote), export.trajectory_frame(local))
    # three chunks of two came back, whatever the order
    assert sorted(progress) == [(2, 6), (4, 6), (6, 6)]
    # three tasks on two idle workers: both ran some
    assert len(stream.data) == 3 and len({task["worker"] for task in stream.data}) == 2


def test_default_chunks_and_an_empty_sweep(client):
    records = run_sweep(client, jobs()[:3])
    assert [r["run"] for r in records] == [0, 1, 2] and all(r["trajectory"] is None for r in records)
    assert run_sweep(client, []) == []


def test_a_failing_job_raises_here(client):
    bad = jobs()[:2] + [sweep.make_job({"scenario": 3, "controller": "no-such-law", "duration": 1.0})]
    with pytest.raises(ValueError, match="no-such-law"):
        run_sweep(client, bad, chunk_size=1)


def test_command_line_against_a_scheduler_address(client, tmp_path):
    pytest.importorskip("xarray", reason="xarray is not installed")
    out, traj = tmp_path / "mc.csv", tmp_path / "mc.nc"
    args = [
        "--scheduler", client.scheduler.address, "--scenario", "3", "--duration", "2",
        "--controller", "nn-nftsmc", "--controller", "se3", "--runs", "3",
        "--mass-error", "-0.2", "0.2", "--inertia-error", "-0.1", "0.1", "--seed", "9",
        "--out", str(out), "--trajectories", str(traj), "--sample-every", "50",
    ]  # fmt: skip
    env = dict(os.environ, PYTHONWARNINGS="error")
    proc = subprocess.run(
        [sys.executable, "-m", "nnftsmc.integrations.dask", *args], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    assert "6 runs on tcp://127.0.0.1" in proc.stdout
    assert "nn-nftsmc: 3/3 completed" in proc.stdout and "se3: 3/3 completed" in proc.stdout
    table = pd.read_csv(out)
    assert table["controller"].tolist() == ["nn-nftsmc"] * 3 + ["se3"] * 3
    # the same draws for each controller, inside the asked ranges
    m = table["job.mass_error"].to_numpy()
    assert np.array_equal(m[:3], m[3:]) and np.all(np.abs(m) <= 0.2)
    assert np.all(
        np.abs(table[["job.inertia_error[0]", "job.inertia_error[1]", "job.inertia_error[2]"]].to_numpy()) <= 0.1
    )
    import xarray as xr

    with xr.open_dataset(traj) as ds:
        assert ds["trajectory"].shape == (6, 40, len(export.VARIABLES))
        assert ds["controller"].to_numpy().tolist() == table["controller"].tolist()


def test_command_line_with_its_own_local_cluster(tmp_path, capsys):
    out = tmp_path / "mc.parquet"
    pytest.importorskip("pyarrow", reason="pyarrow is not installed")
    assert (
        main(["--workers", "1", "--runs", "2", "--duration", "1", "--mass-error", "0", "0.1", "--out", str(out)]) == 0
    )
    table = pd.read_parquet(out)
    assert len(table) == 2 and set(table["status"]) == {"completed"}
    assert "nn-nftsmc: 2/2 completed" in capsys.readouterr().out


def test_cluster_sweep_passes_sensor_noise_like_the_local_one(client):
    noise = {"position": 2e-3, "velocity": 1e-2, "seed": 5}
    remote = run_sweep(client, jobs(), chunk_size=4, noise=noise)
    local = sweep.run_jobs(jobs(), noise=noise)
    quiet = sweep.run_jobs(jobs())
    pd.testing.assert_frame_equal(export.summary_frame(remote), export.summary_frame(local))
    assert not export.summary_frame(remote).equals(export.summary_frame(quiet))
