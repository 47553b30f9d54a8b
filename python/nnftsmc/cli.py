"""The ``nnftsmc`` command.

- ``nnftsmc reproduce [--out DIR]``: the paper's simulations 1–3 with every controller; figures (PNG) per
  simulation, ``metrics.md``, ``metrics.csv`` and ``report.md`` (figures and tables per simulation).
- ``nnftsmc simulate FILE.toml``: the same for a scenario file of yours.
- ``nnftsmc controllers``: the controller and plant names.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import IO, Any, Dict, List, Optional, Sequence

from . import _nnftsmc
from . import plotting, report
from . import scenarios as _scenarios
from ._nnftsmc import QuadrotorParams
from .scenarios import tomllib
from .simulation import SimulationResult, simulate

__all__ = ["main", "Progress"]


class Progress:
    """A progress bar on a stream (stderr by default): redrawn in place on a terminal, one line per step
    otherwise (logs stay readable)."""

    def __init__(self, total: int, stream: Optional[IO[str]] = None, width: int = 28, enabled: bool = True) -> None:
        self.total = max(total, 1)
        self.done = 0
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()

    def update(self, label: str) -> None:
        """Counts one step done, labelled ``label``."""
        self.done += 1
        if not self.enabled:
            return
        filled = round(self.width * self.done / self.total)
        bar = "#" * filled + "." * (self.width - filled)
        elapsed = time.perf_counter() - self.start
        line = f"[{bar}] {self.done}/{self.total} {elapsed:6.1f} s  {label}"
        if self.tty:
            self.stream.write("\r\x1b[2K" + line)
            if self.done == self.total:
                self.stream.write("\n")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return v


def _add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--controllers",
        nargs="+",
        metavar="NAME",
        help=f"controllers to fly (default: all of {', '.join(_nnftsmc.controllers())})",
    )
    p.add_argument("--plant", default="paper", choices=_nnftsmc.plants(), help="plant model (default: paper)")
    p.add_argument("--dt", type=_positive_float, default=1e-3, help="control and integration period [s] (default: 1e-3)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--duration", type=_positive_float, metavar="S", help="simulate S seconds of every scenario")
    g.add_argument(
        "--duration-scale", type=_positive_float, metavar="F", help="simulate F times each scenario's duration (e.g. 0.1)"
    )
    p.add_argument("--preset", default="A", choices=["A", "B", "C"], help="nominal parameter set, SPEC §1.4 (default: A)")
    p.add_argument(
        "--gains",
        type=Path,
        metavar="FILE.toml",
        help='gains per controller: a TOML table per controller name, e.g. ["nn-nftsmc"] then "position.k1" = 2.0',
    )
    p.add_argument("--no-figures", action="store_true", help="write the metrics tables only")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="nnftsmc",
        description="NN-NFTSMC quadrotor control: reproduce the paper's simulations or run your own scenario.",
    )
    parser.add_argument("--version", action="version", version=f"nnftsmc {_nnftsmc.__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    rep = sub.add_parser(
        "reproduce",
        help="the paper's simulations 1-3 with every controller: figures and metrics tables",
        description="Runs the paper's simulations with every controller and writes, into --out, the figures "
        "sim<N>_{position,attitude,errors,inputs,path}.png and the tables metrics.md and metrics.csv.",
    )
    rep.add_argument("--out", type=Path, default=Path("reproduce-out"), help="output directory (default: reproduce-out)")
    rep.add_argument("--sims", nargs="+", type=int, choices=_scenarios.PAPER, default=list(_scenarios.PAPER), help="which simulations (default: 1 2 3)")
    _add_run_options(rep)

    sim = sub.add_parser(
        "simulate",
        help="run a scenario file (TOML) with every controller: figures and metrics tables",
        description="Runs the scenario in FILE (schema: python -c 'import nnftsmc.scenarios as s; help(s)') and "
        "writes <name>_{position,...}.png, metrics.md and metrics.csv into --out.",
    )
    sim.add_argument("file", type=Path, metavar="FILE.toml")
    sim.add_argument("--out", type=Path, default=Path("simulate-out"), help="output directory (default: simulate-out)")
    _add_run_options(sim)

    sub.add_parser("controllers", help="list the controller and plant names")
    return parser


def _duration(args: argparse.Namespace, scenario: "_scenarios.Scenario") -> Optional[float]:
    if args.duration is not None:
        return args.duration
    if args.duration_scale is not None:
        return scenario.duration * args.duration_scale
    return None


def load_gains(path: Path) -> Dict[str, Dict[str, Any]]:
    """``{controller: {key: number | [3 numbers]}}`` from a TOML file with one table per controller name."""
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: {e}") from None
    known = _nnftsmc.controllers()
    for name, table in doc.items():
        if name not in known:
            raise ValueError(f"{path}: {name}: unknown controller (known: {', '.join(known)})")
        if not isinstance(table, dict):
            raise ValueError(f"{path}: {name}: expected a table of gains")
    return doc


def _run(
    args: argparse.Namespace,
    cases: Sequence["_scenarios.Scenario"],
    prefixes: Sequence[str],
    title: str,
    out: IO[str],
) -> int:
    controllers = args.controllers or _nnftsmc.controllers()
    known = _nnftsmc.controllers()
    unknown = [c for c in controllers if c not in known]
    if unknown:
        print(f"nnftsmc: unknown controllers {unknown} (known: {', '.join(known)})", file=sys.stderr)
        return 2
    gains = load_gains(args.gains) if args.gains is not None else {}
    params = QuadrotorParams.preset(args.preset)
    args.out.mkdir(parents=True, exist_ok=True)
    progress = Progress(len(cases) * len(controllers), enabled=not args.quiet)
    table = []
    sections = []
    for scenario, prefix in zip(cases, prefixes):
        results: List[SimulationResult] = []
        for name in controllers:
            r = simulate(
                scenario,
                name,
                args.plant,
                args.dt,
                params=params,
                gains=gains.get(name),
                duration=_duration(args, scenario),
            )
            results.append(r)
            status = "" if r.completed else f"  diverged at {r.diverged_at:.2f} s ({r.divergence})"
            progress.update(f"{scenario.name} {name}{status}")
        rows = report.rows(results)
        table.extend(rows)
        figures = [] if args.no_figures else plotting.save_figures(results, args.out, prefix=prefix)
        sections.append((scenario, rows, figures))
    csv_path = report.write_csv(table, args.out / "metrics.csv")
    md_path = report.write_markdown(table, args.out / "metrics.md", title=title)
    report_path = report.write_report(sections, args.out / "report.md", title=title, command=_command(args))
    print(report.markdown_table(table), file=out)
    print(f"wrote {report_path.name}, {md_path.name}, {csv_path.name}" + ("" if args.no_figures else " and the figures") + f" to {args.out}/", file=out)
    return 0


def _command(args: argparse.Namespace) -> str:
    return "nnftsmc " + " ".join(sys.argv[1:]) if args.argv is None else "nnftsmc " + " ".join(args.argv)


def main(argv: Optional[Sequence[str]] = None, out: Optional[IO[str]] = None) -> int:
    """Entry point of the ``nnftsmc`` command; returns the exit status."""
    args = _parser().parse_args(argv)
    args.argv = list(argv) if argv is not None else None
    out = out if out is not None else sys.stdout
    try:
        if args.command == "controllers":
            print("controllers: " + " ".join(_nnftsmc.controllers()), file=out)
            print("plants: " + " ".join(_nnftsmc.plants()), file=out)
            return 0
        if args.command == "reproduce":
            cases = [_scenarios.paper(n) for n in args.sims]
            title = f"Paper reproduction: simulations {', '.join(map(str, args.sims))} ({args.plant} plant, dt = {args.dt:g} s)"
            return _run(args, cases, [f"sim{n}" for n in args.sims], title, out)
        scenario = _scenarios.load(args.file)
        title = f"{scenario.name} ({args.plant} plant, dt = {args.dt:g} s)"
        return _run(args, [scenario], [scenario.name], title, out)
    except (ValueError, FileNotFoundError) as e:
        print(f"nnftsmc: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
