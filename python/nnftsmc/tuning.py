"""Gain tuning by a fixed objective and a deterministic search: where the NN-NFTSMC defaults come from.

The seed's Table 1 (its gains) is lost, so the gains are ours. This module makes "ours" a procedure, not a
taste: one objective over the paper's three simulations, one search, no randomness. ``nnftsmc tune`` runs it.

Objective
---------
For a gain set ``g`` flown on sims 1–3 (:func:`evaluate`), with per simulation ``n`` its steady-state RMS
``SS_n`` of ``‖e‖`` over the scenario's final window [m], its ``RMSE_n`` of ``‖e‖`` over the whole run [m], its
``ITAE_n`` (``∫ t (|e_x| + |e_y| + |e_z|) dt`` over the whole run [m s²]), and its chattering, the total
variation per second of the thrust ``TV_U,n`` [N/s] and of the three torques summed ``TV_τ,n`` [N m/s]:

.. code-block:: text

    J(g) = Σ_{n, dt} [ w_ss log10 max(SS_n, SS_floor) + w_rmse log10 RMSE_n + w_itae log10 ITAE_n
                       + w_chat ½ (log10 TV_U,n + log10 TV_τ,n) ]

over the sims ``n`` and two control periods ``dt``: the paper's 1 ms, and 5 ms (:data:`SLOW_DT`, 200 Hz, the
rate of RotorPy's examples and of many flight stacks' outer loops), with ``w_ss = w_rmse = w_itae = w_chat = 1``
and ``SS_floor = 1e-5 m`` (:data:`WEIGHTS`, :data:`STEADY_FLOOR`). Logs make the terms scale-free: a factor 10
in any of them weighs the same, so no unit choice hides in the weights. The floor says that steady-state
errors below 10 µm (50× below the project's target of 5e-4 m, and below what any position sensor resolves)
buy nothing, so the search does not trade chattering for them.

A run fails, and ``J = +∞``, if it does not complete (diverged: tilt, speed, tracking error, saturation,
non-finite), if the controller rejects the gains, or if it asks for more thrust than the nominal vehicle's
rotors give (:func:`thrust_limit`, ``4 k ω_max²``: 14.3 N on Set A, 3× hover).

Each of these parts answers a failure of the set the search picked without it:

- the RMSE is dominated by each scenario's initial offset; the ITAE weighs errors by the time they persist.
  Without it, the search found a set whose position error still crawled through 1 cm 11 s into sim 3 (the
  reaching phase stalls where ``ė ≈ 0``, every term of ``ṡ`` carrying ``|ė|^(γ2−1)``) while its steady error,
  RMSE and chattering all looked good;
- at 1 kHz alone the search found sets whose attitude loop (``K1 ≈ 450``) diverges at 200 Hz, on the paper
  plant and on RotorPy's vehicle alike;
- the paper plant has no actuator limits: without the thrust rule the search bought its RMSE and ITAE with
  94 N (20× hover) and 34 rad/s in the first half second of sims 2 and 3, which no vehicle of the presets can
  fly.

Search
------
Coordinate search on a multiplicative (log) grid over the gains of :data:`SEARCH_SPACE` (each one number for
the three channels of its loop), in that fixed order: for each gain, try ``value × f`` and ``value / f``
(clipped to the gain's bounds) and keep the best if it lowers ``J`` by more than :data:`MIN_IMPROVEMENT`
(0.05); repeat sweeps over all gains until one sweep improves nothing (at most :data:`MAX_SWEEPS` sweeps),
then refine ``f`` through :data:`FACTORS` (2, √2, 2^¼). Ties keep the current value, so the result is a
deterministic function of the start point (a gain's two candidates are flown side by side on every core,
:func:`evaluate_many`, and taken in that order: the same result at any thread count). The threshold is there
because ``J`` is noisy: ``sign(s)`` switching makes the closed loop sensitive to the last digits, so moving the
gains by parts in 10⁹ moves ``J``
with a standard deviation of 0.009 (24 draws around the defaults: range 0.036), and without a threshold the
search chases that noise (steps of 6e-4 from converged points were seen); 0.05 is about five standard
deviations. The surface exponents ``γ1 = 2``, ``γ2 = 5/3`` (SPEC §2.1), the observer's shape
``a1 = a2 = 1``, ``b1 = b2 = 2``, the network's size, widths and spans and the cascade's limits are not
searched.

Two starts are used (:data:`STARTS`): the current defaults (does the search move them, i.e. are they a local
optimum of ``J`` on this grid?) and a neutral point with every gain at a round, untuned value (does the search
find the defaults again from elsewhere?).

The rigid-body plant
--------------------
The same objective and search find a gain set for the rigid-body plant (:data:`RIGID_BODY`), with two
differences, both forced: the objective runs over sims 2 and 3 only (sim 1's 0.1 N m yaw disturbance exceeds
the rotors' yaw authority, so no gain set can fly it), and the switching term uses the boundary layer
``tanh(s/ε)`` with ``ε = 0.01`` (m, rad) in both loops (SPEC §2.3's option for real flight, not searched): with
``sign(s)`` no point of the neutral start's neighbourhood completes both scenarios, and the search needs a
finite start.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

from . import _nnftsmc
from ._nnftsmc import QuadrotorParams
from .batch import simulate_batch
from .simulation import paper_gains

__all__ = [
    "Gain",
    "SEARCH_SPACE",
    "WEIGHTS",
    "STEADY_FLOOR",
    "SLOW_DT",
    "FACTORS",
    "MAX_SWEEPS",
    "MIN_IMPROVEMENT",
    "STARTS",
    "RIGID_BODY",
    "Evaluation",
    "TuningResult",
    "evaluate",
    "evaluate_many",
    "cost",
    "start_point",
    "coordinate_search",
    "gains_toml",
    "full_gains",
    "budget",
    "thrust_limit",
]

#: Weights of the objective's terms (see the module docs).
WEIGHTS = {"steady": 1.0, "rmse": 1.0, "itae": 1.0, "chattering": 1.0}

#: The second control period of the objective [s] (200 Hz; see the module docs), ``None`` for 1 kHz alone.
SLOW_DT: Optional[float] = 5e-3

#: Steady-state errors below this [m] count as this.
STEADY_FLOOR = 1e-5

#: Multiplicative steps of the search, coarse to fine.
FACTORS = (2.0, 2.0**0.5, 2.0**0.25)

#: Largest number of sweeps over all gains at one step size.
MAX_SWEEPS = 12

#: A step must lower ``J`` by more than this to be taken: ``J`` is noisy below it (see the module docs).
MIN_IMPROVEMENT = 0.05


@dataclass(frozen=True)
class Gain:
    """One searched gain: its key (as :func:`nnftsmc.default_gains` names it), bounds and neutral start."""

    key: str
    low: float
    high: float
    neutral: float
    unit: str = ""


#: The searched gains, in search order (position loop, attitude loop, network).
SEARCH_SPACE: Tuple[Gain, ...] = (
    Gain("position.alpha", 0.05, 20.0, 1.0, "1/m"),
    Gain("position.beta", 0.05, 20.0, 1.0, "s^γ2 / m^(γ2−1)"),
    Gain("position.k1", 0.1, 200.0, 1.0, "1/s²"),
    Gain("position.eta.rate", 1e-4, 10.0, 0.1, "λ"),
    Gain("position.eta.initial", 1e-4, 5.0, 0.1, "m/s²"),
    Gain("position.observer.r", 2.0, 400.0, 20.0, "rad/s"),
    Gain("attitude.alpha", 0.05, 20.0, 1.0, "1/rad"),
    Gain("attitude.beta", 0.01, 20.0, 1.0, "s^γ2 / rad^(γ2−1)"),
    Gain("attitude.k1", 1.0, 2000.0, 10.0, "1/s²"),
    Gain("attitude.eta.rate", 1e-3, 100.0, 0.1, "λ"),
    Gain("attitude.eta.initial", 1e-3, 50.0, 0.1, "rad/s²"),
    Gain("attitude.observer.r", 2.0, 400.0, 20.0, "rad/s"),
    Gain("rbf.learning_rate", 1e-3, 100.0, 1.0, "Γ (both loops)"),
)

#: The two start points of :func:`coordinate_search` used by the report.
STARTS = ("defaults", "neutral")

#: How the rigid-body gain set is searched (see the module docs): scenarios, gains held fixed, start point.
RIGID_BODY: Dict[str, Any] = {
    "plant": "rigid-body",
    "sims": (2, 3),
    "fixed": {"position.boundary_layer": 0.01, "attitude.boundary_layer": 0.01},
    "start": "neutral",
}


def _expand(gains: Mapping[str, float]) -> Dict[str, float]:
    """Search keys to controller keys: ``rbf.learning_rate`` sets both loops' learning rate."""
    out: Dict[str, float] = {}
    for key, value in gains.items():
        if key.startswith("rbf."):
            out[f"position.{key}"] = value
            out[f"attitude.{key}"] = value
        else:
            out[key] = value
    return out


