"""The section *Verdicts on the paper's claims*: the seed's claims against the runs, with the notes that
precede it (shortened or incomplete runs, or why there are no verdicts)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Dict, List, Mapping, Tuple

from .. import scenarios as _scenarios
from .constants import PROPOSED
from .formatting import number, ratio, seconds, times
from .model import Reproduction


#: The paper's claim on sim 3's steady-state error [m], and this project's target.
CLAIM_STEADY, TARGET_STEADY = 1e-3, 5e-4


def section(rep: Reproduction, page: Path) -> str:
    """The notes on the runs, then the verdicts table (when the runs can decide the claims)."""
    table, notes = _verdicts(rep)
    parts = [n + "\n" for n in notes]
    if table:
        parts.append("## Verdicts on the paper's claims\n")
        parts.append(
            "The seed's claims (§4), flown as SPEC.md restores the scenarios: NN-NFTSMC against the seed's baselines "
            "(GFTSMC in sim 1, SOSMC in sims 2 and 3) on the paper plant, every controller on its default gains. A "
            "difference in convergence time under 5 % counts as none; a steady-state error counts as null against "
            "another's when it is at least 10× smaller. Details, figures and the other controllers follow.\n"
        )
        parts.append(table)
    return "\n".join(parts)


def _verdicts(rep: Reproduction) -> Tuple[str, List[str]]:
    """The table of the seed's claims with verdicts and numbers; empty when the runs cannot decide them."""
    o = rep.options
    need = {PROPOSED, "gftsmc", "sosmc"}
    present = {r["controller"] for t in rep.main.values() for r in t}
    if not (set(o.sims) == set(_scenarios.PAPER) and need <= present and o.plant == "paper"):
        return "", ["(No verdicts: they need sims 1–3 on the paper plant with nn-nftsmc, gftsmc and sosmc.)"]
    notes = [] if o.full_length else [
        "**These runs were shortened (`--duration`): the verdicts describe them, not the paper's scenarios.**"]
    if any(r["status"] != "completed" for n in (1, 2, 3) for c in need for r in [rep.row(n, c)] if r):
        notes.append("**Some of the compared runs did not complete: their metrics are `–` and the verdicts that "
                     "need them say so.**")
    out: List[Tuple[str, str, str]] = []

    def r(n: int, c: str) -> Dict[str, Any]:
        row = rep.row(n, c)
        assert row is not None
        return row

    def better(a: float, b: float, margin: float = 0.05) -> str:
        """``a`` against ``b``, lower is better, as a verdict."""
        if not (math.isfinite(a) or math.isfinite(b)) or math.isnan(a) or math.isnan(b):
            return "not decided"
        if math.isinf(b) and math.isfinite(a):
            return "holds"
        if math.isinf(a):
            return "does not hold"
        if b > 0 and (b - a) / b >= margin:
            return "holds"
        if b > 0 and abs(b - a) / b < margin:
            return "no difference"
        return "does not hold"

    nn1, gf = r(1, PROPOSED), r(1, "gftsmc")
    ss_nn, ss_gf = nn1["steady_state_rms_norm"], gf["steady_state_rms_norm"]
    gf_over_nn = ratio(ss_gf, ss_nn)
    verdict = "not decided" if math.isnan(gf_over_nn) else ("holds" if gf_over_nn >= 10 else ("partly" if gf_over_nn > 1 else "does not hold"))
    extra = ""
    if {"pid", "se3"} <= present:
        extra = (f" PID and SE(3), with integral action against the constant disturbance, reach "
                 f"{number(r(1, 'pid')['steady_state_rms_norm'], 2)} and {number(r(1, 'se3')['steady_state_rms_norm'], 2)} m.")
    out.append((
        "Sim 1: NN-NFTSMC holds a null steady error where GFTSMC does not",
        verdict,
        f"steady ‖e‖ {number(ss_nn, 2)} m against GFTSMC's {number(ss_gf, 2)} m ("
        + (f"{number(gf_over_nn, 2)}× smaller" if gf_over_nn >= 1 else f"{number(1 / gf_over_nn, 2)}× larger") + ")"
        + ("; GFTSMC's is not zero, but both are below a millimetre." if max(ss_nn, ss_gf) < 1e-3 else ".") + extra,
    ))
    st_nn, st_gf = nn1["convergence_time"], gf["convergence_time"]
    out.append((
        "Sim 1: NN-NFTSMC responds faster and takes less time to drive the errors to zero than GFTSMC",
        better(st_nn, st_gf),
        f"mean settling over the six steps {seconds(st_nn)} against {seconds(st_gf)} (take-off {seconds(nn1['takeoff_settling'])} "
        f"against {seconds(gf['takeoff_settling'])}); the shared set-point smoother alone takes {seconds(nn1['smoother_settling'])} "
        f"of it; IAE Σ "
        f"{number(nn1['iae_sum'])} against {number(gf['iae_sum'])} m s; RMSE ‖e‖ {number(nn1['rmse_norm'])} against "
        f"{number(gf['rmse_norm'])} m.",
    ))
    o_nn, o_gf = nn1["overshoot_report_percent"], gf["overshoot_report_percent"]
    out.append((
        "Sim 1: NN-NFTSMC holds the states on their references without oscillation",
        "holds" if o_nn <= o_gf else "does not hold",
        f"largest overshoot of a set-point step {number(o_nn, 2)} % (on {_worst_axis(nn1)}) against GFTSMC's "
        f"{number(o_gf, 2)} % (on {_worst_axis(gf)}).",
    ))
    for n in (2, 3):
        nn, so = r(n, PROPOSED), r(n, "sosmc")
        b_rmse = nn["rmse_norm"] < so["rmse_norm"]
        b_ss = nn["steady_state_rms_norm"] < so["steady_state_rms_norm"]
        out.append((
            f"Sim {n}: better tracking than SOSMC",
            "holds" if b_rmse and b_ss else ("partly" if b_rmse or b_ss else "does not hold"),
            f"RMSE ‖e‖ {number(nn['rmse_norm'])} against {number(so['rmse_norm'])} m, ITAE Σ {number(nn['itae_sum'])} against "
            f"{number(so['itae_sum'])} m s², steady ‖e‖ {number(nn['steady_state_rms_norm'], 2)} against "
            f"{number(so['steady_state_rms_norm'], 2)} m ({times(so['steady_state_rms_norm'], nn['steady_state_rms_norm'])} smaller).",
        ))
        out.append((
            f"Sim {n}: faster convergence than SOSMC",
            better(nn["convergence_time"], so["convergence_time"]),
            f"time until ‖e‖ stays within 2 % of ‖e(0)‖: {seconds(nn['convergence_time'])} against "
            f"{seconds(so['convergence_time'])}.",
        ))
        o_nn, o_so = nn["overshoot_report_percent"], so["overshoot_report_percent"]
        out.append((
            f"Sim {n}: lower oscillation and overshoot than SOSMC",
            "holds" if o_nn < o_so and nn["steady_state_rms_norm"] < so["steady_state_rms_norm"] else "does not hold",
            f"overshoot of the initial convergence {number(o_nn, 2)} % against {number(o_so, 2)} %; the steady-state error "
            f"oscillates with {number(nn['steady_state_rms_norm'], 2)} against {number(so['steady_state_rms_norm'], 2)} m RMS "
            "(the inputs' chattering is the next row).",
        ))
        t_nn, t_so, u_nn, u_so = nn["chattering_tau"], so["chattering_tau"], nn["chattering_U"], so["chattering_U"]
        less = t_nn < t_so and u_nn < u_so
        out.append((
            f"Sim {n}: less chattering than SOSMC",
            "holds" if less else ("partly" if (t_nn < t_so or u_nn < u_so) else "does not hold"),
            f"total variation of the torques {number(t_nn)} against {number(t_so)} N m/s ({times(t_nn, t_so)}), of the thrust "
            f"{number(u_nn)} against {number(u_so)} N/s ({times(u_nn, u_so)}); share of torque power above 5 Hz in the steady "
            f"state {number(nn['high_frequency_share_tau'], 2)} against {number(so['high_frequency_share_tau'], 2)}. "
            + ("NN-NFTSMC's input is the smoother." if less else "NN-NFTSMC's `sign(s)` switching chatters more than "
               "SOSMC's super-twisting law, whose input is continuous by design."),
        ))
    ss3 = r(3, PROPOSED)["steady_state_rms_norm"]
    s3 = _scenarios.paper(3)
    out.append((
        "Sim 3: after convergence the position error is of the order of 1e-3 m",
        "holds" if ss3 <= CLAIM_STEADY else "does not hold",
        f"steady ‖e‖ over {s3.duration - s3.steady_state_window:g}–{s3.duration:g} s: {number(ss3, 2)} m, "
        + ("below the claimed 1e-3 m" if ss3 <= CLAIM_STEADY else "above the claimed 1e-3 m")
        + ("; the project's target of 5e-4 m is met." if ss3 <= TARGET_STEADY else "; the project's target of 5e-4 m is missed."),
    ))
    lines = ["| claim (seed §4) | verdict | numbers |", "|---|---|---|"]
    lines += [f"| {claim} | **{verdict}** | {numbers} |" for claim, verdict, numbers in out]
    return "\n".join(lines) + "\n", notes


def _worst_axis(row: Mapping[str, Any]) -> str:
    """The axis of the largest set-point overshoot of a run."""
    values = {a: row.get(f"overshoot_{a}", math.nan) for a in "xyz"}
    values = {a: v for a, v in values.items() if not math.isnan(v)}
    return max(values, key=lambda a: values[a]) if values else "–"
