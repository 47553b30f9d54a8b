"""Flying the study: one flight (:func:`fly`), its record (:func:`assess_flight`), many in parallel
(:func:`fly_all`) with a progress line (:class:`Progress`)."""

from __future__ import annotations

import concurrent.futures
import math
import multiprocessing
import sys
import time
import warnings
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence

import numpy as np

from .matrix import DURATION, TRANSIENT, VEHICLES, COMPLETION_BOUND, build_environment, canonical_controller
from .matrix import make_controller


#: A study flight ends as ``LOST`` once ‖x − x_d‖ exceeds this [m] (ten times the completion bound: it cannot
#: complete any more, and a vehicle tumbling away can make RotorPy's adaptive integrator crawl).
LOST_BOUND = 10 * COMPLETION_BOUND


class FlightLost(Exception):
    """Raised by :class:`_LastTime` when a study flight's error exceeds :data:`LOST_BOUND`."""


class _LastTime:
    """Passes RotorPy's calls through and keeps the last time, so a flight that raises knows when it did; with
    ``lost_bound``, raises :class:`FlightLost` once the position error exceeds it."""

    def __init__(self, controller: Any, lost_bound: Optional[float] = None) -> None:
        self.controller = controller
        self.t = 0.0
        self.lost_bound = lost_bound

    def update(self, t: float, state: Any, flat_output: Any) -> Dict[str, Any]:
        self.t = float(t)
        if self.lost_bound is not None:
            error = float(np.linalg.norm(np.asarray(state["x"]) - np.asarray(flat_output["x"])))
            if not error <= self.lost_bound:
                raise FlightLost(f"position error {error:.3g} m > {self.lost_bound:g} m")
        return self.controller.update(t, state, flat_output)


def assess_flight(
    time_s: np.ndarray, state: Mapping[str, np.ndarray], reference: np.ndarray, exit_name: str
) -> Dict[str, Any]:
    """The study's record of a flown trajectory: ``time_s`` (N,), RotorPy's state history (``x``, ``v``, ``q``,
    ``w``), the reference positions (N, 3) and RotorPy's exit status name.

    ``rms_after`` and ``max_after`` [m] are those of ``‖x − x_d‖`` over the samples at t ≥ ``TRANSIENT`` (None
    when there are none); ``finite`` whether every state is finite; ``completes`` when the only exit is the
    time-out, every state is finite and the error stays below ``COMPLETION_BOUND`` after the transient.
    """
    finite = all(bool(np.all(np.isfinite(state[k]))) for k in ("x", "v", "q", "w") if k in state)
    error = np.linalg.norm(np.asarray(state["x"], dtype=float) - np.asarray(reference, dtype=float), axis=1)
    after = error[np.asarray(time_s) >= TRANSIENT - 1e-9]
    measured = after.size > 0 and bool(np.all(np.isfinite(after)))
    rms_after = float(math.sqrt(np.mean(after**2))) if measured else None
    max_after = float(np.max(after)) if measured else None
    return {
        "exit": exit_name,
        "finite": finite,
        "end_time": float(time_s[-1]),
        "steps": int(len(time_s) - 1),
        "rms_after": rms_after,
        "max_after": max_after,
        "max_error": float(np.max(error)) if np.all(np.isfinite(error)) else None,
        "completes": bool(
            exit_name == "TIMEOUT" and finite and max_after is not None and max_after < COMPLETION_BOUND
        ),
    }


