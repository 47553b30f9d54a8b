"""Results and sweeps as tables and labelled arrays: pandas, xarray, CSV and Parquet
(``pip install 'nnftsmc[export]'`` for pyarrow and xarray; pandas alone does CSV).

What goes in:

- a :class:`~nnftsmc.SimulationResult` (one run);
- a sweep: records of :mod:`nnftsmc.integrations.sweep` (``run_jobs``, or the Dask ``run_sweep``), or a list of
  :class:`~nnftsmc.SimulationResult` (they become records numbered 0, 1, …).

What comes out:

- :func:`result_frame` — one run's samples, indexed by ``t`` (:meth:`~nnftsmc.SimulationResult.to_pandas`);
- :func:`summary_frame` — one row per run: ``run``, the job's settings as ``job.*`` columns (vectors as
  ``job.KEY[0..2]``, gains as ``job.gains.KEY``, parameters as ``job.params.KEY``), then the run's summary
  (status and every metric per axis or channel, :meth:`~nnftsmc.SimulationResult.summary`);
- :func:`trajectory_frame` — every kept sample of every run, indexed by ``(run, t)``, columns
  :data:`VARIABLES`;
- :func:`to_xarray` — an ``xarray.Dataset`` with ``trajectory`` over ``run × time × variable`` (NaN after a run
  ends: a diverged run stops early), the metrics as variables over ``run``, and as coordinates along ``run``
  the names (``scenario``, ``controller``, ``plant``, ``status``, ``divergence``) and the job's settings
  (``job.*``, as in :func:`summary_frame`) — so ``ds.where(ds["job.mass_error"] > 0)`` selects runs;
- :func:`write` — any of these to ``.csv`` or ``.parquet`` (by the file's suffix), and :func:`write_netcdf`
  for the dataset;
- :class:`StreamWriter` — a long run's samples to ``.csv`` or ``.parquet`` as they are flown, chunk by chunk
  (``simulate(..., on_chunk=writer)``), without holding them: an hour at 1 kHz at full rate.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .simulation import TABLE_LAYOUT, SimulationResult

if TYPE_CHECKING:  # pragma: no cover
    import pandas
    import xarray

__all__ = [
    "VARIABLES",
    "result_frame",
    "summary_frame",
    "trajectory_frame",
    "to_xarray",
    "write",
    "write_netcdf",
    "records_from_results",
    "StreamWriter",
]

#: A record trajectory's arrays and the columns they become: those of
#: :meth:`~nnftsmc.SimulationResult.to_pandas`, in its order.
_LAYOUT = TABLE_LAYOUT

#: The variables of a trajectory, in column order (``saturated`` is 0 or 1 in sweeps).
VARIABLES: Tuple[str, ...] = tuple(name for _, names in _LAYOUT for name in names)

_NAMES = ("scenario", "controller", "plant", "status", "divergence")

Sweep = Sequence[Union[Mapping[str, Any], SimulationResult]]


def _pandas():
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("nnftsmc.export needs pandas: pip install 'nnftsmc[export]'") from e
    return pandas


def require_pyarrow() -> None:
    """Raises ``ImportError`` naming what to install when pyarrow (Parquet) is missing."""
    try:
        import pyarrow  # noqa: F401
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("Parquet needs pyarrow: pip install 'nnftsmc[export]'") from e


def _xarray():
    try:
        import xarray
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("nnftsmc.export.to_xarray needs xarray: pip install 'nnftsmc[export]'") from e
    return xarray


def records_from_results(results: Sequence[SimulationResult]) -> List[Dict[str, Any]]:
    """Records (as a sweep gives) of finished runs, numbered in order, every recorded sample kept."""
    from .integrations.sweep import TRAJECTORY_ARRAYS

    return [
        {
            "run": i,
            "job": {"controller": r.controller, "plant": r.plant, "dt": r.dt},
            "summary": r.summary(),
            "trajectory": {name: np.array(getattr(r, name)) for name in TRAJECTORY_ARRAYS},
        }
        for i, r in enumerate(results)
    ]


def _records(items: Sweep) -> List[Mapping[str, Any]]:
    if isinstance(items, SimulationResult):
        raise TypeError("a sweep is a list of records or results; for one run use result_frame()")
    items = list(items)
    if items and all(isinstance(i, SimulationResult) for i in items):
        return records_from_results(items)  # type: ignore[arg-type]
    for i in items:
        if not (isinstance(i, Mapping) and "summary" in i and "run" in i):
            raise TypeError(
                f"expected sweep records (dicts with 'run' and 'summary') or SimulationResults, got {type(i).__name__}"
            )
    return items  # type: ignore[return-value]


def result_frame(result: SimulationResult) -> "pandas.DataFrame":
    """One run's samples, indexed by ``t`` (the columns of :data:`VARIABLES`)."""
    return result.to_pandas()


