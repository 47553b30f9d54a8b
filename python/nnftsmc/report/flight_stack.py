"""The PID and SE(3) part of the *extras* section (:mod:`.extras`): their table against NN-NFTSMC and what it
shows against the sliding-mode laws."""

from __future__ import annotations

import math
from typing import List

from .constants import PROPOSED
from .formatting import number, times
from .model import Reproduction


SLIDING = ("nn-nftsmc", "nftsmc", "gftsmc", "sosmc")


def paragraphs(rep: Reproduction) -> List[str]:
    """PID and SE(3) against NN-NFTSMC per simulation, and what their rows show."""
    parts = []
    cells = []
    for n in rep.main:
        p, s, b = rep.row(n, "pid"), rep.row(n, "se3"), rep.row(n, PROPOSED)
        if p and s and b:
            cells.append(
                f"| {n} | {number(p['steady_state_rms_norm'], 2)} / {number(s['steady_state_rms_norm'], 2)} / "
                f"{number(b['steady_state_rms_norm'], 2)} | {number(p['rmse_norm'])} / {number(s['rmse_norm'])} / {number(b['rmse_norm'])} | "
                f"{number(p['chattering_tau'])} / {number(s['chattering_tau'])} / {number(b['chattering_tau'])} |"
            )
    parts.append(
        "**PID and SE(3)**, the references a practitioner would fly, tuned by the same rule as the other "
        "baselines (PID / SE(3) / NN-NFTSMC):\n"
    )
    parts.append("| sim | steady ‖e‖ [m] | RMSE ‖e‖ [m] | TV τ [N m/s] |\n|---|--:|--:|--:|\n" + "\n".join(cells) + "\n")
    parts.append(_flight_stack_findings(rep) + "\n")
    return parts


def _flight_stack_findings(rep: Reproduction) -> str:
    """What the PID and SE(3) rows show against the sliding-mode laws, stated only as far as the numbers say."""
    stack = ("pid", "se3")
    out = []

    def get(n: int, c: str, k: str) -> float:
        row = rep.row(n, c)
        return row[k] if row else math.nan

    sliding = [c for c in SLIDING if any(rep.row(n, c) for n in rep.main)]
    if 1 in rep.main and sliding:
        worst_stack = max(get(1, c, "steady_state_rms_norm") for c in stack)
        best_sliding = min(get(1, c, "steady_state_rms_norm") for c in sliding)
        if worst_stack < best_sliding:
            out.append(f"In sim 1 their integral action removes the constant disturbance: steady ‖e‖ at most "
                       f"{number(worst_stack, 2)} m, {times(best_sliding, worst_stack)} below the best sliding-mode law's "
                       f"{number(best_sliding, 2)} m.")
    smooth = [n for n in rep.main if max(get(n, c, "chattering_tau") for c in stack) < min(get(n, c, "chattering_tau") for c in sliding)]
    if smooth:
        out.append("Their torques are the smoothest of all in sim" + ("s " if len(smooth) > 1 else " ")
                   + ", ".join(map(str, smooth)) + ".")
    for n in (2, 3):
        if n in rep.main:
            nn = get(n, PROPOSED, "steady_state_rms_norm")
            st = min(get(n, c, "steady_state_rms_norm") for c in stack)
            if st > nn:
                out.append(f"Against the time-varying disturbance of sim {n} their steady error (≥ {number(st, 2)} m) is "
                           f"{times(st, nn)} NN-NFTSMC's: a linear loop of their bandwidth cannot follow it, where "
                           "NN-NFTSMC's observer estimates it.")
    lower = [n for n in rep.main if max(get(n, c, "rmse_norm") for c in stack) < get(n, PROPOSED, "rmse_norm")]
    if lower:
        out.append("Their RMSE, which the transients dominate, is below NN-NFTSMC's in sim" + ("s " if len(lower) > 1 else " ")
                   + ", ".join(map(str, lower)) + ".")
    return " ".join(out)
