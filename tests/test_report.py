"""The reproduction report and the tuning procedure: the measures they add (settling, convergence, overshoot),
the page and its links, the golden record, the CLI, and the coordinate search on an objective whose optimum is
known."""

from __future__ import annotations

import io
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import nnftsmc
from nnftsmc import cli, report, scenarios, tuning


def brute_settling(t: np.ndarray, e: np.ndarray, t0: float, t1: float, band: float) -> float:
    """The time after ``t0`` from which ``e`` stays within ``band`` until ``t1``, by a plain loop."""
    dt = t[1] - t[0]
    last = None
    for k in range(len(t)):
        if t0 - 1e-9 <= t[k] < t1 - 1e-9 and e[k] > band:
            last = k
    if last is None:
        return 0.0
    if t[last] + dt >= t1 - 1e-9:
        return math.inf
    return t[last] + dt - t0


def test_settling_after_each_setpoint_step() -> None:
    r = nnftsmc.simulate(1, "gftsmc", duration=21.0)
    conv = report.convergence(r)
    e = np.linalg.norm(r.position_error, axis=1)
    starts = [t0 for t0, _, _ in conv["steps"]]
    assert starts == [0.0, 10.0, 20.0]
    ends = [10.0, 20.0, 21.0]
    for (t0, band, settle), t1, target, previous in zip(
        conv["steps"], ends, ([0.6, 0.6, 0.6], [0.3, 0.6, 0.6], [0.3, 0.3, 0.6]), ([0, 0, 0], [0.6, 0.6, 0.6], [0.3, 0.6, 0.6])
    ):
        assert band == pytest.approx(0.02 * np.linalg.norm(np.subtract(target, previous)))
        assert settle == pytest.approx(brute_settling(r.t, e, t0, t1, band), abs=1e-12)
    # the step at 20 s has only 1 s to settle in this shortened run: it does not
    assert conv["steps"][2][2] == math.inf
    assert conv["takeoff"] == conv["steps"][0][2] and 0.5 < conv["takeoff"] < 5.0
    # the controller cannot settle before the smoothed set-point it is given does
    assert 0.5 < conv["smoother"] <= conv["settling"] or math.isinf(conv["settling"])


def test_initial_convergence_and_overshoot() -> None:
    r = nnftsmc.simulate(3, "sosmc", duration=14.0)
    conv = report.convergence(r)
    e_vec = r.position_error
    e = np.linalg.norm(e_vec, axis=1)
    (t0, band, settle), = conv["steps"]
    assert t0 == 0.0 and band == pytest.approx(0.02 * e[0])
    assert settle == pytest.approx(brute_settling(r.t, e, 0.0, 4 * math.pi, band), abs=1e-12)
    # overshoot: y starts 0.5 m above its reference and z 0.5 m below (x starts on it and is not counted)
    first = r.t < 4 * math.pi
    expected = max(max(0.0, -e_vec[first, 1].min()) / e_vec[0, 1], max(0.0, e_vec[first, 2].max()) / -e_vec[0, 2])
    assert e_vec[0, 1] == pytest.approx(0.5) and e_vec[0, 2] == pytest.approx(-0.5) and abs(e_vec[0, 0]) < 1e-12
    assert conv["overshoot_initial"] == pytest.approx(expected)
    # a run that did not complete has none of these
    diverged = nnftsmc.simulate(3, duration=1.0, envelope={"max_tracking_error": 0.01})
    assert diverged.status == "diverged"
    assert all(math.isnan(report.convergence(diverged)[k]) for k in ("settling", "overshoot_initial"))


def test_breakpoints_are_the_reference_segment_changes() -> None:
    assert report.breakpoints(scenarios.paper(1), 70.0) == [10.0, 20.0, 30.0, 40.0, 50.0]
    assert report.breakpoints(scenarios.paper(2), 120.0) == [42.0, 55.0, 87.0]
    assert report.breakpoints(scenarios.paper(3), 80.0) == pytest.approx([4 * math.pi, 20.0, 30.0, 40.0])
    assert report.breakpoints(scenarios.paper(3), 25.0) == pytest.approx([4 * math.pi, 20.0])


