"""The report's data, a leaf every other module may import: :class:`Options` (what runs), :class:`Reproduction`
(everything the sections render from) and :class:`Lyapunov` (the ideal-case run). Nothing here flies or
formats: :mod:`.run` fills a :class:`Reproduction`, the section modules render it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .. import scenarios as _scenarios


@dataclass
class Lyapunov:
    """The ideal-case run of SPEC §2.6 and what ``V = ½ sᵀs`` of each loop did along it."""

    t: np.ndarray
    v: Dict[str, np.ndarray]
    stats: Dict[str, Dict[str, float]]
    breaks: List[float]
    status: str


@dataclass
class Options:
    """What :func:`.run.reproduce` runs. The defaults are the full reproduction."""

    sims: Sequence[int] = _scenarios.PAPER
    controllers: Optional[Sequence[str]] = None
    """All of :func:`nnftsmc.controllers` by default."""
    plant: str = "paper"
    dt: float = 1e-3
    duration: Optional[float] = None
    """Overrides every scenario's duration [s] (a quick look; the verdicts then mean little)."""
    duration_scale: Optional[float] = None
    preset: str = "A"
    gains: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    """Per controller, over its defaults."""
    figures: bool = True
    rigid_body: bool = True
    """Also fly the scenarios on the rigid-body plant (when ``plant`` is ``"paper"``)."""
    lyapunov: bool = True
    ablation: bool = True
    """Sims with the NN learning rate set to 0."""
    tune: bool = True
    """Run the tuning searches of :mod:`nnftsmc.tuning` (minutes)."""
    continuous: bool = True
    """The continuous variant's section (:mod:`.continuous`): its runs beside the paper's law and SOSMC (when
    ``nn-nftsmc-st`` is among the controllers)."""
    nn_study: bool = True
    """The network's study (:mod:`nnftsmc.nn_study`; its sequential design, :data:`nnftsmc.nn_study.STAGES`):
    on full-length runs, or with ``study_quick``."""
    study_quick: bool = False
    """The study on a reduced grid with few seeds (for CI; its verdicts mean little)."""
    study_full: bool = False
    """The exhaustive study: every cell flies all 100 seeds (no sequential stopping; 22 700 runs, ≈ 18 min of
    the reproduction on two cores)."""

    def duration_of(self, scenario: "_scenarios.Scenario") -> Optional[float]:
        if self.duration is not None:
            return self.duration
        if self.duration_scale is not None:
            return scenario.duration * self.duration_scale
        return None

    @property
    def full_length(self) -> bool:
        return self.duration is None and self.duration_scale is None


@dataclass
class Reproduction:
    """Everything the report shows. ``main[n]`` and ``rigid[n]``: the metrics rows (:func:`.tables.report_row`) of
    simulation ``n`` per controller; ``figures[n]``: written later by :func:`.page.write_reproduction` from the
    results kept in ``_results`` while running."""

    options: Options
    main: Dict[int, List[Dict[str, Any]]] = field(default_factory=dict)
    steps: Dict[int, Dict[str, List[Tuple[float, float, float]]]] = field(default_factory=dict)
    rigid: Dict[int, List[Dict[str, Any]]] = field(default_factory=dict)
    lyapunov: Optional[Lyapunov] = None
    ablation: Dict[int, Dict[str, float]] = field(default_factory=dict)
    tuning: Dict[str, Any] = field(default_factory=dict)
    defaults_cost: Optional[Any] = None
    continuous: Dict[Any, Any] = field(default_factory=dict)
    nn_study: Optional[Any] = None
    figures: Dict[str, List[Path]] = field(default_factory=dict)
    elapsed: float = 0.0
    started: str = ""

    def row(self, n: int, controller: str, table: str = "main") -> Optional[Dict[str, Any]]:
        for r in getattr(self, table).get(n, []):
            if r["controller"] == controller:
                return r
        return None


Progress = Optional[Callable[[str], None]]
