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

:func:`run_jobs` runs jobs through the batch runner (:func:`nnftsmc.simulate_batch`: in Rust, across threads,
the GIL released); :func:`run_job` runs one through :func:`nnftsmc.simulate`. Their records are the same, value
for value.

.. code-block:: python

    from nnftsmc.integrations.sweep import monte_carlo_jobs, grid_jobs, run_jobs
    jobs = monte_carlo_jobs(100, {"scenario": 3}, mass_error=(-0.2, 0.2), inertia_error=(-0.2, 0.2), seed=1)
    jobs = grid_jobs({"scenario": 3, "duration": 20.0}, controller=["nn-nftsmc", "se3"],
                     **{"gains.position.k1": [4.0, 8.0]})       # a gain per axis of the grid
    records = run_jobs(jobs)                                     # here, in this process
"""

from __future__ import annotations

import itertools
import math
from typing import Any, Callable, Dict, Iterable, List, Mapping, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from .. import _nnftsmc
from .. import scenarios as _scenarios
from .._nnftsmc import QuadrotorParams
from ..batch import TRAJECTORY_COLUMNS, BatchResult, simulate_batch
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

#: The arrays a record's trajectory keeps, as :class:`~nnftsmc.SimulationResult` names them: those of the core's
#: record that the batch runner keeps too (``_nnftsmc.RECORD``).
TRAJECTORY_ARRAYS = tuple(name for name, *_, columns in _nnftsmc.RECORD if columns)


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


class _Prepared(NamedTuple):
    """A job resolved into :func:`nnftsmc.simulate`'s arguments."""

    scenario: "_scenarios.Scenario"
    controller: Any
    plant: Any
    dt: float
    params: Optional[QuadrotorParams]
    gains: Any
    duration: Any


def _prepare(job: Job) -> _Prepared:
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
    return _Prepared(
        scenario=sc,
        controller=job.get("controller", "nn-nftsmc"),
        plant=job.get("plant", "paper"),
        dt=float(job.get("dt", 1e-3)),
        params=QuadrotorParams(**params) if params is not None else None,
        gains=job.get("gains"),
        duration=job.get("duration"),
    )


def run_job(
    job: Mapping[str, Any], *, sample_every: int = 10, noise: Optional[Mapping[str, Any]] = None
) -> SimulationResult:
    """The :class:`~nnftsmc.SimulationResult` of one job, every ``sample_every``-th step recorded. The core's
    metrics use every step; ``overshoot`` uses the recorded samples and ``high_frequency_share`` is NaN unless
    ``sample_every == 1`` (see :class:`~nnftsmc.SimulationResult`). ``noise`` is :func:`nnftsmc.simulate`'s."""
    return _simulate(_prepare(make_job(job)), sample_every, noise)


def _seeded(noise: Optional[Mapping[str, Any]], run: int) -> Optional[Dict[str, Any]]:
    """``noise`` for run ``run`` of a sweep: its seed (default 0) plus ``run``, as :func:`nnftsmc.simulate_batch`
    seeds its runs (``None`` stays ``None``; a bad seed is left for :func:`nnftsmc.simulate` to name)."""
    if noise is None:
        return None
    out = dict(noise)
    seed = out.get("seed", 0)
    if isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**64:
        out["seed"] = (seed + run) % 2**64
    return out


def _simulate(p: _Prepared, sample_every: int, noise: Optional[Mapping[str, Any]] = None) -> SimulationResult:
    return simulate(
        p.scenario,
        p.controller,
        p.plant,
        p.dt,
        params=p.params,
        gains=p.gains,
        duration=p.duration,
        noise=noise,
        sample_every=sample_every,
    )


#: The core's metrics in the order :func:`nnftsmc.simulate` returns them, which is the order of a summary's
#: columns (``overshoot`` and ``high_frequency_share`` follow, from :class:`~nnftsmc.SimulationResult`).
_CORE_METRICS = (
    "duration",
    "rmse",
    "rmse_norm",
    "iae",
    "ise",
    "itae",
    "max_error",
    "steady_state_rms",
    "steady_state_rms_norm",
    "steady_state_start",
    "attitude_rmse",
    "settling_time",
    "settling_band",
    "effort",
    "chattering",
    "peak_input",
    "saturation_fraction",
)

#: ``(name, width, dtype, columns)`` of the :data:`TRAJECTORY_ARRAYS`: the columns of
#: :data:`nnftsmc.batch.TRAJECTORY_COLUMNS` holding each array's components, as the core's record says
#: (``attitude_ref``, as :class:`~nnftsmc.SimulationResult` records it, is ``roll_cmd, pitch_cmd, yaw_ref``).
_BATCH_ARRAYS = tuple((name, width, dtype, columns) for name, width, dtype, _, columns in _nnftsmc.RECORD if columns)

