"""The section *A law that does not chatter: `nn-nftsmc-st`*: the continuous NN-NFTSMC
(``nnftsmc_core::nn_nftsmc_st``) beside the paper's ``sign(s)`` law and SOSMC on the paper plant — chattering,
steady error, the torque peaks at the reference's segment changes, what each of its three parts does, and the
lower loop rates. :func:`fly` makes its runs (called by :func:`.run.reproduce`), :func:`section` renders them.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable, Dict, Optional

import numpy as np

from .. import scenarios as _scenarios
from ..simulation import paper_gains, simulate
from .constants import PROPOSED
from .formatting import number
from .model import Options, Reproduction
from .settling import breakpoints

VARIANT = "nn-nftsmc-st"
COMPARED = (PROPOSED, VARIANT, "sosmc")
#: The variant with one of its parts taken out (label → gains over its defaults).
ABLATIONS: Dict[str, Dict[str, Any]] = {
    "without the reference smoothing": {"reference_smoothing": 0.0},
    "with the paper's γ2 = 5/3": {"position.gamma2": 5.0 / 3.0, "attitude.gamma2": 5.0 / 3.0},
    "boundary layer tanh(s/ε) instead of super-twisting": {"position.twisting_rate": 0.0, "attitude.twisting_rate": 0.0},
}
#: Lower loop rates flown by the three laws (sims 2 and 3).
RATES = (200, 100)
#: The window after a segment change in which the torque peak is taken [s].
WINDOW = (-0.05, 1.0)


def _metrics(r: Any) -> Dict[str, Any]:
    m = r.metrics
    out = {
        "status": r.status,
        "tv_tau": float(sum(m["chattering"][1:])),
        "tv_u": float(m["chattering"][0]),
        "steady": float(m["steady_state_rms_norm"]),
        "rmse": float(m["rmse_norm"]),
    }
    if r.completed:
        t, tau = r.t, np.abs(np.asarray(r.torque)).max(axis=1)
        joints = breakpoints(r.scenario, float(t[-1]))
        peaks = [float(tau[(t > j + WINDOW[0]) & (t < j + WINDOW[1])].max()) for j in joints]
        out["joint_peak"] = max(peaks) if peaks else math.nan
        out["joints"] = len(joints)
    return out


def fly(opt: "Options", params: Any, tick: Callable[[str], None]) -> Dict[str, Any]:
    """The section's runs: sims 1–3 with the three laws (every sample kept, for the segment-change peaks), the
    variant's ablations in sims 2–3, and the three laws at the lower rates in sims 2–3."""
    out: Dict[str, Any] = {"main": {}, "ablation": {}, "rates": {}}
    sims = [n for n in opt.sims]
    for n in sims:
        sc = _scenarios.paper(n)
        for name in COMPARED:
            r = simulate(sc, name, "paper", opt.dt, params=params, gains=paper_gains(name, opt.gains.get(name)), duration=opt.duration_of(sc))
            out["main"][(n, name)] = _metrics(r)
            tick(f"paper sim {n} {name} (continuous-law section)")
    for n in [n for n in sims if n in (2, 3)]:
        sc = _scenarios.paper(n)
        for label, g in ABLATIONS.items():
            r = simulate(sc, VARIANT, "paper", opt.dt, params=params, gains=paper_gains(VARIANT, g), duration=opt.duration_of(sc), sample_every=1)
            out["ablation"][(n, label)] = _metrics(r)
            tick(f"paper sim {n} {VARIANT} {label}")
        for rate in RATES:
            for name in COMPARED:
                r = simulate(sc, name, "paper", 1.0 / rate, params=params, gains=paper_gains(name, opt.gains.get(name)), duration=opt.duration_of(sc))
                out["rates"][(n, rate, name)] = _metrics(r)
                tick(f"paper sim {n} {name} at {rate} Hz")
    return out


def runs(sims: Any) -> int:
    """How many runs (progress ticks) :func:`fly` makes for ``sims``."""
    later = len([n for n in sims if n in (2, 3)])
    return len(list(sims)) * len(COMPARED) + later * (len(ABLATIONS) + len(RATES) * len(COMPARED))


def _cell(m: Optional[Dict[str, Any]], key: str, digits: int = 3) -> str:
    if m is None:
        return "–"
    if m["status"] != "completed":
        return "diverged"
    return number(m.get(key, math.nan), digits)


