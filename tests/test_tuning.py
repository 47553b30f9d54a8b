"""The tuning search's evaluations flown in batches (issue 21): the same evaluations, decisions and results as
one run and one evaluation at a time, whatever the thread count, and a memo that only saves flights."""

from __future__ import annotations

import math
from typing import Any, Dict, List

import pytest

import nnftsmc
from nnftsmc import tuning

# sim 1 at 200 Hz alone: a real objective, cheap enough for a search in a test
FAST = dict(sims=(1,), dt=5e-3, slow_dt=None)
SPACE = (tuning.SEARCH_SPACE[2], tuning.SEARCH_SPACE[8])  # position.k1, attitude.k1


def _one_run_at_a_time(gains: Dict[str, float], sims=(1, 2), dt=1e-3, slow_dt=5e-3) -> Dict[Any, Dict[str, Any]]:
    """What an evaluation's entries must be: each run flown alone with ``simulate``, in order, stopping at
    the first that fails."""
    flights = [(n, n, dt) for n in sims] + [(f"{n} @ {1.0 / slow_dt:g} Hz", n, slow_dt) for n in sims]
    limit = tuning.thrust_limit()
    runs: Dict[Any, Dict[str, Any]] = {}
    for key, n, step in flights:
        try:
            r = nnftsmc.simulate(n, dt=step, gains=tuning.paper_gains("nn-nftsmc", tuning.full_gains(gains)), sample_every=10**6)
        except ValueError as e:
            runs[key] = {"status": f"rejected: {e}"}
            break
        peak = float(r.metrics["peak_input"][0])
        runs[key] = {
            "status": r.status if not (r.completed and peak > limit) else "too much thrust",
            "diverged_at": r.diverged_at,
            "divergence": r.divergence,
            "steady": float(r.metrics["steady_state_rms_norm"]),
            "itae": float(sum(r.metrics["itae"])),
            "tv_tau": float(sum(r.metrics["chattering"][1:])),
            "peak_thrust": peak,
        }
        if runs[key]["status"] != "completed":
            break
    return runs


def _count_runs(monkeypatch: pytest.MonkeyPatch) -> List[int]:
    """The runs of each ``simulate_batch`` the evaluations make, as they make them."""
    flown: List[int] = []
    batch = tuning.simulate_batch

    def counting(*args: Any, **kwargs: Any) -> Any:
        result = batch(*args, **kwargs)
        flown.append(len(result))
        return result

    monkeypatch.setattr(tuning, "simulate_batch", counting)
    return flown


def test_a_batch_of_evaluations_is_each_evaluation_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    flown = _count_runs(monkeypatch)
    s = tuning.start_point("defaults")
    sets = [
        s,
        {**s, "position.k1": 64.0 * s["position.k1"]},  # asks too much thrust in sim 2
        {**s, "attitude.k1": 500.0},  # diverges at 200 Hz
        {**s, "position.k1": -1.0},  # rejected by the controller
    ]
    evs = tuning.evaluate_many(sets, sims=(1, 2), threads=2)
    # no run that the evaluations one at a time would not fly: 4 + 2 + 3 + 0 (the rejected set flies nothing)
    assert sum(flown) == 9 and max(flown) == 3
    statuses = []
    for g, ev in zip(sets, evs):
        want = _one_run_at_a_time(g)
        assert list(ev.runs) == list(want) and ev.gains == g
        for key, entry in want.items():
            got = ev.runs[key]
            if entry["status"] == "too much thrust":
                assert got["status"].startswith("asks ")
            else:
                assert got["status"] == entry["status"]
            for field in set(entry) - {"status"}:
                assert got[field] == entry[field], (key, field)
        statuses.append([r["status"].split(":")[0].split(" ")[0] for r in ev.runs.values()])
        assert (ev.cost == tuning.cost(ev.runs)) and (math.isfinite(ev.cost) == ev.completed)
    # the four kinds of outcome were met, each where expected
    assert statuses[0] == ["completed"] * 4
    assert statuses[1][-1] == "asks" and statuses[2][-1] == "diverged" and statuses[3] == ["rejected"]
    assert evs[2].runs[list(evs[2].runs)[-1]]["diverged_at"] > 0.0
    # evaluate is evaluate_many of one, and the thread count changes nothing
    assert tuning.evaluate(sets[2], sims=(1, 2)) == evs[2]
    assert tuning.evaluate_many(sets, sims=(1, 2), threads=1) == evs


def test_the_batched_search_decides_as_one_evaluation_at_a_time() -> None:
    start = {g.key: g.neutral for g in SPACE}
    seen: Dict[str, List[Any]] = {"batched": [], "one": []}
    one = tuning.coordinate_search(
        start, space=SPACE, evaluator=lambda g: tuning.evaluate(g, **FAST),  # type: ignore[arg-type]
        on_evaluation=lambda ev, n: seen["one"].append((n, ev.gains)),
    )
    batched = tuning.coordinate_search(start, space=SPACE, threads=2, on_evaluation=lambda ev, n: seen["batched"].append((n, ev.gains)), **FAST)  # type: ignore[arg-type]
    assert batched == one and seen["batched"] == seen["one"]
    assert batched.history and batched.best.cost < batched.start.cost  # the search moved: its decisions were compared
    assert tuning.coordinate_search(start, space=SPACE, threads=1, **FAST) == one  # type: ignore[arg-type]


def test_a_shared_memo_saves_flights_only(monkeypatch: pytest.MonkeyPatch) -> None:
    flown = _count_runs(monkeypatch)
    start = {g.key: g.neutral for g in SPACE}
    alone = tuning.coordinate_search(start, space=SPACE, **FAST)  # type: ignore[arg-type]
    without = sum(flown)
    memo: Dict[Any, tuning.Evaluation] = {}
    first = tuning.coordinate_search(start, space=SPACE, memo=memo, **FAST)  # type: ignore[arg-type]
    with_memo = sum(flown) - without
    again = tuning.coordinate_search(start, space=SPACE, memo=memo, **FAST)  # type: ignore[arg-type]
    assert first == alone and again == alone and again.evaluations == alone.evaluations
    assert with_memo < without  # the search revisits points of its own
    assert sum(flown) == without + with_memo  # and the second search flew nothing
    # another setting is another key: the 1 kHz evaluation of the same gains is flown
    assert tuning.evaluate(start, sims=(1,), slow_dt=None, memo=memo).runs[1]["steady"] != alone.start.runs[1]["steady"]
    assert sum(flown) == without + with_memo + 1


def test_threads_must_be_a_count() -> None:
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="threads"):
            tuning.evaluate_many([tuning.start_point("defaults")], threads=bad)  # type: ignore[arg-type]
