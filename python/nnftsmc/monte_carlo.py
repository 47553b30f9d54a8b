"""``montecarlo``: the core's Monte Carlo robustness study (``nnftsmc_core::montecarlo``) from Python — random
but reproducible variations of a scenario flown by several controllers on the same draws, in Rust across
threads, as a table with one row per run and a summary per controller."""

from __future__ import annotations

import csv
import math
import os
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _nnftsmc
from . import scenarios as _scenarios
from ._nnftsmc import ParameterError, QuadrotorParams
from .simulation import ScenarioLike, as_scenario, metric_columns

if TYPE_CHECKING:  # pragma: no cover
    import pandas

__all__ = ["montecarlo", "MonteCarloResult", "wilson_interval", "CONVERGENCE_THRESHOLD", "PERTURBATION_KEYS"]

#: The convergence threshold of the project's study [m] (the core's ``CONVERGENCE_THRESHOLD``): a run converged
#: when it completed and the steady-state RMS of ``‖e‖`` is below it.
CONVERGENCE_THRESHOLD: float = _nnftsmc.CONVERGENCE_THRESHOLD

#: The keys of ``perturbation``.
PERTURBATION_KEYS = ("mass_error", "inertia_error", "amplitude_spread", "random_phase", "noise")

_Gains = Mapping[str, Union[float, Sequence[float]]]
Controllers = Union[str, Sequence[str], Mapping[str, Union[str, Mapping[str, Any]]]]


def _error(parameter: str, message: str) -> ParameterError:
    err = ParameterError(message)
    err.parameter = parameter
    return err


def _controllers(controllers: Controllers) -> Tuple[List[str], List[Tuple[str, Optional[Dict[str, Any]]]]]:
    """Labels and ``(name, gains or None)`` pairs from a name, a list of names or ``{label: name | {"controller":
    name, "gains": {...}}}``."""
    if isinstance(controllers, str):
        return [controllers], [(controllers, None)]
    if isinstance(controllers, Mapping):
        labels, pairs = [], []
        for label, spec in controllers.items():
            if not isinstance(label, str):
                raise _error("controllers", f"controllers: labels must be strings, got {label!r}")
            where = f"controllers[{label!r}]"
            if isinstance(spec, str):
                pairs.append((spec, None))
            elif isinstance(spec, Mapping):
                unknown = set(spec) - {"controller", "gains"}
                if unknown or "controller" not in spec:
                    raise _error(
                        "controllers",
                        f"{where}: expected {{'controller': name, 'gains': {{...}}}}, got keys {sorted(spec)}",
                    )
                gains = spec.get("gains")
                if gains is not None and not isinstance(gains, Mapping):
                    raise _error("controllers", f"{where}: gains must be a dict, got {type(gains).__name__}")
                pairs.append((spec["controller"], dict(gains) if gains is not None else None))
            else:
                raise _error("controllers", f"{where}: expected a controller name or a dict, got {spec!r}")
            labels.append(label)
        if not labels:
            raise _error("controllers", "controllers: expected at least one controller")
        return labels, pairs
    names = list(controllers)
    for name in names:
        if not isinstance(name, str):
            raise _error("controllers", f"controllers: expected controller names, got {name!r}")
    if len(set(names)) != len(names):
        raise _error("controllers", f"controllers: a name appears twice in {names} (use a dict of labels)")
    return names, [(n, None) for n in names]