def _flatten(prefix: str, value: Any, out: Dict[str, Any]) -> None:
    if isinstance(value, Mapping):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}", v, out)
    elif isinstance(value, (list, tuple, np.ndarray)):
        values = list(value)
        if all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in values):
            for i, v in enumerate(values):
                out[f"{prefix}[{i}]"] = float(v)
        else:
            out[prefix] = repr(values)
    elif isinstance(value, (bool, int, float, str, np.number)) or value is None:
        out[prefix] = value
    else:
        out[prefix] = str(value)


def _row(rec: Mapping[str, Any]) -> Dict[str, Any]:
    """``run``, the job flattened into ``job.*`` (a scenario given as data is named by the summary), the
    summary."""
    row: Dict[str, Any] = {"run": int(rec["run"])}
    job = dict(rec.get("job") or {})
    spec = job.pop("scenario", None)
    if spec is not None and not isinstance(spec, Mapping):
        row["job.scenario"] = str(spec)
    for key, value in job.items():
        _flatten(f"job.{key}", value, row)
    row.update(rec["summary"])
    return row


def summary_frame(items: Sweep) -> "pandas.DataFrame":
    """One row per run, in run order: ``run``, ``job.*`` and the summary's columns (see the module)."""
    pd = _pandas()
    return pd.DataFrame([_row(rec) for rec in sorted(_records(items), key=lambda r: r["run"])])


def _columns(trajectory: Mapping[str, np.ndarray]) -> np.ndarray:
    parts = []
    for name, names in _LAYOUT:
        arr = np.asarray(trajectory[name], dtype=float)
        parts.append(arr.reshape(len(arr), len(names)))
    return np.hstack(parts)


def _kept(items: Sweep) -> List[Mapping[str, Any]]:
    records = sorted(_records(items), key=lambda r: r["run"])
    missing = [r["run"] for r in records if r.get("trajectory") is None]
    if missing:
        raise ValueError(
            f"runs {missing[:5]}{'…' if len(missing) > 5 else ''} kept no trajectory (keep_trajectories=True)"
        )
    return records


def trajectory_frame(items: Sweep) -> "pandas.DataFrame":
    """Every kept sample of every run: index ``(run, t)``, columns :data:`VARIABLES`."""
    pd = _pandas()
    frames = []
    for rec in _kept(items):
        traj = rec["trajectory"]
        t = np.asarray(traj["t"], dtype=float)
        index = pd.MultiIndex.from_arrays([np.full(len(t), int(rec["run"])), t], names=["run", "t"])
        frames.append(pd.DataFrame(_columns(traj), index=index, columns=list(VARIABLES)))
    if not frames:
        return pd.DataFrame(columns=list(VARIABLES), index=pd.MultiIndex.from_arrays([[], []], names=["run", "t"]))
    return pd.concat(frames)


def to_xarray(items: Sweep) -> "xarray.Dataset":
    """The sweep as an ``xarray.Dataset`` (see the module): ``trajectory`` ``(run, time, variable)``, the
    metrics over ``run``, the names and the job's settings as ``run`` coordinates. Runs recorded at different times share
    the union of their times (NaN where a run has no sample)."""
    xr = _xarray()
    records = _kept(items)
    times = (
        np.unique(np.concatenate([np.asarray(r["trajectory"]["t"], dtype=float) for r in records]))
        if records
        else np.zeros(0)
    )
    data = np.full((len(records), len(times), len(VARIABLES)), math.nan)
    for i, rec in enumerate(records):
        t = np.asarray(rec["trajectory"]["t"], dtype=float)
        data[i, np.searchsorted(times, t)] = _columns(rec["trajectory"])
    runs = [int(r["run"]) for r in records]
    coords: Dict[str, Any] = {"run": runs, "time": times, "variable": list(VARIABLES)}
    data_vars: Dict[str, Any] = {
        "trajectory": (("run", "time", "variable"), data, {"description": "samples of each run; NaN after it ends"}),
    }
    rows = [_row(rec) for rec in records]
    keys: List[str] = []
    for row in rows:
        keys.extend(k for k in row if k != "run" and k not in keys)
    for key in keys:
        values = [row.get(key) for row in rows]
        if key in _NAMES or key.startswith("job.") or any(isinstance(v, str) for v in values):
            # what was asked for (the job) and the names label the runs; the metrics are the data
            if any(isinstance(v, str) for v in values):
                coords[key] = ("run", ["" if v is None else str(v) for v in values])
            else:
                coords[key] = ("run", np.array([math.nan if v is None else float(v) for v in values]))
        else:
            data_vars[key] = ("run", np.array([math.nan if v is None else float(v) for v in values]))
    ds = xr.Dataset(data_vars, coords=coords)
    ds["time"].attrs["units"] = "s"
    return ds


