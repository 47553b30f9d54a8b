"""The section *Lyapunov evidence (SPEC §2.6)*: the ideal-case run (:func:`fly_lyapunov`, flown by
:func:`~nnftsmc.report.reproduce`), what ``V = ½ sᵀs`` of each loop did along it, its figure and its text."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Dict, Tuple

import numpy as np

from .. import scenarios as _scenarios
from .._nnftsmc import QuadrotorParams
from ..simulation import paper_gains, simulate
from .constants import PROPOSED
from .formatting import number
from .model import Lyapunov, Options, Reproduction
from .settling import breakpoints
from .tables import figure_links


def _ideal_scenario() -> "_scenarios.Scenario":
    """SPEC §2.6's ideal case on sim 3's reference: no mass or inertia error, no disturbance."""
    return _scenarios.paper(3).replace(
        name="paper3-ideal",
        description="Sim 3's reference and initial state, no model error, no disturbance",
        mass_error=0.0,
        inertia_error=(0.0, 0.0, 0.0),
        disturbance=_scenarios.DisturbanceProfile(),
    )


#: ``‖s‖`` [m or rad] below which a loop counts as having reached its quasi-sliding band.
REACH = 3e-3

#: ``‖s‖`` [m or rad] below which a loop counts as back near its band after a reference segment change.
RECOVER = 1e-2


def fly_lyapunov(opt: Options, params: QuadrotorParams) -> Lyapunov:
    scenario = _ideal_scenario()
    # The exact model: the cascade drops the gyroscopic torque (it needs rotor speeds), so the plant gets
    # no rotor inertia; the paper plant has no actuator limits.
    ideal = params.replace(rotor_inertia=0.0)
    r = simulate(scenario, PROPOSED, opt.plant, opt.dt, params=ideal, gains=paper_gains(PROPOSED, opt.gains.get(PROPOSED)), duration=opt.duration_of(scenario))
    t = np.asarray(r.t)
    v = {loop: 0.5 * np.sum(np.asarray(r.diagnostics[f"{loop}.s"]) ** 2, axis=1) for loop in ("position", "attitude")}
    end = float(t[-1]) + r.dt if len(t) else 0.0
    breaks = breakpoints(scenario, end)
    first = breaks[0] if breaks else end
    stats: Dict[str, Dict[str, float]] = {}
    rises: Dict[str, Tuple[np.ndarray, int]] = {}  # per loop: the reaching steps on which V rose, the reach step
    for loop, series in v.items():
        seg = series[t < first - 1e-9]
        if not len(seg):
            continue
        below = np.flatnonzero(seg <= 0.5 * REACH**2)
        k = int(below[0]) if len(below) else len(seg) - 1
        reaching = seg[: k + 1]
        down = np.count_nonzero(np.diff(reaching) <= 0.0)
        # the quasi-sliding band: the second half of the first segment, well after the reaching phase
        late = seg[t[: len(seg)] >= first / 2]
        recover = []
        for b0, b1 in zip(breaks, breaks[1:] + [end]):
            m = (t >= b0 - 1e-9) & (t < b1 - 1e-9)
            part, tt = series[m], t[m]
            if not len(part):
                continue
            back = np.flatnonzero(part <= 0.5 * RECOVER**2)
            recover.append(float(tt[back[0]] - b0) if len(back) else math.inf)
        # from when on V stays in the band: just after its last step above (∞ if it ends above)
        above = np.flatnonzero(seg > 0.5 * REACH**2)
        if not len(above):
            settled = 0.0
        elif above[-1] + 1 < len(seg):
            settled = float(t[above[-1] + 1])
        else:
            settled = math.inf
        rises[loop] = (np.flatnonzero(np.diff(reaching) > 0.0) + 1, k)
        stats[loop] = {
            "v0": float(seg[0]),
            "settled": settled,
            "reached": float(t[k]),
            "reached_ok": bool(len(below)),
            "decreasing": down / max(len(reaching) - 1, 1),
            "band": float(np.sqrt(2.0 * late.max())) if len(late) else math.nan,
            "band_rms": float(np.sqrt(2.0 * late.mean())) if len(late) else math.nan,
            "segment_end": first,
            "recover_max": max(recover) if recover else math.nan,
        }
    # where the position loop's V rises before the band: how far the attitude loop is from its own surface then
    if "position" in stats and "attitude" in stats:
        att_norm = np.sqrt(2.0 * v["attitude"])
        rise, k = rises["position"]
        fall = np.setdiff1d(np.arange(1, k + 1), rise)
        stats["position"]["attitude_s_on_rise"] = float(np.median(att_norm[rise])) if len(rise) else math.nan
        stats["position"]["attitude_s_on_fall"] = float(np.median(att_norm[fall])) if len(fall) else math.nan
    return Lyapunov(t=t, v=v, stats=stats, breaks=breaks, status=r.status)


def plot_lyapunov(ly: Lyapunov) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 5.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1, sharex=True)
    units = {"position": "m²", "attitude": "rad²"}
    for ax, (loop, series) in zip(axes, ly.v.items()):
        ax.semilogy(ly.t, np.maximum(series, 1e-20), color="C0", linewidth=0.7, label="½ sᵀs")
        ax.axhline(0.5 * REACH**2, color="C3", linestyle="--", linewidth=0.9, label=f"‖s‖ = {REACH:g}")
        for b in ly.breaks:
            ax.axvline(b, color="0.5", linestyle=":", linewidth=0.9)
        ax.set_ylabel(f"{loop}: ½ sᵀs [{units[loop]}]")
        ax.grid(True, which="major", alpha=0.3)
        lo = max(float(np.min(series[series > 0])) if np.any(series > 0) else 1e-20, 1e-20)
        ax.set_ylim(lo / 3, float(series.max()) * 3 if series.size else 1.0)
    axes[0].legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("t [s]   (dotted: reference segment changes)")
    fig.suptitle("Lyapunov evidence (SPEC §2.6): ideal case, sim 3's reference, NN-NFTSMC")
    return fig


def section(rep: Reproduction, page: Path) -> str:
    """``""`` when the ideal case was not flown."""
    ly = rep.lyapunov
    if ly is None or not ly.stats:
        return ""
    parts = [
        "## Lyapunov evidence (SPEC §2.6)\n",
        "The ideal case: sim 3's reference and initial state (0.5 m off in y and z, 0.5 rad in yaw) with an exact "
        "model — no mass or inertia error, no disturbance, no rotor inertia (the gyroscopic torque is the one term "
        "the controller's model drops) and no actuator limits (the paper plant); NN-NFTSMC on its default gains. "
        "The seed's `V̇2 ≤ −γ2 β|ė|^(γ2−1) K1 sᵀs` says that `½ sᵀs` of each loop must decrease along the "
        "trajectory; in discrete time (1 kHz) with `sign(s)` it can only fall to a quasi-sliding band in which `s` "
        f"switches sign every few steps. Run status: {ly.status}.\n",
    ]
    lines = [
        f"| loop | ½sᵀs at t = 0 | first ‖s‖ ≤ {REACH:g} at [s] | steps before that with ½sᵀs not increasing | "
        "largest ‖s‖ in the band | RMS ‖s‖ in the band | longest return to ‖s‖ ≤ 1e-2 after a segment change [s] |",
        "|---|--:|--:|--:|--:|--:|--:|",
    ]
    for loop, st in ly.stats.items():
        unit = "m" if loop == "position" else "rad"
        lines.append(
            f"| {loop} | {number(st['v0'])} | {number(st['reached']) if st['reached_ok'] else 'never'} | "
            f"{100 * st['decreasing']:.1f} % | {number(st['band'], 2)} {unit} | {number(st['band_rms'], 2)} {unit} | "
            f"{number(st['recover_max'])} |"
        )
    parts.append("\n".join(lines) + "\n")
    pos, att = ly.stats.get("position"), ly.stats.get("attitude")
    if pos and att:
        end = pos["segment_end"]
        mono = min(pos["decreasing"], att["decreasing"])
        reached = pos["reached_ok"] and att["reached_ok"]
        parts.append(
            f"The band is measured over the second half of the reference's first, smooth segment ({end / 2:.2f}–{end:.2f} s). "
            "What it shows: from t = 0, `½ sᵀs` of both loops does not increase "
            + ("on any step " if mono >= 1.0 else f"on at least {100 * mono:.1f} % of the steps ")
            + (f"until ‖s‖ first reaches {REACH:g} (within {max(pos['reached'], att['reached']):.2f} s), "
               if reached else "of the run without reaching the band, ")
            + f"falling by {_orders(pos['v0'], pos['band'])} (position) and {_orders(att['v0'], att['band'])} "
            f"(attitude) orders of magnitude to the band, inside ‖s‖ ≤ {REACH:g} for good from t = "
            f"{number(pos['settled'])} s (position) and {number(att['settled'])} s (attitude): the discrete-time sign-switching band "
            f"(largest ‖s‖ {number(pos['band'], 2)} m and {number(att['band'], 2)} rad), not zero. "
            + ("" if mono >= 1.0 else _rises_text(pos, att))
            + "At each change of reference "
            "segment (dotted) the reference's derivatives jump, `s` jumps with them, and the descent repeats: "
            f"both loops are back under ‖s‖ = 1e-2 within {number(max(pos['recover_max'], att['recover_max']))} s. "
            "This is numerical evidence for the seed's Lyapunov argument in its ideal case, not a proof.\n"
        )
    parts.extend(figure_links(rep, "lyapunov", page))
    return "\n".join(parts)


def _rises_text(pos: Dict[str, float], att: Dict[str, float]) -> str:
    """Why `½ sᵀs` rose on some reaching steps (the seed's argument says it never does)."""
    rp, ra = 1.0 - pos["decreasing"], 1.0 - att["decreasing"]
    causes = ["the 1 ms steps, which can overshoot `s = 0`"]
    if ra > 0:
        causes.append("for the attitude loop, a reference (the commanded tilt) whose derivatives the tracking "
                      "differentiator estimates with a lag")
    if rp > 0:
        causes.append(
            "for the position loop, an input (the commanded tilt) realised through the attitude loop with its lag: on "
            f"the steps where the position loop's `½ sᵀs` rises the attitude loop's ‖s‖ is "
            f"{number(pos.get('attitude_s_on_rise', math.nan))} rad (median) against "
            f"{number(pos.get('attitude_s_on_fall', math.nan))} rad where it falls")
    return (f"It rises on {100 * rp:.1f} % (position) and {100 * ra:.1f} % (attitude) of the reaching steps. What the "
            "seed's continuous-time argument for an exactly applied input leaves out, and what can make it rise: "
            + "; ".join(causes)
            + ". Applied exactly to a double integrator at 0.1 ms steps, the same law never lets any channel's "
            "`½ s_i²` rise (`crates/nnftsmc-core/tests/controller_double_integrator.rs`). ")


def _orders(v0: float, band: float) -> str:
    if not (v0 > 0 and band > 0):
        return "–"
    return f"{math.log10(v0 / (0.5 * band * band)):.1f}"