@pytest.fixture(scope="module")
def short_reproduction(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("reproduce")
    opt = report.Options(duration=2.0, tune=False)
    rep = report.reproduce(opt, out_dir=out / "figures")
    page = report.write_reproduction(rep, out / "figures", out / "docs" / "REPRODUCTION.md", command="test")
    return rep, out, page


def test_the_page_links_every_figure_relative_to_itself(short_reproduction) -> None:
    rep, out, page = short_reproduction
    text = page.read_text(encoding="utf-8")
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    kinds = len(nnftsmc.plotting.FIGURES)
    assert len(links) == 3 * kinds + 3 + 1  # per simulation, rigid-body positions, Lyapunov
    for link in links:
        assert link.startswith("../figures/"), link
        assert (page.parent / link).resolve().is_file(), link
    for heading in ("## Verdicts on the paper's claims", "## Simulation 1", "## Simulation 3",
                    "## The same scenarios on the rigid-body plant", "## Lyapunov evidence", "## Tuning the NN-NFTSMC",
                    "## Deviations from the seed"):
        assert heading in text, heading
    assert report.DEVIATIONS in text
    assert "shortened" in text  # the verdicts say they describe shortened runs
    assert "`test`" in text  # the command
    verdicts = re.findall(r"\| \*\*(holds|partly|does not hold|no difference|not decided)\*\* \|", text)
    assert len(verdicts) == 12


def test_the_page_shows_the_runs_numbers(short_reproduction) -> None:
    rep, out, page = short_reproduction
    text = page.read_text(encoding="utf-8")
    for n in (1, 2, 3):
        section = text.split(f"## Simulation {n}\n", 1)[1].split("\n## ", 1)[0]
        for row in rep.main[n]:
            # the shortened runs last 2 s; PX4's cascade leaves sim 1 at 1.26 s (tests/test_golden.py says why)
            assert row["duration"] == pytest.approx(2.0 if row["status"] == "completed" else row["diverged_at"])
            name = row["controller"]
            line = next(line for line in section.splitlines() if line.startswith((f"| {name} |", f"| **{name}** |")))
            cells = [c.strip() for c in line.strip("|").split("|")]
            assert cells[2] == report.number(row["rmse_norm"], 3) and cells[5] == report.number(row["steady_state_rms_norm"], 2)
    # the rigid-body plant: sim 1 is infeasible, and the page says why with the rotors' yaw authority
    assert "Sim 1 is infeasible" in text and "0.054 N m" in text


def test_golden_record_is_the_main_table(short_reproduction, tmp_path: Path) -> None:
    rep, _, _ = short_reproduction
    path = report.write_golden(rep, tmp_path / "g" / "paper.json")
    g = json.loads(path.read_text(encoding="utf-8"))
    assert g["plant"] == "paper" and g["metrics"] == list(report.GOLDEN_METRICS)
    for n in (1, 2, 3):
        for row in rep.main[n]:
            entry = g["runs"][f"paper{n}"][row["controller"]]
            assert entry["status"] == row["status"]
            # a diverged run's metrics are nan in the table and null in the record
            assert all(entry[k] == row[k] or (entry[k] is None and math.isnan(row[k])) for k in report.GOLDEN_METRICS)


def test_partial_runs_give_no_verdicts(tmp_path: Path) -> None:
    rep = report.reproduce(report.Options(sims=[3], controllers=["sosmc"], duration=0.5, tune=False, rigid_body=False))
    assert rep.lyapunov is None and not rep.ablation and rep.defaults_cost is None
    text = report.render(rep, tmp_path / "R.md", command="x")
    assert "No verdicts" in text and "## Simulation 3" in text and "## Simulation 1" not in text


def test_cli_reproduce_report_and_golden_paths(tmp_path: Path) -> None:
    err = io.StringIO()
    sys_stderr, sys.stderr = sys.stderr, err
    try:
        code = cli.main(["reproduce", "--out", str(tmp_path / "o"), "--report", str(tmp_path / "d" / "R.md"),
                         "--write-golden", str(tmp_path / "g.json"), "--duration", "0.3", "--no-rigid-body",
                         "--controllers", "nn-nftsmc", "sosmc"], out=io.StringIO())
    finally:
        sys.stderr = sys_stderr
    assert code == 0
    page = (tmp_path / "d" / "R.md").read_text(encoding="utf-8")
    assert "](../o/sim1_position.png)" in page and "](../o/lyapunov.png)" in page
    assert set(json.loads((tmp_path / "g.json").read_text())["runs"]["paper2"]) == {"nn-nftsmc", "sosmc"}
    lines = err.getvalue().splitlines()
    # 3 sims × 2 controllers, 3 ablation runs, 1 Lyapunov run: one line each off a terminal
    assert len(lines) == 10 and lines[-1].startswith("[" + "#" * 28 + "] 10/10")


# --- tuning -----------------------------------------------------------------------------------------------


def test_cost() -> None:
    run = {"status": "completed", "steady": 1e-4, "rmse": 0.1, "itae": 100.0, "tv_u": 10.0, "tv_tau": 1000.0}
    assert tuning.cost({1: run}) == pytest.approx(-4 - 1 + 2 + 0.5 * (1 + 3))
    # below the floor, steady errors buy nothing
    assert tuning.cost({1: {**run, "steady": 1e-9}}) == tuning.cost({1: {**run, "steady": tuning.STEADY_FLOOR}})
    assert tuning.cost({1: run, 2: {**run, "rmse": 0.01}}) == pytest.approx(2 * tuning.cost({1: run}) - 1)
    assert tuning.cost({1: run, 2: {"status": "diverged"}}) == math.inf
    assert tuning.cost({1: {**run, "tv_u": 0.0}}) == math.inf
    # a slow tail costs: ten times the ITAE, one more unit of J
    assert tuning.cost({1: {**run, "itae": 1000.0}}) == pytest.approx(tuning.cost({1: run}) + 1)


def test_a_run_that_asks_more_thrust_than_the_rotors_give_fails() -> None:
    # Set A's rotors: 4 k ω_max² = 4 · 2.9842e-5 · 346.15² = 14.303 N, 3× the hover thrust
    assert tuning.thrust_limit() == pytest.approx(14.303, abs=1e-3)
    start = tuning.start_point("defaults")
    ok = tuning.evaluate(start, sims=(3,), slow_dt=None)
    assert ok.completed and ok.runs[3]["peak_thrust"] <= tuning.thrust_limit()
    # a position loop four times as stiff completes sim 3, asking for ~40 N: the rule, not divergence, fails it
    hard = tuning.evaluate({**start, "position.k1": 4 * start["position.k1"]}, sims=(3,), slow_dt=None)
    assert hard.cost == math.inf and "thrust" in str(hard.runs[3]["status"])
    assert hard.runs[3]["peak_thrust"] > 2 * tuning.thrust_limit()


def test_evaluate_flies_the_gains() -> None:
    start = tuning.start_point("defaults")
    ev = tuning.evaluate(start, sims=(3,))
    r = nnftsmc.simulate(3, sample_every=1000)
    assert ev.completed and ev.runs[3]["steady"] == r.metrics["steady_state_rms_norm"]
    assert ev.runs[3]["itae"] == pytest.approx(float(np.sum(r.metrics["itae"])))
    # and at the objective's second rate, 200 Hz
    slow = nnftsmc.simulate(3, dt=tuning.SLOW_DT, sample_every=1000)
    assert ev.runs["3 @ 200 Hz"]["steady"] == slow.metrics["steady_state_rms_norm"]
    assert set(tuning.evaluate(start, sims=(3,), slow_dt=None).runs) == {3}
    assert ev.cost == pytest.approx(tuning.cost(ev.runs))
    # the rbf learning rate sets both loops
    assert tuning.full_gains({"rbf.learning_rate": 0.5}) == {"position.rbf.learning_rate": 0.5, "attitude.rbf.learning_rate": 0.5}
    bad = tuning.evaluate({**start, "position.k1": -1.0}, sims=(3,))
    assert bad.cost == math.inf and bad.runs[3]["status"].startswith("rejected")
    # the defaults start point is the controller's defaults
    d = nnftsmc.default_gains("nn-nftsmc")
    assert start["position.k1"] == d["position.k1"][0] and start["rbf.learning_rate"] == d["position.rbf.learning_rate"]


def _each(fake):
    """A fake of :func:`tuning.evaluate` as the :func:`tuning.evaluate_many` the search calls."""
    return lambda sets, *args, **kwargs: [fake(g, *args) for g in sets]


def test_search_finds_a_known_optimum(monkeypatch: pytest.MonkeyPatch) -> None:
    """On an objective with a known minimum (a bowl in log-gains) the search ends within one finest grid step
    of it, deterministically, inside the bounds."""
    space = (tuning.Gain("a", 0.01, 100.0, 1.0), tuning.Gain("b", 0.01, 100.0, 1.0), tuning.Gain("c", 0.5, 2.0, 1.0))
    optimum = {"a": 7.3, "b": 0.05, "c": 50.0}  # c's optimum lies outside its bounds

    def fake(gains, controller="nn-nftsmc", plant="paper", sims=(1, 2, 3), dt=1e-3, params=None, fixed=None, slow_dt=None):
        j = sum((math.log(gains[k] / optimum[k])) ** 2 * (1 + i) for i, k in enumerate(optimum))
        return tuning.Evaluation(dict(gains), j, {1: {"status": "completed"}})

    monkeypatch.setattr(tuning, "evaluate_many", _each(fake))
    res = tuning.coordinate_search({"a": 1.0, "b": 1.0, "c": 1.0}, space=space)
    step = math.log(tuning.FACTORS[-1])
    assert abs(math.log(res.best.gains["a"] / 7.3)) <= step and abs(math.log(res.best.gains["b"] / 0.05)) <= step
    assert res.best.gains["c"] == 2.0  # clipped to the bound
    assert res.best.cost < res.start.cost and res.history and res.history[-1][-1] == res.best.cost
    assert [f for f, _, _ in res.levels] == list(tuning.FACTORS) and all(conv for _, _, conv in res.levels)
    assert res.evaluations <= tuning.budget(space)
    again = tuning.coordinate_search({"a": 1.0, "b": 1.0, "c": 1.0}, space=space)
    assert again.best.gains == res.best.gains and again.evaluations == res.evaluations
    assert res.changed() == {k: (1.0, v) for k, v in res.best.gains.items()}


def test_search_needs_a_finite_start(monkeypatch: pytest.MonkeyPatch) -> None:
    def fake(gains, *args, **kwargs):
        return tuning.Evaluation(dict(gains), math.inf, {2: {"status": "diverged"}})

    monkeypatch.setattr(tuning, "evaluate_many", _each(fake))
    with pytest.raises(ValueError, match="does not complete"):
        tuning.coordinate_search(tuning.start_point("neutral"))
    with pytest.raises(ValueError, match="no value"):
        tuning.coordinate_search({"position.k1": 1.0})
    with pytest.raises(ValueError, match="start"):
        tuning.start_point("random")


def test_cli_tune_prints_and_writes_the_gains(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    target = {g.key: g.neutral * 2.0 for g in tuning.SEARCH_SPACE}

    def fake(gains, controller="nn-nftsmc", plant="paper", sims=(1, 2, 3), dt=1e-3, params=None, fixed=None, slow_dt=None):
        j = sum(math.log(gains[k] / target[k]) ** 2 for k in target)
        return tuning.Evaluation(dict(gains), j, {n: {"status": "completed", "steady": 1e-5, "rmse": 0.1, "itae": 1.0,
                                                      "tv_u": 1.0, "tv_tau": 1.0} for n in sims})

    monkeypatch.setattr(tuning, "evaluate_many", _each(fake))
    out = io.StringIO()
    path = tmp_path / "best.toml"
    assert cli.main(["tune", "--quiet", "--write", str(path)], out=out) == 0
    text = out.getvalue()
    assert "best: J = 0.0000" in text and "| position.k1 | 1 | 2 |" in text
    gains = cli.load_gains(path)["nn-nftsmc"]
    assert gains["position.k1"] == 2.0 and gains["attitude.rbf.learning_rate"] == gains["position.rbf.learning_rate"] == 2.0
    # on the rigid-body plant: sims 2 and 3 with the boundary layer held fixed
    assert cli.main(["tune", "--quiet", "--plant", "rigid-body", "--write", str(path)], out=io.StringIO()) == 0
    gains = cli.load_gains(path)["nn-nftsmc"]
    assert gains["position.boundary_layer"] == tuning.RIGID_BODY["fixed"]["position.boundary_layer"]
