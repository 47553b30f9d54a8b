"""The ``nnftsmc`` command.

- ``nnftsmc reproduce [--out DIR] [--report PATH]``: the full reproduction of the paper (sims 1–3 with every
  controller on the paper plant, the same on the rigid-body plant, the Lyapunov evidence, the NN ablation, the
  tuning searches): figures (PNG), ``metrics.csv``, ``metrics_rigid_body.csv``, ``metrics.md`` into ``DIR``
  and the report ``REPRODUCTION.md`` (in ``DIR``, or at ``PATH``; figure links relative to it);
  ``--write-golden PATH`` also writes the golden-test record. See :mod:`nnftsmc.report`.
- ``nnftsmc tune``: the NN-NFTSMC gain search of :mod:`nnftsmc.tuning`; prints the best gains and their table.
- ``nnftsmc simulate FILE.toml``: a scenario file of yours with every controller: figures and tables.
- ``nnftsmc montecarlo SCENARIO``: the Monte Carlo robustness study of :func:`nnftsmc.montecarlo` (controllers
  on the same perturbed draws): a progress bar, the summary table, and one row per run into ``--out``.
- ``nnftsmc controllers``: the controller and plant names.

Ctrl-C stops any command within a few hundredths of a second (the runs in Rust poll for it): it prints
``nnftsmc: interrupted`` and exits with status 130, the shell's convention for SIGINT.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import IO, Any, Dict, List, Optional, Sequence

from . import _nnftsmc
from . import nn_study, plotting, report, tuning
from . import scenarios as _scenarios
from ._nnftsmc import QuadrotorParams
from .scenarios import tomllib
from .simulation import SimulationResult, simulate

__all__ = ["main", "Progress"]


class Progress:
    """A progress bar on a stream (stderr by default): redrawn in place on a terminal, one line per step
    otherwise (logs stay readable)."""

    def __init__(
        self, total: int, stream: Optional[IO[str]] = None, width: int = 28, enabled: bool = True, every: int = 1
    ) -> None:
        self.total = max(total, 1)
        self.done = 0
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.enabled = enabled
        self.every = max(every, 1)
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()

    def update(self, label: str) -> None:
        """Counts one step done, labelled ``label``. Off a terminal only every ``every``-th step (and the
        last) prints a line."""
        self.advance_to(self.done + 1, label)

    def runs(self, done: int, total: int) -> None:
        """An ``on_progress(done, total)`` callback (:func:`nnftsmc.simulate_batch`,
        :func:`~nnftsmc.integrations.sweep.run_jobs`): moves the bar to ``done`` of ``total`` runs."""
        self.total = max(total, 1)
        self.advance_to(done, "runs")

    def advance_to(self, done: int, label: str) -> None:
        """Moves the bar to ``done`` steps, labelled ``label`` (:meth:`update` is one step)."""
        self.done = done
        if not self.enabled:
            return
        if not self.tty and self.done % self.every and self.done != self.total:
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

    def finish(self, label: str) -> None:
        """Ends the bar early (a search that converged before its budget): the last step, labelled ``label``."""
        self.total = max(self.done, 1)
        self.advance_to(self.done, label)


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
        help="the paper's reproduction: every simulation and controller, figures, tables and REPRODUCTION.md",
        description="The full reproduction of the paper (defaults): sims 1-3 with every controller on the paper "
        "plant (figures sim<N>_{position,attitude,errors,errors_steady,inputs,path}.png), the same on the "
        "rigid-body plant, the Lyapunov evidence (lyapunov.png), the NN ablation and the NN-NFTSMC tuning searches "
        "(a few minutes); writes metrics.csv, metrics_rigid_body.csv and metrics.md into --out and the report "
        "REPRODUCTION.md (into --out, or at --report). The README's ./scripts/reproduce runs it into docs/.",
    )
    rep.add_argument("--out", type=Path, default=Path("reproduce-out"), help="directory of figures and tables (default: reproduce-out)")
    rep.add_argument("--report", type=Path, metavar="PATH", help="the Markdown report (default: OUT/REPRODUCTION.md)")
    rep.add_argument(
        "--write-golden",
        type=Path,
        metavar="PATH",
        help="also write the golden-test record of the paper-plant runs (tests/golden/paper.json)",
    )
    rep.add_argument("--sims", nargs="+", type=int, choices=_scenarios.PAPER, default=list(_scenarios.PAPER), help="which simulations (default: 1 2 3)")
    _add_run_options(rep)
    rep.add_argument("--no-rigid-body", action="store_true", help="skip the rigid-body table")
    rep.add_argument("--no-lyapunov", action="store_true", help="skip the Lyapunov evidence")
    rep.add_argument("--no-ablation", action="store_true", help="skip the NN ablation (learning rate 0)")
    rep.add_argument("--no-tune", action="store_true", help="skip the tuning searches (the defaults' objective is still shown)")
    rep.add_argument("--no-nn-study", action="store_true", help="skip the network's Monte Carlo study (the longest part)")
    rep.add_argument("--full", action="store_true",
                     help="the network's study exhaustive: every cell flies all 100 seeds instead of stopping once its "
                     "verdicts are decided (22 700 runs instead of 13 080: the study 2000 CPU s instead of 1100, so about "
                     "18 min on two idle cores instead of 11 for the whole reproduction)")
    rep.add_argument("--no-continuous", action="store_true", help="skip the continuous variant's section (nn-nftsmc-st)")
    rep.add_argument("--quick", action="store_true",
                     help="the network's study on a reduced grid with 8 seeds (seconds; for CI — the committed report is the full one)")

    tun = sub.add_parser(
        "tune",
        help="the NN-NFTSMC gain search (fixed objective over sims 1-3): prints the best gains and their table",
        description="Coordinate search of nnftsmc.tuning over the main NN-NFTSMC gains with the fixed objective J "
        "over the paper's sims 1-3 (see python -c 'import nnftsmc.tuning as t; help(t)'). Deterministic.",
    )
    tun.add_argument("--start", choices=tuning.STARTS, default="neutral", help="start point (default: neutral)")
    tun.add_argument("--plant", default="paper", choices=_nnftsmc.plants(), help="plant model (default: paper)")
    tun.add_argument(
        "--sims",
        nargs="+",
        type=int,
        choices=_scenarios.PAPER,
        help="scenarios of the objective (default: 1 2 3; on the rigid-body plant 2 3, with the boundary layer of "
        "nnftsmc.tuning.RIGID_BODY)",
    )
    tun.add_argument("--dt", type=_positive_float, default=1e-3, help="control and integration period [s] (default: 1e-3)")
    tun.add_argument("--preset", default="A", choices=["A", "B", "C"], help="nominal parameter set (default: A)")
    tun.add_argument("--write", type=Path, metavar="FILE.toml", help="write the best gains as a gains file (for --gains)")
    tun.add_argument("--quiet", action="store_true", help="no progress bar")

    sim = sub.add_parser(
        "simulate",
        help="run a scenario file (TOML) with every controller: figures and metrics tables",
        description="Runs the scenario in FILE (schema: python -c 'import nnftsmc.scenarios as s; help(s)') and "
        "writes <name>_{position,...}.png, metrics.md and metrics.csv into --out.",
    )
    sim.add_argument("file", type=Path, metavar="FILE.toml")
    sim.add_argument("--out", type=Path, default=Path("simulate-out"), help="output directory (default: simulate-out)")
    _add_run_options(sim)

    _add_montecarlo(sub)
    sub.add_parser("controllers", help="list the controller and plant names")
    return parser


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return v


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 0 <= v < 2**64:
        raise argparse.ArgumentTypeError(f"must be in [0, 2**64), got {text}")
    return v


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


_NOISE = _nnftsmc.STATE_KEYS  # a noise model's channels


def _noise_entry(text: str) -> Any:
    key, sep, value = text.partition("=")
    if not sep or key not in _NOISE:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE with KEY one of {', '.join(_NOISE)}, got {text!r}")
    return key, _number(value)


def _table_path(text: str) -> Path:
    path = Path(text)
    if path.suffix.lower() not in (".csv", ".parquet"):
        raise argparse.ArgumentTypeError(f"expected a .csv or .parquet file, got {text!r}")
    return path


def _add_montecarlo(sub: Any) -> None:
    mc = sub.add_parser(
        "montecarlo",
        help="Monte Carlo robustness study: controllers on the same perturbed draws of a scenario",
        description="Flies RUNS random variations of SCENARIO (mass and inertia errors, disturbance amplitudes and "
        "phases, sensor noise; the core's default study unless changed below) with every controller on the same "
        "draws (nnftsmc.montecarlo), prints the summary per controller and writes one row per run to --out. "
        "The same --seed gives the same draws as the Rust example and the Python API, on any number of threads.",
    )
    mc.add_argument("scenario", metavar="SCENARIO", help="1, 2, 3 (the paper's simulations) or a scenario TOML file")
    mc.add_argument(
        "--controllers",
        nargs="+",
        metavar="NAME",
        help=f"controllers to compare (default: all of {', '.join(_nnftsmc.controllers())})",
    )
    mc.add_argument("--runs", type=_positive_int, default=100, help="draws per controller (default: 100)")
    mc.add_argument("--seed", type=_seed, default=0, help="the study's seed: run i flies the draw of seed + i (default: 0)")
    mc.add_argument("--plant", default="paper", choices=_nnftsmc.plants(), help="plant model (default: paper)")
    mc.add_argument("--dt", type=_positive_float, default=1e-3, help="control and integration period [s] (default: 1e-3)")
    mc.add_argument("--duration", type=_positive_float, metavar="S", help="simulate S seconds of each draw")
    mc.add_argument("--preset", default="A", choices=["A", "B", "C"], help="nominal parameter set (default: A)")
    mc.add_argument("--gain-set", default="auto", choices=["auto", "default", "flight"],
                    help="auto: the gains simulate starts from on --plant; default: the paper defaults; "
                    "flight: the flight rule on any plant (default: auto)")
    mc.add_argument("--threshold", type=_number, default=_nnftsmc.CONVERGENCE_THRESHOLD,
                    help="convergence threshold on the steady-state RMS of the position error [m] (default: 0.02)")
    mc.add_argument("--threads", type=_positive_int, help="worker threads (default: every core)")
    mc.add_argument("--out", type=_table_path, metavar="FILE.csv|FILE.parquet", help="write one row per run")
    g = mc.add_argument_group("perturbation (default: the core's study, docs/RELIABILITY.md)")
    g.add_argument("--mass-error", type=_number, metavar="M", help="relative mass error uniform in ±M (default: 0.3)")
    g.add_argument("--inertia-error", type=_number, metavar="J", help="relative inertia errors uniform in ±J (default: 0.3)")
    g.add_argument("--amplitude-spread", type=_number, metavar="A",
                   help="disturbance amplitudes scaled by 1 ± A (default: 0.5)")
    g.add_argument("--no-random-phase", action="store_true", help="keep the disturbance phases")
    for key in _NOISE:
        g.add_argument(f"--noise-{key.replace('_', '-')}", type=_number, metavar="STD",
                       help=f"sensor noise std of {key.replace('_', ' ')}")
    g.add_argument("--noise", type=_noise_entry, action="append", metavar="KEY=VALUE", default=[],
                   help="sensor noise std, e.g. position=0.002. Any noise option replaces the default noise: the "
                   "components not given are 0")
    mc.add_argument("--quiet", action="store_true", help="no progress bar")
    mc.set_defaults(subparser=mc)


#: The flag of each parameter a ``ParameterError`` of the study may name.
_FLAGS = {
    "perturbation.mass_error": "--mass-error",
    "perturbation.inertia_error": "--inertia-error",
    "perturbation.amplitude_spread": "--amplitude-spread",
    "threshold": "--threshold",
    "scenario": "SCENARIO",
    "controller": "--controllers",
    "controllers": "--controllers",
    "runs": "--runs",
    "duration": "--duration",
}


def _montecarlo(args: argparse.Namespace, out: IO[str]) -> int:
    from .monte_carlo import montecarlo

    perturbation: Dict[str, Any] = {}
    for key in ("mass_error", "inertia_error", "amplitude_spread"):
        if getattr(args, key) is not None:
            perturbation[key] = getattr(args, key)
    if args.no_random_phase:
        perturbation["random_phase"] = False
    noise = dict(args.noise)
    noise.update({k: getattr(args, f"noise_{k}") for k in _NOISE if getattr(args, f"noise_{k}") is not None})
    if noise:
        perturbation["noise"] = noise
    if args.out is not None and args.out.suffix.lower() == ".parquet":
        from .export import require_pyarrow

        require_pyarrow()  # named now, not after the study has flown
    scenario: Any = int(args.scenario) if args.scenario in ("1", "2", "3") else args.scenario
    controllers = args.controllers or _nnftsmc.controllers()
    bar = Progress(args.runs * len(controllers), enabled=not args.quiet, every=max(1, args.runs // 20))
    try:
        result = montecarlo(
            scenario,
            controllers,
            args.runs,
            perturbation,
            seed=args.seed,
            plant=args.plant,
            dt=args.dt,
            params=QuadrotorParams.preset(args.preset),
            gain_set=args.gain_set,
            threshold=args.threshold,
            threads=args.threads,
            progress=bar.runs,
            duration=args.duration,
        )
    except _nnftsmc.ParameterError as e:
        name = getattr(e, "parameter", "")
        flag = _FLAGS.get(name)
        if flag is None and name.startswith("noise."):
            key = name[len("noise.") :]
            flag = f"--noise-{key.replace('_', '-')}" if getattr(args, f"noise_{key}", None) is not None else "--noise"
        if flag is None:
            raise
        args.subparser.error(f"argument {flag}: {e}")
    summary = result.summary_rows()
    reasons = [c[len("diverged_") :] for c in summary[0] if c.startswith("diverged_")]
    print(f"{result.scenario.name}, {args.plant} plant, {args.runs} runs per controller, seed {args.seed}; "
          f"converged: completed and steady-state RMS of ‖e‖ below {args.threshold:g} m", file=out)
    print(f"| controller | converged (95 % CI) | diverged ({', '.join(reasons)}) | RMSE p50 / p90 / p99 / max [m] "
          "| steady-state RMS p50 / p90 / p99 / max [m] |\n|---|---|---|---|---|", file=out)
    for row in summary:
        q = lambda m: " / ".join(f"{row[f'{m}_{p}']:.2e}" for p in ("p50", "p90", "p99", "max"))  # noqa: E731
        print(f"| {row['label']} | {row['converged']}/{row['runs']} ({100 * row['success_rate']:.1f} %, "
              f"{100 * row['success_low']:.1f}–{100 * row['success_high']:.1f} %) | "
              f"{' / '.join(str(row[f'diverged_{r}']) for r in reasons)} | {q('rmse')} | {q('steady_state_rms')} |",
              file=out)
    if args.out is not None:
        if args.out.suffix.lower() == ".csv":
            result.to_csv(args.out)
        else:
            result.to_parquet(args.out)
        print(f"wrote {len(result)} runs to {args.out}", file=out)
    return 0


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


def _reproduce(args: argparse.Namespace, out: IO[str]) -> int:
    options = report.Options(
        sims=sorted(set(args.sims)),
        controllers=args.controllers,
        plant=args.plant,
        dt=args.dt,
        duration=args.duration,
        duration_scale=args.duration_scale,
        preset=args.preset,
        gains=load_gains(args.gains) if args.gains is not None else {},
        figures=not args.no_figures,
        rigid_body=not args.no_rigid_body,
        lyapunov=not args.no_lyapunov,
        ablation=not args.no_ablation,
        tune=not args.no_tune,
        continuous=not args.no_continuous,
        nn_study=not args.no_nn_study,
        study_quick=args.quick,
        study_full=args.full,
    )
    controllers = options.controllers or _nnftsmc.controllers()
    runs = len(options.sims) * len(controllers) * (2 if options.rigid_body and options.plant == "paper" else 1)
    if report.PROPOSED in controllers:
        runs += len(options.sims) * options.ablation + options.lyapunov
    will_tune = (
        options.tune
        and options.plant == "paper"
        and options.full_length
        and report.PROPOSED in controllers
        and set(options.sims) == set(_scenarios.PAPER)
    )
    runs += len(tuning.STARTS) if will_tune else 0
    if options.tune and options.full_length and options.rigid_body and options.plant == "paper" and report.PROPOSED in controllers \
            and set(tuning.RIGID_BODY["sims"]) <= set(options.sims):
        runs += 1 + len(options.sims)  # the rigid-body search and the runs of its gain set
    if options.continuous and options.plant == "paper" and report.continuous.VARIANT in controllers:
        runs += report.continuous.runs(options.sims)
    if options.nn_study and options.plant == "paper" and options.preset == "A" and (options.full_length or options.study_quick):
        runs += nn_study.cells(options.study_quick, options.study_full)
    progress = Progress(runs, enabled=not args.quiet)
    searches: Dict[str, Progress] = {}

    def on_tuning(count: int, budget: int, cost: float) -> None:
        bar = searches.get("current")
        if bar is None or count == 1:
            bar = searches["current"] = Progress(budget, enabled=not args.quiet, every=25)
        bar.update(f"tuning evaluation {count}: J = {cost:.3f}")

    def on_run(label: str) -> None:
        if label.startswith("tuning") and "current" in searches:
            searches.pop("current").finish(label)
        progress.update(label)

    rep = report.reproduce(options, out_dir=args.out, progress=on_run, tuning_progress=on_tuning)
    page = report.write_reproduction(rep, args.out, args.report, command=_command(args))
    if args.write_golden is not None:
        report.write_golden(rep, args.write_golden)
    table = [row for n in options.sims for row in rep.main[n]]
    print(report.markdown_table(table), file=out)
    print(f"wrote {page} and, into {args.out}/, metrics.csv, metrics.md" + ("" if args.no_figures else " and the figures")
          + (f"; golden record {args.write_golden}" if args.write_golden is not None else ""), file=out)
    return 0


def _tune(args: argparse.Namespace, out: IO[str]) -> int:
    params = QuadrotorParams.preset(args.preset)
    rigid = args.plant == tuning.RIGID_BODY["plant"]
    sims = sorted(set(args.sims)) if args.sims else list(tuning.RIGID_BODY["sims"] if rigid else _scenarios.PAPER)
    fixed = tuning.RIGID_BODY["fixed"] if rigid else None
    bar = Progress(tuning.budget(), enabled=not args.quiet, every=25)
    result = tuning.coordinate_search(
        tuning.start_point(args.start),
        plant=args.plant,
        sims=sims,
        dt=args.dt,
        params=params,
        on_evaluation=lambda ev, count: bar.update(f"evaluation {count}: J = {ev.cost:.3f}"),
        fixed=fixed,
    )
    bar.finish(f"done: J = {result.best.cost:.3f} after {result.evaluations} evaluations")
    print(f"start ({args.start}): J = {result.start.cost:.4f}; best: J = {result.best.cost:.4f} "
          f"({result.evaluations} evaluations)", file=out)
    print("| gain | start | best |\n|---|--:|--:|", file=out)
    for g in tuning.SEARCH_SPACE:
        print(f"| {g.key} | {result.start.gains[g.key]:.6g} | {result.best.gains[g.key]:.6g} |", file=out)
    print("\n| sim | steady ‖e‖ [m] | RMSE ‖e‖ [m] | ITAE [m s²] | TV U [N/s] | TV τ [N m/s] |\n|---|--:|--:|--:|--:|--:|",
          file=out)
    for n, run in result.best.runs.items():
        print(f"| {n} | {run['steady']:.3e} | {run['rmse']:.4f} | {run['itae']:.4g} | {run['tv_u']:.3g} | {run['tv_tau']:.3g} |",
              file=out)
    if args.write is not None:
        args.write.write_text(tuning.gains_toml(result.best.gains, fixed=fixed), encoding="utf-8")
        print(f"wrote {args.write}", file=out)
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
            return _reproduce(args, out)
        if args.command == "tune":
            return _tune(args, out)
        if args.command == "montecarlo":
            return _montecarlo(args, out)
        scenario = _scenarios.load(args.file)
        title = f"{scenario.name} ({args.plant} plant, dt = {args.dt:g} s)"
        return _run(args, [scenario], [scenario.name], title, out)
    except (ValueError, FileNotFoundError, ImportError) as e:  # ImportError: an extra a chosen option needs
        print(f"nnftsmc: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\nnnftsmc: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