#: Most trajectory values (8 bytes each) one ``simulate_batch`` call of :func:`run_jobs` holds: 128 MiB.
_TRAJECTORY_BUDGET = 1 << 24


class _BatchRun(SimulationResult):
    """Run ``i`` of a :class:`~nnftsmc.BatchResult` with what a record takes from a run — status, metrics and
    the :data:`TRAJECTORY_ARRAYS` (empty when the batch kept metrics only) — so that ``overshoot``,
    ``high_frequency_share`` and :meth:`summary` come from :class:`~nnftsmc.SimulationResult`'s own code.
    Private: it lacks the arrays the batch runner does not keep (``controller_position_ref``, diagnostics…),
    and never leaves this module."""

    # not SimulationResult.__init__, which reads simulate's dict of arrays
    def __init__(self, batch: BatchResult, i: int, p: _Prepared, sample_every: int) -> None:
        cols = batch.trajectory(i) if batch.trajectories is not None else None
        for name, width, dtype, columns in _BATCH_ARRAYS:
            if cols is None:
                value = np.empty((0, width) if width > 1 else 0, dtype=dtype)
            elif width > 1:
                value = np.column_stack([cols[c] for c in columns])
            elif dtype == "bool":
                value = cols[columns[0]] != 0
            else:
                value = np.array(cols[columns[0]])
            setattr(self, name, value)
        self.status = batch.status[i]
        self.diverged_at = None if batch.completed[i] else float(batch.diverged_at[i])
        self.divergence = batch.divergence[i]
        self.steps = int(batch.steps[i])
        self.scenario = p.scenario
        self.controller = p.controller
        self.plant = p.plant
        self.dt = p.dt
        self.sample_every = sample_every
        order = [k for k in _CORE_METRICS if k in batch.metrics]
        order += [k for k in batch.metrics if k not in _CORE_METRICS]
        self.metrics = {}
        for key in order:
            value = batch.metrics[key][i]
            self.metrics[key] = float(value) if np.ndim(value) == 0 else np.array(value)
        self.metrics["overshoot"] = self._overshoot()
        self.metrics["high_frequency_share"] = self._high_frequency_share()


def _record(run: int, job: Job, result: SimulationResult, keep_trajectory: bool) -> Record:
    return {
        "run": run,
        "job": job,
        "summary": result.summary(),
        "trajectory": _trajectory(result) if keep_trajectory else None,
    }


def _hashable(value: Any) -> Any:
    try:
        hash(value)
    except TypeError:
        return ("unhashable", id(value))  # a bad value: its batch fails and the run raises (see run_jobs)
    return value


def _rows(p: _Prepared, sample_every: int) -> int:
    """About the rows a run keeps (for the memory budget only)."""
    try:
        duration = float(p.duration if p.duration is not None else p.scenario.duration)
        return max(1, math.ceil(duration / p.dt / max(1, int(sample_every)))) + 1
    except (TypeError, ValueError, OverflowError, ZeroDivisionError):
        return 1


def run_jobs(
    jobs: Sequence[Mapping[str, Any]],
    *,
    keep_trajectories: bool = False,
    sample_every: int = 10,
    first_run: int = 0,
    threads: int = 0,
    on_progress: Optional[Callable[[int, int], None]] = None,
    noise: Optional[Mapping[str, Any]] = None,
) -> List[Record]:
    """Runs ``jobs`` here and returns their records in job order (``run`` counts from ``first_run``).

    This is the one place that turns jobs into runs, for a local study and for every Dask worker alike. The
    runs go through :func:`nnftsmc.simulate_batch` on ``threads`` threads (0: every core), one call per group
    of jobs sharing ``dt`` and ``duration`` (what a batch shares), cut so that no call keeps more than 128 MiB
    of samples. Each record is the one :func:`run_job` gives, value for value: the batch runs are
    bit-identical to :func:`nnftsmc.simulate`'s, and ``overshoot`` and ``high_frequency_share`` are computed
    by :class:`~nnftsmc.SimulationResult`'s code from the samples the batch keeps (kept for set-point
    scenarios or ``sample_every == 1`` even when ``keep_trajectories`` is false; dropped after).

    A job that fails raises the error :func:`run_job` raises for it: when a batch fails, its jobs are run one
    by one with :func:`run_job` (the records then come from those runs if none fails).

    ``noise`` is sensor noise as for :func:`nnftsmc.simulate_batch`: the standard deviations are shared and run
    ``r`` (the record's ``run``, counted from ``first_run``) draws from seed ``noise["seed"] + r`` (default seed
    0) — the record :func:`run_job` gives with that seed, and the same records however the jobs are cut into
    chunks (Dask included). Batches then hold consecutive runs only.

    ``on_progress(done, total)`` is called as jobs finish, ``total = len(jobs)`` (the progress callback of
    :func:`nnftsmc.simulate_batch`, over every batch). Ctrl-C stops the runs within a few hundredths of a
    second with ``KeyboardInterrupt``.
    """
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 0:
        raise ValueError(f"threads: expected 0 (every core) or a positive number of threads, got {threads!r}")
    jobs = [make_job(j) for j in jobs]
    prepared = [_prepare(j) for j in jobs]
    groups: Dict[Tuple[Any, ...], List[int]] = {}
    for i, p in enumerate(prepared):
        keep = keep_trajectories or sample_every == 1 or p.scenario.setpoint
        groups.setdefault((p.dt, _hashable(p.duration), bool(keep)), []).append(i)
    results: Dict[int, SimulationResult] = {}
    for (dt, _, keep), members in groups.items():
        for batch in _within_budget(members, prepared, sample_every, keep):
            for part in _consecutive(batch) if noise is not None else [batch]:
                report = None
                if on_progress is not None:
                    report = _offset(on_progress, len(results), len(jobs))
                seeded = _seeded(noise, first_run + part[0])
                runs = _run_batch([prepared[i] for i in part], dt, keep, sample_every, threads, report, seeded)
                results.update(zip(part, runs))
    return [_record(first_run + i, job, results[i], keep_trajectories) for i, job in enumerate(jobs)]