def start_point(which: str, controller: str = "nn-nftsmc", space: Sequence[Gain] = SEARCH_SPACE) -> Dict[str, float]:
    """``"defaults"``: the controller's current default of each searched gain (the first channel's);
    ``"neutral"``: each gain's :attr:`Gain.neutral`."""
    if which == "neutral":
        return {g.key: g.neutral for g in space}
    if which != "defaults":
        raise ValueError(f"start: expected one of {', '.join(STARTS)}, got {which!r}")
    defaults = _nnftsmc.default_gains(controller)
    out = {}
    for g in space:
        key = f"position.{g.key}" if g.key.startswith("rbf.") else g.key
        value = defaults[key]
        out[g.key] = float(value[0] if isinstance(value, list) else value)
    return out


@dataclass(frozen=True)
class Evaluation:
    """A gain set flown on the tuning scenarios: ``cost`` (``J``, ``inf`` if any run failed) and, per
    scenario, ``status`` and the metrics the objective uses (``steady``, ``rmse``, ``itae``, ``tv_u``, ``tv_tau``)
    and checks (``peak_thrust``)."""

    gains: Dict[str, float]
    cost: float
    runs: Dict[int, Dict[str, object]]

    @property
    def completed(self) -> bool:
        return all(r["status"] == "completed" for r in self.runs.values())


