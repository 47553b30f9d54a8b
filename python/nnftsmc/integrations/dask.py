"""Monte Carlo studies and parameter sweeps on a Dask cluster (``pip install 'nnftsmc[dask]'``).

When a study outgrows one machine: the same jobs as :mod:`nnftsmc.integrations.sweep` (plain parameter sets),
cut into chunks, each chunk sent to a worker of a ``dask.distributed`` cluster that runs it with
:func:`nnftsmc.integrations.sweep.run_jobs`, the records gathered back in run order. Every worker needs this
package installed (the same version as the client).

.. code-block:: python

    from dask.distributed import Client
    from nnftsmc.integrations.dask import run_sweep
    from nnftsmc.integrations.sweep import monte_carlo_jobs
    from nnftsmc import export

    client = Client("tcp://scheduler:8786")          # or Client(LocalCluster(...))
    jobs = monte_carlo_jobs(1000, {"scenario": 3}, mass_error=(-0.2, 0.2), inertia_error=(-0.2, 0.2), seed=1)
    records = run_sweep(client, jobs, keep_trajectories=True, sample_every=100)
    export.write(records, "mc.parquet")              # one row per run
    export.to_xarray(records)                        # run × time × variable

On the command line (a Monte Carlo study per controller, with the same draws for each)::

    python -m nnftsmc.integrations.dask --scheduler tcp://scheduler:8786 --scenario 3 \\
        --controller nn-nftsmc --controller se3 --runs 200 --mass-error -0.2 0.2 --inertia-error -0.2 0.2 \\
        --seed 1 --out mc.parquet [--trajectories traj.parquet]

Without ``--scheduler`` it starts a local cluster of ``--workers`` processes.
"""

from __future__ import annotations

import argparse
import functools
import math
import sys
from typing import IO, Any, Callable, List, Mapping, Optional, Sequence

try:
    from dask.distributed import Client, LocalCluster, as_completed
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("nnftsmc.integrations.dask needs dask.distributed: pip install 'nnftsmc[dask]'") from e

from .sweep import Record, chunks, make_job, monte_carlo_jobs, run_chunk

__all__ = ["run_sweep", "main"]


def run_sweep(
    client: Client,
    jobs: Sequence[Mapping[str, Any]],
    *,
    chunk_size: Optional[int] = None,
    keep_trajectories: bool = False,
    sample_every: int = 10,
    threads: int = 1,
    noise: Optional[Mapping[str, Any]] = None,
    on_progress: Optional[Callable[[int, int], None]] = None,
) -> List[Record]:
    """Runs ``jobs`` on ``client``'s cluster; returns their records in run order (``run`` = the job's index).

    - ``chunk_size``: jobs per task (default: enough for about four tasks per worker thread, so that a slow
      chunk does not hold the others up);
    - ``keep_trajectories``, ``sample_every``: keep every ``sample_every``-th sample of each run (what travels
      back is that much smaller);
    - ``threads``: threads each task's batch runs on (default 1: Dask already runs one task per worker thread,
      so more would oversubscribe the cores; 0 = every core of the worker's machine);
    - ``noise``: sensor noise as for :func:`nnftsmc.simulate_batch` (run ``r`` draws from seed ``noise["seed"]
      + r``, the same records as a local :func:`~nnftsmc.integrations.sweep.run_jobs`, however the chunks fall);
    - ``on_progress(done, total)``: called as runs come back.

    A job that fails (an invalid parameter, say) raises its error here.
    """
    jobs = [make_job(j) for j in jobs]
    if not jobs:
        return []
    if chunk_size is None:
        cluster_threads = max(1, sum(client.nthreads().values()))
        chunk_size = max(1, math.ceil(len(jobs) / (4 * cluster_threads)))
    parts = chunks(jobs, chunk_size)
    # run_chunk lives in a module the workers import (not in __main__ when this runs as a script)
    task = functools.partial(
        run_chunk, keep_trajectories=keep_trajectories, sample_every=sample_every, threads=threads, noise=noise
    )
    futures = client.map(task, [start for start, _ in parts], [c for _, c in parts], pure=False)
    records: List[Record] = []
    try:
        for future in as_completed(futures):
            records.extend(future.result())
            if on_progress is not None:
                on_progress(len(records), len(jobs))
    except BaseException:
        client.cancel(futures)
        raise
    records.sort(key=lambda r: r["run"])
    return records


