"""nnftsmc.montecarlo: the core's Monte Carlo study from Python — reproducible on any thread count, paired across
controllers, summarised by the core, validated with named errors, written to CSV and Parquet, and on the CLI."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import nnftsmc
from nnftsmc import cli
from nnftsmc.monte_carlo import wilson_interval

FROZEN = {"position.rbf.learning_rate": 0.0, "attitude.rbf.learning_rate": 0.0}
#: short runs: the study's logic, not its physics
FAST = dict(duration=1.0)


def study(**options):
    args = dict(scenario=3, controllers=["nn-nftsmc", "nftsmc"], runs=5, seed=11, **FAST)
    args.update(options)
    return nnftsmc.montecarlo(**args)


def test_the_table_does_not_depend_on_the_thread_count():
    one = study(threads=1).table
    two = study(threads=2).table
    pd.testing.assert_frame_equal(one, two, check_exact=True)
    assert list(one["run"]) == [0, 1, 2, 3, 4] * 2
    assert list(one["seed"]) == [11, 12, 13, 14, 15] * 2


def test_every_controller_flies_the_same_draws():
    t = study().table
    a, b = t[t.label == "nn-nftsmc"].reset_index(), t[t.label == "nftsmc"].reset_index()
    for column in ("seed", "mass_error", "inertia_error_x", "inertia_error_z", "noise_seed"):
        assert list(a[column]) == list(b[column])
    assert a["mass_error"].abs().max() <= 0.3 and a["mass_error"].std() > 0
    # another seed, other draws
    other = study(seed=12).table
    assert list(other["mass_error"][:4]) == list(t["mass_error"][1:5])  # run i of seed 12 is run i + 1 of seed 11


def test_a_frozen_network_is_another_controller():
    r = nnftsmc.montecarlo(
        3, {"learning": "nn-nftsmc", "frozen": {"controller": "nn-nftsmc", "gains": FROZEN}}, runs=3, **FAST
    )
    assert r.gains["frozen"]["position.rbf.learning_rate"] == 0.0
    assert r.gains["learning"]["position.rbf.learning_rate"] > 0.0
    t = r.table
    assert list(t["controller"].unique()) == ["nn-nftsmc"]
    learning, frozen = t[t.label == "learning"], t[t.label == "frozen"]
    assert not np.array_equal(learning["rmse_norm"].to_numpy(), frozen["rmse_norm"].to_numpy())


def test_gains_start_as_simulate_starts_them():
    r = nnftsmc.montecarlo(3, "nn-nftsmc", runs=1, plant="rigid-body", duration=0.2)
    assert r.gain_set == {"nn-nftsmc": "flight"}
    # the flight gains are designed for the study's sensing, the perturbation's noise
    flight, _ = nnftsmc._nnftsmc.run_gains("nn-nftsmc", "rigid-body", 1e-3, noise=r.perturbation["noise"])
    assert r.gains["nn-nftsmc"] == flight
    perfect, _ = nnftsmc._nnftsmc.run_gains("nn-nftsmc", "rigid-body", 1e-3)
    assert perfect != flight
    paper = nnftsmc.montecarlo(3, "nn-nftsmc", runs=1, plant="rigid-body", duration=0.2, gain_set="default")
    assert paper.gain_set == {"nn-nftsmc": "default"}
    assert paper.gains["nn-nftsmc"] == nnftsmc.default_gains("nn-nftsmc")
    # the flight rule on the paper's plant, when asked for (the rate is 1/dt, the sensing the study's)
    forced = nnftsmc.montecarlo(3, "nn-nftsmc", runs=1, duration=0.2, gain_set="flight")
    assert forced.gain_set == {"nn-nftsmc": "flight"}
    assert forced.gains["nn-nftsmc"] == nnftsmc.flight_gains(
        "nn-nftsmc", nnftsmc.QuadrotorParams.preset("A"), 1000, sensing=forced.perturbation["noise"]
    )


def test_the_table_has_every_metric_under_simulate_s_names():
    t = study(runs=2).table
    run = nnftsmc.simulate(3, "nn-nftsmc", duration=1.0).summary()
    core = [k for k in run if k not in ("scenario", "controller", "plant", "status", "diverged_at", "divergence")]
    core = [k for k in core if not k.startswith(("overshoot", "high_frequency_share"))]
    assert set(core) <= set(t.columns)
    for c in ("label", "controller", "run", "seed", "status", "divergence", "diverged_at", "steps", "converged"):
        assert c in t.columns
    assert (t["steps"] == 1000).all() and (t["status"] == "completed").all()


def test_without_perturbation_a_run_is_simulate():
    zero = {"mass_error": 0.0, "inertia_error": 0.0, "amplitude_spread": 0.0, "random_phase": False, "noise": None}
    t = nnftsmc.montecarlo(3, "nn-nftsmc", runs=2, perturbation=zero, **FAST).table
    # a draw replaces the scenario's mass and inertia errors (here by 0)
    base = nnftsmc.scenarios.paper(3).replace(mass_error=0.0, inertia_error=(0.0, 0.0, 0.0))
    alone = nnftsmc.simulate(base, "nn-nftsmc", duration=1.0).metrics
    assert t["rmse_norm"].tolist() == [alone["rmse_norm"]] * 2
    assert t["itae_y"].tolist() == [alone["itae"][1]] * 2


def test_noise_is_perturbation_noise():
    a = study(runs=2, noise={"position": 0.01})
    b = study(runs=2, perturbation={"noise": {"position": 0.01}})
    pd.testing.assert_frame_equal(a.table, b.table)
    assert a.perturbation["noise"] == {"position": 0.01, "velocity": 0.0, "attitude": 0.0, "attitude_rate": 0.0}
    assert not a.table["rmse_norm"].equals(study(runs=2).table["rmse_norm"])


def nearest_rank(values, p):
    v = np.sort(np.asarray(values))
    return v[max(1, math.ceil(p * len(v) / 100)) - 1]


def test_the_summary_agrees_with_the_table():
    r = nnftsmc.montecarlo(3, ["nn-nftsmc", "pid"], runs=6, threshold=0.3, **FAST)
    s, t = r.summary(), r.table
    for label in r.labels:
        rows = t[t.label == label]
        done = rows[rows.status == "completed"]
        assert s.loc[label, "runs"] == len(rows) == 6
        assert s.loc[label, "completed"] == len(done)
        assert s.loc[label, "converged"] == rows["converged"].sum()
        assert (rows["converged"] == ((rows.status == "completed") & (rows.steady_state_rms_norm < 0.3))).all()
        for q in (50, 90, 99):
            assert s.loc[label, f"rmse_p{q}"] == nearest_rank(done["rmse_norm"], q)
            assert s.loc[label, f"steady_state_rms_p{q}"] == nearest_rank(done["steady_state_rms_norm"], q)
        assert s.loc[label, "rmse_max"] == done["rmse_norm"].max()
        low, high = wilson_interval(int(s.loc[label, "converged"]), 6)
        assert (s.loc[label, "success_low"], s.loc[label, "success_high"]) == (low, high)
        assert 0.0 <= low <= s.loc[label, "success_rate"] <= high <= 1.0


def test_wilson_interval():
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(0, 10)[1] > 0.2
    low, high = wilson_interval(95, 100)
    assert 0.88 < low < 0.89 and 0.978 < high < 0.979
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


@pytest.mark.parametrize(
    "options, parameter",
    [
        (dict(runs=0), "runs"),
        (dict(runs=-3), "runs"),
        (dict(runs=2.5), "runs"),
        (dict(controllers="nn-ftsmc"), "controller"),
        (dict(controllers=[]), "controllers"),
        (dict(controllers={"a": {"controler": "pid"}}), "controllers"),
        (dict(controllers={"a": {"controller": "pid", "gains": {"nope": 1.0}}}), "nope"),
        (dict(perturbation={"mass_eror": 0.1}), "perturbation.mass_eror"),
        (dict(perturbation={"mass_error": 1.0}), "perturbation.mass_error"),
        (dict(perturbation={"inertia_error": math.nan}), "perturbation.inertia_error"),
        (dict(perturbation={"amplitude_spread": "big"}), "perturbation.amplitude_spread"),
        (dict(perturbation={"random_phase": 1}), "perturbation.random_phase"),
        (dict(perturbation=[0.1]), "perturbation"),
        (dict(noise={"position": -1e-3}), "noise.position"),
        (dict(noise={"velocity": math.nan}), "noise.velocity"),
        (dict(noise={"seed": 3}), "noise.seed"),
        (dict(noise={"position": 0.0}, perturbation={"noise": None}), "noise"),
        (dict(threshold=0.0), "threshold"),
        (dict(threshold=math.nan), "threshold"),
        (dict(seed=-1), "seed"),
        (dict(threads=0), "threads"),
        (dict(gain_set="paper"), "gain_set"),
        (dict(gain_set="flight", controllers="pid"), "controller"),
        (dict(duration=-1.0), "duration"),
        (dict(progress=3), "on_progress"),
    ],
)
def test_bad_input_is_named(options, parameter):
    with pytest.raises(nnftsmc.ParameterError) as e:
        study(**options)
    assert e.value.parameter == parameter, str(e.value)


def test_the_scenario_is_converted_as_simulate_converts_it():
    with pytest.raises(ValueError, match="simulations 1, 2 and 3"):
        study(scenario=7)
    with pytest.raises(nnftsmc.ParameterError, match="neither 1, 2, 3 nor an existing TOML file"):
        study(scenario="nope.toml")
    assert study(scenario=nnftsmc.scenarios.paper(3), runs=2).table.equals(study(runs=2).table)


def test_progress_counts_every_run():
    calls = []
    study(runs=4, progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1] == (8, 8)


def test_an_exception_in_progress_stops_the_study():
    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        nnftsmc.montecarlo(3, "nn-nftsmc", runs=200, progress=stop)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_the_table_round_trips(tmp_path: Path, suffix):
    r = study(runs=3)
    path = tmp_path / f"study{suffix}"
    if suffix == ".csv":
        r.to_csv(path)
        back = pd.read_csv(path, keep_default_na=False, na_values=[""])
        back["divergence"] = back["divergence"].astype(object)
    else:
        r.to_parquet(path)
        back = pd.read_parquet(path)
    t = r.table
    assert list(back.columns) == list(t.columns) and len(back) == len(t)
    for c in ("label", "seed", "status", "converged", "steps"):
        assert back[c].tolist() == t[c].tolist()
    np.testing.assert_allclose(back["rmse_norm"], t["rmse_norm"], rtol=1e-15)


def test_the_cli_runs_a_study_and_writes_its_rows(tmp_path: Path, capsys):
    out = tmp_path / "mc.csv"
    argv = ["montecarlo", "3", "--controllers", "nn-nftsmc", "pid", "--runs", "3", "--seed", "5", "--duration", "1",
            "--threads", "2", "--mass-error", "0.1", "--noise", "position=0.002", "--out", str(out), "--quiet"]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert "| nn-nftsmc |" in printed and "| pid |" in printed and "wrote 6 runs" in printed
    rows = pd.read_csv(out)
    assert rows["seed"].tolist() == [5, 6, 7] * 2
    assert rows["mass_error"].abs().max() <= 0.1
    api = nnftsmc.montecarlo(3, ["nn-nftsmc", "pid"], 3, {"mass_error": 0.1, "noise": {"position": 0.002}}, seed=5,
                             duration=1.0)
    np.testing.assert_array_equal(rows["rmse_norm"], api.table["rmse_norm"])


@pytest.mark.parametrize(
    "flags, flag",
    [
        (["--runs", "0"], "--runs"),
        (["--mass-error", "1.5"], "--mass-error"),
        (["--amplitude-spread", "nan"], "--amplitude-spread"),
        (["--noise-velocity", "-1"], "--noise-velocity"),
        (["--noise", "heading=1"], "--noise"),
        (["--out", "x.txt"], "--out"),
        (["--controllers", "nope"], "--controllers"),
        (["--threshold", "0"], "--threshold"),
    ],
)
def test_bad_cli_arguments_name_the_flag(flags, flag, capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["montecarlo", "3", "--runs", "2", "--duration", "0.1", "--quiet", *flags])
    assert e.value.code == 2
    assert f"argument {flag}" in capsys.readouterr().err


def test_the_cli_exits_130_on_ctrl_c(monkeypatch, capsys):
    def interrupted(*_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_montecarlo", interrupted)
    assert cli.main(["montecarlo", "3", "--quiet"]) == 130
    assert "nnftsmc: interrupted" in capsys.readouterr().err
