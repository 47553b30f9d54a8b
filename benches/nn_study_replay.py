"""The network study's stopping rules replayed on the exhaustive study's runs (docs/PERFORMANCE.md, "The network
study's CPU by part"): fly every cell with all its seeds once, keep each run's outcome, then run
:func:`nnftsmc.nn_study.run` again with other stages, thresholds or seed counts, its Monte Carlo served from the
kept runs — the module's own bookkeeping (shared configurations, rotations, stops), no flight — and compare
each design's verdicts (helps, hurts, helps by more than 5 %) with the exhaustive study's, cell by cell, with
the runs it would fly and their CPU time (each run at the CPU time its plant, rate and noise cost, measured).

    python benches/nn_study_replay.py capture runs.pkl      # the exhaustive study (≈ 2 000 CPU s), kept
    python benches/nn_study_replay.py replay runs.pkl       # the designs below against it

A replay of the report's design gives the report's cells to the last digit (`check`, and
`tests/test_nn_study.py` on a small study).
"""

from __future__ import annotations

import argparse
import collections
import json
import pickle
import sys
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

import nnftsmc
from nnftsmc import nn_study

FIELDS = ("status", "steady_state_rms_norm", "itae_x", "itae_y", "itae_z")
#: CPU time per run [s] by (plant, rate); the paper plant at 1 kHz by noise (measured: docs/PERFORMANCE.md).
COST = {("paper", 100): 1.3e-3, ("paper", 200): 18.9e-3, ("rigid-body", 100): 12.2e-3,
        ("rigid-body", 200): 23.7e-3, ("rigid-body", 1000): 115.7e-3}
COST_1KHZ = {False: 87e-3, True: 103e-3}
#: (name, seeds, stages, DECIDE) of the designs compared by default.
DESIGNS: List[Tuple[str, int, Tuple[int, ...], float]] = [
    ("the report's", 100, nn_study.STAGES, nn_study.DECIDE),
    ("every 10 seeds, 1 %", 100, tuple(range(10, 101, 10)), 0.01),
    ("every 10 seeds, 0.5 %", 100, tuple(range(10, 101, 10)), 0.005),
    ("DECIDE 2 %", 100, nn_study.STAGES, 0.02),
    ("DECIDE 5 %", 100, nn_study.STAGES, 0.05),
    ("70 seeds", 70, (10, 20, 40, 70), 0.01),
    ("50 seeds", 50, (10, 20, 30, 40, 50), 0.01),
]

#: The paper plant's gains (a gain set to one of these flies as if not set: nn_study.run's configurations).
_BASE = dict(nnftsmc.default_gains(nn_study.PROPOSED))


def _key(scenario: str, plant: str, dt: float, perturbation: Any, gains: Dict[str, Any]) -> Tuple[Any, ...]:
    # as nn_study.run's: on the paper plant a gain set to its default flies as if not set
    def same(k: str, v: Any) -> bool:
        return plant == "paper" and k in _BASE and np.array_equal(
            np.asarray(_BASE[k], dtype=float) * np.ones(3), np.asarray(v, dtype=float) * np.ones(3))
    return (scenario, plant, round(dt, 9), json.dumps(perturbation, sort_keys=True),
            tuple(sorted((k, float(v)) for k, v in gains.items() if not same(k, v))))


def capture(**kwargs: Any) -> Dict[Tuple[Any, ...], Dict[int, Dict[str, Any]]]:
    """Flies ``nn_study.run(**kwargs)`` and returns every run's outcome: configuration key → seed → fields."""
    runs: Dict[Tuple[Any, ...], Dict[int, Dict[str, Any]]] = {}
    flown = nn_study.montecarlo

    def keep(scenario: Any, controllers: Dict[str, Any], count: int, perturbation: Any = None, seed: int = 0,
             plant: str = "paper", dt: float = 1e-3, **rest: Any) -> Any:
        t = flown(scenario, controllers, count, perturbation=perturbation, seed=seed, plant=plant, dt=dt, **rest)
        c = t.columns()
        for name, spec in controllers.items():
            d = runs.setdefault(_key(scenario.name, plant, dt, perturbation, spec["gains"]), {})
            for i in np.flatnonzero(c["label"] == name):
                d[int(c["seed"][i])] = {f: c[f][i] for f in FIELDS}
        return t

    nn_study.montecarlo = keep
    try:
        nn_study.run(**kwargs)
    finally:
        nn_study.montecarlo = flown
    return runs


class _Table:
    def __init__(self, columns: Dict[str, np.ndarray]) -> None:
        self._columns = columns

    def columns(self) -> Dict[str, np.ndarray]:
        return self._columns