# --- command line ---------------------------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m nnftsmc.integrations.dask",
        description="A Monte Carlo study of the plant's uncertainty on a Dask cluster, per controller (the same "
        "draws for each); writes one row per run.",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="the Dask scheduler's address, e.g. tcp://host:8786")
    where.add_argument("--workers", type=int, default=2, help="without --scheduler: local worker processes (default 2)")
    p.add_argument("--scenario", default="3", help="1, 2, 3 or a TOML file (readable on the workers); default 3")
    p.add_argument("--controller", action="append", help="a controller (repeatable; default nn-nftsmc)")
    p.add_argument("--plant", default="paper", help="paper or rigid-body (default paper)")
    p.add_argument("--dt", type=float, default=1e-3, help="control and integration period [s] (default 1e-3)")
    p.add_argument("--duration", type=float, help="override the scenario's duration [s]")
    p.add_argument("--runs", type=int, default=20, help="runs per controller (default 20)")
    p.add_argument("--mass-error", type=float, nargs=2, metavar=("LO", "HI"), help="uniform Δm/m0 range")
    p.add_argument("--inertia-error", type=float, nargs=2, metavar=("LO", "HI"), help="uniform ΔJ/J0 range, per axis")
    p.add_argument("--position-noise", type=float, default=0.0, help="uniform initial position offset [m], per axis")
    p.add_argument("--seed", type=int, default=0, help="random seed of the draws (default 0)")
    p.add_argument("--chunk-size", type=int, help="jobs per task (default: about four tasks per worker thread)")
    p.add_argument("--out", required=True, help="the summary table: .csv or .parquet")
    p.add_argument("--trajectories", help="also the samples (run × time): .csv, .parquet, or .nc (xarray)")
    p.add_argument("--sample-every", type=int, default=10, help="keep every k-th step of the samples (default 10)")
    return p


def _scenario_spec(text: str) -> Any:
    return int(text) if text.isdigit() else text


def main(argv: Optional[Sequence[str]] = None, stdout: Optional[IO[str]] = None) -> int:
    """The command line; returns the exit status."""
    from .. import export

    out = stdout if stdout is not None else sys.stdout
    args = _parser().parse_args(argv)
    base = {"scenario": _scenario_spec(args.scenario), "plant": args.plant, "dt": args.dt}
    if args.duration is not None:
        base["duration"] = args.duration
    jobs = []
    for name in args.controller or ["nn-nftsmc"]:
        jobs += monte_carlo_jobs(
            args.runs,
            {**base, "controller": name},
            mass_error=tuple(args.mass_error) if args.mass_error else None,
            inertia_error=tuple(args.inertia_error) if args.inertia_error else None,
            initial_position_noise=args.position_noise,
            seed=args.seed,
        )
    keep = args.trajectories is not None
    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        # on this machine only; the scheduler always serves HTTP (its dashboard when bokeh is installed): any free port
        cluster = LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
        )
        client = Client(cluster)
    try:
        print(f"{len(jobs)} runs on {client.scheduler.address}", file=out)
        records = run_sweep(
            client, jobs, chunk_size=args.chunk_size, keep_trajectories=keep, sample_every=args.sample_every
        )
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    summary = export.summary_frame(records)
    export.write(summary, args.out)
    if keep:
        if args.trajectories.lower().endswith(".nc"):
            export.write_netcdf(records, args.trajectories)
        else:
            export.write(export.trajectory_frame(records), args.trajectories)
    for name, rows in summary.groupby("controller", sort=False):
        done = rows[rows["status"] == "completed"]
        rmse = done["rmse_norm"]
        line = f"{name}: {len(done)}/{len(rows)} completed"
        if len(done):
            line += f", rmse_norm median {rmse.median():.4g} m, max {rmse.max():.4g} m"
        print(line, file=out)
    print(f"wrote {args.out}" + (f" and {args.trajectories}" if keep else ""), file=out)
    return 0


if __name__ == "__main__":  # pragma: no cover - exercised through a subprocess in the tests
    sys.exit(main())