def _frame(obj: Any) -> "pandas.DataFrame":
    pd = _pandas()
    if isinstance(obj, pd.DataFrame):
        return obj
    if isinstance(obj, SimulationResult):
        return result_frame(obj)
    return summary_frame(obj)


def write(obj: Any, path: Union[str, "os.PathLike[str]"]) -> Path:
    """Writes ``obj`` — a DataFrame, a :class:`~nnftsmc.SimulationResult` (its samples) or a sweep (its summary
    table; :func:`trajectory_frame` for the samples) — to ``path``: ``.csv`` or ``.parquet`` by its suffix
    (Parquet needs pyarrow). A DataFrame's index is written as columns. Returns the path."""
    path = Path(path)
    frame = _frame(obj)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        frame.to_csv(path, index=not isinstance(frame.index, _pandas().RangeIndex))
    elif suffix in (".parquet", ".pq"):
        require_pyarrow()
        frame.to_parquet(path)
    else:
        raise ValueError(f"path: expected a .csv or .parquet file, got {str(path)!r}")
    return path


def write_netcdf(items: Sweep, path: Union[str, "os.PathLike[str]"]) -> Path:
    """:func:`to_xarray` of a sweep written as netCDF (xarray's default engine: netCDF4 or scipy)."""
    path = Path(path)
    to_xarray(items).to_netcdf(path)
    return path


class StreamWriter:
    """Writes a streamed run to ``path`` as it is flown: pass it as ``on_chunk`` of :func:`nnftsmc.simulate`.
    One row per recorded sample, columns ``t`` then :data:`VARIABLES` (``saturated`` as 0 or 1); ``.parquet``
    (one row group per chunk, needs pyarrow) or ``.csv`` by the file's suffix. Memory holds one chunk at a
    time, so an hour at 1 kHz can be recorded at full rate (docs/RELIABILITY.md has the figures).

    .. code-block:: python

        with nnftsmc.export.StreamWriter("flight.parquet") as writer:
            result = nnftsmc.simulate(3, duration=3600.0, on_chunk=writer)   # metrics in result, samples on disk
        pandas.read_parquet("flight.parquet")

    The file is complete once the writer is closed (the ``with`` block ends, or :meth:`close`); ``rows``
    counts the samples written."""

    def __init__(self, path: Union[str, "os.PathLike[str]"]) -> None:
        self.path = Path(path)
        self.format = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}.get(self.path.suffix.lower())
        if self.format is None:
            raise ValueError(f"path: expected a .csv or .parquet file, got {str(self.path)!r}")
        if self.format == "parquet":
            require_pyarrow()
        self.rows = 0
        self._parquet: Any = None
        self._csv: Optional[IO[str]] = None

    def __call__(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Appends one chunk (a dict of :class:`~nnftsmc.SimulationResult`'s arrays)."""
        t = np.asarray(chunk["t"], dtype=float)
        values = np.column_stack([t, _columns(chunk)])
        names = ["t", *VARIABLES]
        if self.format == "parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            table = pa.Table.from_arrays([pa.array(values[:, i]) for i in range(len(names))], names=names)
            if self._parquet is None:
                self._parquet = pq.ParquetWriter(self.path, table.schema)
            self._parquet.write_table(table)
        else:
            if self._csv is None:
                self._csv = open(self.path, "w", encoding="utf-8", newline="")
                self._csv.write(",".join(names) + "\n")
            # %.17g: every float64 read back bit for bit
            np.savetxt(self._csv, values, delimiter=",", fmt="%.17g")
        self.rows += len(t)

    def close(self) -> None:
        """Finishes the file (a run that wrote nothing leaves none)."""
        if self._parquet is not None:
            self._parquet.close()
            self._parquet = None
        if self._csv is not None:
            self._csv.close()
            self._csv = None

    def __enter__(self) -> "StreamWriter":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
