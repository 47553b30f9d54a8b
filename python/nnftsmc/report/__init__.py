"""Metrics tables and the reproduction report (``docs/REPRODUCTION.md``, written by ``nnftsmc reproduce``).

Tables: every run's flat metrics as CSV (:func:`write_csv`), the headline ones as Markdown
(:func:`markdown_table`). The report: :func:`reproduce` flies everything the report needs and returns a
:class:`Reproduction`; :func:`write_reproduction` writes its figures, CSV files and the Markdown page, whose
numbers and verdicts are all computed from those runs (only :data:`DEVIATIONS` is fixed text); :func:`golden`
is the golden-test record of the same runs (``tests/golden/paper.json``).

Layout, in layers that import only from the layers before them (``tests/test_imports.py`` checks it). Leaves,
importing nothing from their siblings: :mod:`.constants` (names every part uses), :mod:`.model` (:class:`Options`,
:class:`Reproduction`, :class:`Lyapunov`: the data) and :mod:`.formatting` (numbers, statuses and links:
:func:`.formatting.number`). Shared pieces: :mod:`.settling` (:func:`convergence`, :func:`breakpoints`) and
:mod:`.tables` (metrics rows, CSV and Markdown tables). Then the sections, and on top :mod:`.run`
(:func:`reproduce`: the flying), :mod:`.golden_record` and
:mod:`.page` (:func:`render`, :func:`write_reproduction`, the page's header, *Set-up* and *Reproducing this
page*). One module per section of the page, in the page's order: :mod:`.verdicts`, *Set-up* (in
:mod:`.page`), :mod:`.simulations`, :mod:`.extras` (with its PID / SE(3) part in :mod:`.flight_stack`),
:mod:`.nn_contribution` (the network's study, :mod:`nnftsmc.nn_study`), :mod:`.continuous` (the continuous variant
``nn-nftsmc-st``), :mod:`.rigid_body`, :mod:`.lyapunov`, :mod:`.tuning_section`, :mod:`.deviations`.

Adding a section: write a module here with a ``section(rep: Reproduction, page: Path) -> str`` that returns
the section's Markdown (``""`` when it has nothing to show; figure links relative to ``page`` via
:func:`.tables.figure_links`), and put it at its place in :data:`.page.SECTIONS`, the ordered list
:func:`render` assembles the page from. If it needs runs of its own, fly them in :func:`reproduce` (behind an
:class:`Options` flag) and keep their results in a field of :class:`Reproduction`.
"""

from __future__ import annotations

from . import continuous, nn_contribution
from .constants import PAPER_BASELINE, PROPOSED, RIGID_LABEL
from .deviations import DEVIATIONS
from .flight_stack import SLIDING
from .formatting import Column, number
from .golden_record import GOLDEN_METRICS, golden, write_golden
from .lyapunov import REACH, RECOVER
from .model import Lyapunov, Options, Progress, Reproduction
from .page import render, write_reproduction
from .rigid_body import RIGID_COLUMNS
from .run import reproduce
from .settling import SETTLING_FRACTION, breakpoints, convergence
from .tables import (
    LEGEND,
    MARKDOWN_COLUMNS,
    REPORT_COLUMNS,
    markdown_table,
    rows,
    write_csv,
    write_markdown,
    write_report,
)
from .verdicts import CLAIM_STEADY, TARGET_STEADY

__all__ = [
    "rows",
    "write_csv",
    "write_markdown",
    "write_report",
    "markdown_table",
    "MARKDOWN_COLUMNS",
    "convergence",
    "Options",
    "Reproduction",
    "reproduce",
    "write_reproduction",
    "golden",
    "write_golden",
    "GOLDEN_METRICS",
    "DEVIATIONS",
    "PAPER_BASELINE",
]