def section(rep: "Reproduction", page: Path) -> str:
    """The variant's numbers beside the paper's law and SOSMC, and the verdict on the issue's target."""
    c = rep.continuous
    if not c:
        return ""
    main = c["main"]
    sims = sorted({n for n, _ in main})
    parts = [
        f"## A law that does not chatter: `{VARIANT}`\n",
        "The paper's `sign(s)` law keeps its place in the reproduction and its verdict above. Beside it, "
        f"`{VARIANT}` (`nnftsmc_core::nn_nftsmc_st`, listed by `nnftsmc.controllers()`) is NN-NFTSMC with its "
        "discontinuities taken out — network, observer, adaptive `η̂`, surfaces and cascade otherwise the same:\n",
        "1. **super-twisting reaching term** `η̂ sig^½(s/ε) + w`, `ẇ = ω η̂ sign(s)` in place of `η̂ sign(s)` "
        "(Levant 1993; Moreno & Osorio 2012 for its Lyapunov analysis; gains scaled by the adaptive `η̂` as in the "
        "adaptive super-twisting of Shtessel, Taleb & Plestan 2012), `ω = 2 /s`, `ε = 0.01`, `w` frozen while "
        "the actuators saturate. Recorded: in the NFTSM's `ṡ` the input enters through `βγ2|ė|^(γ2−1)`, which "
        "vanishes at `ė = 0`, so the super-twisting's finite-time proof does not carry over as it stands; what "
        "follows is measured, not proven;",
        "2. **`γ2 = 1.2`** (the paper's 5/3): the equivalent control's `sig^(2−γ2)(ė)` has an unbounded slope at "
        "`ė = 0`, and at 1 kHz the exponent 1/3 sustains a period-two oscillation of the command whatever the "
        "switching term (the variant with `γ2 = 5/3` in the ablation table below);",
        "3. **reference smoothing**: each jump of the position or yaw reference or of their rates (sim 2's circle "
        "starts with a 0.3 m step of `x_d`; sim 3 has kinks at every segment) is absorbed into an offset that "
        "decays as a critically damped third-order system with pole `p = ω_p/2`, half the position loop's "
        "bandwidth `ω_p = √(K1 γ2)`; the loops see a reference whose position, rate and acceleration are "
        "continuous, and a smooth reference unchanged. Metrics are still taken against the raw reference.\n",
    ]
    rows = []
    for n in sims:
        for name in COMPARED:
            m = main.get((n, name))
            rows.append(
                f"| {n} | `{name}` | {_cell(m, 'tv_tau')} | {_cell(m, 'tv_u')} | {_cell(m, 'steady', 2)} | "
                f"{_cell(m, 'rmse')} | {_cell(m, 'joint_peak')} |"
            )
    parts.append(
        "Paper plant, 1 kHz, the paper's gains for the two others (every number from this run):\n\n"
        "| sim | law | TV τ [N m/s] | TV U [N/s] | steady ‖e‖ [m] | RMSE ‖e‖ [m] | peak ‖τ‖∞ after a segment change [N m] |\n"
        "|---|---|--:|--:|--:|--:|--:|\n" + "\n".join(rows) + "\n"
    )
    parts.append(
        f"*Peak after a segment change*: the largest torque component within {WINDOW[0]:+g} … +{WINDOW[1]:g} s of "
        "any time the reference changes segment.\n"
    )
    verdicts = []
    for n in [n for n in sims if n in (2, 3)]:
        st, so, nn = main.get((n, VARIANT)), main.get((n, "sosmc")), main.get((n, PROPOSED))
        if not (st and so and st["status"] == so["status"] == "completed"):
            continue
        tv_ok = st["tv_tau"] <= so["tv_tau"]
        ss_ok = st["steady"] * 10.0 <= so["steady"]
        verdicts.append(
            f"sim {n}: torque TV {number(st['tv_tau'])} against SOSMC's {number(so['tv_tau'])} N m/s "
            f"({'met' if tv_ok else 'missed'}), steady error {number(st['steady'], 2)} m, "
            f"{number(so['steady'] / st['steady'], 3)}× below SOSMC's ({'met' if ss_ok else 'missed'}); "
            + (f"the paper's law: {number(nn['tv_tau'])} N m/s and {number(nn['steady'], 2)} m" if nn and nn["status"] == "completed" else "")
        )
    if verdicts:
        parts.append(
            "**Target** (issue 12: in sims 2 and 3 torque TV at or below SOSMC's, steady-state error at least 10× "
            "below SOSMC's): " + "; ".join(verdicts) + ". The price is the transient: the smoothed reference "
            "reaches the loops later than the raw one, so the whole-run RMSE against the raw reference is larger "
            "than the paper's law's (table).\n"
        )
    if c["ablation"]:
        rows = []
        for n in sorted({n for n, _ in c["ablation"]}):
            full = main.get((n, VARIANT))
            rows.append(f"| {n} | all three | {_cell(full, 'tv_tau')} | {_cell(full, 'steady', 2)} | {_cell(full, 'joint_peak')} |")
            for label in ABLATIONS:
                m = c["ablation"].get((n, label))
                rows.append(f"| {n} | {label} | {_cell(m, 'tv_tau')} | {_cell(m, 'steady', 2)} | {_cell(m, 'joint_peak')} |")
        parts.append(
            "What each part does (the variant with one part taken out):\n\n"
            "| sim | variant | TV τ [N m/s] | steady ‖e‖ [m] | peak after a segment change [N m] |\n"
            "|---|---|--:|--:|--:|\n" + "\n".join(rows) + "\n"
        )
    if c["rates"]:
        rows = []
        for n, rate in sorted({(n, r) for n, r, _ in c["rates"]}, key=lambda k: (k[0], -k[1])):
            cells = []
            for name in COMPARED:
                m = c["rates"].get((n, rate, name))
                cells.append(f"{_cell(m, 'tv_tau')} / {_cell(m, 'steady', 2)}")
            rows.append(f"| {n} | {rate} Hz | " + " | ".join(cells) + " |")
        parts.append(
            "At lower loop rates (torque TV [N m/s] / steady ‖e‖ [m], same gains):\n\n"
            "| sim | rate | " + " | ".join(f"`{n}`" for n in COMPARED) + " |\n|---|---|--:|--:|--:|\n" + "\n".join(rows) + "\n"
        )
    parts.append(
        "On the rigid-body plant the variant flies NN-NFTSMC's flight gains (their `γ2` of 1.1 and 1.25 and boundary layer "
        "are continuous already) with the reference smoothing; its super-twisting term is off there: with the "
        "flight rule's larger `η̂` the `sig^½` term (unbounded slope at `s = 0`) raised the rigid-body torque TV "
        "of sims 2–3 from 0.35–0.7 to 3.6–6.8 N m/s at 1 kHz and 100 Hz for a 1.5–2× smaller steady error "
        "(measured while designing it; `nnftsmc_core::nn_nftsmc_st` records it).\n"
    )
    return "\n".join(parts)
