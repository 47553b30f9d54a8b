"""Monte Carlo studies and parameter sweeps as plain data: jobs in, records out (no extra needed).

A **job** is a plain dict — picklable and JSON-able, so it travels to a Dask worker or into a file — with the
keys of :data:`JOB_KEYS`:

- ``scenario``: the number of one of the paper's simulations, the path of a TOML file (readable where the job
  runs), or a scenario as plain data (:func:`scenario_data`);
- ``controller``, ``plant``, ``dt``, ``duration``, ``gains`` (``{key: number | [3 numbers]}``) — as for
  :func:`nnftsmc.simulate`; ``params``: the nominal parameters as ``QuadrotorParams.to_dict()`` (Set A when
  absent);
- ``mass_error``, ``inertia_error`` (a number or 3), ``initial_position`` (3 numbers): replace the scenario's.

A **record** is what one job gives: ``{"run": index, "job": job, "summary": result.summary(), "trajectory":
arrays or None}`` — ``summary`` is :meth:`nnftsmc.SimulationResult.summary` (status and flat metrics) and
``trajectory``, when kept, the run's arrays every ``sample_every``-th step (:data:`TRAJECTORY_ARRAYS`).
:mod:`nnftsmc.export` turns records into pandas, xarray, CSV and Parquet; :mod:`nnftsmc.integrations.dask`
runs jobs on a cluster.

.. code-block:: python

    from nnftsmc.integrations.sweep import monte_carlo_jobs, grid_jobs, run_jobs
    jobs = monte_carlo_jobs(100, {"scenario": 3}, mass_error=(-0.2, 0.2), inertia_error=(-0.2, 0.2), seed=1)
    jobs = grid_jobs({"scenario": 3, "duration": 20.0}, controller=["nn-nftsmc", "se3"],
                     **{"gains.position.k1": [4.0, 8.0]})       # a gain per axis of the grid
    records = run_jobs(jobs)                                     # here, in this process
"""

from __future__ import annotations

import itertools
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .. import scenarios as _scenarios
from .._nnftsmc import QuadrotorParams
from ..simulation import SimulationResult, as_scenario, simulate

__all__ = [
    "Job",
    "Record",
    "JOB_KEYS",
    "TRAJECTORY_ARRAYS",
    "scenario_data",
    "make_job",
    "grid_jobs",
    "monte_carlo_jobs",
    "run_job",
    "run_jobs",
    "run_chunk",
    "chunks",
]

Job = Dict[str, Any]
Record = Dict[str, Any]

#: The keys a job may have.
JOB_KEYS = (
    "scenario",
    "controller",
    "plant",
    "dt",
    "duration",
    "gains",
    "params",
    "mass_error",
    "inertia_error",
    "initial_position",
)

#: The arrays a record's trajectory keeps, as :class:`~nnftsmc.SimulationResult` names them.
TRAJECTORY_ARRAYS = (
    "t",
    "position",
    "velocity",
    "attitude",
    "attitude_rate",
    "position_ref",
    "attitude_ref",
    "thrust",
    "torque",
    "saturated",
)


def scenario_data(scenario: "_scenarios.Scenario") -> Dict[str, Any]:
    """A scenario as plain data for a job: ``Scenario.to_dict()`` with its ``name`` and ``description``."""
    d = scenario.to_dict()
    d["name"] = scenario.name
    d["description"] = scenario.description
    return d


def _scenario(spec: Any) -> "_scenarios.Scenario":
    if isinstance(spec, Mapping):
        d = dict(spec)
        name = str(d.pop("name", "scenario"))
        description = str(d.pop("description", ""))
        return _scenarios.Scenario.from_dict(d, name=name, description=description)
    return as_scenario(spec)


def _triple(value: Any, key: str) -> Tuple[float, float, float]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        v = float(value)
        return (v, v, v)
    try:
        x, y, z = (float(c) for c in value)
    except (TypeError, ValueError):
        raise ValueError(f"{key}: expected a number or 3 numbers, got {value!r}") from None
    return (x, y, z)


def make_job(base: Optional[Mapping[str, Any]] = None, **changes: Any) -> Job:
    """A job from ``base`` with ``changes``; a key ``"gains.KEY"`` sets one gain (merged into ``gains``).
    Unknown keys raise ``ValueError`` (a typo never silently runs the default)."""
    job: Job = {}
    for source in (base or {}), changes:
        for key, value in source.items():
            if key.startswith("gains."):
                gains = dict(job.get("gains") or {})
                gains[key[len("gains.") :]] = value
                job["gains"] = gains
            elif key == "gains" and value is not None:
                job["gains"] = {**(job.get("gains") or {}), **dict(value)}
            elif key in JOB_KEYS:
                job[key] = value
            else:
                raise ValueError(f"{key}: not a job key (known: {', '.join(JOB_KEYS)}, gains.KEY)")
    job.setdefault("scenario", 3)
    return job


