"""The fast subset of the RotorPy flight study (``benches/flight.py``, issue 11), skipped only when RotorPy is not
installed.

A handful of flights chosen to cover the study's matrix — each vehicle, each trajectory (the circle, its
``forward`` yaw wrapping through ±π, the raw step), each wind, each rate — flown 6 s instead of 10 (the criteria
are evaluated after the same 2 s transient), each asserting the study's own verdict on its cell: every flight
completes, and NN-NFTSMC's RMS after 2 s is at most SE3Control's / 5 on the circles, 1.5 × on the step. The
flights, the criteria and the verdict logic are the study's, imported from ``benches/flight.py``; the wind and the
verdict logic are also checked here without flying.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from bench_loader import load_bench

pytest.importorskip("rotorpy", reason="RotorPy is not installed (pip install 'nnftsmc[rotorpy]')")


flight = load_bench("flight.py")

DURATION = 6.0  # s: 4 s measured after the 2 s transient

#: (vehicle, trajectory, wind, rate): every vehicle, trajectory, wind and rate at least once; 100 Hz — RotorPy's
#: default rate — the most, as the cheapest.
CASES = [
    ("hummingbird", "forward", "gusty", 100),
    # a raw 1 m step on a thrust-to-weight-10 vehicle: the allocation's collective shift, bounded by the weight
    # (mixer::THRUST_SHIFT_WEIGHT), no longer lifts the vehicle through a two-second attitude limit cycle
    ("hummingbird", "step", "none", 100),
    ("crazyflie", "circle", "none", 100),
    ("crazyflie", "forward", "constant", 200),
    ("hummingbird", "circle", "gusty", 500),
    ("crazyflie", "step", "gusty", 200),
]



def _describe(f: dict) -> str:
    rms = "–" if f["rms_after"] is None else f"{f['rms_after'] * 1e3:.3g} mm"
    worst = "–" if f["max_after"] is None else f"{f['max_after']:.3g} m"
    return (
        f"{f['controller']}: exit {f['exit']} at {f['end_time']:.2f} s, RMS {rms} and max {worst} after "
        f"{flight.TRANSIENT:g} s" + (f", {f['error']}" if f["error"] else "")
    )


@pytest.mark.parametrize(("vehicle", "trajectory", "wind", "rate"), CASES,
                         ids=["-".join(map(str, c)) for c in CASES])
def test_flight_study_cell(vehicle, trajectory, wind, rate):
    flights = [flight.fly(vehicle, trajectory, wind, rate, c, DURATION) for c in (flight.STUDIED, flight.BASELINE)]
    (cell,) = flight.verdicts(flights)
    details = "; ".join(_describe(f) for f in flights)
    assert cell["completes"], f"not every flight completes ({', '.join(cell['failed'])}): {details}"
    assert cell["ratio_passes"], (
        f"{flight.STUDIED} RMS / {flight.BASELINE} RMS = {cell['ratio']:.3g} > {cell['limit']:g}: {details}"
    )


# --- what the study relies on --------------------------------------------------------------------------------


def test_se3control_flies_cmd_ctbm_as_its_default_motor_speed_abstraction():
    """SE3Control returns every command key; the vehicle's own allocation of its thrust and moments is the one
    SE3Control uses for its motor speeds, so the study's ``cmd_ctbm`` flies it as RotorPy's default does."""
    runs = [
        flight.build_environment("hummingbird", "forward", "gusty", 100, "se3", abstraction=a).run(
            t_final=1.0, terminate=False
        )
        for a in ("cmd_ctbm", "cmd_motor_speeds")
    ]
    assert np.allclose(runs[0]["state"]["x"], runs[1]["state"]["x"], rtol=0, atol=1e-12)


def test_the_step_is_raw():
    env = flight.build_environment("crazyflie", "step", "none", 100, "se3")
    start = env.vehicle.initial_state
    target = env.trajectory.update(0.0)["x"]
    assert np.allclose(start["v"], 0.0) and np.allclose(start["x"], flight.STEP_START)
    assert np.linalg.norm(target - start["x"]) == pytest.approx(flight.VEHICLES["crazyflie"].step_distance)


# --- the wind, without flying ----------------------------------------------------------------------------------


def test_gusty_wind_is_a_mean_plus_gusts_above_half_a_hertz():
    wind = flight.make_wind("gusty")
    dt, period = 0.01, 10.0  # the gusts' common period: 0.7, 1.1 and 1.7 Hz are 7, 11 and 17 cycles
    t = np.arange(0.0, period, dt)
    samples = np.array([wind.update(ti, np.array([5.0, -3.0, 1.0])) for ti in t])
    assert samples.shape == (len(t), 3)
    # deterministic and uniform in space: another instance, elsewhere, blows the same
    again = flight.make_wind("gusty")
    assert np.array_equal(samples, np.array([again.update(ti, np.zeros(3)) for ti in t]))
    assert np.allclose(samples.mean(axis=0), flight.GUSTY_MEAN, atol=1e-12)
    # nothing but the mean below 0.5 Hz; a line at each gust's frequency on every axis
    spectrum = np.abs(np.fft.rfft(samples - samples.mean(axis=0), axis=0)) / len(t)
    freqs = np.fft.rfftfreq(len(t), dt)
    assert np.all(spectrum[freqs < 0.5] < 1e-12)
    for f, amplitude, _ in flight.GUSTS:
        assert f > 0.5
        line = spectrum[np.argmin(np.abs(freqs - f))]
        assert np.allclose(2 * line, amplitude, rtol=1e-9)
    # the amplitudes the study states: ~0.5-1 m/s on x and y, smaller on z
    amplitudes = np.array([a for _, a, _ in flight.GUSTS])
    assert np.all((amplitudes[:, :2] >= 0.5) & (amplitudes[:, :2] <= 1.0))
    assert np.all(amplitudes[:, 2] < amplitudes[:, :2].min(axis=1))


def test_gusty_wind_refuses_bad_parameters():
    with pytest.raises(ValueError, match="frequencies"):
        flight.GustyWind((1.0, 0.0, 0.0), [(0.0, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0))])
    with pytest.raises(ValueError, match="mean"):
        flight.GustyWind((1.0, 0.0), [])


# --- the verdict logic, without flying -------------------------------------------------------------------------


def _flight(controller, rms, *, trajectory="circle", exit="TIMEOUT", completes=True, rate=100):
    return {
        "vehicle": "hummingbird",
        "trajectory": trajectory,
        "wind": "none",
        "rate": rate,
        "controller": controller,
        "exit": exit,
        "finite": True,
        "end_time": 10.0,
        "rms_after": rms,
        "max_after": None if rms is None else 2 * rms,
        "completes": completes,
        "error": None,
        "warnings": [],
    }


@pytest.mark.parametrize(
    ("trajectory", "nn_rms", "passes"),
    [
        ("circle", 0.002, True),  # exactly SE3's / 5
        ("circle", 0.0021, False),
        ("forward", 0.001, True),
        ("forward", 0.003, False),
        ("step", 0.015, True),  # exactly 1.5 × SE3's
        ("step", 0.0151, False),
    ],
)
def test_ratio_criterion(trajectory, nn_rms, passes):
    (cell,) = flight.verdicts(
        [_flight("nn-nftsmc", nn_rms, trajectory=trajectory), _flight("se3", 0.01, trajectory=trajectory)]
    )
    assert cell["completes"]
    assert cell["ratio"] == pytest.approx(nn_rms / 0.01)
    assert cell["ratio_passes"] is passes and cell["passes"] is passes


def test_a_flight_that_does_not_complete_fails_its_cell_and_the_ratio():
    # a fly-away below RotorPy's 20 m/s: it times out, so the ratio is computed, but the cell fails on both
    flyaway = _flight("nn-nftsmc", 50.0, completes=False)
    (cell,) = flight.verdicts([flyaway, _flight("se3", 0.01)])
    assert not cell["completes"] and cell["failed"] == ["nn-nftsmc"]
    assert cell["ratio"] == pytest.approx(5000.0) and cell["ratio_passes"] is False and not cell["passes"]
    # an early safety exit: no ratio at all; a failing baseline fails the cell as well
    spun = dict(_flight("nn-nftsmc", None, completes=False, exit="OVER_SPIN"), end_time=1.2)
    (cell,) = flight.verdicts([spun, _flight("se3", 0.01)])
    assert cell["ratio"] is None and cell["ratio_passes"] is False
    (cell,) = flight.verdicts([_flight("nn-nftsmc", 0.001), _flight("se3", 0.6, completes=False)])
    assert cell["failed"] == ["se3"] and not cell["passes"]


def test_other_controllers_are_reported_not_judged():
    pid = _flight("pid", None, completes=False, exit="OVER_SPIN")
    (cell,) = flight.verdicts([_flight("nn-nftsmc", 0.001), _flight("se3", 0.01), pid])
    assert cell["passes"] and cell["failed"] == []
    assert flight.verdicts([pid]) == []


def test_without_the_baseline_the_ratio_is_not_evaluated():
    cells = flight.verdicts([_flight("nn-nftsmc", 0.001), _flight("nn-nftsmc", 0.001, rate=200)])
    assert [c["rate"] for c in cells] == [100, 200]
    assert all(c["ratio_passes"] is None and c["passes"] for c in cells)
    assert [s[1:] for s in flight.summary(cells)] == [(2, 2), (0, 0), (0, 0), (2, 2)]


def test_assess_flight_completion_rule():
    t = np.arange(0.0, 6.01, 0.01)
    reference = np.zeros((len(t), 3))
    state = {k: np.zeros((len(t), n)) for k, n in (("x", 3), ("v", 3), ("q", 4), ("w", 3))}
    state["q"][:, 3] = 1.0
    state["x"][:, 0] = np.where(t < 2.0, 3.0, 0.1)  # a large error only inside the transient
    record = flight.assess_flight(t, state, reference, "TIMEOUT")
    assert record["completes"] and record["rms_after"] == pytest.approx(0.1) and record["max_error"] == 3.0
    state["x"][-1, 0] = 0.5  # the bound is strict
    assert not flight.assess_flight(t, state, reference, "TIMEOUT")["completes"]
    state["x"][-1, 0] = 0.1
    assert not flight.assess_flight(t, state, reference, "OVER_SPIN")["completes"]
    state["w"][10, 0] = np.nan
    record = flight.assess_flight(t, state, reference, "TIMEOUT")
    assert not record["finite"] and not record["completes"]


def test_report_regenerates_from_json(tmp_path):
    flights = [_flight("nn-nftsmc", 0.001), _flight("se3", 0.01), _flight("nn-nftsmc", 0.03, rate=200),
               _flight("se3", 0.01, rate=200)]
    for f in flights:
        f.update(cpu_time=1.0, wall_time=1.0)
    meta = {
        "command": "python benches/flight.py",
        "date": "2000-01-01 00:00 UTC",
        "wall_time": 4.0,
        "jobs": 1,
        "flown": {"vehicles": ["hummingbird"], "trajectories": ["circle"], "winds": ["none"], "rates": [100, 200],
                  "controllers": ["nn-nftsmc", "se3"], "duration": 10.0},
        "machine": flight.machine(),
    }
    path = tmp_path / "flights.json"
    flight.write_json(path, meta, flights)
    assert json.loads(path.read_text())["flights"] == flights
    out = tmp_path / "FLIGHT.md"
    assert flight.main(["--from-json", str(path), "--out", str(out)]) == 1  # the 200 Hz cell fails its ratio
    page = out.read_text()
    assert page == flight.render_report(*flight.read_json(path)) + "\n"
    assert "| `circle` | `none` | 1 | 10 | 0.1 | pass | 30 | 10 | 3 | **fail** |" in page
    assert "| every criterion | 1 / 2 |" in page and "(fixed text)" in page


@pytest.mark.parametrize(
    "argv",
    [
        ["--vehicles", "blimp"],
        ["--winds", "calm"],
        ["--controllers", "nn-nftsmc,lqr"],
        ["--rates", "0"],
        ["--rates", "-100"],
        ["--duration", "0"],
        ["--duration", "2"],  # not beyond the transient
        ["--jobs", "0"],
        ["--from-json", "flights.json", "--rates", "100"],
    ],
)
def test_bad_command_lines_are_argparse_errors(argv, capsys):
    with pytest.raises(SystemExit) as e:
        flight.parse_args(argv)
    assert e.value.code == 2
    assert "error:" in capsys.readouterr().err


def test_controller_names():
    assert flight.canonical_controller("nnftsmc:nn-nftsmc") == "nn-nftsmc"
    assert flight.canonical_controller("nnftsmc:se3") == "nnftsmc:se3"  # ours, not RotorPy's baseline
    assert type(flight.make_controller("se3", flight.VEHICLES["crazyflie"].quad_params)).__name__ == "SE3Control"
    ours = flight.make_controller("nnftsmc:se3", flight.VEHICLES["crazyflie"].quad_params)
    assert ours.name == "se3" and ours.control_abstraction == "cmd_ctbm"
