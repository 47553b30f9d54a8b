"""``simulate``: one closed-loop run in the Rust core, returned as numpy arrays with its metrics."""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _nnftsmc
from . import scenarios as _scenarios
from ._nnftsmc import QuadrotorParams

if TYPE_CHECKING:  # pragma: no cover
    import pandas

__all__ = ["simulate", "SimulationResult", "ScenarioLike", "HIGH_FREQUENCY_CUTOFF", "COMMAND_CHANNELS", "metric_columns"]

#: What ``simulate`` accepts as a scenario: a :class:`~nnftsmc.scenarios.Scenario`, the number of one of the
#: paper's simulations, or the path of a TOML file.
ScenarioLike = Union["_scenarios.Scenario", int, str, "os.PathLike[str]"]

#: Frequency [Hz] above which the command's power counts as high-frequency (SPEC §5 "high-frequency share").
HIGH_FREQUENCY_CUTOFF = 5.0

#: Names of the command channels, in the order of ``metrics["effort"]`` and friends.
COMMAND_CHANNELS = ("U", "tau_phi", "tau_theta", "tau_psi")

#: Samples per chunk of a streamed run (``simulate(on_chunk=...)``) by default: 31 MB of arrays.
CHUNK_SIZE = 65536


_PAPER: Dict[int, "_scenarios.Scenario"] = {}

#: The recorded arrays :meth:`SimulationResult.to_pandas` tabulates, in its column order, and the columns each
#: becomes (:mod:`nnftsmc.export` writes the same).
TABLE_LAYOUT: Tuple[Tuple[str, Tuple[str, ...]], ...] = (
    ("position", ("x", "y", "z")),
    ("velocity", ("vx", "vy", "vz")),
    ("attitude", ("phi", "theta", "psi")),
    ("attitude_rate", ("phi_rate", "theta_rate", "psi_rate")),
    ("position_ref", ("x_ref", "y_ref", "z_ref")),
    ("attitude_ref", ("phi_ref", "theta_ref", "psi_ref")),
    ("thrust", ("thrust",)),
    ("torque", ("tau_phi", "tau_theta", "tau_psi")),
    ("saturated", ("saturated",)),
)


def as_scenario(scenario: ScenarioLike) -> "_scenarios.Scenario":
    """A :class:`~nnftsmc.scenarios.Scenario` from anything :func:`simulate` accepts."""
    if isinstance(scenario, _scenarios.Scenario):
        return scenario
    if isinstance(scenario, bool):
        raise ValueError(f"scenario: expected a Scenario, 1, 2, 3 or a TOML path, got {scenario!r}")
    if isinstance(scenario, int):
        # parsed once per process (a Scenario is frozen): parsing the TOML was a few per cent of a sim-3 run
        if scenario not in _PAPER:
            _PAPER[scenario] = _scenarios.paper(scenario)
        return _PAPER[scenario]
    if isinstance(scenario, (str, os.PathLike)):
        if not os.path.exists(scenario):
            # an unknown scenario name is bad input, not a file-system error
            err = _nnftsmc.ParameterError(
                f"scenario: {os.fspath(scenario)!r} is neither 1, 2, 3 nor an existing TOML file"
            )
            err.parameter = "scenario"
            raise err
        return _scenarios.load(scenario)
    raise ValueError(f"scenario: expected a Scenario, 1, 2, 3 or a TOML path, got {type(scenario).__name__}")


