"""The command line of ``benches/flight.py``: issue 11's matrix (no sub-command; its flags unchanged), ``study``
(issue 18's grid) and ``figures`` (the noise and speed figures)."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence

from nnftsmc.report.stamp import load_average, machine, utc_now

from . import matrix
from .fly import Progress, fly_all, fly_task
from .legacy_page import render_report
from .matrix import DURATION, FULL_GRID, LEGACY, REDUCED_GRID, TRANSIENT, VEHICLES, WINDS, SENSING
from .matrix import canonical_controller, controller_names, known_controller_names
from .page import figures, full_grid_size, read_json, render_study, write_json
from .verdicts import describe_failure, losses, study_verdicts, verdicts

#: The repository's root: the pages' default places, and the checkout whose commit the records name.
REPO = Path(__file__).resolve().parent.parent.parent


def _names(valid: Callable[[], Sequence[str]], what: str) -> Callable[[str], List[str]]:
    def parse(text: str) -> List[str]:
        names = list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
        unknown = [n for n in names if n not in valid()]
        if not names or unknown:
            raise argparse.ArgumentTypeError(
                f"unknown {what} {', '.join(map(repr, unknown)) or '(none given)'}; choose from {', '.join(valid())}"
            )
        return names

    return parse


def _sensing(text: str) -> List[str]:
    names = list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    for n in names:
        try:
            matrix.parse_sensing(n)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    if not names:
        raise argparse.ArgumentTypeError(f"no sensing given; choose from {', '.join(SENSING)} (NAME*K scales one)")
    return names


def _trajectories(valid: Sequence[str]) -> Callable[[str], List[str]]:
    return _names(lambda: valid, "trajectory")


def _numbers(text: str) -> List[float]:
    try:
        values = list(dict.fromkeys(float(v) for v in text.split(",") if v.strip()))
    except ValueError:
        raise argparse.ArgumentTypeError(f"numbers, comma-separated: got {text!r}") from None
    if not values or any(not (math.isfinite(v) and 0 <= v <= 4) for v in values):
        raise argparse.ArgumentTypeError(f"numbers in [0, 4]: got {text!r}")
    return values


def _rates(text: str) -> List[int]:
    try:
        rates = list(dict.fromkeys(int(r) for r in text.split(",") if r.strip()))
    except ValueError:
        raise argparse.ArgumentTypeError(f"rates are integers [Hz], comma-separated: got {text!r}") from None
    if not rates or any(r <= 0 for r in rates):
        raise argparse.ArgumentTypeError(f"rates must be positive [Hz]: got {text!r}")
    return rates


def _duration(text: str) -> float:
    try:
        d = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text!r}") from None
    if not (math.isfinite(d) and d > TRANSIENT):
        raise argparse.ArgumentTypeError(f"the duration must exceed the {TRANSIENT:g} s transient: got {text}")
    return d


def _jobs(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if n <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: got {n}")
    return n


# --- issue 11's matrix -----------------------------------------------------------------------------------------


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="benches/flight.py",
        description="RotorPy flight study: NN-NFTSMC (default construction) against RotorPy's SE3Control on "
        "RotorPy's vehicles, trajectories, winds and loop rates; writes a Markdown report. Sub-commands: "
        "'study' (issue 18's grid: every peer, sensing, agile trajectories) and 'figures'.",
        epilog="Exit status: 0 when every verdict passes, 1 when one fails, 2 for bad arguments.",
    )
    p.add_argument("--vehicles", type=_names(lambda: list(VEHICLES), "vehicle"),
                   help=f"default {','.join(LEGACY['vehicles'])}")
    p.add_argument("--trajectories", type=_trajectories(LEGACY["trajectories"]),
                   help=f"default {','.join(LEGACY['trajectories'])}")
    p.add_argument("--winds", type=_names(lambda: WINDS, "wind"), help=f"default {','.join(LEGACY['winds'])}")
    p.add_argument("--rates", type=_rates, help=f"RotorPy sim_rate [Hz], default {','.join(map(str, LEGACY['rates']))}")
    p.add_argument("--controllers", type=_names(controller_names, "controller"),
                   help=f"default {','.join(LEGACY['controllers'])}; 'se3' is RotorPy's SE3Control, "
                   f"'{matrix.OURS_PREFIX}NAME' (or a bare NAME of nnftsmc.controllers()) one of ours")
    p.add_argument("--duration", type=_duration, help=f"seconds per flight, default {DURATION:g}")
    p.add_argument("--jobs", type=_jobs, default=os.cpu_count() or 1,
                   help="flights in parallel (processes), default os.cpu_count()")
    p.add_argument(
        "--out", type=Path, default=REPO / "docs" / "FLIGHT.md", help="the Markdown report, default docs/FLIGHT.md"
    )
    p.add_argument("--json", type=Path, help="also write the raw results here")
    p.add_argument("--from-json", type=Path, help="regenerate the report from raw results: nothing is flown")
    return p


FLIGHT_OPTIONS = ("vehicles", "trajectories", "winds", "rates", "controllers", "duration")


def _check_from_json(p: argparse.ArgumentParser, args: argparse.Namespace, options: Sequence[str]) -> None:
    if args.from_json is not None:
        given = [f"--{o.replace('_', '-')}" for o in options if getattr(args, o, None) is not None]
        if given:
            p.error(f"--from-json reports the recorded flights: {', '.join(given)} cannot be combined with it")
        if not args.from_json.is_file():
            p.error(f"--from-json: no such file {str(args.from_json)!r}")


def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    p = parser()
    args = p.parse_args(argv)
    _check_from_json(p, args, FLIGHT_OPTIONS)
    return args


def _command(argv: Optional[Sequence[str]]) -> str:
    return "python benches/flight.py " + " ".join(sys.argv[1:] if argv is None else argv)


def legacy_main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    if args.from_json is not None:
        meta, flights = read_json(args.from_json)
    else:
        flown = {
            "vehicles": args.vehicles or list(LEGACY["vehicles"]),
            "trajectories": args.trajectories or list(LEGACY["trajectories"]),
            "winds": args.winds or list(LEGACY["winds"]),
            "rates": args.rates or list(LEGACY["rates"]),
            "controllers": [canonical_controller(c) for c in (args.controllers or LEGACY["controllers"])],
            "duration": args.duration or DURATION,
        }
        tasks = [
            (v, t, w, r, c, flown["duration"])
            for v in flown["vehicles"]
            for t in flown["trajectories"]
            for w in flown["winds"]
            for r in flown["rates"]
            for c in flown["controllers"]
        ]
        date = utc_now()
        start = time.perf_counter()
        flights = fly_all(tasks, min(args.jobs, len(tasks)), Progress(len(tasks)))
        meta = {
            "command": _command(argv),
            "date": date,
            "wall_time": time.perf_counter() - start,
            "jobs": min(args.jobs, len(tasks)),
            "flown": flown,
            "machine": machine(REPO),
        }
        if args.json is not None:
            write_json(args.json, meta, flights)
    report = render_report(meta, flights)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(report + "\n", encoding="utf-8")
    print(report)
    failing = [c for c in verdicts(flights) if not c["passes"]]
    if failing:
        print(f"\n{len(failing)} cell(s) fail:", file=sys.stderr)
        for c in failing:
            print(f"  {describe_failure(c, flights)}", file=sys.stderr)
        return 1
    return 0


# --- issue 18's study and figures ------------------------------------------------------------------------------

STUDY_OPTIONS = ("vehicles", "trajectories", "winds", "sensing", "rates", "controllers", "duration", "grid")


def study_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="benches/flight.py study",
        description="Issue 18's study: NN-NFTSMC against INDI, PX4's cascade and RotorPy's SE3Control (default and "
        "tuned) on four vehicles, five trajectories, three winds, every sensing preset and two rates. Without a "
        "dimension flag, flies --grid (default 'reduced': slices covering every value); a dimension flag flies "
        "the full grid with that dimension replaced.",
        epilog="Exit status: 0 when NN-NFTSMC loses no cell, 1 when it loses one, 2 for bad arguments.",
    )
    p.add_argument("--grid", choices=("reduced", "full"), help="default reduced")
    p.add_argument("--vehicles", type=_names(lambda: list(VEHICLES), "vehicle"))
    p.add_argument("--trajectories", type=_trajectories(matrix.TRAJECTORIES))
    p.add_argument("--winds", type=_names(lambda: WINDS, "wind"))
    p.add_argument("--sensing", type=_sensing, help=f"of {','.join(SENSING)}; NAME*K scales a preset by K")
    p.add_argument("--rates", type=_rates)
    p.add_argument("--controllers", type=_names(known_controller_names, "controller"),
                   help=f"default {','.join(FULL_GRID['controllers'])} (se3-tuned skipped with a message where "
                   "this installation has none)")
    p.add_argument("--duration", type=_duration, help=f"seconds per flight, default {DURATION:g}")
    p.add_argument("--jobs", type=_jobs, default=os.cpu_count() or 1, help="flights in parallel, default all CPUs")
    p.add_argument("--out", type=Path, default=REPO / "docs" / "FLIGHT_STUDY.md", help="default docs/FLIGHT_STUDY.md")
    p.add_argument("--json", type=Path, help="also write the raw results here")
    p.add_argument("--from-json", type=Path, help="regenerate the page from raw results: nothing is flown")
    p.add_argument("--figures-json", type=Path, help="the figures' raw results (`figures --json`), noted on the page")
    p.add_argument("--journal", type=Path,
                   help="append each flight's record to this JSON-lines file as it lands, and fly only the tasks "
                   "not in it yet (resume an interrupted run)")
    p.add_argument("--deadline", type=float,
                   help="start no flight after this many minutes; the page then says which planned flights flew")
    p.add_argument("--count", action="store_true",
                   help="print the number of flights of the chosen grid and of the full one, and an estimate of "
                   "their time from one measured flight per rate; fly nothing else")
    return p


def _grids(args: argparse.Namespace) -> List[Dict[str, Any]]:
    dims = ("vehicles", "trajectories", "winds", "sensing", "rates", "controllers")
    overrides = {d: getattr(args, d) for d in dims if getattr(args, d) is not None}
    if overrides:
        return [dict(FULL_GRID, **overrides)]
    return [dict(FULL_GRID)] if args.grid == "full" else [dict(g) for g in REDUCED_GRID]


def _skip_unavailable(grids: List[Dict[str, Any]]) -> List[str]:
    skipped: List[str] = []
    for g in grids:
        flown, missing = matrix.available(g["controllers"])
        g["controllers"] = flown
        skipped += [c for c in missing if c not in skipped]
    for c in skipped:
        print(f"benches/flight.py: {c!r} is not available in this installation (no "
              f"nnftsmc.integrations.rotorpy.PEERS[{c!r}]): skipped", file=sys.stderr)
    return skipped


def measured_cost(rates: Sequence[int], duration: float) -> Dict[int, float]:
    """CPU seconds of one NN-NFTSMC flight (Hummingbird, slow circle, calm, ``ekf-mocap``) at each rate."""
    return {int(r): fly_task(("hummingbird", "circle", "none", "ekf-mocap", int(r), matrix.STUDIED, duration, None))
            ["cpu_time"] for r in rates}


def study_main(argv: Sequence[str]) -> int:
    p = study_parser()
    args = p.parse_args(argv)
    _check_from_json(p, args, STUDY_OPTIONS)
    figure_flights: List[Dict[str, Any]] = []
    if args.figures_json is not None:
        figure_flights = read_json(args.figures_json)[1]
    if args.from_json is not None:
        meta, flights = read_json(args.from_json)
    else:
        grids = _grids(args)
        skipped = _skip_unavailable(grids)
        duration = args.duration or DURATION
        tasks = matrix.union_tasks(grids, duration)
        gaps = matrix.unavailable_cells(tasks)
        if gaps:
            tasks = [t for t in tasks if (t[5], t[0], int(t[4])) not in gaps]
            for c, v, r in gaps:
                print(f"benches/flight.py: {c!r} has no controller for {v} at {r} Hz: its flights skipped",
                      file=sys.stderr)
        if args.count:
            full = full_grid_size()
            cost = measured_cost(sorted({t[4] for t in tasks} | set(FULL_GRID["rates"])), duration)
            full_cpu = sum(cost[int(t[4])] for t in matrix.grid_tasks(FULL_GRID, duration))
            cpu = sum(cost[int(t[4])] for t in tasks)
            print(f"measured CPU per flight: " + ", ".join(f"{r} Hz {c:.2f} s" for r, c in sorted(cost.items())))
            print(f"this grid: {len(tasks)} flights, ≈ {cpu:.0f} s CPU, ≈ {cpu / args.jobs:.0f} s wall on "
                  f"{args.jobs} process(es)")
            print(f"the full grid: {full} flights, ≈ {full_cpu:.0f} s CPU ({full_cpu / 3600:.2f} h), ≈ "
                  f"{full_cpu / args.jobs / 3600:.2f} h wall on {args.jobs} process(es)")
            return 0
        planned = len(tasks)
        done: List[Dict[str, Any]] = []
        if args.journal is not None and args.journal.is_file():
            wanted = set(tasks)
            done = [r for r in map(json.loads, args.journal.read_text(encoding="utf-8").splitlines())
                    if matrix.task_of(r) in wanted]
            seen = {matrix.task_of(r) for r in done}
            tasks = [t for t in tasks if t not in seen]
            print(f"benches/flight.py: {len(done)} flights from {args.journal}, {len(tasks)} to fly", file=sys.stderr)
        jobs = max(1, min(args.jobs, len(tasks)))
        load_before = load_average()
        date, start = utc_now(), time.perf_counter()
        deadline = None if args.deadline is None else start + 60.0 * args.deadline
        journal = None
        if args.journal is not None:
            args.journal.parent.mkdir(parents=True, exist_ok=True)

            def journal(record: Dict[str, Any]) -> None:
                with args.journal.open("a", encoding="utf-8") as fh:
                    fh.write(json.dumps(record) + "\n")

        flown = fly_all(tasks, jobs, Progress(len(tasks), eta=True), in_order=True, journal=journal,
                        deadline=deadline)
        order = {t: i for i, t in enumerate(matrix.union_tasks(grids, duration))}
        flights = sorted(done + [f for f in flown if f], key=lambda f: order[matrix.task_of(f)])
        meta = {
            "kind": "study",
            "planned": planned,
            "command": _command(["study", *argv]),
            "date": date,
            "wall_time": time.perf_counter() - start,
            "jobs": jobs,
            "grid": "custom" if any(getattr(args, d) is not None for d in STUDY_OPTIONS[:6]) else (args.grid or "reduced"),
            "grids": grids,
            "skipped": skipped,
            "skipped_cells": [list(g) for g in gaps],
            "duration": duration,
            "load_before": load_before,
            "load_after": load_average(),
            "machine": machine(REPO),
        }
        if args.json is not None:
            write_json(args.json, meta, flights)
    page = render_study(meta, flights, figure_flights)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(page + "\n", encoding="utf-8")
    print(page)
    lost = losses(study_verdicts(flights))
    if lost:
        print(f"\nNN-NFTSMC loses {len(lost)} cell(s) (listed on the page)", file=sys.stderr)
        return 1
    return 0


def figures_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="benches/flight.py figures",
        description="Flies and draws the study's figures: RMS against noise level and against circle speed, per "
        "vehicle, every controller (PNG).",
    )
    p.add_argument("--vehicles", type=_names(lambda: list(VEHICLES), "vehicle"))
    p.add_argument("--controllers", type=_names(known_controller_names, "controller"))
    p.add_argument("--duration", type=_duration)
    p.add_argument("--jobs", type=_jobs, default=os.cpu_count() or 1)
    p.add_argument("--outdir", type=Path, default=REPO / "docs" / "figures", help="default docs/figures")
    p.add_argument("--json", type=Path, help="also write the raw results here")
    p.add_argument("--from-json", type=Path, help="redraw from raw results: nothing is flown")
    p.add_argument("--noise-scales", type=_numbers, default=matrix.NOISE_SCALES,
                   help=f"default {','.join(f'{k:g}' for k in matrix.NOISE_SCALES)}")
    p.add_argument("--speed-fractions", type=_numbers, default=matrix.SPEED_FRACTIONS,
                   help=f"of the fast circle's acceleration, default "
                   f"{','.join(f'{k:g}' for k in matrix.SPEED_FRACTIONS)}")
    p.add_argument("--study-json", type=Path,
                   help="the study's raw results: its flights that are figure points are drawn, not flown again")
    return p


def figures_main(argv: Sequence[str]) -> int:
    p = figures_parser()
    args = p.parse_args(argv)
    _check_from_json(p, args, ("vehicles", "controllers", "duration"))
    study = read_json(args.study_json)[1] if args.study_json is not None and args.study_json.is_file() else []
    if args.from_json is not None:
        meta, flights = read_json(args.from_json)
    else:
        grid = [dict(FULL_GRID, controllers=args.controllers or FULL_GRID["controllers"])]
        skipped = _skip_unavailable(grid)
        known = {matrix.task_of(f) for f in study}
        if args.study_json is not None and not study:
            # the study is still flying: leave out its reduced grid's flights, draw once it has written them
            known = set(matrix.union_tasks(REDUCED_GRID, args.duration or DURATION))
            print(f"benches/flight.py: {args.study_json} is not written yet: the reduced grid's flights are left "
                  f"out; redraw with 'figures --from-json FILE --study-json {args.study_json}'", file=sys.stderr)
        tasks = [t for t in matrix.figure_tasks(args.vehicles or list(VEHICLES), grid[0]["controllers"],
                                                args.duration or DURATION, args.noise_scales,
                                                args.speed_fractions) if t not in known]
        jobs = min(args.jobs, len(tasks))
        load_before = load_average()
        date, start = utc_now(), time.perf_counter()
        flights = fly_all(tasks, jobs, Progress(len(tasks), eta=True))
        meta = {"kind": "figures", "command": _command(["figures", *argv]), "date": date,
                "wall_time": time.perf_counter() - start, "jobs": jobs, "skipped": skipped,
                "load_before": load_before, "load_after": load_average(), "machine": machine(REPO)}
        if args.json is not None:
            write_json(args.json, meta, flights)
    for path in figures(list(flights) + [f for f in study if matrix.figure_point(f)], args.outdir):
        print(path)
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "study":
        return study_main(argv[1:])
    if argv and argv[0] == "figures":
        return figures_main(argv[1:])
    return legacy_main(argv)
