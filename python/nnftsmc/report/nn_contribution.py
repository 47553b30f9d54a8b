"""The section *What the network adds*: the study of :mod:`nnftsmc.nn_study` — NN-NFTSMC with its RBF network
learning against the same law with ``Γ = 0``, paired on Monte Carlo draws, over uncertainty kinds, observer
bandwidth, sensor noise, loop rate, plant and the network's design — as heat maps, tables and a verdict."""

from __future__ import annotations

import math
from pathlib import Path
from typing import List, Sequence

from .. import nn_study
from .formatting import number
from .model import Reproduction
from .tables import figure_links

#: An effect counts as material when the whole 95 % interval of the median ratio is beyond ±5 %.
MATERIAL = nn_study.MATERIAL


def _ci(c: "nn_study.Cell", which: str = "steady") -> str:
    m, lo, hi = getattr(c, which)
    if not m == m:
        return "–"
    if not lo == lo:
        return number(m, 3)
    return f"{number(m, 3)} [{number(lo, 3)}, {number(hi, 3)}]"


def _counts(c: "nn_study.Cell") -> str:
    s = f"{c.paired}/{c.runs}"
    if c.diverged_on or c.diverged_off:
        s += f" (diverged: on {c.diverged_on}, off {c.diverged_off})"
    return s


def _material(cells: Sequence["nn_study.Cell"]) -> List["nn_study.Cell"]:
    return [c for c in cells if c.steady[2] == c.steady[2] and c.steady[2] < 1.0 - MATERIAL]