def grid_jobs(base: Optional[Mapping[str, Any]] = None, **axes: Sequence[Any]) -> List[Job]:
    """Every combination of the ``axes`` (``key=[values]``, keys as in :func:`make_job`) over ``base``, the
    last axis varying fastest."""
    names = list(axes)
    for name in names:
        if isinstance(axes[name], (str, bytes)) or not isinstance(axes[name], Iterable):
            raise ValueError(f"{name}: an axis needs a list of values, got {axes[name]!r}")
    values = [list(axes[n]) for n in names]
    return [make_job(base, **dict(zip(names, combo))) for combo in itertools.product(*values)]


def monte_carlo_jobs(
    n: int,
    base: Optional[Mapping[str, Any]] = None,
    *,
    mass_error: Optional[Tuple[float, float]] = None,
    inertia_error: Optional[Tuple[float, float]] = None,
    initial_position_noise: float = 0.0,
    seed: Optional[int] = None,
) -> List[Job]:
    """``n`` jobs over ``base`` with the plant's uncertainty drawn uniformly: ``mass_error`` in ``(lo, hi)``,
    ``inertia_error`` in ``(lo, hi)`` per axis, and the initial position offset from the scenario's by a uniform
    draw in ``±initial_position_noise`` [m] per axis. Reproducible for a ``seed`` (numpy's ``default_rng``)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n: expected a positive number of runs, got {n!r}")
    rng = np.random.default_rng(seed)
    template = make_job(base)
    initial = _scenario(template["scenario"]).initial.position
    if "initial_position" in template:
        initial = _triple(template["initial_position"], "initial_position")
    jobs = []
    for _ in range(n):
        changes: Dict[str, Any] = {}
        if mass_error is not None:
            lo, hi = mass_error
            changes["mass_error"] = float(rng.uniform(lo, hi))
        if inertia_error is not None:
            lo, hi = inertia_error
            changes["inertia_error"] = [float(v) for v in rng.uniform(lo, hi, 3)]
        if initial_position_noise > 0:
            offset = rng.uniform(-initial_position_noise, initial_position_noise, 3)
            changes["initial_position"] = [float(p + o) for p, o in zip(initial, offset)]
        jobs.append(make_job(template, **changes))
    return jobs


def _trajectory(result: SimulationResult) -> Dict[str, np.ndarray]:
    return {name: np.array(getattr(result, name)) for name in TRAJECTORY_ARRAYS}


def run_job(job: Mapping[str, Any], *, sample_every: int = 10) -> SimulationResult:
    """The :class:`~nnftsmc.SimulationResult` of one job, every ``sample_every``-th step recorded. The core's
    metrics use every step; ``overshoot`` uses the recorded samples and ``high_frequency_share`` is NaN unless
    ``sample_every == 1`` (see :class:`~nnftsmc.SimulationResult`)."""
    job = make_job(job)
    sc = _scenario(job["scenario"])
    changes: Dict[str, Any] = {}
    if "mass_error" in job:
        changes["mass_error"] = float(job["mass_error"])
    if "inertia_error" in job:
        changes["inertia_error"] = _triple(job["inertia_error"], "inertia_error")
    if "initial_position" in job:
        changes["initial"] = _scenarios.InitialState(
            position=_triple(job["initial_position"], "initial_position"),
            velocity=sc.initial.velocity,
            attitude=sc.initial.attitude,
            attitude_rate=sc.initial.attitude_rate,
        )
    if changes:
        sc = sc.replace(**changes).validate()
    params = job.get("params")
    duration = job.get("duration")
    dt = float(job.get("dt", 1e-3))
    return simulate(
        sc,
        job.get("controller", "nn-nftsmc"),
        job.get("plant", "paper"),
        dt,
        params=QuadrotorParams(**params) if params is not None else None,
        gains=job.get("gains"),
        duration=duration,
        sample_every=sample_every,
    )


def _record(run: int, job: Job, result: SimulationResult, keep_trajectory: bool) -> Record:
    return {
        "run": run,
        "job": job,
        "summary": result.summary(),
        "trajectory": _trajectory(result) if keep_trajectory else None,
    }


def run_jobs(
    jobs: Sequence[Mapping[str, Any]],
    *,
    keep_trajectories: bool = False,
    sample_every: int = 10,
    first_run: int = 0,
) -> List[Record]:
    """Runs ``jobs`` here, one after another, and returns their records (``run`` counts from ``first_run``).

    This is the one place that turns jobs into runs, for a local study and for every Dask worker alike.
    """
    records = []
    for i, job in enumerate(jobs):
        job = make_job(job)
        result = run_job(job, sample_every=sample_every)
        records.append(_record(first_run + i, job, result, keep_trajectories))
    return records


def chunks(jobs: Sequence[Job], size: int) -> List[Tuple[int, List[Job]]]:
    """``jobs`` cut into consecutive chunks of at most ``size``, each with the index of its first job."""
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise ValueError(f"chunk_size: expected a positive integer, got {size!r}")
    return [(start, list(jobs[start : start + size])) for start in range(0, len(jobs), size)]


def run_chunk(
    first_run: int, chunk: Sequence[Mapping[str, Any]], keep_trajectories: bool = False, sample_every: int = 10
) -> List[Record]:
    """:func:`run_jobs` of one chunk whose first job is run ``first_run`` (what a Dask worker calls)."""
    return run_jobs(chunk, keep_trajectories=keep_trajectories, sample_every=sample_every, first_run=first_run)
