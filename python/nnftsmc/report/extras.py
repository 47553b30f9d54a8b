"""The section *The ablation, the extra baselines, and what the network adds*: the known-bound NFTSMC against
NN-NFTSMC, the flight-stack references (:mod:`.flight_stack`), and NN-NFTSMC with its network switched off."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, List, Mapping, Tuple

from .. import _nnftsmc
from . import flight_stack
from .constants import PROPOSED
from .formatting import number
from .model import Reproduction


def section(rep: Reproduction, page: Path) -> str:
    """What the ablation and the extra baselines show, and the network's contribution."""
    present = {r["controller"] for t in rep.main.values() for r in t}
    parts = ["## The ablation, the extra baselines, and what the network adds\n"]
    if {"nftsmc", PROPOSED} <= present:
        parts.append(_known_bound(rep))
    if {"pid", "se3", PROPOSED} <= present:
        parts.extend(flight_stack.paragraphs(rep))
    if rep.ablation:
        parts.extend(_network(rep))
    return "\n".join(parts)


def _known_bound(rep: Reproduction) -> str:
    """NFTSMC, the known-bound ablation (eq. 21), against NN-NFTSMC."""
    cells, worse = [], 0
    for n in rep.main:
        a, b = rep.row(n, "nftsmc"), rep.row(n, PROPOSED)
        if a and b:
            worse += a["steady_state_rms_norm"] > b["steady_state_rms_norm"] and a["chattering_tau"] > b["chattering_tau"]
            cells.append(
                f"sim {n}: steady ‖e‖ {number(a['steady_state_rms_norm'], 2)} against {number(b['steady_state_rms_norm'], 2)} m, "
                f"torque TV {number(a['chattering_tau'])} against {number(b['chattering_tau'])} N m/s"
            )
    return (
        "**Known-bound NFTSMC (eq. 21), the paper's own ablation**: the same surfaces and `K1`, no observer, no "
        "network, a fixed switching gain `K2` above the scenarios' uncertainty bound. NFTSMC against NN-NFTSMC: "
        + "; ".join(cells) + ". "
        + (f"In {worse} of {len(cells)} simulations the fixed gain that covers the bound leaves both a larger "
           "steady error and far more chattering." if worse else "The fixed gain does not do worse here.")
        + _eta_note(rep) + "\n"
    )


def _network(rep: Reproduction) -> List[str]:
    """NN-NFTSMC with the network's learning switched off (``rep.ablation``) against its defaults."""
    parts = []
    bw_pos, bw_att = _bandwidths(_nnftsmc.default_gains(PROPOSED) | dict(rep.options.gains.get(PROPOSED, {})))
    cells, worst3 = [], math.nan
    for n, a in rep.ablation.items():
        d = {k: (a[k] - a[f"base_{k}"]) / a[f"base_{k}"] for k in ("rmse_norm", "steady_state_rms_norm", "chattering_tau")}
        if n == 3:
            worst3 = max(abs(d["rmse_norm"]), abs(d["steady_state_rms_norm"]))
        cells.append(
            f"| {n} | {a['status']} | {number(a['base_rmse_norm'])} → {number(a['rmse_norm'])} ({100 * d['rmse_norm']:+.2f} %) | "
            f"{number(a['base_steady_state_rms_norm'], 3)} → {number(a['steady_state_rms_norm'], 3)} "
            f"({100 * d['steady_state_rms_norm']:+.2f} %) | {number(a['base_chattering_tau'])} → {number(a['chattering_tau'])} "
            f"({100 * d['chattering_tau']:+.2f} %) |"
        )
    parts.append(
        "**The network's contribution.** NN-NFTSMC with the RBF learning rate `Γ = 0` in both loops (the weights "
        "stay zero, so `D̂ = 0`; everything else unchanged), against its defaults:\n"
    )
    parts.append("| sim | status | RMSE ‖e‖ [m] | steady ‖e‖ [m] | TV τ [N m/s] |\n|---|---|--:|--:|--:|\n" + "\n".join(cells) + "\n")
    if not math.isnan(worst3):
        parts.append(
            f"In sim 3, switching the network off changes the RMSE and the steady-state error by at most "
            f"{100 * worst3:.2f} % ({'under' if worst3 < 0.05 else 'over'} 5 %). "
            + ("The network's contribution is small: the TANH-NTD observer, which estimates the same lumped "
               f"uncertainty with a bandwidth of ≈ {bw_pos:.0f} rad/s (position) and {bw_att:.0f} rad/s (attitude), "
               "does nearly all the work and leaves the slowly adapting network little to learn."
               if worst3 < 0.05 else "The network contributes measurably here.") + "\n"
        )
    return parts


def _eta_note(rep: Reproduction) -> str:
    """NN-NFTSMC's adapted switching gains at the end of each simulation against NFTSMC's fixed ``K2``."""
    k2 = _nnftsmc.default_gains("nftsmc")
    k2 = {**k2, **dict(rep.options.gains.get("nftsmc", {}))}
    ends = []
    for n in rep.main:
        row = rep.row(n, PROPOSED)
        if row and not math.isnan(row.get("final_eta_position", math.nan)):
            ends.append(f"{number(row['final_eta_position'])} m/s² and {number(row['final_eta_attitude'])} rad/s² (sim {n})")
    if not ends:
        return ""
    first = lambda v: v[0] if isinstance(v, list) else v  # noqa: E731
    return (" In NN-NFTSMC the observer's estimate, not the switching term, rejects the uncertainty: its adaptive "
            "switching gains end at " + ", ".join(ends) + f", against NFTSMC's fixed `K2` = {number(first(k2['position.k2']))} "
            f"m/s² and {number(first(k2['attitude.k2']))} rad/s².")


def _bandwidths(gains: Mapping[str, Any]) -> Tuple[float, float]:
    """Linearised bandwidths ``R √(a1 b1)`` [rad/s] of the position and attitude observers of ``gains``."""
    def bw(loop: str) -> float:
        return float(gains[f"{loop}.observer.r"]) * math.sqrt(float(gains[f"{loop}.observer.a1"]) * float(gains[f"{loop}.observer.b1"]))
    return bw("position"), bw("attitude")