def montecarlo(
    scenario: ScenarioLike,
    controllers: Controllers = "nn-nftsmc",
    runs: int = 100,
    perturbation: Optional[Mapping[str, Any]] = None,
    seed: int = 0,
    plant: str = "paper",
    dt: float = 1e-3,
    *,
    noise: Union[None, str, Mapping[str, Any]] = None,
    params: Optional[QuadrotorParams] = None,
    gain_set: str = "auto",
    threshold: float = CONVERGENCE_THRESHOLD,
    threads: Optional[int] = None,
    progress: Optional[Callable[[int, int], None]] = None,
    duration: Optional[float] = None,
    envelope: Optional[Mapping[str, float]] = None,
    settling_band: Optional[float] = None,
    setpoint_filter: Optional[Mapping[str, float]] = None,
    max_memory: Optional[int] = None,
) -> "MonteCarloResult":
    """A Monte Carlo robustness study: ``runs`` random variations of ``scenario`` (anything
    :func:`nnftsmc.simulate` accepts), each flown by every controller.

    Run ``i`` flies the core's draw ``Perturbation::draw(scenario, seed + i)``: a mass error uniform in
    ``±mass_error``, inertia errors uniform in ``±inertia_error`` per axis (they replace the scenario's), each
    disturbance channel's amplitude scaled by a factor uniform in ``1 ± amplitude_spread`` and, with
    ``random_phase``, its sinusoids' phase drawn on ``[0, 2π)``, and sensor noise of the given standard
    deviations with a drawn seed. The same seed gives the same draws as the Rust example
    ``cargo run -p nnftsmc-core --example monte_carlo``, and every controller flies the same draws (a paired
    comparison). Results are bit-identical whatever ``threads``.

    - ``controllers``: a name, a list of names, or ``{label: name}`` / ``{label: {"controller": name, "gains":
      {...}}}`` to compare one law under several gains (e.g. ``"position.rbf.learning_rate": 0`` for a frozen
      network). Gains start as :func:`nnftsmc.simulate` starts them on ``plant`` (``gain_set="auto"``: flight
      gains on the rigid body for the laws :func:`nnftsmc.flight_gains` covers, the paper defaults elsewhere;
      ``"default"``: the paper defaults everywhere; ``"flight"``: the flight rule on any plant, an error for a
      law without one); a label's ``gains`` go over them.
    - ``perturbation``: ``{mass_error, inertia_error, amplitude_spread, random_phase, noise}`` over the core's
      default study (±30 % mass and inertia, amplitudes ±50 % with random phases, noise 1 mm, 5 mm/s, 1 mrad,
      5 mrad/s); ``noise`` is :func:`nnftsmc.simulate`'s noise (a preset name, or its dict without ``seed``:
      missing keys are 0; ``None`` for no noise); the flight gains (``gain_set="auto"``) are designed for it. ``noise=`` is the same as ``perturbation["noise"]`` (give one of them).
    - ``threshold`` [m]: a run converged when it completed and its steady-state RMS of ``‖e‖`` is below it.
    - ``threads``: ``None`` uses every core, ``k`` runs on ``k`` threads.
    - ``progress``: ``progress(done, total)`` with ``total = runs × len(controllers)``, as
      :func:`nnftsmc.simulate_batch`'s ``on_progress``.
    - ``duration``, ``envelope``, ``settling_band``, ``setpoint_filter``, ``params``, ``max_memory``: as for
      :func:`nnftsmc.simulate_batch`. Only the status and metrics of each run are kept (a few hundred bytes).

    Ctrl-C stops the study within a few hundredths of a second with ``KeyboardInterrupt``. Every invalid input
    raises ``ParameterError`` (a ``ValueError``) naming the parameter, before any run starts.
    """
    labels, pairs = _controllers(controllers)
    if threads is None:
        threads = 0
    elif isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise _error("threads", f"threads: expected None (every core) or a positive number, got {threads!r}")
    if not isinstance(perturbation, (Mapping, type(None))):
        raise _error("perturbation", f"perturbation: expected a dict, got {type(perturbation).__name__}")
    p = dict(perturbation) if perturbation is not None else {}
    if noise is not None:
        if "noise" in p:
            raise _error("noise", "noise: given twice, as noise= and as perturbation['noise']")
        p["noise"] = dict(noise) if isinstance(noise, Mapping) else noise
    elif isinstance(p.get("noise"), Mapping):
        p["noise"] = dict(p["noise"])
    sc = as_scenario(scenario)
    raw = _nnftsmc.montecarlo(
        sc.to_dict(),
        pairs,
        runs,
        seed,
        plant,
        dt,
        params=params,
        perturbation=p,
        gain_set=gain_set,
        duration=duration,
        envelope=dict(envelope) if envelope is not None else None,
        settling_band=settling_band,
        setpoint_filter=dict(setpoint_filter) if setpoint_filter is not None else None,
        threshold=threshold,
        threads=threads,
        max_memory=max_memory,
        on_progress=progress,
    )
    return MonteCarloResult(
        raw,
        labels=labels,
        controllers=[name for name, _ in pairs],
        scenario=sc,
        runs=runs,
        seed=seed,
        plant=plant,
        dt=dt,
        threshold=threshold,
        duration=duration,
    )


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> Tuple[float, float]:
    """The Wilson score interval of a success rate ``successes / n`` (95 % for the default ``z``); ``(nan,
    nan)`` for ``n = 0``. Unlike the normal approximation it stays in ``[0, 1]`` and is not empty at 0 % or 100 %."""
    if n <= 0:
        return (math.nan, math.nan)
    p = successes / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    # at 0 % (100 %) the bound is exactly 0 (1); computed, it would be off by rounding
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return (low, high)