def simulate(
    scenario: ScenarioLike,
    controller: str = "nn-nftsmc",
    plant: str = "paper",
    dt: float = 1e-3,
    *,
    params: Optional[QuadrotorParams] = None,
    gains: Optional[Mapping[str, Union[float, Sequence[float]]]] = None,
    duration: Optional[float] = None,
    envelope: Optional[Mapping[str, float]] = None,
    settling_band: Optional[float] = None,
    setpoint_filter: Optional[Mapping[str, float]] = None,
    noise: Union[None, str, Mapping[str, Any]] = None,
    sample_every: int = 1,
    max_memory: Optional[int] = None,
    on_chunk: Optional[Callable[[Dict[str, np.ndarray]], None]] = None,
    chunk_size: int = CHUNK_SIZE,
    gain_set: str = "auto",
    rate: Optional[float] = None,
) -> "SimulationResult":
    """Flies ``scenario`` with the named controller (see :func:`nnftsmc.controllers`) on the named plant
    (``"paper"``: the seed's Euler-angle model; ``"rigid-body"``: 6-DOF with rotor lag and saturation) at a
    control and integration period ``dt`` [s]. The whole run happens in Rust with the GIL released.

    Options:

    - ``params``: the nominal :class:`QuadrotorParams` (Set A by default). The controller knows these; the
      plant flies them with the scenario's ``mass_error`` and ``inertia_error``.
    - ``gain_set``: where the starting gains come from (the core's rule, as :func:`nnftsmc.montecarlo`'s):
      ``"auto"`` (default) — on the rigid-body plant, for the controllers :func:`nnftsmc.flight_gains` covers,
      their flight gains for ``params`` at ``rate``; everywhere else the paper-tuned defaults —, ``"default"``
      the paper-tuned defaults on any plant (:func:`nnftsmc.default_gains`, which also lists the keys),
      ``"flight"`` the flight rule's on any plant (a ``ParameterError`` naming ``controller`` for a law
      without one). ``rate`` [Hz]: the loop rate the flight rule designs for (default ``1/dt``; > 0).
    - ``gains``: ``{key: number | [3 numbers]}`` over the starting gains. ``result.gains`` and
      ``result.gain_set`` (``"flight"`` or ``"default"``) say what flew.
    - ``duration``: overrides the scenario's [s].
    - ``envelope``: divergence limits ``max_tilt`` [rad], ``max_speed`` [m/s], ``max_tracking_error`` [m],
      ``max_saturation_time`` [s].
    - ``settling_band`` [m] of the settling-time metric (default 0.02); ``setpoint_filter``: gains ``r, a1,
      a2, b1, b2`` of the tanh tracking differentiator that smooths set-point scenarios.
    - ``noise``: the state estimate the controller is given (``nnftsmc_core::noise``): a preset name of
      :data:`nnftsmc.NOISE_PRESETS` (``"perfect"``, ``"mocap"``, ``"ekf-mocap"``, ``"ekf-gnss"``) or a dict
      ``{preset, position, velocity, attitude, attitude_rate, seed}`` over the preset's (default none): a
      channel is a number (Gaussian white, standard deviation per control step in m, m/s, rad, rad/s) or
      ``{white, markov, correlation_time, bias}`` (a first-order Gauss–Markov part of stationary deviation
      ``markov`` and correlation time [s], a bias drawn once per run); each ≥ 0 and finite; ``seed`` an
      integer (default 0: the same seed gives the same draws on every platform). An unknown preset is a
      :class:`~nnftsmc.ParameterError` listing the presets. The plant, the envelope, the metrics and the
      recorded arrays use the true state. On the rigid body the flight gains are designed for this sensing
      (:func:`nnftsmc.flight_gains` ``sensing=``; no noise: a perfect state).
    - ``sample_every``: record every k-th step only (metrics always use every step).
    - ``max_memory``: the most bytes the recorded samples may take (default: ``NNFTSMC_MAX_MEMORY`` if set,
      else half the memory this process may use; :func:`nnftsmc.memory_limit` says how much). A run that
      would record more fails before it starts with a ``ParameterError`` naming ``duration`` that says how
      many bytes it would take and what to do instead; an allocation that still fails is a ``MemoryError``.
    - ``on_chunk``: fly a long run without holding its samples: ``on_chunk(chunk)`` receives them while the
      run goes on, ``chunk_size`` recorded samples at a time (the last chunk shorter), each chunk a dict of
      the arrays of :class:`SimulationResult` for those samples (``t``, ``position``, …, and the diagnostics'
      keys ``"position.s"``, …). The result then holds the metrics and status but no samples, and memory holds
      at most three chunks. :class:`nnftsmc.export.StreamWriter` writes the chunks to Parquet or CSV.

    The run happens in Rust on a worker thread: Ctrl-C raises ``KeyboardInterrupt`` within a few hundredths
    of a second and leaves everything as it was (as does an exception raised by ``on_chunk``).

    The recorded float arrays are read-only views into one buffer the core writes during the run (no copy).
    When every array of a result is gone, its buffer is kept (up to 80 MB in all) for the next run of a
    similar length, whose recording then costs no fresh memory: in a loop over runs, recording adds next to
    nothing to the run's CPU time (docs/PERFORMANCE.md, "Python at the core's speed").

    Raises ``ValueError`` naming the parameter for any invalid input.
    """
    sc = as_scenario(scenario)
    raw = _nnftsmc.simulate(
        sc.to_dict(),
        controller,
        plant,
        dt,
        params=params,
        gains=dict(gains) if gains is not None else None,
        duration=duration,
        envelope=dict(envelope) if envelope is not None else None,
        settling_band=settling_band,
        setpoint_filter=dict(setpoint_filter) if setpoint_filter is not None else None,
        noise=dict(noise) if isinstance(noise, Mapping) else noise,
        sample_every=sample_every,
        max_memory=max_memory,
        on_chunk=on_chunk,
        chunk_size=chunk_size,
        gain_set=gain_set,
        rate=rate,
    )
    return SimulationResult(raw, scenario=sc, controller=controller, plant=plant, dt=dt, sample_every=sample_every)