def section(rep: "Reproduction", page: Path) -> str:
    study = rep.nn_study
    if study is None:
        return ""
    scales = sorted({c.coords["observer"] for c in study.grid}, reverse=True)
    noises = list(dict.fromkeys(c.coords["noise"] for c in study.grid))
    quick = rep.options.study_quick
    parts = [
        "## What the network adds\n",
        ("*A quick run (`--quick`): a reduced grid with few seeds; the intervals are wide and the verdicts below "
         "mean little. The committed report is the full study.*\n" if quick else ""),
        f"NN-NFTSMC (the paper's gains, `Γ = 4`) against the same law with `Γ = 0` in both loops (the weights stay "
        f"zero; everything else equal), on the same draws: {_seeds(study)} (`nnftsmc.montecarlo`, "
        f"seeds {study.seed} … {study.seed + study.runs - 1}: mass and inertia errors uniform in ±30 %, "
        "disturbance amplitudes ±50 % with random phases, the noise seed). Every cell flies sim 3's reference "
        "(spiral climb, ramps, a descent ending near the ground; 80 s at 1 kHz unless stated) with one kind of "
        "uncertainty:\n",
        "\n".join(f"- **{k}**: {nn_study.describe(k)}" for k in study.kinds) + "\n",
        "Observer bandwidth: both loops' observer `R` times the factor (×1 is the tuned ≈ 80 rad/s position, "
        "57 rad/s attitude). Noise: standard deviations per step on position / attitude (velocity and rate five "
        "times larger). Each cell: the per-seed ratio NN on / NN off of the steady-state RMS of `‖e‖` (last 20 s) "
        "and of the ITAE, over the seeds where both runs completed; the median and its distribution-free 95 % "
        "interval (binomial order statistics). A ratio below 1 means the network helps.\n",
    ]
    figs = figure_links(rep, "nn_study", page)
    if figs:
        parts.append("".join(figs))
    for kind in study.kinds:
        cells = {(c.coords["observer"], c.coords["noise"]): c for c in study.grid if c.coords["kind"] == kind}
        if not cells:
            continue
        head = "| noise \\ observer | " + " | ".join(f"×{s:g}" for s in scales) + " |\n|---|" + "--:|" * len(scales)
        rows = [f"| {nz} | " + " | ".join(_ci(cells[(s, nz)]) if (s, nz) in cells else "–" for s in scales) + " |" for nz in noises]
        parts.append(f"**{kind}** — steady-state RMS, NN on / off:\n\n{head}\n" + "\n".join(rows) + "\n")
    full = [
        f"| {c.coords['kind']} | ×{c.coords['observer']:g} | {c.coords['noise']} | {_counts(c)} | {_ci(c)} | "
        f"{_ci(c, 'itae')} | {number(c.steady_off_median, 2)} |"
        for c in study.grid
    ]
    parts.append(
        "<details><summary>Every cell with its ITAE ratio and run counts</summary>\n\n"
        "| kind | observer | noise | paired runs | steady RMS on/off | ITAE on/off | steady RMS, NN off (median) [m] |\n"
        "|---|--:|---|--:|--:|--:|--:|\n" + "\n".join(full) + "\n\n</details>\n"
    )
    if study.rates:
        rows = [
            f"| {c.coords['kind']} | {c.coords['plant']} | {c.coords['rate']} Hz | {_counts(c)} | {_ci(c)} | {_ci(c, 'itae')} | "
            f"{number(c.steady_off_median, 2)} |"
            for c in study.rates
        ]
        parts.append(
            "Loop rate and plant (tuned observer, no noise; the rigid body flies the flight gains of "
            "`nnftsmc_core::flight`, whose own `Γ` is 1 with leakage):\n\n"
            "| kind | plant | rate | paired runs | steady RMS on/off | ITAE on/off | steady RMS, NN off [m] |\n"
            "|---|---|--:|--:|--:|--:|--:|\n" + "\n".join(rows) + "\n"
        )
    if study.designs:
        rows = [
            f"| {c.coords['kind']} | {c.coords['design']} | {_counts(c)} | {_ci(c)} | {_ci(c, 'itae')} |" for c in study.designs
        ]
        parts.append(
            f"The network's design, where the observer is weakest (×{nn_study.DESIGN_SCALE:g}, noise "
            f"{nn_study.DESIGN_NOISE}), each against "
            "`Γ = 0` on the same draws: learning rate, input (`network_input`: the error pair, the measured rate "
            "`ẋ` — the form of a drag —, the reference's rate), width and spans. Neurons stay 5 per channel (a "
            "compile-time constant of the core):\n\n"
            "| kind | design | paired runs | steady RMS on/off | ITAE on/off |\n|---|---|--:|--:|--:|\n" + "\n".join(rows) + "\n"
        )
    if study.learning:
        rates = sorted({c.coords["learning_rate"] for c in study.learning})
        cells = {(c.coords["kind"], c.coords["observer"], c.coords["learning_rate"]): c for c in study.learning}
        keys = list(dict.fromkeys((c.coords["kind"], c.coords["observer"]) for c in study.learning))
        rows = [
            f"| {k} | ×{o:g} | " + " | ".join(_ci(cells[(k, o, lr)]) if (k, o, lr) in cells else "–" for lr in rates)
            + f" | {number(cells[(k, o, rates[0])].steady_off_median, 2) if (k, o, rates[0]) in cells else '–'} |"
            for k, o in keys
        ]
        parts.append(
            f"The learning rate against the observer's bandwidth (noise {nn_study.DESIGN_NOISE}; steady RMS NN on / "
            "off, each `Γ` against `Γ = 0` on the same draws):\n\n"
            "| kind | observer | " + " | ".join(f"Γ = {lr:g}" for lr in rates) + " | steady RMS, NN off [m] |\n"
            "|---|--:|" + "--:|" * len(rates) + "--:|\n" + "\n".join(rows) + "\n"
        )
    parts.append(_design(study))
    parts.append(_verdict(study))
    return "\n".join(p for p in parts if p)


def _sequential(study: "nn_study.Study") -> bool:
    return len(study.stages) > 1


def _seeds(study: "nn_study.Study") -> str:
    if _sequential(study):
        return (f"up to {study.runs} seeds per cell, flown in stages of {', '.join(map(str, study.stages))} seeds "
                "until the cell's verdicts are decided (the sequential design below)")
    return f"{study.runs} seeds per cell"