def cost(runs: Mapping[Any, Mapping[str, object]]) -> float:
    """``J`` of the module docs from the per-scenario metrics of :func:`evaluate`."""
    total = 0.0
    for r in runs.values():
        if r["status"] != "completed":
            return math.inf
        steady, rmse, itae, tv_u, tv_tau = (float(r[k]) for k in ("steady", "rmse", "itae", "tv_u", "tv_tau"))  # type: ignore[arg-type]
        if not all(math.isfinite(v) and v > 0 for v in (rmse, itae, tv_u, tv_tau)) or not math.isfinite(steady):
            return math.inf
        total += WEIGHTS["steady"] * math.log10(max(steady, STEADY_FLOOR))
        total += WEIGHTS["rmse"] * math.log10(rmse)
        total += WEIGHTS["itae"] * math.log10(itae)
        total += WEIGHTS["chattering"] * 0.5 * (math.log10(tv_u) + math.log10(tv_tau))
    return total


def evaluate(
    gains: Mapping[str, float],
    controller: str = "nn-nftsmc",
    plant: str = "paper",
    sims: Sequence[int] = (1, 2, 3),
    dt: float = 1e-3,
    params: Optional[QuadrotorParams] = None,
    fixed: Optional[Mapping[str, float]] = None,
    slow_dt: Optional[float] = SLOW_DT,
    *,
    threads: int = 0,
    memo: Optional[Dict[Any, "Evaluation"]] = None,
) -> "Evaluation":
    """Flies ``gains`` (search keys) and ``fixed`` (controller keys, not searched), over the controller's
    defaults (on either plant: the search is over the paper-tuned set, :func:`~nnftsmc.simulation.paper_gains`),
    on the paper's simulations ``sims``, at ``dt`` (runs keyed ``n``) and, unless ``slow_dt`` is ``None``, at
    ``slow_dt`` too (runs keyed ``"n @ 200 Hz"``). The runs stop at the first that fails (its entry says why).
    ``threads`` and ``memo`` as :func:`evaluate_many`'s."""
    return evaluate_many([gains], controller, plant, sims, dt, params, fixed, slow_dt, threads=threads, memo=memo)[0]