def metric_columns(metrics: Mapping[str, Any], runs: bool = False) -> Dict[str, Any]:
    """``metrics`` as flat columns, the names of :meth:`SimulationResult.summary`: a metric per axis becomes
    ``key_x, key_y, key_z`` (``key_phi, key_theta, key_psi`` for attitude metrics), one per command channel
    ``key_U, key_tau_phi, …`` (:data:`COMMAND_CHANNELS`), a scalar stays ``key``. With ``runs``, every value
    has a leading axis over runs (a :class:`~nnftsmc.BatchResult`'s ``(n, 3)``, ``(n, 4)``, ``(n,)``)."""
    out: Dict[str, Any] = {}
    lead = 1 if runs else 0
    for key, value in metrics.items():
        arr = np.asarray(value)
        per = arr.shape[lead:]
        if per == (3,):
            axes = ("phi", "theta", "psi") if key.startswith("attitude") else ("x", "y", "z")
        elif per == (4,):
            axes = COMMAND_CHANNELS
        else:
            out[key] = arr
            continue
        for k, name in enumerate(axes):
            out[f"{key}_{name}"] = arr[..., k]
    return out


def paper_gains(
    controller: str, gains: Optional[Mapping[str, Union[float, Sequence[float]]]] = None
) -> Dict[str, Any]:
    """Every gain of ``controller``'s paper-tuned defaults (:func:`nnftsmc.default_gains`) with ``gains`` over
    them: what :func:`simulate` flies on any plant when passed as ``gains`` (on the rigid-body plant it would
    otherwise start from the flight gains)."""
    return {**_nnftsmc.default_gains(controller), **dict(gains or {})}