def _within_budget(members: List[int], prepared: List[_Prepared], sample_every: int, keep: bool) -> List[List[int]]:
    """``members`` cut into consecutive batches whose trajectories fit :data:`_TRAJECTORY_BUDGET`."""
    if not keep:
        return [members]
    batches: List[List[int]] = []
    current: List[int] = []
    rows = 0
    for i in members:
        r = _rows(prepared[i], sample_every)
        # the batch reserves its longest run's rows for every run
        if current and (len(current) + 1) * max(rows, r) * len(TRAJECTORY_COLUMNS) > _TRAJECTORY_BUDGET:
            batches.append(current)
            current, rows = [], 0
        current.append(i)
        rows = max(rows, r)
    batches.append(current)
    return batches


def _consecutive(batch: List[int]) -> List[List[int]]:
    """``batch`` cut where its indices stop being consecutive (a batch seeds its runs' noise in order)."""
    parts: List[List[int]] = []
    for i in batch:
        if parts and parts[-1][-1] + 1 == i:
            parts[-1].append(i)
        else:
            parts.append([i])
    return parts


def _offset(progress: Callable[[int, int], None], before: int, total: int) -> Callable[[int, int], None]:
    """A batch's ``progress(done, n)`` as the sweep's: ``before`` jobs already done, ``total`` in all."""
    return lambda done, _n: progress(before + done, total)


def _run_batch(
    batch: List[_Prepared],
    dt: float,
    keep: bool,
    sample_every: int,
    threads: int,
    progress: Optional[Callable[[int, int], None]] = None,
    noise: Optional[Mapping[str, Any]] = None,
) -> List[SimulationResult]:
    try:
        out = simulate_batch(
            [p.scenario for p in batch],
            [p.controller for p in batch],
            [p.plant for p in batch],
            dt,
            params=[p.params for p in batch],
            gains=[p.gains for p in batch],
            duration=batch[0].duration,
            noise=noise,
            keep="trajectories" if keep else "metrics",
            sample_every=sample_every,
            threads=threads,
            on_progress=progress,
        )
    except (ValueError, TypeError, OverflowError):
        # the failing job raises its own error, as it would alone
        alone = []
        for k, p in enumerate(batch):
            alone.append(_simulate(p, sample_every, _seeded(noise, k)))
            if progress is not None:
                progress(len(alone), len(batch))
        return alone
    return [_BatchRun(out, i, p, sample_every) for i, p in enumerate(batch)]


def chunks(jobs: Sequence[Job], size: int) -> List[Tuple[int, List[Job]]]:
    """``jobs`` cut into consecutive chunks of at most ``size``, each with the index of its first job."""
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise ValueError(f"chunk_size: expected a positive integer, got {size!r}")
    return [(start, list(jobs[start : start + size])) for start in range(0, len(jobs), size)]


def run_chunk(
    first_run: int,
    chunk: Sequence[Mapping[str, Any]],
    keep_trajectories: bool = False,
    sample_every: int = 10,
    threads: int = 0,
    noise: Optional[Mapping[str, Any]] = None,
) -> List[Record]:
    """:func:`run_jobs` of one chunk whose first job is run ``first_run`` (what a Dask worker calls)."""
    return run_jobs(
        chunk,
        keep_trajectories=keep_trajectories,
        sample_every=sample_every,
        first_run=first_run,
        threads=threads,
        noise=noise,
    )