def _design(study: "nn_study.Study") -> str:
    """The sequential design and its error rates (nothing for an exhaustive study)."""
    if not _sequential(study):
        return ""
    n = study.runs
    need = nn_study.critical(n)
    bounds = nn_study.boundaries(study.stages)
    qs = [i / 200 for i in range(201)]
    rates = {q: nn_study.design_errors(q, study.stages) for q in qs}
    worst = max(qs, key=lambda q: rates[q][0])
    full_type1 = sum(math.comb(n, k) for k in range(need, n + 1)) / 2.0**n
    cells = study.cells
    stopped = [c for c in cells if c.runs < n]
    at = {s: sum(1 for c in cells if c.runs == s) for s in study.stages}
    seeds = lambda q: f"{rates[q][2]:.0f} at q = {q:g}"  # noqa: E731
    return (
        "**Sequential design.** A cell's verdicts — the network helps (the 95 % interval of the median ratio lies "
        f"below 1), hurts (above 1), helps by more than {MATERIAL:.0%} (below {1 - MATERIAL:g}) — rest on counts: "
        f"with all {n} seeds the interval lies below a threshold exactly when at least {need} of the {n} ratios do "
        f"(the binomial order statistics). The seeds are flown in stages of {', '.join(map(str, study.stages))}, each "
        f"set of draws (kind, plant, rate, noise) in its own rotation of the seeds 0 … {n - 1} (`nn_study.seed_offsets`: "
        "the stages of different draws start at different seeds, so that their stops do not err together on one "
        "shared prefix; all of them are the exhaustive study's seeds); after "
        "each stage but the last a cell stops once each of its three counts decides which side of "
        f"{need} the {n}-seed count will end on, to a predictive probability of {1 - nn_study.DECIDE:.0%} (uniform "
        "prior on the per-seed probability `q` of a ratio below the threshold): `b` of `n` ratios decide when "
        + ", ".join(f"`b ≥ {u}` or `b ≤ {lo}` of {s}" for s, u, lo in bounds)
        + ". A cell with a run that did not complete flies on to all "
        f"{n} seeds. Its error rates, exact over the binomial paths for independent seeds "
        "(`nnftsmc.nn_study.design_errors`): a stopped verdict differs from the one the same cell's "
        f"{n} seeds would give with probability at most {rates[worst][0]:.2%} (at q = {worst:g}, where the "
        f"{n}-seed verdict is itself close to a coin toss between seed sets) and at most "
        f"{max(rates[q][0] for q in qs if q <= 0.3 or q >= 0.8):.2%} for q ≤ 0.3 or q ≥ 0.8; a median ratio of exactly 1 (q = ½) is called \"helps\" with probability {rates[0.5][1]:.2%} "
        f"(the {n}-seed test: {full_type1:.2%}); expected seeds per verdict "
        + ", ".join(seeds(q) for q in (1.0, 0.9, 0.8, 0.7, 0.5))
        + f". This run flew {study.flown} runs (each configuration once, shared by the cells that compare it) "
        f"against {study.configurations * n} for every cell with all {n} seeds: "
        + ", ".join([f"{at[s]} cells stopped at {s} seeds" for s in study.stages[:-1] if at[s]] + [f"{at[n]} flew all {n}"])
        + f" ({len(stopped)} of {len(cells)} stopped early). `nnftsmc reproduce --full` flies every cell with all "
        f"{n} seeds.\n"
    )


