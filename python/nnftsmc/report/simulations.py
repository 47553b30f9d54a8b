"""The sections *Simulation 1–3*: per simulation its metrics table, the settling time after each set-point
step (sim 1) and its figures."""

from __future__ import annotations

from pathlib import Path
from .. import scenarios as _scenarios
from .constants import PAPER_BASELINE
from .formatting import number
from .model import Reproduction
from .tables import figure_links, report_table


def section(rep: Reproduction, page: Path) -> str:
    """One section per simulation flown, in the order of ``rep.options.sims``."""
    return "\n".join(_sim_section(rep, n, page) for n in rep.options.sims if n in rep.main)


def _sim_section(rep: Reproduction, n: int, page: Path) -> str:
    s = _scenarios.paper(n)
    parts = [f"## Simulation {n}\n",
             f"{s.description} ({s.duration:g} s; the seed compares with {PAPER_BASELINE[n].upper()}).\n",
             report_table(rep.main[n])]
    steps = rep.steps.get(n, {})
    if s.setpoint and steps and any(steps.values()):
        first = next(st for st in steps.values() if st)
        header = ["controller"] + [f"{t0:g} s (band {100 * band:.2g} cm)" for t0, band, _ in first]
        lines = ["| " + " | ".join(header) + " |", "|---|" + "--:|" * len(first)]
        for name, st in steps.items():
            cells = [number(v, 3) for _, _, v in st] if st else ["–"] * len(first)
            lines.append("| " + " | ".join([name] + cells) + " |")
        parts.append("Settling time [s] after each set-point step (2 % of the step):\n")
        parts.append("\n".join(lines) + "\n")
    parts.extend(figure_links(rep, f"sim{n}", page))
    return "\n".join(parts)
