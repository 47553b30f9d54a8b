"""What the RBF network adds: NN-NFTSMC with its network learning (``Γ`` as tuned) against the same law with
``Γ = 0`` (the weights stay zero, everything else equal), flown on the same Monte Carlo draws
(:func:`nnftsmc.montecarlo`: drawn mass and inertia errors, disturbance amplitudes and phases, sensor-noise
seeds), across the conditions where an observer is weak and a learned model could help:

- **uncertainty kinds** (:data:`KINDS`), all on the reference of the paper's sim 3 (spiral climb, ramps, a
  descent that ends near the ground): constant, slowly varying (the paper's sinusoids), state-dependent
  (quadratic drag, RotorPy's parasitic drag, a ground-effect-like thrust gain) and abrupt (a rotor losing 20 %
  of its thrust, a payload of +30 % mass picked up in flight);
- **observer bandwidth**: both loops' TANH-NTD observers scaled from the tuned ``R`` down by ``1/32``
  (position ≈ 80 → 2.5 rad/s);
- **sensor noise**: none, 1 mm / 1 mrad (with 5 mm/s, 5 mrad/s on the rates) and 5 mm / 5 mrad (25 mm/s,
  25 mrad/s);
- **control rate and plant**: 100, 200, 1000 Hz on the paper plant (paper gains) and on the rigid body
  (flight gains);
- **the network's design** where the observer is weak: learning rate, input (the error pair, the measured
  rate, the reference's rate: ``network_input``), width and spans; and the learning rate against the observer's
  bandwidth.

Each cell gives the per-seed paired ratios NN on / NN off of the steady-state RMS of ``‖e‖`` and of the ITAE
over the seeds where both runs completed, their median and a distribution-free 95 % confidence interval of
the median (order statistics of the binomial, :func:`median_ci`). :func:`run` flies it, :func:`heat_maps`
draws one heat map per kind; the report (``nnftsmc reproduce``) shows the tables and the verdict.

**The sequential design** (the report's default; ``nnftsmc reproduce --full`` flies every cell with all 100
seeds). A cell's verdicts are counts: with ``N = 100`` paired seeds the interval lies below a threshold exactly
when at least 61 ratios do. The seeds are flown in :data:`STAGES` (10, 20, 40, 70, 100);
after a stage the cell stops once each of its three counts (ratios below 1: helps; above 1: hurts; below
``1 −`` :data:`MATERIAL`: helps materially) is in the region :func:`boundaries` decides, where the predictive
probability (uniform prior on the per-seed probability) that the 100-seed count ends on the other side of 61 is
at most :data:`DECIDE` (1 %). Each set of draws (kind, plant, rate, noise) flies the seeds ``0 … 99`` in its
own rotation (:func:`seed_offsets`: the ``n`` seeds of a stage start at that draws' offset and wrap), so the
cells of different draws do not all stop on the same ten or twenty draws: with one shared prefix (seeds
``0 … n − 1`` everywhere, as before) their stops erred together — five cells of the ground kind stopped at 20
seeds on "not helps by 5 %" where the 100-seed study said it does. A cell that reaches 100 seeds is exactly the
exhaustive one (the same seeds, in another order), and a stopped cell is the exhaustive study with its fewer
seeds; a cell with a run that did not complete is flown on to 100. :func:`design_errors` computes the error rates exactly over the binomial paths for independent seeds:
the probability that a stopped verdict differs from the 100-seed one is at most 1.3 % per verdict (its worst
case, a per-seed probability near 0.6 where the 100-seed verdict is itself close to a coin toss between seed
sets) and at most 0.01 % when that probability is ≤ 0.3 or ≥ 0.8; a true median of 1 is called "helps" with
probability 2.0 % (1.8 % for the 100-seed test). Cells whose effect is clear stop at 10 seeds.
``benches/nn_study_replay.py`` judges other designs on the exhaustive study's runs, cell by cell, through this
module's :func:`run` (docs/PERFORMANCE.md, *The network study's CPU by part*: replayed there, the report's
design keeps all 141 cells' verdicts with 13 080 of the 22 700 runs; of the designs tried there, none that keeps them
saves more than 10 %).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _nnftsmc
from . import scenarios as _scenarios
from .monte_carlo import montecarlo

PROPOSED = "nn-nftsmc"
#: The learning switched off in both loops.
OFF = {"position.rbf.learning_rate": 0.0, "attitude.rbf.learning_rate": 0.0}

#: Observer-bandwidth factors (both loops' ``observer.r`` times the factor).
OBSERVER_SCALES = (1.0, 0.25, 1.0 / 16.0, 1.0 / 32.0)
#: Sensor-noise levels: label → standard deviations per control step.
NOISE_LEVELS: Dict[str, Optional[Dict[str, float]]] = {
    "none": None,
    "1 mm": {"position": 1e-3, "velocity": 5e-3, "attitude": 1e-3, "attitude_rate": 5e-3},
    "5 mm": {"position": 5e-3, "velocity": 25e-3, "attitude": 5e-3, "attitude_rate": 25e-3},
}
RATES = (100, 200, 1000)
PLANTS = ("paper", "rigid-body")

#: The network designs compared where the observer is weak (label → gains over the tuned ones, both loops).
DESIGNS: Dict[str, Dict[str, float]] = {
    "tuned (Γ = 4, input [e, ė])": {},
    "Γ × 10": {"rbf.learning_rate": 40.0},
    "Γ × 100": {"rbf.learning_rate": 400.0},
    "input ẋ (measured rate)": {"network_input": 1.0},
    "input ẋ, Γ × 10": {"network_input": 1.0, "rbf.learning_rate": 40.0},
    "input ẋ_d (reference rate)": {"network_input": 2.0},
    "width × 2": {"rbf.width": 2.0},
    "spans × ½": {"rbf.error_span": 0.5, "rbf.rate_span": 0.5},
}
#: Where the designs are compared: where the observer is weakest and a sensor's noise is on (the cells where
#: a network can matter), on the abrupt and the near-ground uncertainty.
DESIGN_SCALE = 1.0 / 32.0
DESIGN_NOISE = "1 mm"
DESIGN_KINDS = ("rotor loss", "payload", "ground")
#: The learning rate against the observer's bandwidth (noise :data:`DESIGN_NOISE`): both loops' ``Γ`` (the
#: tuned 4 and ten and a hundred times it) at these observer factors, on these kinds.
LEARNING_RATES = (4.0, 40.0, 400.0)
LEARNING_SCALES = (1.0, 0.25, 1.0 / 32.0)
LEARNING_KINDS = ("rotor loss", "payload")

def _constant_disturbance(value: float) -> Dict[str, Any]:
    seg = [{"start": 0.0, "poly": [value, 0.0, 0.0]}]
    return {"kind": "acceleration", "linear": [seg, seg, seg], "angular": [seg, seg, seg]}


_NO_DISTURBANCE = _constant_disturbance(0.0)


def _kinds(mass: float) -> Dict[str, Tuple[str, Dict[str, Any]]]:
    """Kind → (description, changes to sim 3's scenario dict)."""
    c = 0.5 * mass  # N/(m/s)²: 0.5 m/s² at 1 m/s
    return {
        "constant": ("0.5 m/s² and 0.5 rad/s² on every channel, constant", {"disturbance": _constant_disturbance(0.5)}),
        "slow": ("the paper's 0.5 sin(0.4–0.7 t) accelerations (sim 3 as flown)", {}),
        "drag": (f"quadratic drag −c|v|v, c = {c:.3g} N/(m/s)² per axis", {"disturbance": _NO_DISTURBANCE, "uncertainty": {"quadratic_drag": [c, c, c]}}),
        "parasitic": (
            f"RotorPy's parasitic drag −c‖v_b‖v_b in the body frame, c = {c:.3g} N/(m/s)²",
            {"disturbance": _NO_DISTURBANCE, "uncertainty": {"parasitic_drag": [c, c, c]}},
        ),
        "ground": (
            "ground-effect-like thrust gain 1 + 0.3 exp(−z/0.2 m) (sim 3 ends its descent near z = 0)",
            {"disturbance": _NO_DISTURBANCE, "uncertainty": {"ground_effect": {"gain": 0.3, "height": 0.2}}},
        ),
        "rotor loss": (
            "rotor 1 loses 20 % of its thrust at t = 30 s",
            {"disturbance": _NO_DISTURBANCE, "uncertainty": {"rotor_loss": {"time": 30.0, "rotor": 0, "fraction": 0.2}}},
        ),
        "payload": (
            "a payload of +30 % mass picked up at t = 30 s",
            {"disturbance": _NO_DISTURBANCE, "uncertainty": {"payload": {"time": 30.0, "mass_fraction": 0.3}}},
        ),
    }


KINDS = tuple(_kinds(1.0))


def scenario(kind: str, params: Optional[_nnftsmc.QuadrotorParams] = None) -> "_scenarios.Scenario":
    """Sim 3 with the uncertainty of ``kind`` (one of :data:`KINDS`)."""
    kinds = _kinds((params or _nnftsmc.QuadrotorParams.preset("A")).mass)
    if kind not in kinds:
        raise ValueError(f"kind: unknown {kind!r} (known: {', '.join(kinds)})")
    d = {**_scenarios.paper(3).to_dict(), **kinds[kind][1]}
    return _scenarios.Scenario.from_dict(d, name=f"sim 3, {kind}")


def describe(kind: str) -> str:
    return _kinds(_nnftsmc.QuadrotorParams.preset("A").mass)[kind][0]


def median_ci(values: Sequence[float], level: float = 0.95) -> Tuple[float, float, float]:
    """The median of ``values`` and a distribution-free confidence interval for it at ``level``: the order
    statistics of ranks ``l`` and ``n + 1 − l``, ``l`` the largest rank with ``P(Bin(n, ½) < l) ≤ (1 −
    level)/2`` (coverage at least ``level``). NaNs for fewer than 6 values (no such interval exists)."""
    v = np.sort(np.asarray(values, dtype=float))
    n = len(v)
    if n == 0:
        return math.nan, math.nan, math.nan
    med = float(np.median(v))
    alpha = (1.0 - level) / 2.0
    cdf, l = 0.0, 0
    for k in range(n + 1):  # cdf = P(Bin < k + 1) after adding k
        p = math.comb(n, k) / 2.0**n
        if cdf + p > alpha:
            break
        cdf += p
        l = k + 1
    if l < 1:
        return med, math.nan, math.nan
    return med, float(v[l - 1]), float(v[n - l])


#: An effect counts as material when the whole 95 % interval of the median ratio is beyond ±5 %.
MATERIAL = 0.05

#: The sequential design of the report's default run: the seeds of a cell are flown in these stages (cumulative
#: counts, seeds ``seed …``); after each stage but the last the cell stops if its verdicts are decided
#: (:func:`decided`), otherwise it is flown on to the next; a cell that reaches the last stage is the
#: exhaustive one. :func:`design_errors` gives the design's error rates.
STAGES = (10, 20, 40, 70, 100)
#: A verdict counts as decided at a stage when the predictive probability that the exhaustive study
#: (:data:`STAGES`\ ``[-1]`` seeds) would give the other verdict is at most this.
DECIDE = 0.01


def critical(n: int, level: float = 0.95) -> int:
    """How many of ``n`` ratios must lie below a threshold for :func:`median_ci`'s upper bound to lie below it:
    ``n + 1 − l`` for the rank ``l`` of :func:`median_ci` (``n + 1`` when no interval exists)."""
    alpha = (1.0 - level) / 2.0
    cdf, l = 0.0, 0
    for k in range(n + 1):
        p = math.comb(n, k) / 2.0**n
        if cdf + p > alpha:
            break
        cdf += p
        l = k + 1
    return n + 1 - l if l >= 1 else n + 1


def _predictive(b: int, n: int, total: int, need: int) -> float:
    """``P(b + X ≥ need)`` for ``X`` the count among ``total − n`` further seeds, beta-binomial under a uniform
    prior on the per-seed probability updated by ``b`` of ``n``."""
    rest = total - n
    lbeta = lambda a, c: math.lgamma(a) + math.lgamma(c) - math.lgamma(a + c)  # noqa: E731
    base = lbeta(1 + b, 1 + n - b)
    p = 0.0
    for x in range(max(0, need - b), rest + 1):
        p += math.exp(math.log(math.comb(rest, x)) + lbeta(1 + b + x, 1 + n - b + rest - x) - base)
    return min(1.0, p)


def boundaries(stages: Sequence[int] = STAGES, decide: float = DECIDE) -> List[Tuple[int, int, int]]:
    """Per stage but the last, ``(n, upper, lower)``: with ``b`` of the ``n`` paired ratios on one side of a
    threshold, the exhaustive count's verdict ``b_N ≥`` :func:`critical`\\ ``(N)`` is decided *true* when ``b ≥
    upper`` and *false* when ``b ≤ lower`` (``N = stages[-1]``). ``upper`` is at least what the interval of
    ``n`` ratios needs and ``lower`` below it, so a stopped cell's own interval says what was decided."""
    total = stages[-1]
    need = critical(total)
    out = []
    for n in stages[:-1]:
        pred = [_predictive(b, n, total, need) for b in range(n + 1)]
        up = min([b for b in range(n + 1) if pred[b] >= 1.0 - decide], default=n + 1)
        low = max([b for b in range(n + 1) if pred[b] <= decide], default=-1)
        out.append((n, max(up, critical(n)), min(low, critical(n) - 1)))
    return out


def _sides(ratios: np.ndarray) -> Tuple[int, int, int]:
    """The counts the verdicts rest on: ratios below 1, above 1, below ``1 −`` :data:`MATERIAL`."""
    return int((ratios < 1.0).sum()), int((ratios > 1.0).sum()), int((ratios < 1.0 - MATERIAL).sum())


def decided(ratios: np.ndarray, bounds: Tuple[int, int, int]) -> bool:
    """Whether a cell whose ``n`` seeds all paired (``ratios``, ``bounds = (n, upper, lower)`` of
    :func:`boundaries`) has its three verdicts decided: helps (ratios below 1), hurts (above 1) and material
    (below ``1 −`` :data:`MATERIAL`), each decided true or false."""
    n, up, low = bounds
    return len(ratios) == n and all(c >= up or c <= low for c in _sides(ratios))


#: The rotation between successive sets of draws, as a share of the seeds: the golden ratio's fractional part
#: (a Weyl sequence: the offsets of the first ``k`` sets spread evenly over the seeds for every ``k``).
ROTATION = (math.sqrt(5.0) - 1.0) / 2.0


def seed_offsets(draws: Sequence[Any], runs: int) -> Dict[Any, int]:
    """The sequential design's rotation (module docs): the ``k``-th distinct set of draws (in order of first
    appearance) flies the seed ``(offset + i) mod runs`` at its ``i``-th place, ``offset = ⌊k φ runs⌋ mod runs``
    with φ = :data:`ROTATION`: the first set ``0``, then 61, 23, 85, 47, … of 100. Every set's first ``runs``
    places are the seeds ``0 … runs − 1``."""
    out: Dict[Any, int] = {}
    for d in draws:
        if d not in out:
            out[d] = int(math.floor(len(out) * ROTATION * runs)) % runs
    return out


def seed_blocks(offset: int, first: int, n: int, runs: int) -> List[Tuple[int, int]]:
    """The places ``first … n − 1`` of a rotation starting at ``offset`` (:func:`seed_offsets`) as contiguous
    ``(seed, count)`` blocks of seeds, in the order of the places (at most two: the rotation wraps once)."""
    if not 0 <= first <= n <= runs:
        raise ValueError(f"seed_blocks: expected 0 <= first <= n <= runs, got {first}, {n}, {runs}")
    blocks, i = [], first
    while i < n:
        s = (offset + i) % runs
        count = min(n - i, runs - s)
        blocks.append((s, count))
        i += count
    return blocks


def design_errors(q: float, stages: Sequence[int] = STAGES, decide: float = DECIDE) -> Tuple[float, float, float]:
    """The design for one verdict when each seed's ratio lies on the verdict's side with probability ``q``
    (independent seeds), computed exactly over the binomial paths: ``(disagree, p_true, seeds)``.

    ``disagree`` bounds the probability that the verdict read where the cell stopped differs from the one the
    same cell's ``stages[-1]`` seeds would give: the sum over stages of the probability that the count lies in
    a decided region while the exhaustive count ends on the other side (a union bound, so it holds whichever
    stage the cell stops at — a cell waits until its three verdicts are all decided). ``p_true`` and
    ``seeds`` are for the verdict alone, stopped at its first decided stage: the probability of the verdict
    *true* (at ``q = ½`` the error of the first kind of "helps", one side) and the expected seeds flown."""
    total, bounds = stages[-1], boundaries(stages, decide)
    need = critical(total)

    def pmf(m: int) -> np.ndarray:
        return np.array([math.comb(m, k) * q**k * (1.0 - q) ** (m - k) for k in range(m + 1)])

    counts = np.arange(total + 1)
    disagree = 0.0
    for n, up, low in bounds:
        at_n, rest = pmf(n), pmf(total - n)
        tail = np.array([rest[max(0, need - b):].sum() for b in range(n + 1)])  # P(final ≥ need | b at n)
        b = np.arange(n + 1)
        disagree += float((at_n * (b >= up) * (1.0 - tail)).sum() + (at_n * (b <= low) * tail).sum())
    open_ = np.zeros(total + 1)
    open_[0] = 1.0
    p_true, seeds, prev = 0.0, 0.0, 0
    for i, n in enumerate(stages):
        seeds += float(open_.sum()) * (n - prev)
        open_ = np.convolve(open_, pmf(n - prev))[: total + 1]
        if i < len(bounds):
            _, up, low = bounds[i]
            p_true += float((open_ * (counts >= up)).sum())
            open_ = open_ * ((counts < up) & (counts > low))
        else:
            p_true += float((open_ * (counts >= need)).sum())
        prev = n
    return disagree, p_true, seeds


@dataclass
class Cell:
    """One comparison: its coordinates, run counts and the ratios' medians with their intervals. ``runs`` is
    the number of seeds flown (fewer than the study's when the sequential design stopped the cell)."""

    coords: Dict[str, Any]
    runs: int
    paired: int
    diverged_on: int
    diverged_off: int
    steady: Tuple[float, float, float]
    itae: Tuple[float, float, float]
    steady_off_median: float

    @property
    def verdict(self) -> str:
        _, lo, hi = self.steady
        if not (lo == lo and hi == hi):
            return "too few runs"
        if hi < 1.0:
            return "helps"
        if lo > 1.0:
            return "hurts"
        return "no difference"


@dataclass
class Study:
    runs: int
    seed: int
    kinds: List[str]
    grid: List[Cell] = field(default_factory=list)
    rates: List[Cell] = field(default_factory=list)
    designs: List[Cell] = field(default_factory=list)
    learning: List[Cell] = field(default_factory=list)
    elapsed: float = 0.0
    #: The stages of the sequential design (``(runs,)``: every cell flies every seed).
    stages: Tuple[int, ...] = ()
    #: Runs flown (each configuration's seeds once, shared by the cells that compare it).
    flown: int = 0
    #: Configurations flown (an exhaustive study flies ``configurations × runs`` runs).
    configurations: int = 0

    @property
    def cells(self) -> List[Cell]:
        return self.grid + self.rates + self.designs + self.learning


class _Series:
    """The per-seed outcome of one configuration (kind, plant, rate, noise, gains), in the order of its draws'
    rotation (:func:`seed_offsets`; seeds ``seed …`` in order for an exhaustive study)."""

    def __init__(self) -> None:
        self.completed = np.zeros(0, dtype=bool)
        self.steady = np.zeros(0)
        self.itae = np.zeros(0)

    def __len__(self) -> int:
        return len(self.completed)

    def extend(self, columns: Mapping[str, Any], rows: np.ndarray) -> None:
        col = lambda name: np.asarray(columns[name][rows], dtype=float)  # noqa: E731
        self.completed = np.concatenate([self.completed, columns["status"][rows] == "completed"])
        self.steady = np.concatenate([self.steady, col("steady_state_rms_norm")])
        self.itae = np.concatenate([self.itae, col("itae_x") + col("itae_y") + col("itae_z")])


def _cell(on: _Series, off: _Series, n: int, coords: Dict[str, Any]) -> Cell:
    ok = on.completed[:n] & off.completed[:n]
    steady_off = off.steady[:n]
    with np.errstate(divide="ignore", invalid="ignore"):  # a diverged run's metrics; dropped by `ok`
        steady, it = (on.steady[:n] / steady_off)[ok], (on.itae[:n] / off.itae[:n])[ok]
    return Cell(
        coords=coords,
        runs=n,
        paired=int(ok.sum()),
        diverged_on=int((~on.completed[:n]).sum()),
        diverged_off=int((~off.completed[:n]).sum()),
        steady=median_ci(steady),
        itae=median_ci(it),
        steady_off_median=float(np.median(steady_off[ok])) if ok.any() else math.nan,
    )


def _ratios(on: _Series, off: _Series, n: int) -> np.ndarray:
    ok = on.completed[:n] & off.completed[:n]
    with np.errstate(divide="ignore", invalid="ignore"):
        return (on.steady[:n] / off.steady[:n])[ok]


def _base_gains(plant: str, rate: float, params: Any) -> Dict[str, Any]:
    if plant == "rigid-body":
        return dict(_nnftsmc.flight_gains(PROPOSED, params, rate))
    return dict(_nnftsmc.default_gains(PROPOSED))


def _scaled(gains: Mapping[str, Any], scale: float) -> Dict[str, Any]:
    return {k: float(np.asarray(gains[k]).flat[0]) * scale for k in ("position.observer.r", "attitude.observer.r")}


def _both(loop_gains: Mapping[str, float]) -> Dict[str, float]:
    return {f"{loop}.{k}": v for loop in ("position", "attitude") for k, v in loop_gains.items()}


def run(
    runs: int = 100,
    seed: int = 0,
    kinds: Optional[Sequence[str]] = None,
    scales: Sequence[float] = OBSERVER_SCALES,
    noises: Optional[Sequence[str]] = None,
    rates: Sequence[int] = RATES,
    plants: Sequence[str] = PLANTS,
    rate_kinds: Sequence[str] = ("slow", "drag", "payload"),
    designs: Optional[Sequence[str]] = None,
    design_kinds: Sequence[str] = DESIGN_KINDS,
    learning_rates: Sequence[float] = LEARNING_RATES,
    learning_scales: Sequence[float] = LEARNING_SCALES,
    learning_kinds: Sequence[str] = LEARNING_KINDS,
    threads: Union[None, int, Callable[[], Optional[int]]] = None,
    progress: Optional[Callable[[str], None]] = None,
    stages: Optional[Sequence[int]] = None,
    stop: Optional[Callable[[], bool]] = None,
) -> Study:
    """Flies the study (module docs): ``runs`` seeds per cell, seeds ``seed … seed + runs − 1`` in every cell
    (the same draws throughout). With ``stages`` (increasing, the last ``runs``; e.g. :data:`STAGES`) the
    sequential design: a cell stops after the first stage at which :func:`decided` says its verdicts are
    decided, each set of draws flying the seeds in its own rotation (:func:`seed_offsets`). A configuration two cells share (the tuned network at ×1/32 and 1 mm is a grid, a design and a
    learning-rate cell) is flown once. ``threads`` as :func:`nnftsmc.montecarlo`'s, or a function giving it
    before each flight (the report's: one thread while other work holds the other core). ``progress(label)``
    after each cell is done; ``stop()``, asked between
    flights and after each run, ends the study with ``KeyboardInterrupt`` (within a run; for a study on a
    thread of its own, where Ctrl-C does not reach)."""
    import time

    start = time.perf_counter()
    params = _nnftsmc.QuadrotorParams.preset("A")
    kinds = list(kinds if kinds is not None else KINDS)
    noises = list(noises if noises is not None else NOISE_LEVELS)
    designs = list(designs if designs is not None else DESIGNS)
    stages = tuple(stages) if stages is not None else (runs,)
    if list(stages) != sorted(set(stages)) or stages[-1] != runs or stages[0] < 1:
        raise ValueError(f"stages: expected increasing positive seed counts ending at runs = {runs}, got {stages}")
    study = Study(runs=runs, seed=seed, kinds=kinds, stages=stages)
    bounds = boundaries(stages) if len(stages) > 1 else []

    # every cell: (list, coords, label, (kind, plant, dt, noise) of its draws, gains on, gains off)
    specs: List[Tuple[str, Dict[str, Any], str, Tuple[str, str, float, str], Dict[str, Any], Dict[str, Any]]] = []
    base = _base_gains("paper", 1000.0, params)
    for kind in kinds:
        for scale in scales:
            g = _scaled(base, scale)
            for noise in noises:
                specs.append(("grid", {"kind": kind, "observer": scale, "noise": noise},
                              f"NN study: {kind}, observer × {scale:g}, noise {noise}",
                              (kind, "paper", 1e-3, noise), g, {**g, **OFF}))
    for kind in rate_kinds:
        for plant in plants:
            for rate in rates:
                specs.append(("rates", {"kind": kind, "plant": plant, "rate": rate}, f"NN study: {kind}, {plant} at {rate} Hz",
                              (kind, plant, 1.0 / rate, "none"), {}, dict(OFF)))
    g = _scaled(base, DESIGN_SCALE)
    for kind in design_kinds:
        for d in designs:
            specs.append(("designs", {"kind": kind, "design": d}, f"NN study: design {d} on {kind}",
                          (kind, "paper", 1e-3, DESIGN_NOISE), {**g, **_both(DESIGNS[d])}, {**g, **OFF}))
    for kind in learning_kinds:
        for scale in learning_scales:
            g = _scaled(base, scale)
            for lr in learning_rates:
                specs.append(("learning", {"kind": kind, "observer": scale, "learning_rate": lr},
                              f"NN study: Γ = {lr:g} on {kind}, observer × {scale:g}",
                              (kind, "paper", 1e-3, DESIGN_NOISE), {**g, **_both({"rbf.learning_rate": lr})}, {**g, **OFF}))

    series: Dict[Tuple[Any, ...], _Series] = {}

    def key(draws: Tuple[str, str, float, str], gains: Mapping[str, Any]) -> Tuple[Any, ...]:
        # on the paper plant a gain set to its default flies as if not set (Γ = 4 is the tuned network)
        same = lambda k, v: draws[1] == "paper" and k in base and np.array_equal(np.asarray(base[k], dtype=float) * np.ones(3), np.asarray(v, dtype=float) * np.ones(3))  # noqa: E731
        return (draws, tuple(sorted((k, float(v)) for k, v in gains.items() if not same(k, v))))

    for _, _, _, draws, on, off in specs:
        for gains in (on, off):
            series.setdefault(key(draws, gains), _Series())
    study.configurations = len(series)

    def halt(done: int = 0, total: int = 0) -> None:
        if stop is not None and stop():
            raise KeyboardInterrupt

    # the sequential design's rotations (module docs); an exhaustive study flies seeds seed … in order
    offsets = seed_offsets([spec[3] for spec in specs], runs) if len(stages) > 1 else {}

    def fly(draws: Tuple[str, str, float, str], labels: Dict[Tuple[Any, ...], Dict[str, Any]], first: int, n: int) -> None:
        kind, plant, dt, noise = draws
        names = {f"c{i}": k for i, k in enumerate(labels)}
        for start, count in seed_blocks(offsets.get(draws, 0), first, n, runs):
            t = montecarlo(
                scenario(kind, params),
                {name: {"controller": PROPOSED, "gains": labels[k]} for name, k in names.items()},
                count,
                perturbation={"noise": NOISE_LEVELS[noise]},
                seed=seed + start,
                plant=plant,
                dt=dt,
                params=params,
                threads=threads() if callable(threads) else threads,
                progress=halt,
            )
            c = t.columns()
            for name, k in names.items():
                series[k].extend(c, c["label"] == name)
            study.flown += len(c["label"])

    done: Dict[int, Cell] = {}
    for stage, n in enumerate(stages):
        # the configurations the open cells need up to n seeds, grouped by their draws and how far they are
        needed: Dict[Tuple[Any, ...], Dict[Tuple[Any, ...], Dict[str, Any]]] = {}
        for i, (_, _, _, draws, on, off) in enumerate(specs):
            if i in done:
                continue
            for gains in (on, off):
                k = key(draws, gains)
                if len(series[k]) < n:
                    needed.setdefault((draws, len(series[k])), {})[k] = gains
        for (draws, first), labels in needed.items():
            halt()
            fly(draws, labels, first, n)
        for i, (_, coords, label, draws, on, off) in enumerate(specs):
            if i in done:
                continue
            a, b = series[key(draws, on)], series[key(draws, off)]
            if n == stages[-1] or decided(_ratios(a, b, n), bounds[stage]):
                done[i] = _cell(a, b, n, coords)
                if progress:
                    progress(label)
    for i, (which, *_rest) in enumerate(specs):
        getattr(study, which).append(done[i])
    study.elapsed = time.perf_counter() - start
    return study


def heat_maps(study: Study) -> Dict[str, Any]:
    """One matplotlib figure per kind: the median ratio of steady-state RMS (NN on / off) over observer
    bandwidth × noise, coloured by its log (blue: the network helps), each cell annotated with the median and
    its 95 % interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm

    figs: Dict[str, Any] = {}
    for kind in study.kinds:
        cells = [c for c in study.grid if c.coords["kind"] == kind]
        if not cells:
            continue
        scales = sorted({c.coords["observer"] for c in cells}, reverse=True)
        noises = list(dict.fromkeys(c.coords["noise"] for c in cells))
        grid = np.full((len(noises), len(scales)), np.nan)
        for c in cells:
            grid[noises.index(c.coords["noise"]), scales.index(c.coords["observer"])] = c.steady[0]
        logs = np.log10(grid)
        span = max(0.05, float(np.nanmax(np.abs(logs))) if np.isfinite(logs).any() else 0.05)
        fig, ax = plt.subplots(figsize=(1.7 * len(scales) + 1.8, 0.9 * len(noises) + 1.4))
        im = ax.imshow(logs, cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -span, span), aspect="auto")
        for c in cells:
            i, j = noises.index(c.coords["noise"]), scales.index(c.coords["observer"])
            m, lo, hi = c.steady
            text = f"{m:.3g}\n[{lo:.3g}, {hi:.3g}]" if lo == lo else f"{m:.3g}"
            if c.paired < c.runs:
                text += f"\n{c.paired}/{c.runs} paired"
            ax.text(j, i, text, ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(scales)), [f"×{s:g}" for s in scales])
        ax.set_yticks(range(len(noises)), noises)
        ax.set_xlabel("observer bandwidth (× tuned R)")
        ax.set_ylabel("sensor noise")
        ax.set_title(f"{kind}: steady-state RMS, NN on / off (median, 95 % CI)", fontsize=9)
        fig.colorbar(im, ax=ax, label="log10 ratio (< 0: NN helps)")
        fig.tight_layout()
        figs[kind] = fig
    return figs


#: The reduced study of ``--quick`` (CI): three kinds, a 2 × 2 grid, 8 seeds.
QUICK: Dict[str, Any] = dict(
    runs=8,
    kinds=("slow", "drag", "payload"),
    scales=(1.0, 1.0 / 16.0),
    noises=("none", "5 mm"),
    rates=(200, 1000),
    rate_kinds=("drag",),
    designs=("tuned (Γ = 4, input [e, ė])", "input ẋ (measured rate)"),
    design_kinds=("payload",),
    learning_rates=(4.0, 400.0),
    learning_scales=(1.0, 1.0 / 32.0),
    learning_kinds=("payload",),
)


def configuration(quick: bool = False, full: bool = False) -> Dict[str, Any]:
    """The arguments of :func:`run` for the report: by default the sequential design over the whole grid (up
    to 100 seeds per cell, :data:`STAGES`); with ``full`` every cell flies all 100 seeds (the exhaustive
    study); or :data:`QUICK`."""
    if quick:
        return dict(QUICK)
    return dict(runs=STAGES[-1]) if full else dict(runs=STAGES[-1], stages=STAGES)


def cells(quick: bool = False, full: bool = False) -> int:
    """How many cells (progress ticks) :func:`run` flies with :func:`configuration`."""
    import inspect

    defaults = {k: p.default for k, p in inspect.signature(run).parameters.items()}
    c = {**defaults, **configuration(quick, full)}
    kinds = c["kinds"] if c["kinds"] is not None else KINDS
    noises = c["noises"] if c["noises"] is not None else tuple(NOISE_LEVELS)
    designs = c["designs"] if c["designs"] is not None else tuple(DESIGNS)
    return (
        len(kinds) * len(c["scales"]) * len(noises)
        + len(c["rate_kinds"]) * len(c["plants"]) * len(c["rates"])
        + len(c["design_kinds"]) * len(designs)
        + len(c["learning_kinds"]) * len(c["learning_scales"]) * len(c["learning_rates"])
    )


def save_heat_maps(study: Study, out_dir: Any) -> List[Any]:
    """Writes :func:`heat_maps` as ``nn_study_<kind>.png`` into ``out_dir``; returns the paths."""
    from pathlib import Path

    import matplotlib.pyplot as plt

    paths = []
    for kind, fig in heat_maps(study).items():
        path = Path(out_dir) / f"nn_study_{kind.replace(' ', '_')}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
