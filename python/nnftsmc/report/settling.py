"""How fast a run converges (the report's *settling* and *overshoot* columns): :func:`breakpoints` of a
scenario's reference and :func:`convergence` of a run, after each set-point step or from the start."""

from __future__ import annotations

import math
from typing import Any, Dict, List

import numpy as np

from .. import scenarios as _scenarios
from ..simulation import SimulationResult


#: Settling and convergence bands as a fraction of the step (SPEC §5's 2 % band).
SETTLING_FRACTION = 0.02


def breakpoints(scenario: "_scenarios.Scenario", duration: float) -> List[float]:
    """Times in ``(0, duration)`` where some reference signal changes segment (a step, or a jump in a
    derivative), sorted."""
    tr = scenario.trajectory
    starts = {seg.start for sig in (tr.x, tr.y, tr.z, tr.yaw) for seg in sig if 0.0 < seg.start < duration}
    return sorted(starts)


def convergence(r: SimulationResult) -> Dict[str, Any]:
    """How fast ``r`` converges, from its recorded samples (every step must be recorded).

    - Set-point scenarios: after each set-point change at ``t_k`` (and the start), the time until ``‖e‖``
      stays within ``2 %`` of the step's size ``‖Δp_k‖`` until the next change (``steps``: ``(t_k, band,
      settling)``; ``inf`` if it never does). ``settling`` is their mean, ``takeoff`` the first one, ``smoother``
      the mean of the same measure for the smoothed set-point the controller is given (what the shared
      set-point smoother alone takes).
    - Other scenarios: the same for the start alone, with the band ``2 % ‖e(0)‖``, until the reference's first
      segment change (``settling``); and the ``overshoot`` of that initial convergence, the largest excursion
      of an axis error past zero against its initial sign, as a fraction of its initial value (largest axis
      with ``|e_i(0)| > 1 mm``).

    ``nan`` everywhere for a run that did not complete or was not recorded at every step."""
    out: Dict[str, Any] = {"settling": math.nan, "takeoff": math.nan, "smoother": math.nan, "overshoot_initial": math.nan, "steps": []}
    if not r.completed or r.sample_every != 1 or len(r.t) < 2:
        return out
    t, e_vec = r.t, r.position_error
    e = np.linalg.norm(e_vec, axis=1)
    end = float(t[-1]) + r.dt
    cuts = [0.0] + breakpoints(r.scenario, end) + [end]

    def settle(t0: float, t1: float, band: float, err: np.ndarray = e) -> float:
        m = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
        idx = np.flatnonzero(m)
        if not len(idx):
            return math.nan
        above = np.flatnonzero(err[idx] > band)
        if not len(above):
            return 0.0
        if above[-1] == len(idx) - 1:
            return math.inf
        return float(t[idx[above[-1]]] + r.dt - t0)

    if r.scenario.setpoint:
        previous = np.asarray(r.scenario.initial.position, dtype=float)
        lag = np.linalg.norm(r.controller_position_ref - r.position_ref, axis=1)
        smoother = []
        steps = []
        for t0, t1 in zip(cuts, cuts[1:]):
            k = int(np.searchsorted(t, t0 - 1e-9))
            target = r.position_ref[k]
            size = float(np.linalg.norm(target - previous))
            previous = target
            if size < 1e-9:
                continue
            band = SETTLING_FRACTION * size
            steps.append((t0, band, settle(t0, t1, band)))
            smoother.append(settle(t0, t1, band, lag))
        out["steps"] = steps
        if steps:
            out["takeoff"] = steps[0][2]
            out["settling"] = float(np.mean([s for _, _, s in steps]))
            out["smoother"] = float(np.mean(smoother))
        return out
    band = SETTLING_FRACTION * float(e[0])
    out["steps"] = [(0.0, band, settle(0.0, cuts[1], band))]
    out["settling"] = out["steps"][0][2]
    m = t < cuts[1] - 1e-9
    worst = 0.0
    for axis in range(3):
        e0 = float(e_vec[0, axis])
        if abs(e0) > 1e-3:
            beyond = -np.sign(e0) * e_vec[m, axis]
            worst = max(worst, float(beyond.max(initial=0.0)) / abs(e0))
    out["overshoot_initial"] = worst
    return out
