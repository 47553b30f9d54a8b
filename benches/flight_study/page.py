"""The study's page (``docs/FLIGHT_STUDY.md``) and figures (``docs/figures/flight_*.png``), computed from the
flights' records; the records' JSON (:func:`write_json`, :func:`read_json`) regenerates both, nothing flown."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from nnftsmc.report.stamp import machine_lines

from .matrix import (
    COMPLETION_BOUND,
    FULL_GRID,
    NOISE_FIGURE_PRESET,
    NOISE_SCALES,
    SPEED_FRACTIONS,
    STUDY_CONTROLLERS,
    TRANSIENT,
    TURBULENCE_MEAN,
    TURBULENCE_SEED,
    TURBULENCE_SIGMA,
    TURBULENCE_TIME,
    CONSTANT_WIND,
    VEHICLES,
    describe_trajectory,
    figure_point,
    grid_tasks,

)
from .verdicts import summary_lines
from .fly import LOST_BOUND
from .verdicts import AIM, flight_status, flew_to_the_end, length, losses, study_summary, study_verdicts

FIGURES = {"noise": "flight_noise.png", "speed": "flight_speed.png"}


def write_json(path: Path, meta: Mapping[str, Any], flights: Sequence[Mapping[str, Any]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"meta": meta, "flights": list(flights)}, indent=1) + "\n", encoding="utf-8")


def read_json(path: Path) -> Tuple[Dict[str, Any], List[Dict[str, Any]]]:
    data = json.loads(path.read_text(encoding="utf-8"))
    return data["meta"], data["flights"]


def _rms(f: Optional[Mapping[str, Any]]) -> str:
    if f is None:
        return "–"
    if not f["completes"]:
        return f"**{flight_status(f)}**"
    return f"{f['rms_after'] * 1e3:.3g}"


def _order(values: Sequence[str], known: Sequence[str]) -> List[str]:
    return sorted(values, key=lambda v: (known.index(v) if v in known else len(known), v))


def full_grid_size() -> int:
    """The number of flights of :data:`FULL_GRID` (``se3-tuned`` included)."""
    return len(grid_tasks(FULL_GRID))


def estimate(flights: Sequence[Mapping[str, Any]], jobs: int) -> Optional[Tuple[float, float]]:
    """``(CPU seconds, wall seconds on jobs processes)`` the full grid would take at the measured mean CPU time
    per flight of each rate (None when a rate of the grid was not flown)."""
    per_rate: Dict[int, List[float]] = {}
    for f in flights:
        per_rate.setdefault(int(f["rate"]), []).append(float(f["cpu_time"]))
    if any(r not in per_rate for r in FULL_GRID["rates"]):
        return None
    mean = {r: sum(v) / len(v) for r, v in per_rate.items()}
    cpu = sum(mean[int(t[4])] for t in grid_tasks(FULL_GRID))
    return cpu, cpu / max(jobs, 1)


def cells_table(vehicle: str, cells: Sequence[Mapping[str, Any]], flights: Sequence[Mapping[str, Any]],
                controllers: Sequence[str]) -> str:
    """Every cell of a vehicle: the RMS of each controller [mm], the best completing peer, the ratio, the verdict."""
    by_key = {(f["vehicle"], f["trajectory"], f["wind"], f.get("sensing", "perfect"), int(f["rate"]),
               f["controller"]): f for f in flights}
    head = ["trajectory", "wind", "sensing", "rate"] + list(controllers) + ["best peer", "ratio", "verdict"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in cells:
        if c["vehicle"] != vehicle:
            continue
        key = (c["vehicle"], c["trajectory"], c["wind"], c["sensing"], c["rate"])
        entries = [f"`{c['trajectory']}`", f"`{c['wind']}`", f"`{c['sensing']}`", str(c["rate"])]
        entries += [_rms(by_key.get(key + (name,))) for name in controllers]
        entries += [c["best_peer"] or "none completes", "–" if c["ratio"] is None else f"{c['ratio']:.3g}",
                    "pass" if c["passes"] else "**loss**"]
        rows.append("| " + " | ".join(entries) + " |")
    return "\n".join(rows)


def losses_table(cells: Sequence[Mapping[str, Any]], flights: Sequence[Mapping[str, Any]]) -> Optional[str]:
    """Every cell where NN-NFTSMC loses, with its numbers and every peer's."""
    lost = losses(cells)
    if not lost:
        return None
    by_key = {(f["vehicle"], f["trajectory"], f["wind"], f.get("sensing", "perfect"), int(f["rate"]),
               f["controller"]): f for f in flights}
    rows = ["| vehicle | trajectory | wind | sensing | rate | why | nn-nftsmc | best peer | ratio | every peer [mm] |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for c in lost:
        key = (c["vehicle"], c["trajectory"], c["wind"], c["sensing"], c["rate"])
        why = "does not complete where a peer does" if not c["completes_passes"] else "RMS above the best peer's"
        best = f"{c['best_peer']} {length(c['best_rms'])}" if c["best_peer"] else "–"
        peers = ", ".join(f"{p} {_rms(by_key.get(key + (p,)))}" for p in c["peers"])
        ratio = "–" if c["ratio"] is None else f"{c['ratio']:.3g}"
        rows.append(
            f"| {c['vehicle']} | `{c['trajectory']}` | `{c['wind']}` | `{c['sensing']}` | {c['rate']} | {why} "
            f"| {_rms(c['ours'])} | {best} | {ratio} "
            f"| {peers} |"
        )
    return "\n".join(rows)


def incomplete_table(flights: Sequence[Mapping[str, Any]]) -> Optional[str]:
    failed = [f for f in flights if not f["completes"]]
    if not failed:
        return None
    rows = ["| vehicle | trajectory | wind | sensing | rate | controller | exit | end [s] | max error after 2 s | note |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for f in failed:
        note = f["error"] or ("; ".join(f["warnings"]) if f["warnings"] else "")
        rows.append(
            f"| {f['vehicle']} | `{f['trajectory']}` | `{f['wind']}` | `{f.get('sensing', 'perfect')}` | {f['rate']} "
            f"| {f['controller']} | {f['exit']} | {f['end_time']:.2f} | {length(f['max_after'])} "
            f"| {note.replace('|', '/')[:160]} |"
        )
    return "\n".join(rows)


def _is_figure_flight(f: Mapping[str, Any]) -> bool:
    return "@" in f["trajectory"] or "*" in f.get("sensing", "") or f.get("design") is not None


def render_study(meta: Mapping[str, Any], flights: Sequence[Mapping[str, Any]],
                 figure_flights: Sequence[Mapping[str, Any]] = ()) -> str:
    """The study's Markdown page: computed header, summary, losses and tables, then :data:`ABOUT` (fixed text)."""
    flights = [f for f in flights if not _is_figure_flight(f)]
    cells = study_verdicts(flights)
    m = meta["machine"]
    controllers = _order({f["controller"] for f in flights}, STUDY_CONTROLLERS)
    cpu = sum(f["cpu_time"] for f in flights)
    est = estimate(flights, meta["jobs"])
    full = full_grid_size()
    out = [
        "# RotorPy flight study: sensing, agile trajectories and the strongest peers (issue 18)",
        "",
        f"<!-- Written by `{meta['command']}`; regenerate with "
        "`python benches/flight.py study --from-json docs/figures/flight_study.json"
        + (" --figures-json docs/figures/flight_figures.json" if figure_flights else "")
        + " --out docs/FLIGHT_STUDY.md`; the figures with `python benches/flight.py figures --from-json "
        "docs/figures/flight_figures.json --study-json docs/figures/flight_study.json`. -->",
        "",
        "## What was flown (computed)",
        "",
        f"- **Grid**: {meta['grid']} — {len(flights)} flights in {len(cells)} cells, {meta['duration']:g} s each"
        + (f" (**{meta['planned'] - len(flights)} of its {meta['planned']} planned flights not flown**: the run's "
           "deadline came first; the cells below are those flown)" if meta.get("planned", len(flights)) > len(flights)
           else "") + ":",
    ]
    for g in meta["grids"]:
        out.append(
            f"  - vehicles {', '.join(g['vehicles'])} × trajectories {', '.join(g['trajectories'])} × winds "
            f"{', '.join(g['winds'])} × sensing {', '.join(g['sensing'])} × rates "
            f"{', '.join(map(str, g['rates']))} Hz × controllers {', '.join(g['controllers'])}"
        )
    if meta.get("skipped"):
        out.append(f"- **Not flown**: {', '.join(meta['skipped'])} — not available in this installation "
                   f"(`nnftsmc.integrations.rotorpy.PEERS` has no such entry).")
    if meta.get("skipped_cells"):
        out.append("- **Not flown where the peer has no controller**: " + "; ".join(
            f"{c} on {v} at {r} Hz" for c, v, r in meta["skipped_cells"]) + " (no tuned gains cached for that "
            "vehicle and rate: `python -m nnftsmc.integrations.rotorpy tune-se3` writes them).")
    out += [
        f"- **Run**: {meta['date']}; {meta['wall_time']:.0f} s wall on {meta['jobs']} process(es), {cpu:.0f} s of "
        f"flight CPU time; load average before {meta.get('load_before')}, after {meta.get('load_after')}.",
        *machine_lines(m),
        f"- **The full grid** (`python benches/flight.py study --grid full --jobs N`): {full} flights "
        + (f"(≈ {est[0] / 3600:.1g} h of CPU at this run's mean CPU time per flight and rate, ≈ {est[1] / 3600:.2g} h "
           f"wall on {meta['jobs']} processes)." if est else "(no estimate: a rate of it was not flown)."),
        "",
        "## Summary (computed)",
        "",
        *summary_lines(study_summary(cells)),
    ]
    nobody = [c for c in cells if c["none_completes"]]
    out += ["", f"Cells where no controller completes: {len(nobody)}."]
    lost = losses_table(cells, flights)
    out += ["", "## Where NN-NFTSMC loses (computed)", ""]
    out += [lost] if lost else ["Nowhere in this grid."]
    for vehicle in _order({c["vehicle"] for c in cells}, list(VEHICLES)):
        out += ["", f"## {VEHICLES[vehicle].label} (computed)", "",
                f"T/W {VEHICLES[vehicle].thrust_to_weight:.2g}; "
                + "; ".join(f"`{t}`: {describe_trajectory(vehicle, t)}"
                            for t in _order({c['trajectory'] for c in cells if c['vehicle'] == vehicle},
                                            FULL_GRID["trajectories"]))
                + f". RMS of ‖x − x_d‖ after {TRANSIENT:g} s [mm].", "",
                cells_table(vehicle, cells, flights, controllers)]
    failed = incomplete_table(flights)
    if failed:
        out += ["", "## Flights that do not complete (computed)", "", failed]
    if figure_flights:
        out += ["", "## Figures (computed)", "", *figure_notes(figure_flights)]
    out += ["", "## About this study (fixed text)", "", ABOUT]
    return "\n".join(out)


def figure_notes(figure_flights: Sequence[Mapping[str, Any]]) -> List[str]:
    """What the figures show, computed from their flights (the scales and speeds flown)."""
    noise = sorted({x for f in figure_flights for what, x in figure_point(f) if what == "noise"})
    speed = sorted({x for f in figure_flights for what, x in figure_point(f) if what == "speed"})
    return [
        f"{len(figure_flights)} flights of `python benches/flight.py figures` (and the study's own where they are "
        "figure points), 100 Hz, calm air:",
        "",
        f"- `docs/figures/{FIGURES['noise']}`: RMS against the noise level on the slow circle — the "
        f"`{NOISE_FIGURE_PRESET}` estimate with every standard deviation and bias × "
        f"{', '.join(f'{k:g}' for k in noise)}; our laws designed once for the unscaled `{NOISE_FIGURE_PRESET}` "
        "(the adapter's default), the peers given the same estimate errors.",
        f"- `docs/figures/{FIGURES['speed']}`: RMS against speed on circles, a perfect state — "
        f"{', '.join(f'{v:.2g}' for v in speed)} m/s over the vehicles (each vehicle's slow circle, its fast one "
        "and those between that were flown).",
        "",
        "Hollow markers: the flight did not complete (it ran to the time-out but left the "
        f"{COMPLETION_BOUND} m bound); missing: it stopped early.",
    ]


def figures(figure_flights: Sequence[Mapping[str, Any]], outdir: Path) -> List[Path]:
    """The two PNG figures from the figure flights; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vehicles = _order({f["vehicle"] for f in figure_flights}, list(VEHICLES))
    controllers = _order({f["controller"] for f in figure_flights}, STUDY_CONTROLLERS)
    outdir.mkdir(parents=True, exist_ok=True)
    written = []
    for kind in ("noise", "speed"):
        fig, axes = plt.subplots(1, len(vehicles), figsize=(4.2 * len(vehicles), 3.6), squeeze=False)
        for ax, vehicle in zip(axes[0], vehicles):
            for i, c in enumerate(controllers):
                points = []
                for f in figure_flights:
                    if f["vehicle"] != vehicle or f["controller"] != c:
                        continue
                    xs_of = [x for what, x in figure_point(f) if what == kind]
                    if not xs_of:
                        continue
                    x = xs_of[0]
                    if flew_to_the_end(f):
                        points.append((x, f["rms_after"] * 1e3, f["completes"]))
                points.sort()
                if not points:
                    continue
                xs, ys, ok = zip(*points)
                line, = ax.plot(xs, ys, "-", label=c, color=f"C{i}", alpha=0.8)
                ax.scatter([x for x, _, k in points if k], [y for _, y, k in points if k], color=line.get_color(), s=18)
                ax.scatter([x for x, _, k in points if not k], [y for _, y, k in points if not k],
                           facecolors="none", edgecolors=line.get_color(), s=40)
            ax.set_yscale("log")
            ax.set_title(VEHICLES[vehicle].label)
            ax.set_xlabel(f"{NOISE_FIGURE_PRESET} errors × k" if kind == "noise" else "circle speed [m/s]")
            ax.grid(True, which="both", alpha=0.3)
        axes[0][0].set_ylabel(f"RMS ‖x − x_d‖ after {TRANSIENT:g} s [mm]")
        # one legend beside the panels, so that it hides no point
        legend = {}
        for ax in axes[0]:
            for handle, label in zip(*ax.get_legend_handles_labels()):
                legend.setdefault(label, handle)
        fig.legend(list(legend.values()), list(legend), loc="center right", fontsize=8)
        fig.suptitle("RMS against noise level (slow circle, 100 Hz)" if kind == "noise"
                     else "RMS against speed (circles, perfect state, 100 Hz)")
        fig.tight_layout(rect=(0.0, 0.0, 0.94, 1.0))
        path = outdir / FIGURES[kind]
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def _vector(v: Sequence[float]) -> str:
    return "(" + ", ".join(f"{c:g}" for c in v) + ")"


ABOUT = f"""\
**Criteria (issue 18, item 5).** A flight *completes* when RotorPy's only exit is the time-out, every state is
finite and ‖x − x_d‖ stays below {COMPLETION_BOUND} m after the first {TRANSIENT:g} s (as in docs/FLIGHT.md). A
cell is (vehicle, trajectory, wind, sensing, rate); the peers are every other controller flown in it. NN-NFTSMC
*loses* a cell when it does not complete where a peer completes, or when its RMS of ‖x − x_d‖ after
{TRANSIENT:g} s exceeds the best completing peer's (ratio > 1). The aim, ratio ≤ {AIM:g}, is counted, not
required. Every losing cell is in the losses table with every controller's number. A flight whose error
exceeds {LOST_BOUND:g} m ends there as `LOST` (it cannot complete any more); RotorPy's own exits are those of
docs/FLIGHT.md.

**Controllers.** Ours — `nn-nftsmc`, `indi` (differential-flatness feedforward, INDI attitude loop), `px4`
(PX4's cascade) — are `RotorPyController(quad_params, name)` with their flight rules for the vehicle at the
adapter's design rate, 100 Hz: under an estimate `RotorPyController(quad_params, name, noise=preset)`, whose
flight rule then designs for that estimate; on a perfect state no `noise`, so the rule designs for its default
estimator `ekf-mocap` (what a user who says nothing gets). `se3` is RotorPy's `SE3Control` with its default
gains; `se3-tuned` the same law with gains from the tuning search of issue 18, flown when
`nnftsmc.integrations.rotorpy.PEERS` provides it. The peers are given the same estimate errors: the same
`nnftsmc.Sensor` (noise dict and seed) measures our state, converted back to RotorPy's quaternion and body rate.

**Sensing.** `perfect`, and the presets of `nnftsmc.NOISE_PRESETS` (their figures and sources are in
`nnftsmc`'s documentation of the presets): `mocap`, `ekf-mocap` (the default estimator), `ekf-gnss` (whose
0.5 m, 60 s correlated position error no controller can see: it is tracking error by construction, and cells
under it measure who degrades least).

**Trajectories** (each vehicle's sizes on its section): `circle` — RotorPy's `ThreeDCircularTraj` at 0.2 Hz
(issue 11's); `circle-fast` — the same radius at a centripetal acceleration of 0.3 g·√((T/W)² − 1) (that
fraction of what full thrust holds level), at most 1.5 g: Hummingbird 1.5 g, Crazyflie ≈ 0.5 g; `figure8` — x =
A sin ωt, y = (A/4) sin 2ωt with the heading along the velocity (forward yaw, analytic rate and acceleration),
peak acceleration half the fast circle's, its heading turning at 2ω at the lobes' ends; `minsnap` — RotorPy's
`MinSnap` through six waypoints (a closed 3-D loop, × the circle radius) at an average speed of
0.4·√(a_fast · r) (Hummingbird 1.5 m/s), then hovering at the last; `step` — the raw set-point step of
docs/FLIGHT.md. Every flight starts on its trajectory (the step's at rest at its start).

**Winds.** `none`; `constant` {_vector(CONSTANT_WIND)} m/s; `turbulent` — {_vector(TURBULENCE_MEAN)} m/s plus a
first-order Gauss–Markov process per axis (σ {_vector(TURBULENCE_SIGMA)} m/s, correlation time
{TURBULENCE_TIME:g} s, seed {TURBULENCE_SEED}; Dryden's first-order spectrum) drawn on a 10 ms grid and
interpolated, so every controller and rate meets the same field. Winds act through RotorPy's aerodynamics
(rotor drag, induced inflow, parasitic drag).

**Figures.** `python benches/flight.py figures` flies them and writes `docs/figures/flight_noise.png` and
`docs/figures/flight_speed.png`; `--from-json` redraws them.
"""
