"""The verdicts on flown cells: issue 11's (:func:`verdicts`: NN-NFTSMC against SE3Control, a ratio limit by
trajectory) and the study's of issue 18 (:func:`study_verdicts`: NN-NFTSMC against the best of every peer)."""

from __future__ import annotations

from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

from .matrix import BASELINE, STUDIED, TRANSIENT

#: Issue 11's verdicts judge these two; other controllers' flights are reported, not judged.
CONTROLLERS = (STUDIED, BASELINE)
#: The ratio criterion, NN-NFTSMC's RMS after the transient over SE3Control's, by trajectory.
RATIO_LIMIT = {"circle": 1.0 / 5.0, "forward": 1.0 / 5.0, "step": 1.5}
#: The study's aim (issue 18): NN-NFTSMC's RMS at most this fraction of the best peer's.
AIM = 0.5

Cell = Tuple[str, str, str, int]


def length(metres: Optional[float]) -> str:
    """A length for the pages: mm below a metre, m from one, 3 significant digits."""
    if metres is None:
        return "–"
    if metres >= 1.0:
        return f"{metres:.3g} m"
    return f"{metres * 1e3:.3g} mm"


def flight_status(f: Mapping[str, Any]) -> str:
    """A failed flight in a few words: the exit and when, or the error that broke the completion bound."""
    if f["exit"] == "TIMEOUT" and f["finite"]:
        return f"error {length(f['max_after'])} after {TRANSIENT:g} s"
    return f"{f['exit']} at {f['end_time']:.2f} s"


def flew_to_the_end(f: Mapping[str, Any]) -> bool:
    """Timed out with finite states: its RMS covers the whole measured window (a ratio is then meaningful, even
    when the flight broke the completion bound)."""
    return f["exit"] == "TIMEOUT" and f["finite"] and f["rms_after"] is not None


# --- issue 11 --------------------------------------------------------------------------------------------------


def cell_of(flight: Mapping[str, Any]) -> Cell:
    """The cell of a flight (or of a verdict), issue 11's: (vehicle, trajectory, wind, rate)."""
    return (flight["vehicle"], flight["trajectory"], flight["wind"], int(flight["rate"]))


def verdicts(flights: Iterable[Mapping[str, Any]]) -> List[Dict[str, Any]]:
    """One verdict per (vehicle, trajectory, wind, rate) flown with NN-NFTSMC or SE3Control, in the order of first
    appearance (the verdicts judge these two; other controllers' flights are reported, not judged):

    - ``completes``: each of their flights in the cell completes (``failed``: the controllers whose flight does
      not);
    - ``ratio_passes``: NN-NFTSMC's RMS after the transient is at most ``RATIO_LIMIT[trajectory]`` times
      SE3Control's, both flights completing (``ratio``: the quotient when both flights ran to the time-out,
      ``limit``); None when either controller was not flown;
    - ``passes``: both (the ratio only when evaluated).
    """
    cells: Dict[Cell, Dict[str, Mapping[str, Any]]] = {}
    for f in flights:
        cells.setdefault(cell_of(f), {})[f["controller"]] = f
    out = []
    for (vehicle, trajectory, wind, rate), by_controller in cells.items():
        judged = {c: f for c, f in by_controller.items() if c in CONTROLLERS}
        if not judged:
            continue
        failed = [c for c, f in judged.items() if not f["completes"]]
        studied, baseline = by_controller.get(STUDIED), by_controller.get(BASELINE)
        limit = RATIO_LIMIT[trajectory]
        ratio = ratio_passes = None
        if studied is not None and baseline is not None:
            if flew_to_the_end(studied) and flew_to_the_end(baseline) and baseline["rms_after"] > 0:
                ratio = studied["rms_after"] / baseline["rms_after"]
            ratio_passes = bool(studied["completes"] and baseline["completes"] and ratio is not None and ratio <= limit)
        out.append(
            {
                "vehicle": vehicle,
                "trajectory": trajectory,
                "wind": wind,
                "rate": rate,
                "completes": not failed,
                "failed": failed,
                "ratio": ratio,
                "limit": limit,
                "ratio_passes": ratio_passes,
                "passes": not failed and ratio_passes is not False,
            }
        )
    return out


def summary(cells: Sequence[Mapping[str, Any]]) -> List[Tuple[str, int, int]]:
    """``(criterion, cells passing, cells evaluated)`` for each criterion and for all of them."""
    tracking = [c for c in cells if c["trajectory"] != "step" and c["ratio_passes"] is not None]
    step = [c for c in cells if c["trajectory"] == "step" and c["ratio_passes"] is not None]
    return [
        (f"every flight completes ({', '.join(CONTROLLERS)})", sum(c["completes"] for c in cells), len(cells)),
        (
            f"circle, forward: {STUDIED} RMS ≤ {BASELINE} RMS / {1 / RATIO_LIMIT['circle']:g}",
            sum(c["ratio_passes"] for c in tracking),
            len(tracking),
        ),
        (
            f"step: {STUDIED} RMS ≤ {RATIO_LIMIT['step']:g} × {BASELINE} RMS",
            sum(c["ratio_passes"] for c in step),
            len(step),
        ),
        ("every criterion", sum(c["passes"] for c in cells), len(cells)),
    ]


