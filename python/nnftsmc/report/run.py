"""The flying: :class:`Options` says what runs, :func:`reproduce` flies it and returns the
:class:`Reproduction` every section renders from (metrics rows, convergence steps, the ablation, the Lyapunov
case, the tuning searches, the figures' paths)."""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path
from typing import Any, Callable, List, Mapping, Optional, Sequence, Union

from .. import _nnftsmc
from .. import scenarios as _scenarios
from .._nnftsmc import QuadrotorParams
from ..simulation import SimulationResult, paper_gains, simulate
from .. import nn_study
from . import continuous, stamp
from .constants import PROPOSED, RIGID_LABEL
from .lyapunov import fly_lyapunov, plot_lyapunov
from .model import Options, Progress, Reproduction
from .settling import convergence
from .tables import report_row




def reproduce(
    options: Optional[Options] = None,
    out_dir: Optional[Union[str, Path]] = None,
    progress: Progress = None,
    tuning_progress: Optional[Callable[[int, int, float], None]] = None,
) -> Reproduction:
    """Flies everything of ``options`` (the full reproduction by default). Figures of the runs go to
    ``out_dir`` as they are flown (so that no more than one scenario's runs are held in memory); none if
    ``out_dir`` is ``None`` or ``options.figures`` is false. ``progress(label)`` is called after each run,
    ``tuning_progress(count, budget, best_cost)`` after each evaluation of a tuning search."""
    from .. import plotting, tuning

    opt = options or Options()
    controllers = list(opt.controllers) if opt.controllers is not None else _nnftsmc.controllers()
    known = _nnftsmc.controllers()
    unknown = [c for c in controllers if c not in known]
    if unknown:
        raise ValueError(f"controllers: unknown {unknown} (known: {', '.join(known)})")
    params = QuadrotorParams.preset(opt.preset)
    rep = Reproduction(options=opt)
    rep.started = stamp.utc_now()
    start = time.perf_counter()
    out = Path(out_dir) if out_dir is not None else None
    draw = out is not None and opt.figures
    if draw:
        out.mkdir(parents=True, exist_ok=True)  # type: ignore[union-attr]

    def tick(label: str) -> None:
        if progress is not None:
            progress(label)

    def fly(plant: str, n: int, names: Sequence[str], gains: Mapping[str, Mapping[str, Any]], label: str = "") -> List[SimulationResult]:
        scenario = _scenarios.paper(n)
        results = []
        for name in names:
            # the paper-tuned gains on both plants (simulate would start from the flight gains on the rigid body)
            g = paper_gains(name, gains.get(name))
            r = simulate(scenario, name, plant, opt.dt, params=params, gains=g, duration=opt.duration_of(scenario))
            if label:
                r.controller = f"{name} {label}"
            results.append(r)
            tick(f"{plant} sim {n} {r.controller}" + ("" if r.completed else f"  diverged at {r.diverged_at:.2f} s ({r.divergence})"))
        return results

    # The network's study (its Monte Carlo runs in Rust) flies on a thread of its own beside everything else,
    # which is one core's work (one run at a time, the figures, the searches): the two together keep both cores
    # busy. Results are the same either way (runs are bit-identical whatever the thread count); only the order
    # of the progress ticks moves.
    # While the rest runs the study takes one thread (the rest is the critical path), then every core.
    study, rest_running = _Background(), threading.Event()
    if opt.nn_study and opt.plant == "paper" and opt.preset == "A" and (opt.full_length or opt.study_quick):
        rest_running.set()
        study.start(lambda: nn_study.run(
            **nn_study.configuration(opt.study_quick, opt.study_full),
            threads=lambda: 1 if rest_running.is_set() else None,
            progress=tick,
            stop=study.stopping,
        ))
    try:
        _fly_the_rest(opt, controllers, params, rep, fly, tick, draw, out, tuning_progress)
    except BaseException:
        study.cancel()
        raise
    rest_running.clear()
    rep.nn_study = study.result()
    if rep.nn_study is not None and draw:
        rep.figures["nn_study"] = nn_study.save_heat_maps(rep.nn_study, out)  # type: ignore[arg-type]
    rep.elapsed = time.perf_counter() - start
    return rep