def _pandas(what: str):
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(f"{what} needs pandas: pip install 'nnftsmc[pandas]'") from e
    return pandas


def _csv_field(values: Any) -> List[Any]:
    """One column's CSV fields: floats as their shortest round-trip repr and NaN empty, as pandas writes them."""
    values = np.asarray(values)
    if values.dtype.kind == "f":
        return ["" if v != v else repr(v) for v in values.tolist()]
    return values.tolist()


class MonteCarloResult:
    """The runs of one :func:`montecarlo` study.

    - ``table``: a pandas DataFrame, one row per (controller label, run), labels in the order given and runs
      in order: ``label``, ``controller``, ``run``, ``seed`` (of the draw), ``status`` (``"completed"`` or
      ``"diverged"``), ``divergence`` (``""`` or e.g. ``"tilt"``), ``diverged_at`` [s] (NaN when completed),
      ``steps``, ``converged``, ``gain_set``, the draw's ``mass_error``, ``inertia_error_x/y/z`` and
      ``noise_seed``, then every core metric under the names of :meth:`nnftsmc.SimulationResult.summary`
      (``rmse_norm``, ``steady_state_rms_norm``, ``rmse_x``, ``itae_z``, ``chattering_tau_phi``, …);
    - :meth:`summary`: a DataFrame per label from the core's summary (counts, divergences by reason, success
      rate with its 95 % Wilson interval, percentiles of the RMSE and of the steady-state RMS);
    - without pandas: :meth:`columns` (the table's columns as numpy arrays), :meth:`summary_rows` (the summary
      as dicts) and :meth:`to_csv`; only :attr:`table` and :meth:`summary` need ``nnftsmc[pandas]``;
    - :meth:`to_csv`, :meth:`to_parquet` (``nnftsmc[export]``): the table to a file;
    - the study's inputs: ``labels``, ``controllers``, ``scenario``, ``runs``, ``seed``, ``perturbation`` (the
      one flown, defaults filled in), ``plant``, ``dt``, ``duration``, ``threshold``; ``gains`` and
      ``gain_set`` per label (what each controller flew).
    """

    def __init__(
        self,
        raw: Dict[str, Any],
        *,
        labels: List[str],
        controllers: List[str],
        scenario: "_scenarios.Scenario",
        runs: int,
        seed: int,
        plant: str,
        dt: float,
        threshold: float,
        duration: Optional[float],
    ) -> None:
        self._raw = raw
        self.labels = labels
        self.controllers = controllers
        self.scenario = scenario
        self.runs = runs
        self.seed = seed
        self.plant = plant
        self.dt = dt
        self.threshold = threshold
        self.duration = duration
        self.perturbation: Dict[str, Any] = raw["perturbation"]
        self.gains: Dict[str, Dict[str, Any]] = dict(zip(labels, raw["gains"]))
        self.gain_set: Dict[str, str] = dict(zip(labels, raw["gain_set"]))
        self._table: Optional["pandas.DataFrame"] = None
        self._columns: Optional[Dict[str, Any]] = None

    @property
    def table(self) -> "pandas.DataFrame":
        """One row per (label, run); see the class docs (built on first use; needs pandas — :meth:`columns`
        gives the same columns as numpy arrays without it)."""
        if self._table is None:
            self._table = _pandas("MonteCarloResult.table").DataFrame(self.columns())
        return self._table

    def columns(self) -> Dict[str, np.ndarray]:
        """The columns of :attr:`table` as numpy arrays of ``runs × len(labels)`` rows, in its order (labels in
        the order given, runs in order within a label) — what :attr:`table` is built from, with no extra needed."""
        if self._columns is None:
            raw, n, k = self._raw, self.runs, len(self.labels)
            st = raw["status"]
            columns: Dict[str, Any] = {
                "label": np.repeat(np.array(self.labels, dtype=object), n),
                "controller": np.repeat(np.array(self.controllers, dtype=object), n),
                "run": np.tile(np.arange(n, dtype=np.int64), k),
                "seed": np.tile(raw["seed"], k),
                "status": np.where(st["completed"], "completed", "diverged").astype(object),
                "divergence": np.array(st["reason"], dtype=object),
                "diverged_at": st["diverged_at"],
                "steps": st["steps"].astype(np.int64),
                "converged": raw["converged"],
                "gain_set": np.repeat(np.array(raw["gain_set"], dtype=object), n),
                "mass_error": np.tile(raw["mass_error"], k),
            }
            for axis, name in enumerate("xyz"):
                columns[f"inertia_error_{name}"] = np.tile(raw["inertia_error"][:, axis], k)
            columns["noise_seed"] = np.tile(raw["noise_seed"], k)
            columns.update(metric_columns(raw["metrics"], runs=True))
            self._columns = columns
        return dict(self._columns)

    def summary(self) -> "pandas.DataFrame":
        """:meth:`summary_rows` as a DataFrame indexed by label (needs pandas)."""
        return _pandas("MonteCarloResult.summary()").DataFrame(self.summary_rows()).set_index("label")

    def summary_rows(self) -> List[Dict[str, Any]]:
        """Per label, in order, a dict: ``label``, ``controller``, ``runs``, ``completed``, ``converged``,
        ``success_rate`` (converged / runs) with ``success_low``, ``success_high`` (its 95 % Wilson interval),
        ``diverged_<reason>`` counts, and ``rmse_p50/p90/p99/max`` and ``steady_state_rms_p50/p90/p99/max`` [m]
        over the completed runs (nearest rank, computed by the core; NaN when no run completed). No extra
        needed; :meth:`summary` is the same as a DataFrame."""
        rows = []
        for label, name, s in zip(self.labels, self.controllers, self._raw["summaries"]):
            low, high = wilson_interval(s["converged"], s["runs"])
            row: Dict[str, Any] = {
                "label": label,
                "controller": name,
                "runs": s["runs"],
                "completed": s["completed"],
                "converged": s["converged"],
                "success_rate": s["converged"] / s["runs"],
                "success_low": low,
                "success_high": high,
            }
            for reason, count in s["diverged"].items():
                row[f"diverged_{reason}"] = count
            for metric in ("rmse", "steady_state_rms"):
                p = s[metric] or {}
                for q in ("p50", "p90", "p99", "max"):
                    row[f"{metric}_{q}"] = p.get(q, math.nan)
            rows.append(row)
        return rows

    def to_csv(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes :attr:`table` as CSV (no index column; no extra needed): a header of the column names, floats
        to full precision, NaN as an empty field (as pandas writes it)."""
        columns = self.columns()
        with open(path, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(columns)
            w.writerows(zip(*(_csv_field(v) for v in columns.values())))

    def to_parquet(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes :attr:`table` as Parquet (needs pyarrow: ``pip install 'nnftsmc[export]'``)."""
        from .export import require_pyarrow

        require_pyarrow()
        self.table.to_parquet(path, index=False)

    def __len__(self) -> int:
        return self.runs * len(self.labels)

    def __repr__(self) -> str:
        done = ", ".join(f"{label}: {s['converged']}/{s['runs']}" for label, s in zip(self.labels, self._raw["summaries"]))
        return f"MonteCarloResult(scenario={self.scenario.name!r}, plant={self.plant!r}, seed={self.seed}, converged {done})"