def describe_failure(cell: Mapping[str, Any], flights: Sequence[Mapping[str, Any]]) -> str:
    """One line saying why a cell fails."""
    name = f"{cell['vehicle']} {cell['trajectory']} {cell['wind']} {cell['rate']} Hz"
    reasons = []
    for f in flights:
        if cell_of(f) == cell_of(cell) and f["controller"] in cell["failed"]:
            reasons.append(f"{f['controller']} {flight_status(f)}")
    if cell["ratio_passes"] is False and cell["ratio"] is not None:
        reasons.append(f"ratio {cell['ratio']:.3g} > {cell['limit']:.3g}")
    return f"{name}: " + "; ".join(reasons)


# --- the study of issue 18 -------------------------------------------------------------------------------------

StudyCell = Tuple[str, str, str, str, int]


def study_cell_of(flight: Mapping[str, Any]) -> StudyCell:
    """The study's cell: (vehicle, trajectory, wind, sensing, rate); a flight without ``sensing`` is issue 11's,
    on a perfect state."""
    return (flight["vehicle"], flight["trajectory"], flight["wind"], flight.get("sensing", "perfect"),
            int(flight["rate"]))


def study_verdicts(flights: Iterable[Mapping[str, Any]]) -> List[Dict[str, Any]]:
    """One verdict per study cell where NN-NFTSMC and at least one peer flew, in the order of first appearance.
    The peers are every other controller flown in the cell.

    - ``completes_passes``: NN-NFTSMC completes, or no peer does (``completing_peers``: the peers that do);
    - ``best_peer``, ``best_rms``: the completing peer with the smallest RMS after the transient (None when none
      completes); ``ratio``: NN-NFTSMC's RMS over it, both completing (else None);
    - ``rms_passes``: ``ratio ≤ 1`` (None when not evaluated: no completing peer, or NN-NFTSMC does not
      complete — that loss is counted by ``completes_passes``);
    - ``aim``: ``ratio ≤ AIM`` (None when not evaluated);
    - ``passes``: ``completes_passes`` and ``rms_passes`` is not False; ``none_completes``: nobody completes.
    """
    cells: Dict[StudyCell, Dict[str, Mapping[str, Any]]] = {}
    for f in flights:
        cells.setdefault(study_cell_of(f), {})[f["controller"]] = f
    out = []
    for key, by_controller in cells.items():
        ours = by_controller.get(STUDIED)
        peers = {c: f for c, f in by_controller.items() if c != STUDIED}
        if ours is None or not peers:
            continue
        completing = {c: f for c, f in peers.items() if f["completes"]}
        best = min(completing, key=lambda c: completing[c]["rms_after"]) if completing else None
        best_rms = completing[best]["rms_after"] if best is not None else None
        ratio = None
        if best is not None and ours["completes"]:
            ratio = ours["rms_after"] / best_rms if best_rms > 0 else (0.0 if ours["rms_after"] == 0 else None)
        completes_passes = bool(ours["completes"] or not completing)
        rms_passes = None if ratio is None else bool(ratio <= 1.0)
        out.append(
            {
                "vehicle": key[0],
                "trajectory": key[1],
                "wind": key[2],
                "sensing": key[3],
                "rate": key[4],
                "ours": ours,
                "peers": sorted(peers),
                "completing_peers": sorted(completing),
                "completes_passes": completes_passes,
                "best_peer": best,
                "best_rms": best_rms,
                "ratio": ratio,
                "rms_passes": rms_passes,
                "aim": None if ratio is None else bool(ratio <= AIM),
                "passes": completes_passes and rms_passes is not False,
                "none_completes": not ours["completes"] and not completing,
            }
        )
    return out


def study_summary(cells: Sequence[Mapping[str, Any]]) -> List[Tuple[str, int, int]]:
    """``(criterion, cells passing, cells evaluated)`` of the study."""
    rms = [c for c in cells if c["rms_passes"] is not None]
    return [
        (f"{STUDIED} completes wherever a peer completes", sum(c["completes_passes"] for c in cells), len(cells)),
        (f"{STUDIED} RMS ≤ the best completing peer's", sum(c["rms_passes"] for c in rms), len(rms)),
        (f"{STUDIED} RMS ≤ {AIM:g} × the best peer's (the aim)", sum(c["aim"] for c in rms), len(rms)),
        ("every criterion", sum(c["passes"] for c in cells), len(cells)),
    ]


def losses(cells: Sequence[Mapping[str, Any]]) -> List[Mapping[str, Any]]:
    """The cells where NN-NFTSMC loses: it does not complete where a peer does, or its RMS exceeds the best
    completing peer's."""
    return [c for c in cells if not c["passes"]]


def summary_lines(rows: Sequence[Tuple[str, int, int]]) -> List[str]:
    """The pages' summary table of ``(criterion, passing, evaluated)`` rows."""
    out = ["| criterion | cells passing |", "|---|---|"]
    for criterion, passing, evaluated in rows:
        out.append(f"| {criterion} | {passing} / {evaluated} |" if evaluated else f"| {criterion} | not evaluated |")
    return out
