"""The section *Tuning the NN-NFTSMC*: the objective and search of :mod:`nnftsmc.tuning`, the gain sets it
found from each start, and the rigid-body search. (Named ``tuning_section`` to keep it apart from
:mod:`nnftsmc.tuning`.)"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, List, Sequence, Tuple

from .._nnftsmc import QuadrotorParams
from .formatting import number
from .model import Reproduction


def section(rep: Reproduction, page: Path) -> str:
    """The procedure always; its results when the defaults were evaluated (full-length sims 1–3)."""
    from .. import tuning

    parts = [
        "## Tuning the NN-NFTSMC\n",
        "The seed's Table 1 is lost, so every NN-NFTSMC gain is ours. The procedure (`nnftsmc tune`, module "
        "`nnftsmc.tuning`) is a fixed objective over sims 1–3 on the paper plant, each flown at the paper's 1 kHz and "
        "at 200 Hz (the rate of RotorPy's examples and of many flight stacks' outer loops),\n",
        "    J = Σ_(n, rate) [ log10 max(SS_n, 1e-5 m) + log10 RMSE_n + log10 ITAE_n + ½ (log10 TV_U,n + log10 TV_τ,n) ]\n",
        "(SS: steady-state RMS and RMSE: whole-run RMS of ‖e‖ [m]; ITAE: ∫ t (|e_x| + |e_y| + |e_z|) dt [m s²]; TV: "
        "total variation per second of the thrust [N/s] and of the torques [N m/s]; lower is better). A run that "
        "diverges, or asks for more thrust than the nominal vehicle's rotors give (4 k ω_max², "
        f"{tuning.thrust_limit(QuadrotorParams.preset(rep.options.preset)):.3g} N), costs +∞. The logs make the terms scale-free, so a factor 10 in any of them weighs the same; the "
        "floor says that steady errors below 10 µm buy nothing. The ITAE term makes slow tails cost (the RMSE is "
        "dominated by the initial offsets); the 200 Hz runs keep the defaults usable at the rates users fly; the paper "
        "plant has no actuator limits, so the thrust rule keeps the search from buying tracking with thrust no vehicle "
        "of the presets has (why each is there: *Deviations*). The tables below show the 1 kHz runs. The search is a deterministic coordinate search on a multiplicative grid over "
        f"{len(tuning.SEARCH_SPACE)} gains (" + ", ".join(f"`{g.key}`" for g in tuning.SEARCH_SPACE) + "; each one "
        "number for the three channels of its loop, `rbf.learning_rate` for both loops): each gain in turn is "
        f"multiplied and divided by f and the better kept if J falls by more than {tuning.MIN_IMPROVEMENT:g} (J is noisy: "
        "`sign(s)` switching makes the loop sensitive to the last digits; see *Deviations*); sweeps repeat until one "
        "improves nothing "
        f"(at most {tuning.MAX_SWEEPS}), then f is refined through 2, √2, 2^¼. The exponents γ1 = 2, γ2 = 5/3, the "
        "observer's shape, the network's size and spans and the cascade's limits are not searched. It runs from two "
        "starts: the current defaults, and a neutral point with round, untuned values.\n",
    ]
    if rep.defaults_cost is None:
        parts.append("(Not evaluated in this run: it needs the full-length sims 1–3 on the paper plant.)\n")
        return "\n".join(parts)
    keys = [g.key for g in tuning.SEARCH_SPACE]
    sets: List[Tuple[str, Any]] = [("current defaults", rep.defaults_cost)]
    paper_runs = {w: res for w, res in rep.tuning.items() if w in tuning.STARTS}
    for which, res in paper_runs.items():
        if which == "neutral":
            sets.append(("neutral start", res.start))
        sets.append((f"searched from the {'defaults' if which == 'defaults' else 'neutral start'}", res.best))
    parts.append(_gain_table(sets, keys, (1, 2, 3)))
    if paper_runs:
        parts.append("Searches: " + "; ".join(
            f"from the {w}: {res.evaluations} evaluations ({_levels(res)}), J {res.start.cost:.3f} → {res.best.cost:.3f}"
            for w, res in paper_runs.items()) + ".\n")
        d = rep.defaults_cost
        best_name, best = min(((w if w == "defaults" else f"{w} start", r.best) for w, r in paper_runs.items()), key=lambda x: x[1].cost)
        step = math.log(tuning.FACTORS[-1]) * 1.01
        recovered = "neutral" in paper_runs and all(
            abs(math.log(paper_runs["neutral"].best.gains[k] / d.gains[k])) <= step for k in keys)
        moved = paper_runs.get("defaults")
        text = "Result: "
        if moved is not None:
            text += (f"the search from the defaults moves them (J {moved.start.cost:.3f} → {moved.best.cost:.3f}): they are "
                     "not a local optimum of J on this grid. " if moved.best.cost < moved.start.cost - 1e-9 else
                     "the search from the defaults keeps them: they are a local optimum of J on this grid. ")
        if "neutral" in paper_runs:
            text += ("The search from the neutral start recovers them (every gain within one finest grid step). "
                     if recovered else "The search from the neutral start does not recover them: J has several local "
                     "optima, and the gains it finds differ. ")
        if best.cost >= d.cost - 1e-9:
            text += (f"The defaults are the best set found (J = {d.cost:.3f}): they are this procedure's result, adopted "
                     "as `NnNftsmcGains::default()` in the Rust core, and every table above flies them. ")
        else:
            text += (f"The best set found (from the {best_name}, J = {best.cost:.3f} against {d.cost:.3f} for the "
                     "defaults) is better than the defaults, which this report does not change: they live in the Rust "
                     "core (`NnNftsmcGains::default()`) and every table above flies them; `nnftsmc tune --write FILE.toml` "
                     "writes the set as a gains file for `nnftsmc reproduce --gains FILE.toml`. ")
        text += _chattering_note(rep, sets) + "\n"
        parts.append(text)
    else:
        parts.append(f"(The searches were skipped, `--no-tune`: the defaults' J = {rep.defaults_cost.cost:.3f}.)\n")
    rigid = rep.tuning.get("rigid-body")
    if rigid is not None:
        cfg = tuning.RIGID_BODY
        parts.append(
            "**A gain set for the rigid-body plant.** The same objective and search on the rigid-body plant, over sims "
            + " and ".join(str(n) for n in cfg["sims"]) + " only (sim 1 is infeasible there, see above), from the "
            "neutral start, with the boundary layer `tanh(s/ε)`, `ε = 0.01` (m, rad), in both loops in place of "
            "`sign(s)` (SPEC §2.3's option for real flight; not searched): with `sign(s)` no neighbour of the "
            "neutral start completes both scenarios, and the search needs a finite start. "
            f"{rigid.evaluations} evaluations ({_levels(rigid)}), J {rigid.start.cost:.3f} → {rigid.best.cost:.3f}:\n"
        )
        parts.append(_gain_table([("neutral start", rigid.start), ("searched", rigid.best)], keys, cfg["sims"]))
        on_paper = rep.tuning.get("rigid-body on paper")
        if on_paper is not None:
            cells = []
            for n, ev in on_paper.items():
                run, so = ev.runs.get(n, {}), rep.row(n, "sosmc")
                if run.get("status") != "completed":
                    status = str(run.get("status", "not flown"))
                    if status == "diverged":
                        status += f" at {float(run['diverged_at']):.2f} s ({run['divergence']})"
                    cells.append(f"sim {n} {status}")
                    continue
                cells.append(
                    f"sim {n}: steady ‖e‖ {number(float(run['steady']), 2)} m, torque TV {number(float(run['tv_tau']))} N m/s"
                    + (f" (SOSMC {number(so['steady_state_rms_norm'], 2)} m, {number(so['chattering_tau'])} N m/s)" if so else "")
                )
            parts.append(
                "The same set (with its boundary layer, so not the seed's `sign(s)` law) on the paper plant: "
                + "; ".join(cells) + ".\n"
            )
    elif "rigid-body failed" in rep.tuning:
        parts.append(f"The rigid-body search could not start: {rep.tuning['rigid-body failed']}.\n")
    return "\n".join(parts)


def _gain_table(sets: Sequence[Tuple[str, Any]], keys: Sequence[str], sims: Sequence[int]) -> str:
    header = ["gain"] + [name for name, _ in sets]
    lines = ["| " + " | ".join(header) + " |", "|---|" + "--:|" * len(sets)]
    for k in keys:
        lines.append("| `" + k + "` | " + " | ".join(number(ev.gains[k], 3) for _, ev in sets) + " |")
    lines.append("| **J** | " + " | ".join(f"**{ev.cost:.3f}**" for _, ev in sets) + " |")
    for n in sims:
        for label, key, digits in (("steady ‖e‖ [m]", "steady", 2), ("RMSE ‖e‖ [m]", "rmse", 3),
                                   ("ITAE [m s²]", "itae", 3), ("TV U [N/s]", "tv_u", 3), ("TV τ [N m/s]", "tv_tau", 3)):
            cells = []
            for _, ev in sets:
                run = ev.runs.get(n, {})
                cells.append(number(float(run[key]), digits) if run.get("status") == "completed" else (run.get("status") or "–"))
            lines.append(f"| sim {n} {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _chattering_note(rep: Reproduction, sets: Sequence[Tuple[str, Any]]) -> str:
    """Whether any gain set of the tuning table would change the chattering verdict of sims 2 and 3."""
    notes = []
    for n in (2, 3):
        so = rep.row(n, "sosmc")
        tvs = [float(ev.runs[n]["tv_tau"]) for _, ev in sets if ev.runs.get(n, {}).get("status") == "completed"]
        if so and tvs and not math.isnan(so["chattering_tau"]):
            notes.append(f"sim {n}: lowest torque TV of the table {number(min(tvs))} against SOSMC's {number(so['chattering_tau'])} N m/s")
    if not notes:
        return ""
    return ("No gain set of the table changes the chattering verdict (" if all(
        min(float(ev.runs[n]["tv_tau"]) for _, ev in sets if ev.runs.get(n, {}).get("status") == "completed")
        >= rep.row(n, "sosmc")["chattering_tau"] for n in (2, 3) if rep.row(n, "sosmc")) else
        "Some gain set of the table has less torque chattering than SOSMC (") + "; ".join(notes) + ")."


def _levels(res: Any) -> str:
    return ", ".join(
        f"f = {f:.3g}: {sweeps} sweep{'s' if sweeps != 1 else ''}{'' if conv else ' (sweep limit)'}" for f, sweeps, conv in res.levels
    )