def _verdict(study: "nn_study.Study") -> str:
    every = study.grid + study.rates + study.designs + study.learning
    judged = [c for c in every if c.verdict != "too few runs"]
    helps = [c for c in judged if c.verdict == "helps"]
    hurts = [c for c in judged if c.verdict == "hurts"]
    material = _material(every)
    best = min(judged, key=lambda c: c.steady[0]) if judged else None
    worst = max(judged, key=lambda c: c.steady[0]) if judged else None

    def where(c: "nn_study.Cell") -> str:
        return ", ".join(f"{k} {('×%g' % v) if k == 'observer' else v}" for k, v in c.coords.items())

    text = (
        f"**Verdict.** Of {len(judged)} cells with enough paired runs, the network's 95 % interval lies below 1 "
        f"in {len(helps)} and above 1 in {len(hurts)}; in the rest the difference is within the interval. "
    )
    if best is not None and worst is not None:
        text += (
            f"The largest median gain is {number(best.steady[0], 3)} ({where(best)}; interval {_ci(best)}), the largest "
            f"loss {number(worst.steady[0], 3)} ({where(worst)}; {_ci(worst)}). "
        )
    if material:
        by_kind = {}
        for c in material:
            by_kind.setdefault(c.coords["kind"], []).append(c)
        grid_kinds = {c.coords["kind"] for c in study.grid}
        pieces = []
        for kind, cs in by_kind.items():
            of = len([c for c in study.grid if c.coords["kind"] == kind]) if kind in grid_kinds else 0
            grid_cs = [c for c in cs if any(c is g for g in study.grid)]
            scales = sorted({c.coords["observer"] for c in grid_cs})
            meds = [c.steady[0] for c in cs]
            pieces.append(
                f"{kind}: {len(grid_cs)} of {of} grid cells"
                + (f" (observer ×{scales[0]:g}" + (f" … ×{scales[-1]:g})" if scales[-1] != scales[0] else ")") if scales else "")
                + (f" and {len(cs) - len(grid_cs)} design or learning-rate cells" if len(cs) > len(grid_cs) else "")
                + f", median ratios {number(min(meds), 2)}–{number(max(meds), 2)}"
            )
        fast = [c for c in study.grid if c.coords["observer"] == max(c2.coords["observer"] for c2 in study.grid)]
        fast_spread = max(abs(c.steady[0] - 1.0) for c in fast) if fast else math.nan
        text += (
            f"It helps by more than {MATERIAL:.0%} with the whole interval in {len(material)} cells — "
            + "; ".join(pieces)
            + ". With the tuned observer (×1) the median ratio stays within "
            + f"{number(100 * fast_spread, 2)} % of 1 in every kind and noise level: there the observer estimates the "
            "lumped uncertainty before the slowly adapting network can learn it, and the network earns its place "
            "only where the observer is slowed (as sensor noise forces in practice) and the uncertainty is one the "
            "observer then lags behind. "
        )
    else:
        text += (
            f"Nowhere does it help by more than {MATERIAL:.0%} with the whole interval: as tuned and in every variant "
            "tried, the TANH-NTD observer estimates the lumped uncertainty the network is meant to learn, and the "
            "network's share of the result is within a few per cent — a finding, not a failure of the study. "
        )
    if study.designs:
        best = {}
        for c in study.designs:
            k = c.coords["kind"]
            if c.verdict != "too few runs" and (k not in best or c.steady[0] < best[k].steady[0]):
                best[k] = c
        tuned = {c.coords["kind"]: c for c in study.designs if c.coords["design"] == next(iter(nn_study.DESIGNS))}
        text += (
            f"Where the observer is weakest (×{nn_study.DESIGN_SCALE:g}, noise {nn_study.DESIGN_NOISE}) the design "
            "matters: the best per kind is "
            + "; ".join(
                f"{k}: {c.coords['design']}, {_ci(c)}, a steady error of about {number(c.steady[0] * c.steady_off_median, 2)} m "
                f"against {number(c.steady_off_median, 2)} m without learning"
                + (f" (the tuned network: {_ci(tuned[k])})" if k in tuned and tuned[k] is not c else "")
                for k, c in best.items()
            )
            + ". "
            + ("The learning rate is what counts there, more than the input: a network that adapts faster than the "
               "slowed observer takes over its job. " if best and all("Γ" in c.coords["design"] for c in best.values()) else "")
        )
    return text + "\n"