_JOB_PREFIX = re.compile(r"^jobs\[\d+\]: ")


def evaluate_many(
    gain_sets: Sequence[Mapping[str, float]],
    controller: str = "nn-nftsmc",
    plant: str = "paper",
    sims: Sequence[int] = (1, 2, 3),
    dt: float = 1e-3,
    params: Optional[QuadrotorParams] = None,
    fixed: Optional[Mapping[str, float]] = None,
    slow_dt: Optional[float] = SLOW_DT,
    *,
    threads: int = 0,
    memo: Optional[Dict[Any, "Evaluation"]] = None,
) -> List["Evaluation"]:
    """:func:`evaluate` for several gain sets at once: flight after flight in :func:`evaluate`'s order,
    the sets whose earlier runs all completed fly it side by side, one :func:`nnftsmc.simulate_batch` on
    ``threads`` threads (0: every core). So no run is flown that the sets' evaluations one at a time would not
    fly, and each evaluation is the one :func:`evaluate` gives alone, bit for bit, whatever ``threads`` (the
    core's runs are the same at any thread count).

    ``memo``, a dict kept by the caller, holds the evaluations already made (keyed by the gains and every
    argument above but ``threads``): a gain set found there is not flown again. Evaluations are deterministic,
    so this changes nothing but the time (the report's two searches on the paper plant pass through the same
    points)."""
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 0:
        raise ValueError(f"threads: expected an integer >= 0 (0: every core), got {threads!r}")
    limit = thrust_limit(params)
    setting = (controller, plant, list(sims), dt, slow_dt, sorted(dict(fixed or {}).items()),
               sorted(params.to_dict().items()) if params is not None else None)
    # repr: exact for floats, and hashable whatever the values
    keys = [repr((setting, sorted(g.items()))) for g in gain_sets] if memo is not None else []
    out: List[Optional[Evaluation]] = [memo.get(k) for k in keys] if memo is not None else [None] * len(gain_sets)
    todo = [i for i, ev in enumerate(out) if ev is None]
    expanded = {i: paper_gains(controller, {**dict(fixed or {}), **_expand(gain_sets[i])}) for i in todo}
    runs: Dict[int, Dict[Any, Dict[str, object]]] = {i: {} for i in todo}
    flights: List[Tuple[Any, int, float]] = [(n, n, dt) for n in sims]
    if slow_dt is not None:
        flights += [(f"{n} @ {1.0 / slow_dt:g} Hz", n, slow_dt) for n in sims]
    open_ = list(todo)
    for key, n, step in flights:
        for i, outcome in _fly(open_, n, step, controller, plant, params, expanded, threads).items():
            runs[i][key] = _entry(outcome, limit)
            if runs[i][key]["status"] != "completed":
                open_.remove(i)
    for i in todo:
        ev = Evaluation(dict(gain_sets[i]), cost(runs[i]), runs[i])
        out[i] = ev
        if memo is not None:
            memo[keys[i]] = ev
    return out  # type: ignore[return-value]