def fly(
    vehicle: str,
    trajectory: str,
    wind: str,
    rate: int,
    controller: str,
    duration: float = DURATION,
    *,
    sensing: Optional[str] = None,
    design: Optional[str] = None,
) -> dict:
    """One flight, as a JSON-ready dict: the flight's names, :func:`assess_flight`'s record, ``wall_time`` and
    ``cpu_time`` [s], ``error`` (the exception a failed step raised, else None) and ``warnings`` (the distinct
    warning messages raised during the flight, which do not stop it).

    ``sensing`` (a name of :func:`matrix.parse_sensing`) is the state estimate the controller is given and
    ``design`` the one our laws' flight rule designs for (see :func:`matrix.make_controller`); without
    ``sensing`` the flight is issue 11's (a perfect state, and no ``sensing`` key in the record), our laws
    designed for the perfect state they fly (``sensing="perfect"``: the adapter's default designs for an EKF).

    A step that raises (RotorPy's integrator refuses a non-finite state; ``SE3Control`` cannot orient a
    non-finite force) ends the flight with the exit ``ERROR`` at the time of the last control update; a study
    flight (``sensing`` given) whose error exceeds :data:`LOST_BOUND` ends with the exit ``LOST``.
    """
    if not duration > TRANSIENT:
        raise ValueError(f"duration: must exceed the {TRANSIENT} s transient, got {duration}")
    record: Dict[str, Any] = {
        "vehicle": vehicle,
        "trajectory": trajectory,
        "wind": wind,
        "rate": int(rate),
        "controller": canonical_controller(controller),
        "duration": float(duration),
    }
    if sensing is not None:
        record["sensing"] = sensing
    if design is not None:
        record["design"] = design
    wall0, cpu0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings(record=True) as caught:
        # the same flight whatever the caller's filters (pytest turns warnings into errors): record, don't raise
        warnings.simplefilter("always")
        quad_params = VEHICLES[vehicle].quad_params
        timed = _LastTime(make_controller(controller, quad_params, sensing or "perfect",
                                          "perfect" if sensing is None and design is None else design, rate),
                          None if sensing is None else LOST_BOUND)
        env = build_environment(vehicle, trajectory, wind, rate, timed)
        try:
            result = env.run(t_final=duration, terminate=False)
        except Exception as e:  # noqa: BLE001 - any failure of a step is the flight's outcome
            record.update(
                {
                    "exit": "LOST" if isinstance(e, FlightLost) else "ERROR",
                    "finite": None,  # unknown: RotorPy returns no history when a step raises
                    "end_time": timed.t,
                    "steps": None,
                    "rms_after": None,
                    "max_after": None,
                    "max_error": None,
                    "completes": False,
                    "error": f"{type(e).__name__}: {e}",
                }
            )
        else:
            record.update(assess_flight(result["time"], result["state"], result["flat"]["x"], result["exit"].name))
            record["error"] = None
    record["wall_time"] = time.perf_counter() - wall0
    record["cpu_time"] = time.process_time() - cpu0
    record["warnings"] = sorted({f"{w.category.__name__}: {w.message}" for w in caught})[:5]
    return record


def fly_task(task: Sequence[Any]) -> dict:
    """:func:`fly` of a task: issue 11's ``(vehicle, trajectory, wind, rate, controller, duration)`` or the
    study's ``(vehicle, trajectory, wind, sensing, rate, controller, duration, design)``."""
    if len(task) == 6:
        return fly(*task)
    v, t, w, s, r, c, d, design = task
    return fly(v, t, w, r, c, d, sensing=s, design=design)


def _indexed_flight(item):
    return item[0], fly_task(item[1])


def _cost(task: Sequence[Any]) -> float:
    """A flight's relative cost, for the order: its rate."""
    return float(task[3] if len(task) == 6 else task[4])


def fly_all(tasks: Sequence[Sequence[Any]], jobs: int, progress: Callable[[int], None], *,
            in_order: bool = False, journal: Optional[Callable[[dict], None]] = None,
            deadline: Optional[float] = None) -> List[dict]:
    """Every flight of ``tasks`` (:func:`fly_task`'s), on ``jobs`` processes; ``progress(done)`` and
    ``journal(record)`` after each. Results in task order. Flown longest first (the highest rate), unless
    ``in_order``: then in the given order, so that a run stopped early has flown its first tasks. With
    ``deadline`` (a ``time.perf_counter()`` value) no flight starts after it; the flights not flown are ``{}``.

    The pool is ``concurrent.futures.ProcessPoolExecutor`` (multiprocessing underneath) rather than
    ``multiprocessing.Pool``: a worker that dies (a crash in a compiled extension) breaks it with an error
    instead of leaving ``Pool.imap`` waiting forever for the lost flight.
    """
    # the longest flights first, so that the pool does not end waiting on one
    items = list(enumerate(tasks)) if in_order else sorted(enumerate(tasks), key=lambda item: -_cost(item[1]))
    results: List[dict] = [{}] * len(tasks)
    if jobs == 1:
        for done, item in enumerate(items, 1):
            if deadline is not None and time.perf_counter() > deadline:
                break
            i, results[i] = _indexed_flight(item)
            if journal is not None:
                journal(results[i])
            progress(done)
        return results
    with concurrent.futures.ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context()) as pool:
        futures = [pool.submit(_indexed_flight, item) for item in items]
        for done, future in enumerate(concurrent.futures.as_completed(futures), 1):
            if future.cancelled():
                continue
            i, results[i] = future.result()
            if journal is not None:
                journal(results[i])
            progress(done)
            if deadline is not None and time.perf_counter() > deadline:
                for f in futures:
                    f.cancel()
    return results


class Progress:
    """``flights done / total, elapsed`` (and, for the study, the time left at the pace so far) on stderr: one
    line rewritten on a terminal, a line per flight otherwise."""

    def __init__(self, total: int, *, eta: bool = False) -> None:
        self.total = total
        self.start = time.perf_counter()
        self.tty = sys.stderr.isatty()
        self.eta = eta

    def __call__(self, done: int) -> None:
        elapsed = time.perf_counter() - self.start
        line = f"flights {done}/{self.total}, {elapsed:.0f} s elapsed"
        if self.eta and done:
            line += f", ~{elapsed / done * (self.total - done):.0f} s left"
        sys.stderr.write(("\r" + line + ("\n" if done == self.total else "")) if self.tty else line + "\n")
        sys.stderr.flush()