class _Background:
    """One piece of work on a thread of its own: :meth:`result` waits for it and re-raises what it raised;
    :meth:`cancel` asks it to stop (it polls :meth:`stopping`) and waits for it to end."""

    def __init__(self) -> None:
        self._thread: Optional[threading.Thread] = None
        self._stop = threading.Event()
        self._value: Any = None
        self._error: Optional[BaseException] = None

    def start(self, work: Callable[[], Any]) -> None:
        def body() -> None:
            try:
                self._value = work()
            except BaseException as e:  # handed to the caller by result()
                self._error = e

        self._thread = threading.Thread(target=body, name="nnftsmc-nn-study")
        self._thread.start()

    def stopping(self) -> bool:
        return self._stop.is_set()

    def cancel(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()

    def result(self) -> Any:
        if self._thread is None:
            return None
        try:
            self._thread.join()  # Ctrl-C here raises KeyboardInterrupt in this thread
        except BaseException:
            self.cancel()
            raise
        if self._error is not None:
            raise self._error
        return self._value


def _fly_the_rest(
    opt: Options,
    controllers: List[str],
    params: QuadrotorParams,
    rep: Reproduction,
    fly: Callable[..., List[SimulationResult]],
    tick: Callable[[str], None],
    draw: bool,
    out: Optional[Path],
    tuning_progress: Optional[Callable[[int, int, float], None]],
) -> None:
    """Everything of :func:`reproduce` but the network's study."""
    from .. import plotting, tuning

    for n in opt.sims:
        results = fly(opt.plant, n, controllers, opt.gains)
        rep.main[n] = [report_row(r) for r in results]
        rep.steps[n] = {r.controller: convergence(r)["steps"] for r in results}
        if draw:
            rep.figures[f"sim{n}"] = plotting.save_figures(results, out, prefix=f"sim{n}")  # type: ignore[arg-type]
        del results

    if opt.ablation and PROPOSED in controllers:
        off = {"position.rbf.learning_rate": 0.0, "attitude.rbf.learning_rate": 0.0}
        for n in opt.sims:
            scenario = _scenarios.paper(n)
            base = rep.row(n, PROPOSED)
            g = paper_gains(PROPOSED, {**opt.gains.get(PROPOSED, {}), **off})
            r = simulate(scenario, PROPOSED, opt.plant, opt.dt, params=params, gains=g, duration=opt.duration_of(scenario), sample_every=1000)
            tick(f"{opt.plant} sim {n} {PROPOSED} without learning")
            rep.ablation[n] = {
                "status": r.status,  # type: ignore[dict-item]
                "rmse_norm": float(r.metrics["rmse_norm"]),
                "steady_state_rms_norm": float(r.metrics["steady_state_rms_norm"]),
                "chattering_tau": float(sum(r.metrics["chattering"][1:])),
                "base_rmse_norm": base["rmse_norm"] if base else math.nan,
                "base_steady_state_rms_norm": base["steady_state_rms_norm"] if base else math.nan,
                "base_chattering_tau": base["chattering_tau"] if base else math.nan,
            }

    if opt.continuous and opt.plant == "paper" and continuous.VARIANT in controllers:
        rep.continuous = continuous.fly(opt, params, tick)

    if opt.lyapunov and PROPOSED in controllers:
        rep.lyapunov = fly_lyapunov(opt, params)
        tick(f"{opt.plant} ideal case (Lyapunov) {PROPOSED}")
        if draw:
            path = out / "lyapunov.png"  # type: ignore[operator]
            plot_lyapunov(rep.lyapunov).savefig(path, dpi=110)
            rep.figures["lyapunov"] = [path]

    def on_eval(ev: Any, count: int) -> None:
        if tuning_progress is not None:
            tuning_progress(count, tuning.budget(), ev.cost)

    if opt.plant == "paper" and opt.full_length and PROPOSED in controllers and set(opt.sims) == set(_scenarios.PAPER):
        # the searches fly a gain's two candidates at once (every core) and share the points they both pass
        # through: the same results as one evaluation at a time, in less time
        memo: dict = {}
        rep.defaults_cost = tuning.evaluate(tuning.start_point("defaults"), params=params, memo=memo)
        if opt.tune:
            for which in tuning.STARTS:
                rep.tuning[which] = tuning.coordinate_search(tuning.start_point(which), params=params, on_evaluation=on_eval, memo=memo)
                tick(f"tuning from the {which}: J = {rep.tuning[which].best.cost:.3f}")

    if opt.rigid_body and opt.plant == "paper":
        rigid_tuned = None
        cfg = tuning.RIGID_BODY
        if opt.tune and opt.full_length and PROPOSED in controllers and set(cfg["sims"]) <= set(opt.sims):
            try:
                rigid_tuned = tuning.coordinate_search(
                    tuning.start_point(cfg["start"]),
                    plant=cfg["plant"],
                    sims=cfg["sims"],
                    params=params,
                    fixed=cfg["fixed"],
                    on_evaluation=on_eval,
                )
            except ValueError as e:  # the start does not complete: reported, no rigid-body set
                rep.tuning["rigid-body failed"] = str(e)
            else:
                rep.tuning["rigid-body"] = rigid_tuned
                # the same set, boundary layer and all, on the paper plant: does the boundary layer change the
                # paper-plant picture (chattering)?
                rep.tuning["rigid-body on paper"] = {
                    n: tuning.evaluate(rigid_tuned.best.gains, sims=(n,), params=params, fixed=cfg["fixed"]) for n in (1, 2, 3)
                }
            tick("tuning for the rigid-body plant" + (f": J = {rigid_tuned.best.cost:.3f}" if rigid_tuned else ": no finite start"))
        for n in opt.sims:
            results = fly("rigid-body", n, controllers, opt.gains)
            if rigid_tuned is not None:
                g = {PROPOSED: tuning.full_gains(rigid_tuned.best.gains, cfg["fixed"])}
                results += fly("rigid-body", n, [PROPOSED], g, label=RIGID_LABEL)
            rep.rigid[n] = [report_row(r) for r in results]
            if draw:
                rep.figures[f"rigid_sim{n}"] = plotting.save_figures(
                    results, out, prefix=f"rigid_sim{n}", kinds=["position"]  # type: ignore[arg-type]
                )
            del results