def _fly(
    sets: Sequence[int],
    n: int,
    step: float,
    controller: str,
    plant: str,
    params: Optional[QuadrotorParams],
    expanded: Mapping[int, Mapping[str, Any]],
    threads: int,
) -> Dict[int, Any]:
    """Per gain set of ``sets`` (indices into ``expanded``), the outcome of sim ``n`` at ``step``: a
    ``(status, diverged_at, divergence, metrics)`` row, or the message (``str``) if the controller rejected
    the gains."""
    if not sets:
        return {}
    try:
        # metrics use every step whatever is kept: keep metrics only
        b = simulate_batch(n, controller, plant, step, params=params, gains=[expanded[i] for i in sets], threads=threads)
    except ValueError as e:
        if len(sets) == 1:
            return {sets[0]: _JOB_PREFIX.sub("", str(e))}
        # a batch names only its first rejected run: each set on its own
        return {i: _fly([i], n, step, controller, plant, params, expanded, threads)[i] for i in sets}
    return {
        i: (b.status[j], None if b.completed[j] else float(b.diverged_at[j]), b.divergence[j], {k: v[j] for k, v in b.metrics.items()})
        for j, i in enumerate(sets)
    }


def _entry(outcome: Any, limit: float) -> Dict[str, object]:
    """A run's entry of :attr:`Evaluation.runs` from an outcome of :func:`_fly`."""
    if isinstance(outcome, str):  # a gain outside the controller's rules
        return {"status": f"rejected: {outcome}"}
    status, diverged_at, divergence, m = outcome
    peak = float(m["peak_input"][0])
    too_much = status == "completed" and peak > limit
    return {
        "status": f"asks {peak:.3g} N of thrust, above the rotors' {limit:.3g} N" if too_much else status,
        "diverged_at": diverged_at,
        "divergence": divergence,
        "steady": float(m["steady_state_rms_norm"]),
        "rmse": float(m["rmse_norm"]),
        "itae": float(sum(m["itae"])),
        "tv_u": float(m["chattering"][0]),
        "tv_tau": float(sum(m["chattering"][1:])),
        "peak_thrust": peak,
    }


def thrust_limit(params: Optional[QuadrotorParams] = None) -> float:
    """The largest thrust the nominal vehicle's rotors give, ``4 k ω_max²`` [N] (Set A: 14.3 N, 3× hover): a
    gain set that asks for more in any run fails (see the module docs)."""
    p = params if params is not None else QuadrotorParams.preset("A")
    return 4.0 * p.thrust_coefficient * p.rotor_speed_max**2


@dataclass
class TuningResult:
    """What :func:`coordinate_search` found: the ``best`` evaluation, the ``start`` one, every step that
    improved ``J`` (``history``: ``(factor, key, old, new, J)``), per step size the sweeps made and whether
    the last one improved nothing (``levels``: ``(factor, sweeps, converged)``), and the number of
    evaluations."""

    start: Evaluation
    best: Evaluation
    history: List[Tuple[float, str, float, float, float]] = field(default_factory=list)
    levels: List[Tuple[float, int, bool]] = field(default_factory=list)
    evaluations: int = 0

    def changed(self, rel: float = 1e-9) -> Dict[str, Tuple[float, float]]:
        """The gains the search moved: ``{key: (start, best)}``."""
        return {
            k: (v, self.best.gains[k])
            for k, v in self.start.gains.items()
            if abs(self.best.gains[k] - v) > rel * abs(v)
        }


def budget(space: Sequence[Gain] = SEARCH_SPACE) -> int:
    """The largest number of evaluations :func:`coordinate_search` can make (for a progress bar)."""
    return 1 + len(FACTORS) * MAX_SWEEPS * len(space) * 2


