"""Figures like the paper's Figs. 4–13 for one or several controllers on one scenario: position against the
reference, attitude, tracking errors, control inputs, and the path in 3-D.

Every function takes one :class:`~nnftsmc.simulation.SimulationResult` or a sequence of them (same scenario)
and returns a :class:`matplotlib.figure.Figure` drawn with the Agg canvas (no display, no global pyplot
state); :func:`save_figures` writes them all as PNG.
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .simulation import SimulationResult

__all__ = [
    "plot_position",
    "plot_attitude",
    "plot_errors",
    "plot_steady_errors",
    "plot_inputs",
    "plot_path",
    "save_figures",
    "FIGURES",
]

Results = Union[SimulationResult, Sequence[SimulationResult]]

_REFERENCE = dict(color="black", linestyle="--", linewidth=1.2, label="reference")
_SMOOTHED = dict(color="0.55", linestyle=":", linewidth=1.2, label="reference (smoothed)")


def _as_list(results: Results) -> List[SimulationResult]:
    items = [results] if isinstance(results, SimulationResult) else list(results)
    if not items:
        raise ValueError("results: expected at least one SimulationResult")
    names = {r.scenario.name for r in items}
    if len(names) > 1:
        raise ValueError(f"results: expected one scenario, got {sorted(names)}")
    return items


def _figure(rows: int, title: str, height: float = 2.1) -> Tuple[Figure, np.ndarray]:
    fig = Figure(figsize=(9.0, 0.8 + height * rows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(rows, 1, sharex=True))
    fig.suptitle(title)
    return fig, axes


def _longest(rs: Sequence[SimulationResult]) -> SimulationResult:
    """The run that lasted longest: it carries the reference over the whole horizon (others may have diverged)."""
    return max(rs, key=len)


def _label(r: SimulationResult) -> str:
    if r.completed:
        return r.controller
    return f"{r.controller} (diverged at {r.diverged_at:.2f} s: {r.divergence})"


def _colors(results: Sequence[SimulationResult]) -> Dict[str, str]:
    return {r.controller: f"C{i % 10}" for i, r in enumerate(results)}


def _mark_divergence(ax, r: SimulationResult, y: np.ndarray, color: str) -> None:
    if not r.completed and len(r.t):
        ax.plot(r.t[-1], y[-1], marker="x", color=color, markersize=8, linestyle="none")


def _title(results: Sequence[SimulationResult], what: str) -> str:
    s = results[0].scenario
    return f"{s.name}: {what} ({results[0].plant} plant)"


def _finish(fig: Figure, axes: np.ndarray) -> None:
    axes[-1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    # as many columns as fit the figure's width (about 110 characters of small text)
    widest = max(len(label) for label in unique)
    ncol = max(1, min(len(unique), 4, 110 // (widest + 6)))
    fig.legend(unique.values(), unique.keys(), loc="outside lower center", ncol=ncol, fontsize="small")


def plot_position(results: Results) -> Figure:
    """``x, y, z`` against the reference (the paper's Figs. 4, 8, 11)."""
    rs = _as_list(results)
    fig, axes = _figure(3, _title(rs, "position"))
    colors = _colors(rs)
    longest = _longest(rs)
    for i, (ax, name) in enumerate(zip(axes, ("x", "y", "z"))):
        ax.plot(longest.t, longest.position_ref[:, i], **_REFERENCE)
        if longest.scenario.setpoint:
            ax.plot(longest.t, longest.controller_position_ref[:, i], **_SMOOTHED)
        for r in rs:
            ax.plot(r.t, r.position[:, i], color=colors[r.controller], linewidth=1.0, label=_label(r))
            _mark_divergence(ax, r, r.position[:, i], colors[r.controller])
        ax.set_ylabel(f"{name} [m]")
    _finish(fig, axes)
    return fig


def _grid(rs: Sequence[SimulationResult], columns: Sequence[str], title: str) -> Tuple[Figure, np.ndarray]:
    """One row per controller, one column per channel, each panel on its own scale: a chattering law would
    otherwise flatten every other law to a line."""
    fig = Figure(figsize=(3.0 * len(columns) + 0.8, 1.2 + 1.7 * len(rs)), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(rs), len(columns), sharex=True, squeeze=False)
    fig.suptitle(_title(rs, title))
    for ax, label in zip(axes[0], columns):
        ax.set_title(label, fontsize="medium")
    for row, r in zip(axes, rs):
        row[0].set_ylabel(r.controller if r.completed else f"{r.controller}\n(diverged at {r.diverged_at:.2f} s)", fontsize="small")
        for ax in row:
            ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    return fig, axes


def plot_attitude(results: Results) -> Figure:
    """``φ, θ, ψ`` [deg] (Figs. 5, 9, 12), one row per controller, with its commanded attitude dashed."""
    rs = _as_list(results)
    fig, axes = _grid(rs, ("φ [deg]", "θ [deg]", "ψ [deg]"), "attitude (dashed: commanded)")
    colors = _colors(rs)
    for row, r in zip(axes, rs):
        c = colors[r.controller]
        for i, ax in enumerate(row):
            ax.plot(r.t, np.degrees(r.attitude_ref[:, i]), color="black", linewidth=0.7, linestyle="--")
            ax.plot(r.t, np.degrees(r.attitude[:, i]), color=c, linewidth=0.8)
            _mark_divergence(ax, r, np.degrees(r.attitude[:, i]), c)
    return fig


def plot_errors(results: Results, start: Optional[float] = None) -> Figure:
    """Tracking errors ``e = p − p_ref`` per axis (Figs. 6, 10, 13), with the RMSE in the legend; from
    ``start`` [s] on only, when given (to see the steady state at its own scale)."""
    rs = _as_list(results)
    what = "position tracking error" if start is None else f"position tracking error from t = {start:g} s"
    fig, axes = _figure(3, _title(rs, what))
    colors = _colors(rs)
    for i, (ax, name) in enumerate(zip(axes, ("x", "y", "z"))):
        for r in rs:
            keep = slice(None) if start is None else r.t >= start
            e = r.position_error[keep, i]
            if start is None:
                label = f"{_label(r)}, RMSE ‖e‖ = {r.metrics['rmse_norm']:.3g} m"
            else:
                label = f"{_label(r)}, steady RMS ‖e‖ = {r.metrics['steady_state_rms_norm']:.3g} m"
            ax.plot(r.t[keep], e, color=colors[r.controller], linewidth=1.0, label=label)
            if len(e):
                _mark_divergence(ax, r, e, colors[r.controller])
        ax.axhline(0.0, color="black", linewidth=0.6)
        ax.set_ylabel(f"e_{name} [m]")
    _finish(fig, axes)
    return fig


def plot_inputs(results: Results) -> Figure:
    """Control inputs ``U, τφ, τθ, τψ`` (Fig. 7), one row per controller."""
    rs = _as_list(results)
    fig, axes = _grid(rs, ("U [N]", "τφ [N m]", "τθ [N m]", "τψ [N m]"), "control inputs")
    colors = _colors(rs)
    for row, r in zip(axes, rs):
        for i, ax in enumerate(row):
            u = r.thrust if i == 0 else r.torque[:, i - 1]
            ax.plot(r.t, u, color=colors[r.controller], linewidth=0.6)
            _mark_divergence(ax, r, u, colors[r.controller])
    return fig


def plot_path(results: Results) -> Figure:
    """The flown path in 3-D against the reference."""
    rs = _as_list(results)
    fig = Figure(figsize=(7.5, 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    colors = _colors(rs)
    ref = _longest(rs).position_ref
    ax.plot(ref[:, 0], ref[:, 1], ref[:, 2], **_REFERENCE)
    for r in rs:
        p = r.position
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=colors[r.controller], linewidth=1.0, label=_label(r))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(_title(rs, "path"))
    ax.legend(loc="upper left", fontsize="small")
    return fig


def plot_steady_errors(results: Results) -> Figure:
    """``|e_x|, |e_y|, |e_z|`` on a log scale over the scenario's steady-state window (the metrics' final
    window): the controllers' steady errors differ by orders of magnitude, and on a linear scale the smallest
    would be a flat line at zero."""
    rs = _as_list(results)
    start = float(rs[0].metrics["steady_state_start"])
    fig, axes = _figure(3, _title(rs, f"|position tracking error| from t = {start:g} s (log scale)"))
    colors = _colors(rs)
    for i, (ax, name) in enumerate(zip(axes, ("x", "y", "z"))):
        for r in rs:
            keep = r.t >= start
            if not np.any(keep):
                continue
            e = np.abs(r.position_error[keep, i])
            label = f"{_label(r)}, steady RMS ‖e‖ = {r.metrics['steady_state_rms_norm']:.3g} m"
            ax.semilogy(r.t[keep], np.maximum(e, 1e-12), color=colors[r.controller], linewidth=0.8, label=label)
        ax.set_ylabel(f"|e_{name}| [m]")
        lo, hi = ax.get_ylim()
        ax.set_ylim(max(lo, 1e-9), hi)
    _finish(fig, axes)
    return fig


#: Figure kinds :func:`save_figures` writes, by file suffix.
FIGURES = {
    "position": plot_position,
    "attitude": plot_attitude,
    "errors": plot_errors,
    "errors_steady": plot_steady_errors,
    "inputs": plot_inputs,
    "path": plot_path,
}


def save_figures(
    results: Results,
    out_dir: Union[str, Path],
    prefix: Optional[str] = None,
    kinds: Optional[Sequence[str]] = None,
    dpi: int = 110,
) -> List[Path]:
    """Writes ``{prefix}_{kind}.png`` into ``out_dir`` for each kind of :data:`FIGURES` (all by default);
    ``prefix`` defaults to the scenario's name. Returns the paths written."""
    rs = _as_list(results)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    prefix = prefix or rs[0].scenario.name
    kinds = list(kinds) if kinds is not None else list(FIGURES)
    unknown = [k for k in kinds if k not in FIGURES]
    if unknown:
        raise ValueError(f"kinds: unknown figure kinds {unknown} (known: {', '.join(FIGURES)})")
    paths = []
    for kind in kinds:
        fig = FIGURES[kind](rs)
        path = out / f"{prefix}_{kind}.png"
        fig.savefig(path, dpi=dpi)
        paths.append(path)
    return paths