class SimulationResult:
    """One run. Time runs along axis 0 of every array; vectors are ``(x, y, z)`` or ``(φ, θ, ψ)`` along axis 1.

    Arrays (``n`` recorded samples; sample ``k`` is the state at ``t[k]`` and the command held over
    ``[t[k], t[k] + dt)``):

    - ``t`` ``(n,)`` [s];
    - ``position``, ``velocity`` ``(n, 3)`` [m, m/s]; ``attitude`` ``(n, 3)`` ``(φ, θ, ψ)`` [rad];
      ``attitude_rate`` ``(n, 3)`` [rad/s];
    - ``position_ref`` ``(n, 3)``: the scenario's reference (raw set-points for set-point scenarios);
      ``controller_position_ref``: what the controller was given (the smoothed set-points);
    - ``attitude_ref`` ``(n, 3)``: the controller's commanded ``φ_d, θ_d`` and the reference ``ψ_d``;
    - ``thrust`` ``(n,)`` [N]; ``torque`` ``(n, 3)`` ``(τφ, τθ, τψ)`` [N m]; ``saturated`` ``(n,)`` bool;
    - ``virtual_control`` ``(n, 3)`` [m/s²]; ``disturbance_linear``, ``disturbance_angular`` ``(n, 3)``;
    - ``diagnostics``: ``{"position.s", "position.nn_estimate", "position.observer_estimate",
      "position.eta_hat", "attitude.s", ...}`` → ``(n, 3)`` (zero for terms a law does not have).

    ``status`` is ``"completed"`` or ``"diverged"`` (then ``diverged_at`` [s] and ``divergence``, e.g.
    ``"tilt"``, say when and why). ``metrics`` (SPEC §5) is a dict: from the core, over every step —
    ``rmse``, ``iae``, ``ise``, ``itae``, ``max_error``, ``steady_state_rms``, ``attitude_rmse`` (``(3,)``),
    ``rmse_norm``, ``steady_state_rms_norm``, ``steady_state_start``, ``settling_time``, ``settling_band``,
    ``duration``, ``saturation_fraction`` (floats), ``effort``, ``chattering`` and ``peak_input`` (largest
    ``|u_i|``) (``(4,)`` over ``COMMAND_CHANNELS``); and from the recorded samples — ``overshoot`` ``(3,)`` (largest overshoot of a
    set-point step as a fraction of the step; NaN for scenarios that are not set-point sequences) and
    ``high_frequency_share`` ``(4,)`` (share of the command's power over the steady-state window, mean
    removed, above ``HIGH_FREQUENCY_CUTOFF``; NaN unless every step was recorded).
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    attitude: np.ndarray
    attitude_rate: np.ndarray
    position_ref: np.ndarray
    attitude_ref: np.ndarray
    controller_position_ref: np.ndarray
    thrust: np.ndarray
    torque: np.ndarray
    saturated: np.ndarray
    virtual_control: np.ndarray
    disturbance_linear: np.ndarray
    disturbance_angular: np.ndarray

    #: The recorded arrays (each series of the core's record, ``_nnftsmc.RECORD``, but the diagnostics), in its
    #: order: the annotations above name them for type checkers (a test keeps the two equal).
    _ARRAYS = tuple(name for name, *_ in _nnftsmc.RECORD if "." not in name)
    _DIAGNOSTICS = tuple(name for name, *_ in _nnftsmc.RECORD if "." in name)

    def __init__(
        self,
        raw: Dict[str, Any],
        *,
        scenario: "_scenarios.Scenario",
        controller: str,
        plant: str,
        dt: float,
        sample_every: int = 1,
    ) -> None:
        for name in self._ARRAYS:
            arr = raw[name]
            arr.flags.writeable = False
            setattr(self, name, arr)
        self.diagnostics: Dict[str, np.ndarray] = {k: raw[k] for k in self._DIAGNOSTICS}
        for v in self.diagnostics.values():
            v.flags.writeable = False
        st = raw["status"]
        self.status: str = st["status"]
        self.diverged_at: Optional[float] = st["t"]
        self.divergence: Optional[str] = st["reason"]
        self.steps: int = st["steps"]
        self.scenario = scenario
        self.controller = controller
        self.plant = plant
        self.dt = dt
        self.sample_every = sample_every
        self._core_metrics: Mapping[str, Any] = raw["metrics"]
        self._metrics: Optional[Dict[str, Any]] = None
        #: every gain the controller flew with, and where they started (``"flight"`` or ``"default"``)
        self.gains: Dict[str, Any] = dict(raw["gains"])
        self.gain_set: str = raw["gain_set"]

    @property
    def metrics(self) -> Dict[str, Any]:
        """The metrics of the class docs. The two from the recorded samples (``overshoot``, and
        ``high_frequency_share``: an FFT of the command, ≈ 5 ms for sim 3) are computed when ``metrics`` is first
        read, so a run whose metrics are never read does not pay for them; the values are the same either way."""
        if self._metrics is None:
            # set first: the two read the core's metrics through this property
            m = self._metrics = dict(self._core_metrics)
            try:
                m["overshoot"] = self._overshoot()
                m["high_frequency_share"] = self._high_frequency_share()
            except BaseException:
                self._metrics = None
                raise
        return self._metrics

    @metrics.setter
    def metrics(self, value: Dict[str, Any]) -> None:
        self._metrics = value

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    @property
    def position_error(self) -> np.ndarray:
        """``position − position_ref`` ``(n, 3)`` [m]."""
        return self.position - self.position_ref

    @property
    def command(self) -> np.ndarray:
        """``(n, 4)``: ``U, τφ, τθ, τψ``."""
        return np.column_stack([self.thrust, self.torque])

    def _overshoot(self) -> np.ndarray:
        out = np.full(3, math.nan)
        if not self.scenario.setpoint or len(self.t) < 2:
            return out
        ref, pos = self.position_ref, self.position
        for axis in range(3):
            r = ref[:, axis]
            # segments between set-point changes; the step into segment i is r[start_i] − r[start_i − 1]
            changes = np.flatnonzero(np.abs(np.diff(r)) > 1e-12) + 1
            worst = 0.0
            bounds = list(changes) + [len(r)]
            previous = self.scenario.initial.position[axis]
            start = 0
            for end in bounds:
                step = r[start] - previous
                if abs(step) > 1e-9:
                    beyond = np.sign(step) * (pos[start:end, axis] - r[start])
                    worst = max(worst, float(beyond.max(initial=0.0)) / abs(step))
                previous = r[start]
                start = end
            out[axis] = worst
        return out

    def _high_frequency_share(self) -> np.ndarray:
        # Over the steady-state window: there chattering is what remains, while a transient's sharp edges
        # (a set-point step, the first instants) would count as high frequency too.
        out = np.full(4, math.nan)
        window = self.t >= self.metrics["steady_state_start"]
        if self.sample_every != 1 or np.count_nonzero(window) < 16:
            return out
        u = np.column_stack([self.thrust[window], self.torque[window]])  # self.command[window], copying less
        u = u - u.mean(axis=0)
        power = np.abs(np.fft.rfft(u, axis=0)) ** 2
        f = np.fft.rfftfreq(len(u), d=self.dt)
        total = power[1:].sum(axis=0)
        high = power[f > HIGH_FREQUENCY_CUTOFF].sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.where(total > 0, high / total, 0.0)
        return share

    def summary(self) -> Dict[str, Any]:
        """Flat metrics for tables: ``scenario``, ``controller``, ``plant``, ``status``, ``diverged_at``, and
        each metric per axis (``rmse_x``…) or channel (``effort_U``, ``chattering_tau_phi``…)."""
        row: Dict[str, Any] = {
            "scenario": self.scenario.name,
            "controller": self.controller,
            "plant": self.plant,
            "status": self.status,
            "diverged_at": self.diverged_at if self.diverged_at is not None else math.nan,
            "divergence": self.divergence or "",
        }
        row.update((k, float(v)) for k, v in metric_columns(self.metrics).items())
        return row

    def to_pandas(self) -> "pandas.DataFrame":
        """The recorded arrays as a DataFrame indexed by ``t`` (needs pandas: ``pip install nnftsmc[pandas]``).
        Columns: ``x, y, z, vx, vy, vz, phi, theta, psi, phi_rate, theta_rate, psi_rate, x_ref, y_ref, z_ref,
        phi_ref, theta_ref, psi_ref, thrust, tau_phi, tau_theta, tau_psi, saturated``."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_pandas() needs pandas: pip install 'nnftsmc[pandas]'") from e
        columns: Dict[str, np.ndarray] = {}
        for name, names in TABLE_LAYOUT:
            arr = getattr(self, name)
            if arr.ndim == 1:
                columns[names[0]] = arr
            else:
                columns.update((n, arr[:, i]) for i, n in enumerate(names))
        return pd.DataFrame(columns, index=pd.Index(self.t, name="t"))

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        status = self.status if self.completed else f"diverged at {self.diverged_at:.3f} s ({self.divergence})"
        return (
            f"SimulationResult(scenario={self.scenario.name!r}, controller={self.controller!r}, "
            f"plant={self.plant!r}, samples={len(self)}, status={status!r}, "
            f"rmse_norm={self.metrics['rmse_norm']:.4g} m)"
        )


def simulate_all(
    scenario: ScenarioLike,
    controllers: Optional[Sequence[str]] = None,
    **options: Any,
) -> List[SimulationResult]:
    """:func:`simulate` for several controllers (all of :func:`nnftsmc.controllers` by default) on one
    scenario, with the same options."""
    sc = as_scenario(scenario)
    names = list(controllers) if controllers is not None else _nnftsmc.controllers()
    return [simulate(sc, name, **options) for name in names]