def coordinate_search(
    start: Mapping[str, float],
    controller: str = "nn-nftsmc",
    plant: str = "paper",
    sims: Sequence[int] = (1, 2, 3),
    space: Sequence[Gain] = SEARCH_SPACE,
    dt: float = 1e-3,
    params: Optional[QuadrotorParams] = None,
    on_evaluation: Optional[Callable[[Evaluation, int], None]] = None,
    fixed: Optional[Mapping[str, float]] = None,
    slow_dt: Optional[float] = SLOW_DT,
    evaluator: Optional[Callable[[Mapping[str, float]], Evaluation]] = None,
    *,
    threads: int = 0,
    memo: Optional[Dict[Any, Evaluation]] = None,
) -> TuningResult:
    """The search of the module docs from ``start`` (values for every gain of ``space``); ``fixed`` gains
    (controller keys) are set in every evaluation and not searched.

    ``evaluator(gains)``, when given, replaces :func:`evaluate` (and the arguments it takes: ``controller``,
    ``plant``, ``sims``, ``dt``, ``params``, ``fixed``, ``slow_dt``): the same search over another law's gains
    or other flights, e.g. RotorPy's ``SE3Control`` (:func:`nnftsmc.integrations.rotorpy.tune_se3`).

    The two candidates of a gain (``value × f`` and ``value / f``) are flown together
    (:func:`evaluate_many`, on ``threads`` threads, 0: every core) and then taken in that order, so the search
    makes the same decisions as one evaluating them one after the other, whatever ``threads``; ``memo`` as
    :func:`evaluate_many`'s (the report shares one between its searches). With ``evaluator`` the candidates
    are evaluated one at a time.

    ``on_evaluation(evaluation, count)`` is called after each evaluation (a progress bar), in the search's
    order. Raises
    ``ValueError`` if the start point itself does not complete every scenario (the search needs a finite
    ``J`` to improve on)."""
    keys = [g.key for g in space]
    missing = [k for k in keys if k not in start]
    if missing:
        raise ValueError(f"start: no value for {missing}")
    bounds = {g.key: (g.low, g.high) for g in space}
    count = 0

    def run(candidates: Sequence[Mapping[str, float]]) -> List[Evaluation]:
        nonlocal count
        if evaluator is not None:
            evs = [evaluator(gains) for gains in candidates]
        else:
            evs = evaluate_many(candidates, controller, plant, sims, dt, params, fixed, slow_dt, threads=threads, memo=memo)
        for ev in evs:
            count += 1
            if on_evaluation is not None:
                on_evaluation(ev, count)
        return evs

    (current,) = run([{k: float(start[k]) for k in keys}])
    if not math.isfinite(current.cost):
        failed = {n: r["status"] for n, r in current.runs.items() if r["status"] != "completed"}
        raise ValueError(f"start: the start point does not complete every scenario: {failed}")
    result = TuningResult(start=current, best=current)
    for f in FACTORS:
        sweeps, converged = 0, False
        for _ in range(MAX_SWEEPS):
            sweeps += 1
            improved = False
            for key in keys:
                lo, hi = bounds[key]
                value = current.gains[key]
                best = current
                candidates = [min(max(c, lo), hi) for c in (value * f, value / f)]
                moved = [c for c in candidates if abs(c - value) > 1e-12 * abs(value)]
                for ev in run([{**current.gains, key: c} for c in moved]):
                    if ev.cost < best.cost - (MIN_IMPROVEMENT if best is current else 0.0):
                        best = ev
                if best is not current:
                    result.history.append((f, key, value, best.gains[key], best.cost))
                    current = best
                    improved = True
            if not improved:
                converged = True
                break
        result.levels.append((f, sweeps, converged))
    result.best = current
    result.evaluations = count
    return result


def full_gains(gains: Mapping[str, float], fixed: Optional[Mapping[str, float]] = None) -> Dict[str, float]:
    """Controller keys for ``simulate(gains=...)`` from search keys and fixed gains."""
    return {**dict(fixed or {}), **_expand(gains)}


def gains_toml(gains: Mapping[str, float], controller: str = "nn-nftsmc", fixed: Optional[Mapping[str, float]] = None) -> str:
    """A gains file for ``nnftsmc reproduce --gains`` / ``simulate --gains``: the searched (and fixed) gains of
    one controller."""
    lines = [f'["{controller}"]']
    for key, value in full_gains(gains, fixed).items():
        lines.append(f'"{key}" = {value!r}')
    return "\n".join(lines) + "\n"
