"""The section *The same scenarios on the rigid-body plant*: the rotors' authority, the rigid-body tables,
what the paper-plant runs asked of the rotors, and the rigid-body gain set's runs."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, Mapping, Tuple

from .. import scenarios as _scenarios
from .._nnftsmc import QuadrotorParams
from .constants import RIGID_LABEL
from .formatting import Column, number, status_cell
from .model import Reproduction
from .tables import figure_links, report_table


#: Columns of the rigid-body table.
RIGID_COLUMNS: Tuple[Column, ...] = (
    ("RMSE ‖e‖ [m]", "rmse_norm", lambda v: number(v, 3)),
    ("steady ‖e‖ [m]", "steady_state_rms_norm", lambda v: number(v, 2)),
    ("settling [s]", "convergence_time", lambda v: number(v, 3)),
    ("TV U [N/s]", "chattering_U", lambda v: number(v, 3)),
    ("TV τ [N m/s]", "chattering_tau", lambda v: number(v, 3)),
    ("sat. [%]", "saturation_percent", lambda v: number(v, 2)),
)


def _authority(p: QuadrotorParams, mass: float) -> Dict[str, float]:
    """What the rotors can give [N, N m]: the largest thrust, roll/pitch torque (one rotor at ω_max, its
    opposite at 0) and yaw torque at the hover thrust of ``mass`` (the two rotors of one spin direction
    carrying it) and at the largest speeds."""
    w2 = p.rotor_speed_max**2
    hover = mass * p.gravity
    return {
        "thrust": 4 * p.thrust_coefficient * w2,
        "roll_pitch": p.arm_length * p.thrust_coefficient * w2,
        "yaw_hover": p.drag_coefficient * min(hover / p.thrust_coefficient, 2 * w2),
        "yaw_max": p.drag_coefficient * 2 * w2,
    }


def section(rep: Reproduction, page: Path) -> str:
    """``""`` when the rigid-body plant was not flown."""
    if not rep.rigid:
        return ""
    p = QuadrotorParams.preset(rep.options.preset)
    a = _authority(p, p.mass * (1 + _scenarios.paper(1).mass_error))
    parts = [
        "## The same scenarios on the rigid-body plant\n",
        "The rigid-body plant (SPEC §1.2) adds what the paper never models: rotor speeds limited to "
        f"`[{p.rotor_speed_min:g}, {p.rotor_speed_max:.0f}] rad/s` (largest thrust {a['thrust']:.1f} N ≈ "
        f"{a['thrust'] / (p.mass * p.gravity):.1f}× the nominal hover thrust), a first-order motor lag `τ_m = "
        f"{p.motor_time_constant:g} s`, the allocation with priorities of a flight stack (SPEC §2.7), and the true "
        "rigid-body (quaternion) dynamics in body rates. Every controller keeps its paper-plant gains here (passed "
        "explicitly: on this plant `simulate` starts NN-NFTSMC, NFTSMC and GFTSMC from their flight gains, "
        "`nnftsmc.flight_gains`, which are in `docs/FLIGHT_RIGID.md`)"
        + ("; NN-NFTSMC is also flown with a gain set tuned for this plant (last row, see *Tuning*)." if any(
            r["controller"].endswith(RIGID_LABEL) for t in rep.rigid.values() for r in t) else ".") + "\n",
    ]
    if 1 in rep.rigid:
        parts.append(
            f"Sim 1 is infeasible on Set {rep.options.preset} for any controller: its yaw disturbance of 0.1 N m exceeds "
            "the rotors' yaw authority `d (ω2² + ω4²)` (with `ω1 = ω3 = 0`): "
            f"{a['yaw_hover']:.3f} N m at the hover thrust of the true mass, {a['yaw_max']:.3f} N m with both rotors at "
            "full speed (when no roll or pitch authority is left).\n"
        )
    for n, table in rep.rigid.items():
        parts.append(f"**Sim {n}**\n")
        parts.append(report_table(table, RIGID_COLUMNS))
    parts.append(_rigid_summary(rep, a))
    for n in rep.rigid:
        parts.extend(figure_links(rep, f"rigid_sim{n}", page))
    return "\n".join(parts)


def _rigid_summary(rep: Reproduction, a: Mapping[str, float]) -> str:
    runs = [(n, r) for n, t in rep.rigid.items() for r in t if not r["controller"].endswith(RIGID_LABEL)]
    done = [(n, r["controller"]) for n, r in runs if r["status"] == "completed"]
    lines = [
        f"With their paper-plant gains {len(done)} of {len(runs)} runs complete: "
        + (", ".join(f"{c} (sim {n})" for n, c in done) if done else "none") + "."
    ]
    # what the paper-plant runs asked of the rotors
    peaks = []
    for name in [r["controller"] for r in next(iter(rep.main.values()), [])]:
        rp = [rep.row(n, name) for n in rep.main]
        vals = [r["peak_tau_roll_pitch"] for r in rp if r and not math.isnan(r.get("peak_tau_roll_pitch", math.nan))]
        if vals:
            peaks.append((name, max(vals)))
    if peaks:
        over = [name for name, v in peaks if v > 2 * a["roll_pitch"]]
        flew = {c for _, c in done}
        lines.append(
            "On the paper plant, which has no limits, the largest roll/pitch torque each law asked for over sims "
            "1–3 was " + ", ".join(f"{name} {number(v)} N m" for name, v in peaks)
            + f"; the rotors can give at most {a['roll_pitch']:.2f} N m (one rotor at full speed, the opposite one "
            "stopped). What exceeds that cannot be realised: the plant's allocation cuts it (with priorities: roll "
            "and pitch first, the collective thrust shifted by at most 10 % of its range, yaw last; the *sat.* column). "
            + (f"The laws that asked for more than twice the authority ({', '.join(over)}) "
               + ("all fail on the rigid-body plant with their paper-plant gains."
                  if not (set(over) & flew) else f"include some that still complete a run ({', '.join(sorted(set(over) & flew))}).")
               if over else "No law asked for more than twice the authority.")
        )
    tuned = [(n, r) for n, t in rep.rigid.items() for r in t if r["controller"].endswith(RIGID_LABEL)]
    if tuned:
        lines.append(
            "With the rigid-body gain set (boundary layer `ε = 0.01` and the gains of the rigid-body search): "
            + "; ".join(
                f"sim {n} {status_cell(r)}" + (f", steady ‖e‖ {number(r['steady_state_rms_norm'], 2)} m, RMSE {number(r['rmse_norm'])} m"
                                           if r["status"] == "completed" else "")
                for n, r in tuned
            )
            + "."
        )
    for n, r in tuned:
        others = [o for o in rep.rigid[n] if o["status"] == "completed" and not o["controller"].endswith(RIGID_LABEL)]
        if r["status"] == "completed" and others:
            lines.append(
                f"Sim {n} on the rigid-body plant, NN-NFTSMC with the rigid-body gain set against the other runs that "
                "complete: steady ‖e‖ " + number(r["steady_state_rms_norm"], 2) + " m against "
                + ", ".join(f"{o['controller']} {number(o['steady_state_rms_norm'], 2)}" for o in others)
                + " m; torque TV " + number(r["chattering_tau"]) + " N m/s against "
                + ", ".join(f"{o['controller']} {number(o['chattering_tau'])}" for o in others) + " N m/s."
            )
    return "\n\n".join(lines) + "\n"