def replay(kept: Dict[Tuple[Any, ...], Dict[int, Dict[str, Any]]], decide: float = nn_study.DECIDE,
           **kwargs: Any) -> Tuple[nn_study.Study, float]:
    """``nn_study.run(**kwargs)`` with ``DECIDE = decide``, its Monte Carlo served from ``kept``; returns the
    study and the CPU seconds its runs cost (:data:`COST`)."""
    cpu = [0.0]

    def served(scenario: Any, controllers: Dict[str, Any], count: int, perturbation: Any = None, seed: int = 0,
               plant: str = "paper", dt: float = 1e-3, **rest: Any) -> _Table:
        cols: Dict[str, List[Any]] = collections.defaultdict(list)
        rate = int(round(1.0 / dt))
        each = COST.get((plant, rate), COST_1KHZ[(perturbation or {}).get("noise") is not None])
        for name, spec in controllers.items():
            d = kept[_key(scenario.name, plant, dt, perturbation, spec["gains"])]
            for s in range(seed, seed + count):
                cols["label"].append(name)
                for f in FIELDS:
                    cols[f].append(d[s][f])
                cpu[0] += each
        return _Table({k: np.asarray(v) for k, v in cols.items()})

    flown, bounds = nn_study.montecarlo, nn_study.boundaries
    nn_study.montecarlo = served
    nn_study.boundaries = lambda stages=nn_study.STAGES, decide_=decide: bounds(stages, decide_)
    try:
        study = nn_study.run(**kwargs)
    finally:
        nn_study.montecarlo, nn_study.boundaries = flown, bounds
    return study, cpu[0]


def verdicts(study: nn_study.Study) -> Dict[str, Tuple[str, bool]]:
    """Cell (its coordinates as JSON) → (verdict, helps by more than :data:`nn_study.MATERIAL`)."""
    return {json.dumps(c.coords, sort_keys=True): (c.verdict, bool(c.steady[2] < 1.0 - nn_study.MATERIAL))
            for c in study.cells}


def compare(kept: Dict[Tuple[Any, ...], Dict[int, Dict[str, Any]]],
            candidates: Sequence[Tuple[str, int, Tuple[int, ...], float]] = DESIGNS, **scope: Any) -> List[Dict[str, Any]]:
    """Each design against the exhaustive study on the same runs: runs flown, CPU, the counts of helps, hurts
    and helps materially, and the cells whose verdicts differ."""
    full, full_cpu = replay(kept, runs=max(d[1] for d in candidates), **scope)
    ref = verdicts(full)

    def counts(v: Dict[str, Tuple[str, bool]]) -> Tuple[int, int, int]:
        return (sum(x[0] == "helps" for x in v.values()), sum(x[0] == "hurts" for x in v.values()),
                sum(x[1] for x in v.values()))

    out = [dict(name="exhaustive", flown=full.flown, cpu=full_cpu, counts=counts(ref), differ=[])]
    for name, seeds, stages, decide in candidates:
        study, cpu = replay(kept, decide=decide, runs=seeds, stages=stages, **scope)
        v = verdicts(study)
        out.append(dict(name=name, flown=study.flown, cpu=cpu, counts=counts(v),
                        differ=[(k, ref[k], v[k]) for k in ref if ref[k] != v[k]]))
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=("capture", "replay"))
    ap.add_argument("path")
    ap.add_argument("--threads", type=int, default=None)
    a = ap.parse_args(argv)
    if a.what == "capture":
        start, cpu = time.perf_counter(), time.process_time()
        runs = capture(**nn_study.configuration(full=True), threads=a.threads)
        with open(a.path, "wb") as f:
            pickle.dump(runs, f)
        print(f"{sum(len(d) for d in runs.values())} runs of {len(runs)} configurations in "
              f"{time.perf_counter() - start:.0f} s wall, {time.process_time() - cpu:.0f} CPU s")
        return 0
    with open(a.path, "rb") as f:
        runs = pickle.load(f)
    print("| design | runs | CPU s | helps / hurts / helps by > 5 % | cells that differ |")
    print("|---|--:|--:|--:|--:|")
    rows = compare(runs)
    for r in rows:
        print(f"| {r['name']} | {r['flown']} | {r['cpu']:.0f} | {' / '.join(map(str, r['counts']))} | {len(r['differ'])} |")
    for r in rows:
        for k, ref, got in r["differ"]:
            print(f"{r['name']}: {k}: exhaustive {ref}, this design {got}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
